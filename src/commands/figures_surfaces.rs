//! The multi-surface figures of `hrrtc figures` (issue 23): where the one
//! plane of the paper and hrrtc's multi-surface sampling put contact
//! samples, in the two cases the one plane gets wrong. The bar of
//! narrow_tunnels in a tube's corner (floor and left wall touched), seen
//! from above (each sample's reference point); and a cube's corner 1 mm
//! above a 90° ridge, the ridge seen end-on (each sample's point nearest
//! the roof). Grey: one plane; colour: multi-surface; the same draws.

use std::path::Path;

use anyhow::Context;
use hrrtc_core::contact::{
    ContactDetector, ContactShooter, DeviceReading, Draw, EllipseParams, OperatorState,
    ShooterKind, ShooterParams, DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::geometry::collision::{CollisionWorld, Obstacle, Solid};
use hrrtc_core::geometry::mesh::Mesh;
use hrrtc_core::na::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use hrrtc_core::rng::Rng;
use hrrtc_core::space::ConfigSpace;
use hrrtc_core::validation::Validator;
use hrrtc_core::{Config, Real};

use crate::svg::Plot;

const DELTA: Real = 0.003;

/// A 60 mm square tube along x of four box walls, and the bar.
fn tube() -> CollisionWorld {
    let wall = |name: &str, size: [Real; 3], y: Real, z: Real| {
        Obstacle::new(name, Solid::cuboid(size), Isometry3::translation(0.0, y, z))
    };
    CollisionWorld::new(
        Solid::cuboid([0.16, 0.05, 0.05]),
        vec![
            wall("floor", [0.4, 0.3, 0.1], 0.0, -0.08),
            wall("ceiling", [0.4, 0.3, 0.1], 0.0, 0.08),
            wall("left", [0.4, 0.1, 0.06], -0.08, 0.0),
            wall("right", [0.4, 0.1, 0.06], 0.08, 0.0),
        ],
    )
}

/// An open roof along x whose two faces meet at z = 0 at a right angle.
fn ridge() -> CollisionWorld {
    let (w, l) = (0.3 * std::f32::consts::FRAC_1_SQRT_2, 0.3);
    let mut mesh = Mesh {
        vertices: vec![
            Point3::new(-l, 0.0, 0.0),
            Point3::new(l, 0.0, 0.0),
            Point3::new(-l, -w, -w),
            Point3::new(l, -w, -w),
            Point3::new(-l, w, -w),
            Point3::new(l, w, -w),
        ],
        triangles: vec![[0, 2, 3], [0, 3, 1], [0, 1, 5], [0, 5, 4]],
    };
    let roof = Obstacle::new("roof", Solid::mesh(&mut mesh), Isometry3::identity());
    CollisionWorld::new(Solid::cuboid([0.1, 0.1, 0.1]), vec![roof])
}

/// The accepted samples of `n` draws from the part at `pose` pushed by
/// `force`, one plane and multi-surface, mapped to plot coordinates.
fn samples(
    world: &CollisionWorld,
    pose: Config,
    force: Vector3<Real>,
    n: usize,
    seed: u64,
    at: &dyn Fn(&Config) -> (f64, f64),
) -> anyhow::Result<[Vec<(f64, f64)>; 2]> {
    let space = ConfigSpace::new(
        Point3::new(-1.0, -1.0, -1.0),
        Point3::new(1.0, 1.0, 1.0),
        0.09,
    );
    let validator = Validator::new(world, space, DELTA);
    let detector = ContactDetector::new(world, DEFAULT_CONTACT_THRESHOLD);
    let state = OperatorState::update(
        None,
        &DeviceReading { pose, force },
        &detector,
        &EllipseParams::default(),
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let contact = state.contact.context("the figure's part must touch")?;
    let draw = Draw {
        contact: &contact,
        ellipse: state.ellipse.as_ref(),
        touched: &state.touched,
        scale: 1.0,
    };
    let one = ContactShooter::new(
        ShooterKind::Hrrtc,
        ShooterParams::default(),
        world,
        &validator,
    );
    let multi = one.clone().with_multi_surface(0.09);
    let mut out = [Vec::new(), Vec::new()];
    for (k, shooter) in [one, multi].iter().enumerate() {
        let mut rng = Rng::new(seed);
        for _ in 0..n {
            if let Ok(q) = shooter.shoot_in(&draw, &pose, &validator, &mut rng).outcome {
                out[k].push(at(&q));
            }
        }
    }
    Ok(out)
}

fn label(what: &str, n: usize, of: usize) -> String {
    format!("{what}: {n} of {of} accepted")
}

/// Writes both figures into `out`; returns their paths.
pub fn write(out: &Path, n: usize, seed: u64) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();

    let world = tube();
    let pose = Config::from_parts(
        Translation3::new(0.0, -0.004, -0.004),
        UnitQuaternion::identity(),
    );
    let centre = |q: &Config| (q.translation.x as f64, q.translation.y as f64);
    let [one, multi] = samples(
        &world,
        pose,
        Vector3::new(2.0, -1.0, -2.0),
        n,
        seed,
        &centre,
    )?;
    let mut plot = Plot::new(
        "The bar in a tube's corner (floor and left wall), from above",
        "x along the tube (m)",
        "y across it (m)",
        (-0.2, 0.2),
        (-0.045, 0.045),
        false,
    );
    for y in [-0.03, 0.03] {
        plot.line(&[(-0.2, y), (0.2, y)], "#000000", false, None);
    }
    plot.points(
        &one,
        "#999999",
        2.0,
        Some(&label("one plane (the floor's)", one.len(), n)),
    );
    plot.points(
        &multi,
        "#1f77b4",
        1.6,
        Some(&label("multi-surface", multi.len(), n)),
    );
    plot.cross(0.0, -0.004, "#d62728");
    let path = out.join("multi_surface_tube_corner.svg");
    std::fs::write(&path, plot.render())
        .with_context(|| format!("cannot write {}", path.display()))?;
    written.push(path);

    let world = ridge();
    let down = Vector3::new(-1.0, -1.0, -1.0);
    let rotation = UnitQuaternion::rotation_between(&down, &-Vector3::z()).context("a rotation")?;
    let corner = rotation * Vector3::new(-0.05, -0.05, -0.05);
    let pose = Config::from_parts(
        Translation3::from(Vector3::new(0.0, 0.0, 0.001) - corner),
        rotation,
    );
    let roof = world.clone();
    let nearest = move |q: &Config| {
        let p = roof
            .contacts(q, 0.05)
            .into_iter()
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
            .map_or(Point3::origin(), |c| c.point_on_part);
        (p.y as f64, p.z as f64)
    };
    let [one, multi] = samples(&world, pose, -Vector3::z() * 3.0, n, seed, &nearest)?;
    let mut plot = Plot::new(
        "A cube's corner 1 mm above a 90° ridge, the ridge end-on",
        "y (m)",
        "z (m)",
        (-0.08, 0.08),
        (-0.09, 0.02),
        true,
    );
    plot.line(
        &[(-0.09, -0.09), (0.0, 0.0), (0.09, -0.09)],
        "#000000",
        false,
        None,
    );
    plot.points(
        &one,
        "#999999",
        2.0,
        Some(&label("one plane (the bisector)", one.len(), n)),
    );
    plot.points(
        &multi,
        "#2ca02c",
        1.6,
        Some(&label(
            "multi-surface: the part's point nearest the roof",
            multi.len(),
            n,
        )),
    );
    plot.cross(0.0, 0.001, "#d62728");
    let path = out.join("multi_surface_ridge.svg");
    std::fs::write(&path, plot.render())
        .with_context(|| format!("cannot write {}", path.display()))?;
    written.push(path);
    Ok(written)
}
