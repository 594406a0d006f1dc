//! What users bring: meshes that are open, double-sided or wound inwards,
//! thin mesh walls and sharp mesh edges under edge validation, contact on
//! tilted mesh faces at micrometre gaps and beside walls, and an STL part.
//! Each test sets up a case that the checks must tell apart, so that it
//! fails if they do not.

use std::path::{Path, PathBuf};

use hrrtc_core::contact::{contact_point, ContactDetector, DeviceReading, OperatorState};
use hrrtc_core::contact::{face_distance, ContactShooter, ShooterKind, ShooterParams};
use hrrtc_core::contact::{haptic_ellipse, EllipseParams};
use hrrtc_core::geometry::mesh::Mesh;
use hrrtc_core::geometry::solidity::Solidity;
use hrrtc_core::na::{Point3, Translation3, Unit, UnitQuaternion, Vector3};
use hrrtc_core::rng::Rng;
use hrrtc_core::scene::Scene;
use hrrtc_core::validation::Validator;
use hrrtc_core::{Config, Real};

/// A fresh directory for one test's files.
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hrrtc-meshes-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_obj(dir: &Path, name: &str, m: &Mesh) {
    let mut s = String::new();
    for v in &m.vertices {
        s += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    for t in &m.triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(dir.join(name), s).unwrap();
}

fn reversed(m: &Mesh) -> Vec<[u32; 3]> {
    m.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect()
}

/// A scene with a 0.1 m cube part (a mesh) at the origin and one obstacle.
fn scene_with(dir: &Path, obstacle: &str, part: &str) -> Result<Scene, String> {
    write_obj(dir, "cube.obj", &Mesh::cuboid([0.1, 0.1, 0.1]));
    let text = format!(
        r#"
        resolution = 0.005
        [part]
        {part}
        [bounds]
        min = [-1.0, -1.0, -1.0]
        max = [1.0, 1.0, 1.0]
        [start]
        position = [0.0, 0.0, 0.0]
        [goal]
        position = [0.8, 0.8, 0.8]
        [[obstacles]]
        name = "shell"
        {obstacle}
        "#
    );
    Scene::from_toml(&text, dir, Path::new("case")).map_err(|e| e.to_string())
}

#[test]
fn open_and_double_sided_meshes_are_surfaces_and_closed_ones_are_solids() {
    let d = dir("solidity");
    let shell = Mesh::cuboid([0.4, 0.4, 0.4]);
    let mut open = shell.clone();
    open.triangles.drain(2..4); // no lid (+z)
    let mut twice = shell.clone();
    twice.triangles.extend(reversed(&shell));
    let mut inward = shell.clone();
    inward.triangles = reversed(&shell);
    let mut sheet = shell.clone();
    sheet.triangles.truncate(2);
    sheet.triangles.extend(reversed(&sheet));

    let part = r#"mesh = "cube.obj""#;
    // The cube at the origin sits inside the 0.4 m shell, touching nothing.
    for (name, mesh, solid) in [
        ("closed.obj", &shell, true),
        ("inward.obj", &inward, true),
        ("open.obj", &open, false),
        ("twice.obj", &twice, false),
        ("sheet.obj", &sheet, false),
    ] {
        write_obj(&d, name, mesh);
        let loaded = scene_with(&d, &format!(r#"mesh = "{name}""#), part);
        if solid {
            let err = loaded.err().unwrap_or_default();
            assert!(err.contains("start pose collides"), "{name}: {err}");
        } else {
            let scene = loaded.unwrap_or_else(|e| panic!("{name}: {e}"));
            let o = &scene.world.obstacles[0];
            assert!(!o.solid.closed, "{name}");
            assert!(scene.world.is_free(&scene.start), "{name}");
            // Its triangles still count: the cube across the shell's floor.
            assert!(
                !scene.world.is_free(&Config::translation(0.0, 0.0, -0.2)),
                "{name}"
            );
        }
    }
    let kinds = |m: &Mesh| hrrtc_core::geometry::collision::Solid::mesh(&mut m.clone()).solidity;
    assert_eq!(kinds(&shell), Solidity::Solid);
    assert_eq!(kinds(&inward), Solidity::TurnedOutwards);
    assert!(matches!(kinds(&open), Solidity::Open { .. }));
    assert!(matches!(kinds(&twice), Solidity::DoubleSided { .. }));
    assert!(matches!(kinds(&sheet), Solidity::DoubleSided { .. }));
}

/// A thin mesh plate (2 mm, under δ = 5 mm) standing in x = 0 up to z = 0,
/// and a sharp mesh wedge (a 10° edge along y at x = 0.3, z = 0).
fn thin_and_sharp(d: &Path) -> Scene {
    write_obj(d, "plate.obj", &Mesh::cuboid([0.002, 0.6, 0.6]));
    let (h, w) = (0.2 as Real, 0.2 * (5.0 as Real).to_radians().tan());
    let wedge = Mesh {
        vertices: vec![
            Point3::new(-w, -0.3, -h),
            Point3::new(w, -0.3, -h),
            Point3::new(0.0, -0.3, 0.0),
            Point3::new(-w, 0.3, -h),
            Point3::new(w, 0.3, -h),
            Point3::new(0.0, 0.3, 0.0),
        ],
        triangles: vec![
            [0, 2, 1],
            [3, 4, 5],
            [0, 1, 4],
            [0, 4, 3],
            [1, 2, 5],
            [1, 5, 4],
            [2, 0, 3],
            [2, 3, 5],
        ],
    };
    write_obj(d, "wedge.obj", &wedge);
    let text = r#"
        resolution = 0.005
        [part]
        mesh = "cube.obj"
        [bounds]
        min = [-0.5, -0.3, -0.3]
        max = [0.8, 0.3, 0.3]
        [start]
        position = [-0.4, 0.0, 0.2]
        [goal]
        position = [0.7, 0.0, 0.2]
        [[obstacles]]
        name = "thin plate"
        mesh = "plate.obj"
        position = [0.0, 0.0, -0.3]
        [[obstacles]]
        name = "wedge"
        mesh = "wedge.obj"
        position = [0.3, 0.0, 0.0]
        "#;
    write_obj(d, "cube.obj", &Mesh::cuboid([0.1, 0.1, 0.1]));
    Scene::from_toml(text, d, Path::new("thin_and_sharp")).unwrap()
}

#[test]
fn accepted_edges_are_free_at_every_instant_near_thin_plates_and_sharp_edges() {
    let scene = thin_and_sharp(&dir("certified"));
    let delta = scene.resolution.unwrap();
    let v = Validator::for_scene(&scene, delta);
    let space = &scene.space;
    let mut rng = Rng::new(11);
    let (mut accepted, mut plain_tunnels) = (0, 0);
    let fine_free = |a: &Config, b: &Config| {
        let n = (space.distance(a, b) / (delta / 50.0)).ceil().max(1.0) as usize;
        (0..=n).all(|i| {
            scene
                .world
                .is_free(&space.interpolate(a, b, i as Real / n as Real))
        })
    };
    let cube = Mesh::cuboid([0.1, 0.1, 0.1]);
    for k in 0..6000 {
        // Straight moves of a turned cube whose lowest corner passes over the
        // plate's top edge (x = 0) or the wedge's ridge (x = 0.3), both at
        // z = 0, from 2 mm below to 8 mm above: below, it crosses 2 mm of
        // plate or a fraction of a millimetre of wedge, less than δ.
        let x0 = if k % 2 == 0 { 0.0 } else { 0.3 };
        let r = UnitQuaternion::from_scaled_axis(Vector3::new(
            rng.normal(),
            rng.normal(),
            rng.normal(),
        ));
        let low = cube
            .vertices
            .iter()
            .map(|p| r * p)
            .min_by(|a, b| a.z.total_cmp(&b.z))
            .unwrap();
        let (length, dip) = (rng.range(0.01, 0.05), rng.range(-0.002, 0.008));
        let (y, dy) = (rng.range(-0.2, 0.2), rng.range(-0.01, 0.01));
        let centre = |t: Real| {
            Vector3::new(
                x0 - low.x + length * (t - 0.5),
                y + dy * t - low.y,
                dip - low.z,
            )
        };
        let a = Config::from_parts(Translation3::from(centre(0.0)), r);
        let b = Config::from_parts(Translation3::from(centre(1.0)), r);
        if !v.is_free(&a) {
            continue;
        }
        let truly_free = fine_free(&a, &b);
        if v.edge_is_valid(&a, &b) {
            accepted += 1;
            assert!(
                truly_free,
                "an accepted edge collides between its checks: {a:?} → {b:?}"
            );
        }
        // δ-stepping on the obstacles as they are, as before meshes had a
        // margin: checks the same states without it.
        let n = v.steps(&a, &b);
        let plain = (1..=n).all(|i| {
            scene
                .world
                .is_free(&space.interpolate(&a, &b, i as Real / n as Real))
        });
        plain_tunnels += (plain && !truly_free) as u32;
    }
    assert!(accepted > 500, "only {accepted} edges accepted");
    // The cases are hard enough that stepping alone misses collisions.
    assert!(
        plain_tunnels > 5,
        "δ-stepping missed only {plain_tunnels} collisions"
    );
}

/// A slab tilted by `angle` about x then 20° about z: as a box or as the
/// same box as a mesh. Returns the scene and the unit normal of its top.
fn tilted_slab(
    d: &Path,
    as_mesh: bool,
    part: &str,
    angle: Real,
) -> (Scene, Unit<Vector3<Real>>, UnitQuaternion<Real>) {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (20.0 as Real).to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), angle.to_radians());
    write_obj(d, "slab.obj", &Mesh::cuboid([0.8, 0.6, 0.1]));
    write_obj(d, "cube.obj", &Mesh::cuboid([0.1, 0.1, 0.1]));
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/parts/plate.stl"),
        d.join("plate.stl"),
    )
    .unwrap();
    let q = rot.coords;
    let shape = if as_mesh {
        r#"mesh = "slab.obj""#
    } else {
        "box = [0.8, 0.6, 0.1]"
    };
    let text = format!(
        r#"
        resolution = 0.004
        [part]
        mesh = "{part}"
        [bounds]
        min = [-1.0, -1.0, -1.0]
        max = [1.0, 1.0, 1.0]
        [start]
        position = [-0.8, -0.8, -0.8]
        [goal]
        position = [0.8, 0.8, 0.8]
        [[obstacles]]
        name = "tilted slab"
        {shape}
        orientation = [{}, {}, {}, {}]
        "#,
        q.x, q.y, q.z, q.w
    );
    let scene = Scene::from_toml(&text, d, Path::new("tilted")).unwrap();
    (scene, Unit::new_normalize(rot * Vector3::z()), rot)
}

/// The part resting on the slab's top face at `gap`, its frame aligned with
/// the slab, lifted by the part's half thickness `half`.
fn resting(n: &Unit<Vector3<Real>>, rot: &UnitQuaternion<Real>, half: Real, gap: Real) -> Config {
    let along = *rot * Vector3::new(0.1, -0.05, 0.0);
    Config::from_parts(
        Translation3::from(along + n.into_inner() * (0.05 + half + gap)),
        *rot,
    )
}

#[test]
fn the_contact_normal_is_the_faces_at_micrometre_gaps_on_boxes_and_meshes() {
    let d = dir("normals");
    for (part, half) in [("cube.obj", 0.05), ("plate.stl", 0.01)] {
        for as_mesh in [false, true] {
            let (scene, n, rot) = tilted_slab(&d, as_mesh, part, 35.0);
            let detector = ContactDetector::new(&scene.world, 0.003);
            for gap in [1e-6, 3e-6, 3e-5, 1e-3] {
                let q = resting(&n, &rot, half, gap);
                let reading = DeviceReading {
                    pose: q,
                    force: -n.into_inner() * 3.0,
                };
                let s = OperatorState::update(None, &reading, &detector, &EllipseParams::default())
                    .unwrap();
                let c = s
                    .contact
                    .unwrap_or_else(|| panic!("{part} mesh={as_mesh} gap {gap}: no contact"));
                let angle = c.normal.dot(&n).clamp(-1.0, 1.0).acos().to_degrees();
                assert!(
                    angle < 0.01,
                    "{part} mesh={as_mesh} gap {gap}: normal {angle}° off"
                );
                // The contact point is under the part's middle (its lowest
                // face lies on the plane), not at a corner.
                let under = q.translation.vector - n.into_inner() * (half + gap);
                assert!(
                    (c.point.coords - under).norm() < 1e-4,
                    "{part} mesh={as_mesh} gap {gap}: contact point {:?}, expected {under:?}",
                    c.point
                );
            }
        }
    }
}

/// Draws `n` contact configurations for the cube resting on the slab, with
/// a firm sliding push; returns (accepted, every accepted configuration's
/// distance to the contact face and its lowest corner's height).
fn draws(
    scene: &Scene,
    q: &Config,
    n_c: &Unit<Vector3<Real>>,
    kind: ShooterKind,
    n: usize,
) -> (usize, Vec<(Real, Real)>) {
    let validator = Validator::for_scene(scene, scene.resolution.unwrap());
    let detector = ContactDetector::new(&scene.world, 0.003);
    let force = -n_c.into_inner() * 8.0 + q.rotation * Vector3::x() * 6.0;
    let s = OperatorState::update(
        None,
        &DeviceReading { pose: *q, force },
        &detector,
        &EllipseParams::default(),
    )
    .unwrap();
    let mut contact = s.contact.unwrap();
    contact.delta_p = q.rotation * Vector3::new(0.002, 0.001, 0.0);
    let ellipse = haptic_ellipse(&contact, &EllipseParams::default(), 0.0);
    let params = ShooterParams::default();
    let shooter = ContactShooter::new(kind, params, &scene.world, &validator);
    let mut rng = Rng::new(4);
    let mut out = Vec::new();
    for _ in 0..n {
        if let Ok(c) = shooter
            .shoot(&contact, Some(&ellipse), q, &validator, &mut rng)
            .outcome
        {
            let d = face_distance(&scene.world, &c, &contact, 0.05, params.tolerance)
                .unwrap_or(Real::INFINITY);
            let (_, low) = contact_point(
                &scene.world.part.vertices,
                &c,
                &contact.plane_point,
                &contact.normal,
            );
            out.push((d, low));
        }
    }
    (out.len(), out)
}

#[test]
fn contact_sampling_on_a_mesh_face_matches_the_same_box() {
    let d = dir("sampling");
    let margin = 0.004 / 2.0;
    let band = margin + ShooterParams::default().tolerance;
    for kind in [ShooterKind::Hrrtc, ShooterKind::Irrtc] {
        let mut counts = Vec::new();
        for as_mesh in [false, true] {
            let (scene, n, rot) = tilted_slab(&d, as_mesh, "cube.obj", 35.0);
            let q = resting(&n, &rot, 0.05, 0.0005);
            let (accepted, samples) = draws(&scene, &q, &n, kind, 2000);
            for (dist, low) in samples {
                assert!(
                    dist >= margin - 1e-5 && dist <= band + 1e-5,
                    "{kind:?} mesh={as_mesh}: {dist} m from the contact face, band [{margin}, {band}]"
                );
                assert!(
                    low <= band + 1e-4,
                    "{kind:?} mesh={as_mesh}: lowest corner {low} m up"
                );
            }
            counts.push(accepted);
        }
        let (boxes, meshes) = (counts[0] as f64, counts[1] as f64);
        assert!(boxes > 200.0, "{kind:?}: {boxes} accepted on the box");
        assert!(
            (meshes / boxes - 1.0).abs() < 0.1,
            "{kind:?}: {meshes} accepted on the mesh, {boxes} on the box"
        );
    }
}

#[test]
fn samples_past_a_faces_edge_beside_a_wall_are_not_in_contact_with_it() {
    // A floor ending at x = 0.2 and a wall rising beyond a 5 mm slot, and
    // the cube resting on the floor 7 cm from its edge, pushed towards it.
    let d = dir("edge");
    write_obj(&d, "cube.obj", &Mesh::cuboid([0.1, 0.1, 0.1]));
    for as_mesh in [false, true] {
        let (floor, wall) = if as_mesh {
            write_obj(&d, "floor.obj", &Mesh::cuboid([0.6, 0.6, 0.1]));
            write_obj(&d, "wall.obj", &Mesh::cuboid([0.1, 0.6, 0.4]));
            (r#"mesh = "floor.obj""#, r#"mesh = "wall.obj""#)
        } else {
            ("box = [0.6, 0.6, 0.1]", "box = [0.1, 0.6, 0.4]")
        };
        let text = format!(
            r#"
            resolution = 0.004
            [part]
            mesh = "cube.obj"
            [bounds]
            min = [-0.5, -0.5, -0.5]
            max = [0.5, 0.5, 0.5]
            [start]
            position = [-0.3, 0.0, 0.3]
            [goal]
            position = [0.0, 0.0, 0.3]
            [[obstacles]]
            name = "floor"
            {floor}
            position = [-0.1, 0.0, -0.05]
            [[obstacles]]
            name = "wall"
            {wall}
            position = [0.255, 0.0, 0.0]
            "#
        );
        let scene = Scene::from_toml(&text, &d, Path::new("edge")).unwrap();
        let n = Vector3::z_axis();
        let q = Config::translation(0.13, 0.0, 0.0505);
        let (accepted, samples) = draws(&scene, &q, &n, ShooterKind::Hrrtc, 3000);
        assert!(accepted > 100, "mesh={as_mesh}: {accepted} accepted");
        let band = 0.002 + ShooterParams::default().tolerance;
        for (dist, low) in samples {
            assert!(
                dist <= band + 1e-5,
                "mesh={as_mesh}: {dist} m from the floor"
            );
            assert!(
                low.abs() <= band + 1e-4,
                "mesh={as_mesh}: lowest corner {low} m from the floor's plane"
            );
        }
    }
}

#[test]
fn an_stl_plate_is_placed_on_its_drawn_point_on_a_steep_face() {
    // plate.stl repeats each corner once per triangle; on a face tilted by
    // 70° the contact point must be the middle of its lowest distinct
    // corners, exactly where the shooter drew it.
    let d = dir("stl");
    let (scene, n, rot) = tilted_slab(&d, true, "plate.stl", 70.0);
    // The distinct corners, read from the file here (not by hrrtc's loader).
    let raw = std::fs::read(d.join("plate.stl")).unwrap();
    let count = u32::from_le_bytes(raw[80..84].try_into().unwrap()) as usize;
    let mut corners: Vec<[u32; 3]> = Vec::new();
    for t in 0..count {
        for k in 0..3 {
            let at = |c: usize| {
                let o = 84 + 50 * t + 12 + 12 * k + 4 * c;
                u32::from_le_bytes(raw[o..o + 4].try_into().unwrap())
            };
            let bits = [at(0), at(1), at(2)];
            if !corners.contains(&bits) {
                corners.push(bits);
            }
        }
    }
    assert_eq!(corners.len(), 8);
    let corners: Vec<Point3<Real>> = corners
        .iter()
        .map(|b| {
            Point3::new(
                f32::from_bits(b[0]),
                f32::from_bits(b[1]),
                f32::from_bits(b[2]),
            )
        })
        .collect();

    let q = resting(&n, &rot, 0.01, 0.0005);
    let validator = Validator::for_scene(&scene, 0.004);
    let detector = ContactDetector::new(&scene.world, 0.003);
    let s = OperatorState::update(
        None,
        &DeviceReading {
            pose: q,
            force: -n.into_inner() * 5.0 + rot * Vector3::x() * 3.0,
        },
        &detector,
        &EllipseParams::default(),
    )
    .unwrap();
    let contact = s.contact.unwrap();
    let ellipse = s.ellipse.unwrap();
    let shooter = ContactShooter::new(
        ShooterKind::Hrrtc,
        ShooterParams::default(),
        &scene.world,
        &validator,
    );
    let mut rng = Rng::new(8);
    let (mut accepted, mut off) = (0, 0);
    let mut drawn_sum = Vector3::zeros();
    for _ in 0..2000 {
        let shot = shooter.shoot(&contact, Some(&ellipse), &q, &validator, &mut rng);
        drawn_sum += shot.point.coords;
        if let Ok(c) = shot.outcome {
            accepted += 1;
            let (p, _) = contact_point(&corners, &c, &contact.plane_point, &contact.normal);
            off += ((p - shot.point).norm() > 2e-4) as u32;
        }
    }
    assert!(accepted > 500, "{accepted} accepted");
    assert_eq!(
        off, 0,
        "{off} of {accepted} placed more than 0.2 mm from their point"
    );
    // The ellipse's centre is the contact point: the mean of the drawn
    // points is within 4 standard errors of it.
    let mean = drawn_sum / 2000.0;
    let se = ellipse.semi_major / 2.0 / (2000.0 as Real).sqrt();
    assert!(
        (mean - contact.point.coords).norm() < 4.0 * se,
        "mean {mean:?} vs centre {:?}",
        contact.point
    );
}

/// Two closed cubes of edge `size` in one mesh, the second moved by `offset`.
fn two_cubes(size: Real, offset: Vector3<Real>) -> Mesh {
    let mut m = Mesh::cuboid([size; 3]);
    let other = Mesh::cuboid([size; 3]);
    let n = m.vertices.len() as u32;
    m.vertices.extend(other.vertices.iter().map(|v| v + offset));
    m.triangles
        .extend(other.triangles.iter().map(|t| t.map(|i| i + n)));
    m
}

#[test]
fn each_piece_of_a_solid_holds_the_part_on_its_own() {
    use hrrtc_core::geometry::collision::{CollisionWorld, Obstacle, Solid};
    use hrrtc_core::na::Isometry3;
    // Overlapping shells, as CAD exports them: cubes [0, 1]³ and
    // [0.6, 1.6] × [0, 1]². A small cube at (0.3, 0.5, 0.5) is inside the
    // first, and nearest to a face of the second that faces it.
    let shells = Solid::mesh(&mut two_cubes(1.0, Vector3::new(0.6, 0.0, 0.0)));
    assert_eq!(shells.bodies.len(), 2);
    let world = CollisionWorld::new(
        Solid::mesh(&mut Mesh::cuboid([0.05; 3])),
        vec![Obstacle::new(
            "shells",
            shells,
            Isometry3::translation(0.5, 0.5, 0.5),
        )],
    );
    let inside = Config::translation(0.3, 0.5, 0.5);
    assert!(!world.is_free(&inside), "inside the first shell");
    assert!(
        !world.is_free(&Config::translation(1.5, 0.5, 0.5)),
        "inside the second"
    );
    assert!(world.is_free(&Config::translation(2.5, 0.5, 0.5)));
    // Penetration without surfaces crossing is still a contact, at 0.
    let c = world.contacts(&inside, 0.001);
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].distance, 0.0);
    assert_eq!(world.distance_to(&inside, 0, 0.001), Some(0.0));

    // A solid part around one of two far-apart small cubes of one obstacle.
    let pair = Solid::mesh(&mut two_cubes(0.01, Vector3::new(0.5, 0.0, 0.0)));
    let world = CollisionWorld::new(
        Solid::mesh(&mut Mesh::cuboid([0.1; 3])),
        vec![Obstacle::new("pair", pair, Isometry3::identity())],
    );
    assert!(
        !world.is_free(&Config::identity()),
        "the part swallows the first cube"
    );
    assert!(world.is_free(&Config::translation(0.25, 0.0, 0.0)));
    // The same with margins (edge validation's world).
    let grown = world.inflated(0.002);
    assert!(!grown.is_free(&Config::identity()));
}

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(format!("{name}.toml"))
}

/// Configurations of a shipped scene near its route (σ 4 mm, 2.3° per
/// axis): the part against and inside the meshes.
fn near_route(scene: &Scene, n: usize, seed: u64) -> Vec<Config> {
    let mut rng = Rng::new(seed);
    let mut noise = |s: f64| {
        Vector3::new(
            rng.normal() as Real,
            rng.normal() as Real,
            rng.normal() as Real,
        ) * s as Real
    };
    (0..n)
        .map(|k| {
            let route = &scene.route;
            let (a, b) = (
                &route[k % (route.len() - 1)],
                &route[k % (route.len() - 1) + 1],
            );
            let t = (k as Real * 0.618).fract();
            let p = a.translation.vector.lerp(&b.translation.vector, t) + noise(0.004);
            let r =
                a.rotation.slerp(&b.rotation, t) * UnitQuaternion::from_scaled_axis(noise(0.04));
            Config::from_parts(Translation3::from(p), r)
        })
        .collect()
}

#[test]
fn the_quick_proximity_queries_give_the_exact_queries_answers_on_cad_meshes() {
    // `is_within` stops at the first close pair, the distance searches
    // nearest first and skips pairs that cannot beat the best, and the
    // touched set's normals come from the contact query's own pairs: each
    // must answer exactly as the full searches do.
    let (mut close, mut far, mut normals) = (0, 0, 0);
    for name in ["peg_in_hole", "ring_puzzle"] {
        let scene = Scene::load(shipped(name)).unwrap();
        let world = &scene.world;
        for q in near_route(&scene, 120, 5) {
            for margin in [0.0025, 0.0055] {
                let exact = world.distance(&q, margin).is_some();
                assert_eq!(world.is_within(&q, margin), exact, "{name} at {q}");
                for i in 0..world.obstacles.len() {
                    let exact = world.distance_to(&q, i, margin).is_some();
                    assert_eq!(world.is_within_of(&q, i, margin), exact);
                }
                close += exact as u32;
                far += !exact as u32;
            }
            let one = world.contacts_with_normals(&q, 0.006);
            let two = world.contacts(&q, 0.006);
            assert_eq!(one.len(), two.len());
            for ((c, n), d) in one.iter().zip(&two) {
                assert_eq!(
                    (c.obstacle, c.point_on_part, c.point_on_obstacle, c.distance),
                    (d.obstacle, d.point_on_part, d.point_on_obstacle, d.distance)
                );
                assert_eq!(*n, world.surface_normal(&q, d));
                normals += 1;
            }
        }
    }
    assert!(
        close > 50 && far > 50 && normals > 50,
        "{close} close, {far} far, {normals} normals"
    );
}
