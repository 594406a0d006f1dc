//! Contact planning: HapticSampling's ellipse (equations 1–3), the contact
//! shooters' settling, the operator state, degenerate inputs, and the
//! interactive planner's authority sharing (Algorithm 2).

use std::path::Path;
use std::sync::Arc;

use hrrtc_core::contact::{haptic_ellipse, AreaLaw, Ellipse, EllipseParams};
use hrrtc_core::contact::{
    tangent_of, Contact, ContactDetector, DeviceReading, OperatorState, DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::contact::{Alpha, Extensions, InteractivePlanner, InteractiveSettings};
use hrrtc_core::contact::{ContactShooter, ShooterKind, ShooterParams, Touched};
use hrrtc_core::na::{Point3, Translation3, Unit, UnitQuaternion, Vector3};
use hrrtc_core::planner::{self, BiRrt, Limits, Planner, PlannerSettings, Problem};
use hrrtc_core::rng::Rng;
use hrrtc_core::scene::Scene;
use hrrtc_core::validation::Validator;
use hrrtc_core::{Config, Real};

const N: usize = 10_000;

/// A contact on the plane z = 0 (normal +z) at the origin.
fn flat_contact(force: Vector3<Real>, delta_p: Vector3<Real>) -> Contact {
    let normal = Vector3::z_axis();
    Contact {
        plane_point: Point3::origin(),
        normal,
        tangent: tangent_of(&normal),
        point: Point3::new(0.1, -0.2, 0.0),
        force,
        delta_p,
        start_orientation: UnitQuaternion::identity(),
        obstacle: 0,
        start_height: 0.0,
    }
}

/// A push of `f` newtons at angle `phi` from the inward normal, leaning
/// towards +x.
fn push(f: Real, phi: Real) -> Vector3<Real> {
    Vector3::new(f * phi.sin(), 0.0, -f * phi.cos())
}

/// Principal standard deviations (major, minor), the major direction's angle
/// from t_c, and √det of the in-plane covariance of `points`.
fn principal(points: &[Point3<Real>], c: &Contact) -> (f64, f64, f64, f64) {
    let (t, b) = (c.tangent.into_inner(), c.normal.cross(&c.tangent));
    let uv: Vec<(f64, f64)> = points
        .iter()
        .map(|p| ((p - c.point).dot(&t) as f64, (p - c.point).dot(&b) as f64))
        .collect();
    let n = uv.len() as f64;
    let (mu, mv) = (
        uv.iter().map(|x| x.0).sum::<f64>() / n,
        uv.iter().map(|x| x.1).sum::<f64>() / n,
    );
    let (mut suu, mut svv, mut suv) = (0.0, 0.0, 0.0);
    for (u, v) in &uv {
        suu += (u - mu).powi(2) / n;
        svv += (v - mv).powi(2) / n;
        suv += (u - mu) * (v - mv) / n;
    }
    let tr = suu + svv;
    let det = suu * svv - suv * suv;
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    let (l1, l2) = (tr / 2.0 + disc, tr / 2.0 - disc);
    let angle = 0.5 * (2.0 * suv).atan2(suu - svv);
    (l1.sqrt(), l2.sqrt(), angle, det.sqrt())
}

fn draws(e: &Ellipse, seed: u64) -> Vec<Point3<Real>> {
    let mut rng = Rng::new(seed);
    (0..N).map(|_| e.sample(&mut rng)).collect()
}

#[test]
fn elongation_follows_exp_4_phi() {
    let params = EllipseParams::default();
    for (i, phi) in [0.1 as Real, 0.3, 0.5, 0.7].into_iter().enumerate() {
        let c = flat_contact(push(5.0, phi), Vector3::new(0.001, 0.0, 0.0));
        let e = haptic_ellipse(&c, &params, 0.0);
        assert!((e.phi - phi).abs() < 1e-5, "equation 1: φ = {}", e.phi);
        let pts = draws(&e, i as u64);
        let (major, minor, _, _) = principal(&pts, &c);
        let expected = (4.0 * phi as f64).exp();
        let ratio = major / minor;
        assert!(
            (ratio / expected - 1.0).abs() < 0.03,
            "φ = {phi}: ratio {ratio}, expected {expected}"
        );
        for p in &pts {
            assert!(e.contains(p, 1e-5), "{p:?} off the ellipse");
        }
    }
}

#[test]
fn pushing_along_the_normal_gives_a_disk() {
    let c = flat_contact(push(5.0, 0.0), Vector3::new(0.002, 0.001, 0.0));
    let e = haptic_ellipse(&c, &EllipseParams::default(), 0.0);
    assert!(e.phi.abs() < 1e-3);
    assert!((e.semi_major / e.semi_minor - 1.0).abs() < 1e-2);
    let (major, minor, _, _) = principal(&draws(&e, 9), &c);
    assert!((major / minor - 1.0).abs() < 0.03, "{major} / {minor}");
}

#[test]
fn the_major_axis_follows_the_motion_on_both_sides_of_the_tangent() {
    let params = EllipseParams::default();
    for (i, theta) in [-2.5 as Real, -1.0, -0.3, 0.4, 1.2, 2.8]
        .into_iter()
        .enumerate()
    {
        let motion = Vector3::new(theta.cos(), theta.sin(), 0.3) * 0.002; // the normal part is projected out
        let c = flat_contact(push(5.0, 0.6), motion);
        let e = haptic_ellipse(&c, &params, 0.0);
        assert!(
            (e.theta - theta).abs() < 1e-4,
            "equation 3 with its sign: {} vs {theta}",
            e.theta
        );
        let (_, _, angle, _) = principal(&draws(&e, 100 + i as u64), &c);
        // The principal axis is a direction: compare modulo π.
        let diff = ((angle - theta as f64).rem_euclid(std::f64::consts::PI)
            + 0.5 * std::f64::consts::PI)
            .rem_euclid(std::f64::consts::PI)
            - 0.5 * std::f64::consts::PI;
        assert!(diff.abs() < 0.03, "θ = {theta}: principal axis at {angle}");
    }
}

#[test]
fn doubling_the_force_doubles_the_area() {
    let params = EllipseParams::default();
    for phi in [0.0 as Real, 0.4] {
        let area = |f: Real, seed| {
            let c = flat_contact(push(f, phi), Vector3::new(0.001, 0.0, 0.0));
            let e = haptic_ellipse(&c, &params, 0.0);
            let (_, _, _, sqrt_det) = principal(&draws(&e, seed), &c);
            // Uniform in an ellipse: √det Σ = (a/2)(b/2) = area / 4π.
            (e.area() as f64, 4.0 * std::f64::consts::PI * sqrt_det)
        };
        let (small, small_seen) = area(3.0, 1);
        let (big, big_seen) = area(6.0, 2);
        assert!((big / small - 2.0).abs() < 1e-4);
        assert!(
            (big_seen / small_seen - 2.0).abs() < 0.06,
            "measured ratio {}",
            big_seen / small_seen
        );
        assert!((small_seen / small - 1.0).abs() < 0.03);
    }
    // The authors' rule instead grows the area with the square of the force.
    let sq = EllipseParams {
        area_law: AreaLaw::AxesScaleWithForce,
        gain: 0.01,
        ..params
    };
    let a = |f| haptic_ellipse(&flat_contact(push(f, 0.3), Vector3::zeros()), &sq, 0.0).area();
    assert!((a(4.0) / a(2.0) - 4.0).abs() < 1e-3);
}

#[test]
fn degenerate_pushes_have_defined_ellipses() {
    let params = EllipseParams::default();
    let cases = [
        ("no force", Vector3::zeros(), Vector3::new(0.001, 0.0, 0.0)),
        ("no motion", push(5.0, 0.5), Vector3::zeros()),
        (
            "tangential force",
            Vector3::new(5.0, 0.0, 0.0),
            Vector3::new(0.001, 0.0, 0.0),
        ),
        (
            "pulling away",
            Vector3::new(0.0, 1.0, 5.0),
            Vector3::new(0.001, 0.0, 0.0),
        ),
        (
            "NaN force",
            Vector3::new(Real::NAN, 0.0, 1.0),
            Vector3::new(0.001, 0.0, 0.0),
        ),
        (
            "NaN motion",
            push(5.0, 0.5),
            Vector3::new(Real::NAN, 0.0, 0.0),
        ),
        (
            "infinite force",
            Vector3::new(Real::INFINITY, 0.0, 0.0),
            Vector3::zeros(),
        ),
    ];
    for (what, f, dp) in cases {
        let e = haptic_ellipse(&flat_contact(f, dp), &params, 0.7);
        for v in [e.semi_major, e.semi_minor, e.theta, e.phi, e.area()] {
            assert!(v.is_finite(), "{what}: {e:?}");
        }
        assert!(
            e.area() >= params.min_area * 0.999 && e.area() <= params.max_area * 1.001,
            "{what}"
        );
        assert!(e.phi <= params.max_phi + 1e-6, "{what}");
        let mut rng = Rng::new(1);
        assert!(
            (0..100).all(|_| e.sample(&mut rng).coords.iter().all(|c| c.is_finite())),
            "{what}"
        );
    }
    // No force: a disk of the smallest area.
    let e = haptic_ellipse(
        &flat_contact(Vector3::zeros(), Vector3::zeros()),
        &params,
        0.7,
    );
    assert!(
        (e.semi_major - e.semi_minor).abs() < 1e-6 && (e.area() - params.min_area).abs() < 1e-7
    );
    // A force whose square overflows f32 is the largest force, not none.
    let e = haptic_ellipse(
        &flat_contact(Vector3::new(0.0, 0.0, -2.0e19), Vector3::zeros()),
        &params,
        0.0,
    );
    assert!(
        (e.area() - params.max_area).abs() < 1e-3 * params.max_area,
        "{e:?}"
    );
    // No motion keeps the last θ.
    let e = haptic_ellipse(
        &flat_contact(push(5.0, 0.5), Vector3::zeros()),
        &params,
        0.7,
    );
    assert!((e.theta - 0.7).abs() < 1e-6);
    // Tangential and pulling-away forces are clamped to the largest φ.
    for f in [Vector3::new(5.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 5.0)] {
        assert!(
            (haptic_ellipse(&flat_contact(f, Vector3::zeros()), &params, 0.0).phi - params.max_phi)
                .abs()
                < 1e-6
        );
    }
}

/// A scene with one box tilted about two axes, and a cube resting on its top
/// face at `gap` (part frame aligned with the box).
fn tilted(gap: Real) -> (Arc<Scene>, Config, Unit<Vector3<Real>>) {
    tilted_with(gap, "")
}

/// Six walls 2 cm thick enclosing the goal of [`tilted`]'s scene (0.8 m on
/// each axis) with 2 cm to spare around the cube: a goal no planner
/// reaches, for tests that count samples over many iterations.
const GOAL_CAGE: &str = r#"
        [[obstacles]]
        box = [0.2, 0.2, 0.02]
        position = [0.8, 0.8, 0.69]
        [[obstacles]]
        box = [0.2, 0.2, 0.02]
        position = [0.8, 0.8, 0.91]
        [[obstacles]]
        box = [0.2, 0.02, 0.2]
        position = [0.8, 0.69, 0.8]
        [[obstacles]]
        box = [0.2, 0.02, 0.2]
        position = [0.8, 0.91, 0.8]
        [[obstacles]]
        box = [0.02, 0.2, 0.2]
        position = [0.69, 0.8, 0.8]
        [[obstacles]]
        box = [0.02, 0.2, 0.2]
        position = [0.91, 0.8, 0.8]
"#;

/// [`tilted`]'s scene with more obstacles (TOML).
fn tilted_with(gap: Real, extra: &str) -> (Arc<Scene>, Config, Unit<Vector3<Real>>) {
    let rot = UnitQuaternion::from_euler_angles(0.5, -0.35, 0.2);
    let q = rot.coords;
    let text = format!(
        r#"
        resolution = 0.004
        [part]
        mesh = "parts/cube.obj"
        [bounds]
        min = [-1.0, -1.0, -1.0]
        max = [1.0, 1.0, 1.0]
        [start]
        position = [-0.8, -0.8, -0.8]
        [goal]
        position = [0.8, 0.8, 0.8]
        [[obstacles]]
        name = "tilted slab"
        box = [0.8, 0.6, 0.1]
        position = [0.0, 0.0, 0.0]
        orientation = [{}, {}, {}, {}]
        {extra}
        "#,
        q.x, q.y, q.z, q.w
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let scene = Arc::new(Scene::from_toml(&text, &dir, Path::new("tilted")).unwrap());
    let n = Unit::new_normalize(rot * Vector3::z());
    let pose = Config::from_parts(
        Translation3::from(n.into_inner() * (0.05 + 0.05 + gap)),
        rot,
    );
    (scene, pose, n)
}

fn detector(scene: &Scene) -> ContactDetector {
    ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD)
}

#[test]
fn the_operator_state_enters_and_leaves_contact_with_the_face_normal() {
    let (scene, on, n) = tilted(0.001);
    let d = detector(&scene);
    let read = |pose: Config| DeviceReading {
        pose,
        force: -n.into_inner() * 4.0,
    };
    let s0 = OperatorState::update(None, &read(on), &d, &EllipseParams::default()).unwrap();
    let c = s0.contact.expect("1 mm from the face is contact");
    assert!(
        c.normal.dot(&n) > 0.9999,
        "n_c is the face normal: {:?}",
        c.normal
    );
    assert!(c.tangent.dot(&c.normal).abs() < 1e-5);
    // The contact point is on the plane, under the cube's centre.
    let under = on.translation.vector - n.into_inner() * (0.05 + 0.001);
    assert!(
        (c.point.coords - under).norm() < 2e-3,
        "{:?} vs {under:?}",
        c.point
    );
    // Sliding keeps the first plane; Δp is the motion.
    let slide = Config::from_parts(
        Translation3::from(on.translation.vector + c.tangent.into_inner() * 0.01),
        on.rotation,
    );
    let s1 = OperatorState::update(Some(&s0), &read(slide), &d, &EllipseParams::default()).unwrap();
    let c1 = s1.contact.unwrap();
    assert_eq!(c1.plane_point, c.plane_point);
    assert!((c1.delta_p - c.tangent.into_inner() * 0.01).norm() < 1e-5);
    // Lifted beyond the threshold: out of contact.
    let (_, far, _) = tilted(DEFAULT_CONTACT_THRESHOLD + 0.002);
    let s2 = OperatorState::update(Some(&s1), &read(far), &d, &EllipseParams::default()).unwrap();
    assert!(s2.contact.is_none());
    // Bad poses are refused; a NaN force counts as zero.
    let mut bad = on;
    bad.translation.vector.x = Real::NAN;
    assert!(OperatorState::update(Some(&s2), &read(bad), &d, &EllipseParams::default()).is_err());
    let nan_force = DeviceReading {
        pose: on,
        force: Vector3::new(Real::NAN, 0.0, 0.0),
    };
    let s3 = OperatorState::update(None, &nan_force, &d, &EllipseParams::default()).unwrap();
    assert_eq!(s3.contact.unwrap().force, Vector3::zeros());
}

/// A 0.1 m cube entering a square channel (12 cm wide, walls from x = 0)
/// through the block's front face.
fn channel() -> Arc<Scene> {
    let text = r#"
        [part]
        box = [0.1, 0.1, 0.1]
        [bounds]
        min = [-0.5, -0.3, -0.3]
        max = [0.8, 0.3, 0.3]
        [start]
        position = [-0.3, 0.0, 0.0]
        [goal]
        position = [0.7, 0.0, 0.0]
        [[obstacles]]
        name = "top"
        box = [0.5, 0.6, 0.2]
        position = [0.25, 0.0, 0.16]
        [[obstacles]]
        name = "bottom"
        box = [0.5, 0.6, 0.2]
        position = [0.25, 0.0, -0.16]
        [[obstacles]]
        name = "left"
        box = [0.5, 0.2, 0.12]
        position = [0.25, -0.16, 0.0]
        [[obstacles]]
        name = "right"
        box = [0.5, 0.2, 0.12]
        position = [0.25, 0.16, 0.0]
        "#;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    Arc::new(Scene::from_toml(text, &dir, Path::new("channel")).unwrap())
}

#[test]
fn contact_moves_to_the_channel_wall_once_the_part_is_past_the_entry_face() {
    let scene = channel();
    let read = |x: Real, y: Real| DeviceReading {
        pose: Config::translation(x, y, 0.0),
        force: Vector3::new(2.0, 0.0, 0.0),
    };
    // Against the block's front face (x = 0), off the channel's axis.
    let at_face = read(-0.051, 0.05);
    // In the mouth (4 mm in), 1 mm from the right wall (y = 0.06)...
    let mouth = read(-0.046, 0.009);
    // ... and then well inside, on the same wall.
    let inside = read(0.1, 0.009);
    for (d, follows) in [
        (detector(&scene), true),
        (detector(&scene).keeping_first_plane(), false),
    ] {
        let s0 = OperatorState::update(None, &at_face, &d, &EllipseParams::default()).unwrap();
        let c0 = s0.contact.expect("on the front face");
        assert!(c0.normal.x < -0.999, "{:?}", c0.normal);
        let s1 = OperatorState::update(Some(&s0), &mouth, &d, &EllipseParams::default()).unwrap();
        // Still within 6 mm of the front face's plane: the same episode.
        assert_eq!(s1.contact.unwrap().plane_point, c0.plane_point);
        let s2 = OperatorState::update(Some(&s1), &inside, &d, &EllipseParams::default()).unwrap();
        let c2 = s2.contact.expect("against the right wall");
        if follows {
            assert!(c2.normal.y < -0.999, "the wall's normal: {:?}", c2.normal);
            assert!((c2.point.y - 0.06).abs() < 1e-3, "{:?}", c2.point);
        } else {
            assert_eq!(c2.plane_point, c0.plane_point);
        }
    }
}

#[test]
fn accepted_contact_configurations_are_free_and_within_the_band_on_a_tilted_face() {
    let (scene, on, n) = tilted(0.0005);
    let validator = Validator::for_scene(&scene, 0.004);
    let margin = validator.resolution / 2.0;
    let d = detector(&scene);
    for kind in [ShooterKind::Hrrtc, ShooterKind::Irrtc] {
        let params = ShooterParams::default();
        let shooter = ContactShooter::new(kind, params, &scene.world, &validator);
        let mut rng = Rng::new(4);
        let (mut accepted, mut rejected) = (0, 0);
        // A firm, sliding push so the ellipse reaches the face's edges too.
        let force = -n.into_inner() * 8.0 + on.rotation * Vector3::x() * 6.0;
        let state = OperatorState::update(
            None,
            &DeviceReading { pose: on, force },
            &d,
            &EllipseParams::default(),
        )
        .unwrap();
        let mut contact = state.contact.unwrap();
        contact.delta_p = on.rotation * Vector3::new(0.002, 0.001, 0.0);
        let ellipse = haptic_ellipse(&contact, &EllipseParams::default(), 0.0);
        for _ in 0..2000 {
            match shooter
                .shoot(&contact, Some(&ellipse), &on, &validator, &mut rng)
                .outcome
            {
                Ok(q) => {
                    accepted += 1;
                    assert!(q
                        .translation
                        .vector
                        .iter()
                        .chain(q.rotation.coords.iter())
                        .all(|c| c.is_finite()));
                    assert!(scene.world.is_free(&q) && validator.is_free(&q));
                    let (_, dist) = scene.world.distance(&q, 1.0).expect("an obstacle near");
                    assert!(
                        dist >= margin - 1e-4 && dist <= margin + params.tolerance + 1e-4,
                        "{kind:?}: distance {dist} outside [{margin}, {}]",
                        margin + params.tolerance
                    );
                }
                Err(_) => rejected += 1,
            }
        }
        assert!(
            accepted > 200,
            "{kind:?}: only {accepted} accepted, {rejected} rejected"
        );
        if kind == ShooterKind::Irrtc {
            // I-RRT-C keeps the orientation of the contact start.
            let mut rng = Rng::new(5);
            let shot = (0..200)
                .find_map(|_| {
                    shooter
                        .shoot(&contact, Some(&ellipse), &on, &validator, &mut rng)
                        .outcome
                        .ok()
                })
                .unwrap();
            assert!(shot.rotation.angle_to(&on.rotation) < 1e-5);
        }
    }
}

#[test]
fn alpha_one_is_birrt_with_the_same_seed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let scene = Arc::new(Scene::load(dir.join("wall_hole.toml")).unwrap());
    let settings = PlannerSettings {
        seed: 7,
        ..PlannerSettings::for_scene(&scene)
    };
    let limits = Limits {
        time: None,
        iterations: Some(400_000),
    };
    let mut b = BiRrt::new(Problem::of(&scene), &scene.world, settings.clone()).unwrap();
    let interactive = InteractiveSettings {
        alpha: Alpha::new(1.0).unwrap(),
        ..Default::default()
    };
    let mut i =
        InteractivePlanner::new(Problem::of(&scene), &scene.world, settings, interactive).unwrap();
    // An operator parked in free space: α = 1 never asks for it.
    let parked = Config::from_parts(
        Translation3::new(-0.3, 0.3, 0.3),
        UnitQuaternion::identity(),
    );
    i.set_operator_state(Some(OperatorState {
        q_device: parked,
        contact: None,
        ellipse: None,
        touched: Touched::EMPTY,
    }));
    let forever = std::time::Duration::from_secs(3600);
    assert!(planner::run(&mut b, limits, forever, |_, _| {}));
    assert!(planner::run(&mut i, limits, forever, |_, _| {}));
    let nodes = |p: &dyn Planner| {
        p.base()
            .roadmap
            .nodes()
            .iter()
            .map(|n| n.config)
            .collect::<Vec<_>>()
    };
    assert_eq!(nodes(&b), nodes(&i));
    assert_eq!(b.base().roadmap.edges(), i.base().roadmap.edges());
    assert_eq!(i.counters().operator.drawn, 0);
    assert_eq!(i.counters().random.drawn, i.base().iterations);
}

#[test]
fn alpha_zero_takes_only_the_operator_and_skips_an_unchanged_device() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let scene = Arc::new(Scene::load(dir.join("wall_hole.toml")).unwrap());
    let settings = PlannerSettings::for_scene(&scene);
    // The paper's Algorithm 2: an unchanged q_device is an idle iteration.
    let interactive = InteractiveSettings {
        alpha: Alpha::new(0.0).unwrap(),
        extensions: Extensions::paper(),
        ..Default::default()
    };
    let mut p =
        InteractivePlanner::new(Problem::of(&scene), &scene.world, settings, interactive).unwrap();
    // Before any operator state (no device yet, or a stale link), α = 0
    // draws nothing: a random sample would be the machine's.
    assert!(p.waiting_for_operator());
    for _ in 0..1000 {
        p.step();
    }
    assert_eq!(
        p.counters().random.drawn,
        0,
        "random samples with no operator"
    );
    assert_eq!(p.base().iterations, 0);
    assert_eq!(p.base().roadmap.node_count(), 2);
    // The operator carries the cube along the scene's route, through the hole.
    let route = scene.route.clone();
    for w in route.windows(2) {
        for k in 0..=20 {
            let q = scene.space.interpolate(&w[0], &w[1], k as Real / 20.0);
            p.set_operator_state(Some(OperatorState {
                q_device: q,
                contact: None,
                ellipse: None,
                touched: Touched::EMPTY,
            }));
            p.step();
            p.step(); // the same q_device again: skipped
        }
    }
    let c = p.counters();
    assert_eq!(c.random.drawn, 0, "α = 0: no machine samples");
    // Every inserted q_device was offered a second time and skipped; the
    // route's steps are longer than δ, so the only other skips are the
    // route's corners, offered twice.
    assert!(c.operator_unchanged >= c.operator.drawn, "{c:?}");
    assert!(
        c.operator_unchanged <= c.operator.drawn + route.len() as u64,
        "{c:?}"
    );
    assert!(
        c.operator.accepted > 0 && c.operator.accepted == c.operator.drawn - c.operator.rejected
    );
    assert!(
        p.base().solved(),
        "following the route through the hole solves wall_hole: {c:?}"
    );
    // Every waypoint between the start and the goal is the operator's.
    use hrrtc_core::roadmap::NodeSource;
    let sources = p.base().path_sources().unwrap();
    assert_eq!(sources.first(), Some(&NodeSource::Start));
    assert_eq!(sources.last(), Some(&NodeSource::Goal));
    assert!(sources[1..sources.len() - 1]
        .iter()
        .all(|&s| s == NodeSource::Operator));
    // After shortcutting, a waypoint is a node's (with its source) or new.
    let (path, after) = p.base_mut().optimized_path_with_sources().unwrap();
    assert_eq!(after.len(), path.waypoints.len());
    assert!(after.iter().all(|s| matches!(
        s,
        NodeSource::Start | NodeSource::Goal | NodeSource::Operator | NodeSource::Shortcut
    )));
}

/// H-RRT-C with `extensions` on the tilted-face scene, δ = 4 mm.
fn tilted_planner_with(scene: &Scene, extensions: Extensions) -> InteractivePlanner {
    let settings = PlannerSettings {
        resolution: 0.004,
        ..PlannerSettings::for_scene(scene)
    };
    InteractivePlanner::new(
        Problem::of(scene),
        &scene.world,
        settings,
        InteractiveSettings {
            extensions,
            ..InteractiveSettings::default()
        },
    )
    .unwrap()
}

#[test]
fn contact_iterations_feed_the_roadmap_and_nan_never_enters_it() {
    let (scene, on, n) = tilted(0.0005);
    // The paper's rule: in contact, contact samples only.
    let mut p = tilted_planner_with(&scene, Extensions::paper());
    let d = detector(&scene);
    let mut state = OperatorState::update(
        None,
        &DeviceReading {
            pose: on,
            force: -n.into_inner() * 5.0,
        },
        &d,
        &EllipseParams::default(),
    )
    .unwrap();
    for k in 0..500 {
        if let Some(c) = state.contact.as_mut() {
            c.delta_p = if k % 50 == 0 {
                Vector3::new(Real::NAN, 0.0, 0.0)
            } else {
                c.tangent.into_inner() * 0.001
            };
            c.force = if k % 70 == 0 {
                Vector3::new(Real::INFINITY, 1.0, 0.0)
            } else {
                c.force
            };
        }
        // The ellipse of the degenerate contact, as the operator state
        // would carry it.
        state.ellipse = state
            .contact
            .map(|c| haptic_ellipse(&c, &EllipseParams::default(), 0.0));
        p.set_operator_state(Some(state));
        p.step();
        assert!(p.ellipse().is_some());
    }
    let c = p.counters();
    assert_eq!(c.contact.drawn, 500);
    assert!(c.contact.accepted > 100, "{c:?}");
    assert_eq!(
        c.random.drawn + c.operator.drawn,
        0,
        "in contact, only contact samples"
    );
    for node in p.base().roadmap.nodes() {
        let q = node.config;
        assert!(q
            .translation
            .vector
            .iter()
            .chain(q.rotation.coords.iter())
            .all(|x| x.is_finite()));
    }
}

/// A device pressed 1 mm into the tilted face and slid along it in 5 mm
/// steps (more than δ), 200 iterations a step: the counters of a planner
/// with `extensions`.
fn slide_pressed_in(extensions: Extensions) -> (InteractivePlanner, Vec<Config>) {
    let (scene, into, n) = tilted_with(-0.001, GOAL_CAGE);
    let mut p = tilted_planner_with(&scene, extensions);
    let d = detector(&scene);
    let mut state: Option<OperatorState> = None;
    let mut poses = Vec::new();
    for k in 0..30 {
        let along = into.rotation * Vector3::x() * (0.005 * k as Real - 0.07);
        let pose = Config::from_parts(
            Translation3::from(into.translation.vector + along),
            into.rotation,
        );
        let reading = DeviceReading {
            pose,
            force: -n.into_inner() * 3.0,
        };
        state = Some(
            OperatorState::update(state.as_ref(), &reading, &d, &EllipseParams::default()).unwrap(),
        );
        assert!(state.unwrap().contact.is_some());
        poses.push(pose);
        p.set_operator_state(state);
        for _ in 0..200 {
            p.step();
        }
    }
    (p, poses)
}

#[test]
fn in_contact_the_extensions_offer_the_device_projected_and_keep_a_random_share() {
    let (p, poses) = slide_pressed_in(Extensions::default());
    let c = *p.counters();
    let v = &p.base().validator;
    assert!(
        poses.iter().all(|q| !v.is_free(q)),
        "the device is pressed in"
    );
    // Every pose was offered once, each one projected out of the face.
    assert_eq!(c.operator.drawn, poses.len() as u64, "{c:?}");
    assert_eq!(c.projected.drawn, c.operator.drawn, "{c:?}");
    assert!(c.projected.accepted >= c.projected.drawn * 9 / 10, "{c:?}");
    // Lifted by about the 1 mm of penetration plus the clearance (2 mm
    // for δ = 4 mm), and hardly turned: the part lay flat on the face.
    let mean_um = c.projected_um_sum / c.projected.accepted.max(1);
    assert!((2_000..6_000).contains(&mean_um), "{c:?}");
    assert!(c.projected_mdeg_max < 2_000, "{c:?}");
    let operator_nodes: Vec<_> = p
        .base()
        .roadmap
        .nodes()
        .iter()
        .filter(|n| n.source == hrrtc_core::roadmap::NodeSource::Operator)
        .collect();
    assert!(operator_nodes.len() as u64 >= c.projected.accepted);
    assert!(operator_nodes.iter().all(|n| v.is_free(&n.config)));
    // The random share in contact: α = 0.1 of 6,000 iterations, give or
    // take five standard deviations (±116).
    let share = c.random.drawn as f64 / p.base().iterations as f64;
    assert!((0.08..0.12).contains(&share), "random share {share}: {c:?}");
}

#[test]
fn in_contact_the_papers_rule_offers_no_device_and_no_random_sample() {
    let (p, _) = slide_pressed_in(Extensions::paper());
    let c = p.counters();
    assert_eq!(
        (c.operator.drawn, c.random.drawn, c.projected.drawn),
        (0, 0, 0),
        "{c:?}"
    );
    assert_eq!(c.contact.drawn, p.base().iterations);
}

/// A planner at authority `alpha` given 100 iterations with the device at
/// rest on wall_hole's start.
fn at_rest(alpha: f64) -> InteractivePlanner {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let scene = Arc::new(Scene::load(dir.join("wall_hole.toml")).unwrap());
    let settings = PlannerSettings::for_scene(&scene);
    let interactive = InteractiveSettings {
        alpha: Alpha::new(alpha).unwrap(),
        ..Default::default()
    };
    let mut p =
        InteractivePlanner::new(Problem::of(&scene), &scene.world, settings, interactive).unwrap();
    p.set_operator_state(Some(OperatorState {
        q_device: scene.start,
        contact: None,
        ellipse: None,
        touched: Touched::EMPTY,
    }));
    for _ in 0..100 {
        p.step();
    }
    p
}

#[test]
fn an_unchanged_device_draws_a_machine_sample_instead_of_idling() {
    // Almost all human mode: the first offer draws q_device; the 99
    // others find it unchanged and draw a random sample each.
    let p = at_rest(0.001);
    let c = p.counters();
    assert_eq!((c.operator.drawn, c.operator_unchanged), (1, 0), "{c:?}");
    assert_eq!(c.random.drawn, 99, "{c:?}");
    assert_eq!(p.base().iterations, 100);
    // α = 0 asks for no machine sample at all: those iterations idle.
    let p = at_rest(0.0);
    let c = p.counters();
    assert_eq!(
        (c.operator.drawn, c.operator_unchanged, c.random.drawn),
        (1, 99, 0),
        "{c:?}"
    );
}

#[test]
fn the_planner_samples_the_ellipse_the_operator_state_carries() {
    let (scene, on, n) = tilted_with(0.0005, GOAL_CAGE);
    // Insertion probes place contact nodes off the ellipse, on purpose
    // (tests/insertion.rs): this test is about the contact samples.
    let mut p = tilted_planner_with(
        &scene,
        Extensions {
            insertion: false,
            ..Extensions::default()
        },
    );
    let d = detector(&scene);
    let reading = DeviceReading {
        pose: on,
        force: -n.into_inner() * 5.0,
    };
    let mut state = OperatorState::update(None, &reading, &d, &EllipseParams::default()).unwrap();
    let computed = state.ellipse.expect("an ellipse in contact");
    assert_eq!(
        computed,
        haptic_ellipse(&state.contact.unwrap(), &EllipseParams::default(), 0.0)
    );
    // A much smaller ellipse than the 5 N push gives (8 cm across): if the
    // planner computed its own, its samples would fall outside this one.
    let small = Ellipse {
        semi_major: 0.012,
        semi_minor: 0.004,
        ..computed
    };
    state.ellipse = Some(small);
    p.set_operator_state(Some(state));
    assert_eq!(p.ellipse(), Some(small));
    let before = p.base().roadmap.node_count();
    for _ in 0..400 {
        p.step();
    }
    let contact = state.contact.unwrap();
    // The random share in contact adds random nodes too: the contact
    // shooter's are the ones drawn in the ellipse.
    let nodes: Vec<_> = p.base().roadmap.nodes()[before..]
        .iter()
        .filter(|n| n.source == hrrtc_core::roadmap::NodeSource::Contact)
        .collect();
    assert!(nodes.len() > 50, "only {} contact nodes", nodes.len());
    for node in nodes {
        let (point, _) = hrrtc_core::contact::contact_point(
            d.vertices(),
            &node.config,
            &contact.plane_point,
            &contact.normal,
        );
        assert!(
            small.contains(&point, 1e-4),
            "a contact node at {point:?}, outside the ellipse the state carries"
        );
    }
}

#[test]
fn the_ellipse_keeps_its_direction_within_an_episode_and_forgets_it_after() {
    let (scene, on, n) = tilted(0.0005);
    let d = detector(&scene);
    let params = EllipseParams::default();
    // Pushing into the face and along it: an elongated ellipse.
    let force = -n.into_inner() * 4.0 + on.rotation * Vector3::x() * 3.0;
    let at = |q: Config| DeviceReading { pose: q, force };
    let slide = |dx: Real, dy: Real| {
        Config::from_parts(
            Translation3::from(on.translation.vector + on.rotation * Vector3::new(dx, dy, 0.0)),
            on.rotation,
        )
    };
    let s0 = OperatorState::update(None, &at(on), &d, &params).unwrap();
    let s1 = OperatorState::update(Some(&s0), &at(slide(0.0, 0.002)), &d, &params).unwrap();
    let theta = s1.ellipse.unwrap().theta;
    assert!(
        theta.abs() > 0.1,
        "sliding sideways turns the ellipse: {theta}"
    );
    // Held still: no motion, the direction stays.
    let s2 = OperatorState::update(Some(&s1), &at(slide(0.0, 0.002)), &d, &params).unwrap();
    assert_eq!(s2.ellipse.unwrap().theta, theta);
    // Lifted straight off, then put straight back: a new episode with no
    // motion along the face, and no memory of the last one's direction.
    let back = slide(0.0, 0.002);
    let off = Config::from_parts(
        Translation3::from(back.translation.vector + n.into_inner() * 0.05),
        on.rotation,
    );
    let s3 = OperatorState::update(Some(&s2), &at(off), &d, &params).unwrap();
    assert!(s3.contact.is_none() && s3.ellipse.is_none());
    let s4 = OperatorState::update(Some(&s3), &at(back), &d, &params).unwrap();
    assert_eq!(s4.ellipse.unwrap().theta, 0.0);
}
