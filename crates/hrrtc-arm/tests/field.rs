//! The arm's distance field on what users bring: a tilted slab read as a box
//! and as a mesh must give the same signed distances, so that the arm feels
//! a CAD face as it feels the primitive it approximates.

use hrrtc_arm::field::distance_field::DistanceField;
use hrrtc_core::geometry::collision::{CollisionWorld, Obstacle, Solid};
use hrrtc_core::geometry::mesh::Mesh;
use hrrtc_core::na::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use hrrtc_core::rng::Rng;
use hrrtc_core::space::ConfigSpace;
use hrrtc_core::Real;

/// A 0.8 × 0.6 × 0.1 m slab turned by 20° about z and 35° about x, as a box
/// or as a mesh, under a 0.1 m cube part.
fn tilted_slab(as_mesh: bool, rot: UnitQuaternion<Real>) -> CollisionWorld {
    let size = [0.8, 0.6, 0.1];
    let slab = if as_mesh {
        Solid::mesh(&mut Mesh::cuboid(size))
    } else {
        Solid::cuboid(size)
    };
    let pose = Isometry3::from_parts(Translation3::identity(), rot);
    CollisionWorld::new(
        Solid::mesh(&mut Mesh::cuboid([0.1, 0.1, 0.1])),
        vec![Obstacle::new("tilted slab", slab, pose)],
    )
}

#[test]
fn the_arms_distance_field_reads_a_mesh_face_as_it_reads_the_box() {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (20.0 as Real).to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), (35.0 as Real).to_radians());
    let n = rot * Vector3::z();
    let space = ConfigSpace::new(
        Point3::new(-1.0, -1.0, -1.0),
        Point3::new(1.0, 1.0, 1.0),
        0.1,
    );
    let fields: Vec<DistanceField> = [false, true]
        .into_iter()
        .map(|as_mesh| DistanceField::for_world(&tilted_slab(as_mesh, rot), &space).unwrap())
        .collect();
    let mut rng = Rng::new(5);
    for _ in 0..2000 {
        // Points above the top face, from 2 cm inside the slab to 2 cm out.
        let along = rot * Vector3::new(rng.range(-0.35, 0.35), rng.range(-0.25, 0.25), 0.0);
        let h = rng.range(-0.02, 0.02);
        let p = Point3::from(along + n * (0.05 + h));
        let (a, b) = (fields[0].distance(&p), fields[1].distance(&p));
        assert!((a - b).abs() < 1e-3, "box {a}, mesh {b} at height {h}");
        if h.abs() > 0.005 {
            assert_eq!(a.signum(), h.signum());
        }
    }
}
