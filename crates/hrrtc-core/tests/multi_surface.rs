//! Contact on several surfaces at once (issue 23): a corner above a 90° and
//! a 170° mesh ridge, a flat face on a curved mesh, and a bar in a tube
//! touching two and four walls. The one-plane contact sampling gets each
//! wrong but the 170° ridge's draws: a normal that turns by 45° at
//! micrometre gaps over the 90° ridge and no sample accepted there, draws
//! lost beside a curved surface, and samples pushed into a tube's walls.

use hrrtc_core::contact::{
    ContactDetector, ContactShooter, DeviceReading, Draw, EllipseParams, Extensions,
    InteractivePlanner, InteractiveSettings, OperatorState, Rejection, ShooterKind, ShooterParams,
    DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::geometry::collision::{CollisionWorld, Obstacle, Solid};
use hrrtc_core::geometry::mesh::Mesh;
use hrrtc_core::na::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use hrrtc_core::planner::{Planner, PlannerSettings, Problem};
use hrrtc_core::rng::Rng;
use hrrtc_core::space::ConfigSpace;
use hrrtc_core::validation::Validator;
use hrrtc_core::{Config, Real};

const DELTA: Real = 0.003;

fn validator(world: &CollisionWorld) -> Validator {
    let space = ConfigSpace::new(
        Point3::new(-1.0, -1.0, -1.0),
        Point3::new(1.0, 1.0, 1.0),
        0.09,
    );
    Validator::new(world, space, DELTA)
}

/// An open roof: two 0.6 m long faces meeting at a ridge along x at z = 0,
/// at `angle` degrees to each other (through the solid side, below).
fn ridge(angle: Real) -> CollisionWorld {
    let beta = (180.0 - angle).to_radians() / 2.0;
    let (w, l) = (0.3, 0.3);
    let (dy, dz) = (w * beta.cos(), -w * beta.sin());
    let vertices = vec![
        Point3::new(-l, 0.0, 0.0),
        Point3::new(l, 0.0, 0.0),
        Point3::new(-l, -dy, dz),
        Point3::new(l, -dy, dz),
        Point3::new(-l, dy, dz),
        Point3::new(l, dy, dz),
    ];
    let triangles = vec![[0, 2, 3], [0, 3, 1], [0, 1, 5], [0, 5, 4]];
    let mut mesh = Mesh {
        vertices,
        triangles,
    };
    let roof = Obstacle::new("roof", Solid::mesh(&mut mesh), Isometry3::identity());
    CollisionWorld::new(Solid::cuboid([0.1, 0.1, 0.1]), vec![roof])
}

/// The 0.1 m cube with a corner straight down, that corner at `gap` above
/// the origin.
fn corner_down(gap: Real) -> Config {
    let down = Vector3::new(-1.0, -1.0, -1.0);
    let rotation = UnitQuaternion::rotation_between(&down, &-Vector3::z()).unwrap();
    let corner = rotation * Vector3::new(-0.05, -0.05, -0.05);
    Config::from_parts(
        Translation3::from(Vector3::new(0.0, 0.0, gap) - corner),
        rotation,
    )
}

fn state_at(world: &CollisionWorld, q: &Config, force: Vector3<Real>) -> OperatorState {
    let detector = ContactDetector::new(world, DEFAULT_CONTACT_THRESHOLD);
    OperatorState::update(
        None,
        &DeviceReading { pose: *q, force },
        &detector,
        &EllipseParams::default(),
    )
    .unwrap()
}

/// What `n` multi-surface draws (or one-plane ones) from `state` give.
struct Outcome {
    accepted: Vec<Config>,
    floating: usize,
    penetrating: usize,
}

fn draws(world: &CollisionWorld, state: &OperatorState, multi: bool, n: usize) -> Outcome {
    let validator = validator(world);
    let shooter = ContactShooter::new(
        ShooterKind::Hrrtc,
        ShooterParams::default(),
        world,
        &validator,
    );
    let shooter = if multi {
        shooter.with_multi_surface(0.09)
    } else {
        shooter
    };
    let contact = state.contact.expect("in contact");
    let ellipse = state.ellipse.expect("an ellipse");
    let draw = Draw {
        contact: &contact,
        ellipse: Some(&ellipse),
        touched: &state.touched,
        scale: 1.0,
    };
    let mut rng = Rng::new(23);
    let mut out = Outcome {
        accepted: Vec::new(),
        floating: 0,
        penetrating: 0,
    };
    for _ in 0..n {
        match shooter
            .shoot_in(&draw, &state.q_device, &validator, &mut rng)
            .outcome
        {
            Ok(q) => out.accepted.push(q),
            Err(Rejection::Floating) => out.floating += 1,
            Err(Rejection::Penetrating) => out.penetrating += 1,
            Err(_) => {}
        }
    }
    out
}

/// Every accepted sample is free for the validator and within the contact
/// band (δ/2 plus the tolerance) of some obstacle.
fn assert_in_band(world: &CollisionWorld, accepted: &[Config]) {
    let validator = validator(world);
    let band = DELTA / 2.0 + ShooterParams::default().tolerance;
    for q in accepted {
        assert!(validator.is_free(q), "a sample collides: {q:?}");
        let (_, d) = world.distance(q, 1.0).expect("an obstacle near");
        assert!(d <= band + 1e-4, "a sample {d} m from every obstacle");
    }
}

#[test]
fn the_normal_and_point_over_a_ridge_stay_put_as_the_gap_closes() {
    for angle in [90.0, 170.0] {
        let world = ridge(angle);
        for gap in [1e-3, 3e-4, 1e-4, 8e-5, 5e-5, 2e-5, 1e-5, 1e-6, 0.0] {
            let s = state_at(&world, &corner_down(gap), -Vector3::z() * 3.0);
            let c = s
                .contact
                .unwrap_or_else(|| panic!("{angle}°, {gap} m: no contact"));
            // The ridge's bisector is +z; one face's normal is (90 − angle/2)°
            // from it.
            assert!(
                c.normal.z > 1.0f32.to_radians().cos(),
                "{angle}° ridge, gap {gap} m: normal {:?}",
                c.normal
            );
            let off = Vector3::new(c.point.x, c.point.y, c.point.z).norm();
            assert!(
                off < 1e-3,
                "{angle}° ridge, gap {gap} m: contact point {:?}",
                c.point
            );
            let t = s.touched.iter().next().expect("the roof touched");
            assert!(t.normal.z > 1.0f32.to_radians().cos(), "{:?}", t.normal);
        }
    }
}

#[test]
fn samples_over_a_ridge_are_accepted_at_a_millimetre() {
    for angle in [90.0, 170.0] {
        let world = ridge(angle);
        let s = state_at(&world, &corner_down(1e-3), -Vector3::z() * 3.0);
        let out = draws(&world, &s, true, 2000);
        assert!(
            out.accepted.len() >= 400,
            "{angle}°: {} of 2000 accepted ({} floating, {} penetrating)",
            out.accepted.len(),
            out.floating,
            out.penetrating
        );
        assert_in_band(&world, &out.accepted);
    }
}

/// An open cylinder of 2,000 triangles, radius 0.15 m, along x.
fn cylinder() -> CollisionWorld {
    let (n, r, l) = (1000usize, 0.15, 0.4);
    let mut vertices = Vec::new();
    for i in 0..n {
        let a = (i as Real) * std::f32::consts::TAU / n as Real;
        vertices.push(Point3::new(-l, r * a.cos(), r * a.sin()));
        vertices.push(Point3::new(l, r * a.cos(), r * a.sin()));
    }
    let mut triangles = Vec::new();
    for i in 0..n as u32 {
        let j = (i + 1) % n as u32;
        triangles.push([2 * i, 2 * j, 2 * j + 1]);
        triangles.push([2 * i, 2 * j + 1, 2 * i + 1]);
    }
    assert_eq!(triangles.len(), 2000);
    let mut mesh = Mesh {
        vertices,
        triangles,
    };
    let c = Obstacle::new("cylinder", Solid::mesh(&mut mesh), Isometry3::identity());
    CollisionWorld::new(Solid::cuboid([0.1, 0.1, 0.1]), vec![c])
}

#[test]
fn a_flat_face_on_a_curved_mesh_loses_under_two_percent_of_its_draws() {
    let world = cylinder();
    // Face down on the top of the cylinder, 1 mm above it, pushed at 3 N.
    let q = Config::translation(0.0, 0.0, 0.15 + 0.05 + 0.001);
    let s = state_at(&world, &q, -Vector3::z() * 3.0);
    let n = 2000;
    let out = draws(&world, &s, true, n);
    assert!(
        (out.floating as f64) < 0.02 * n as f64,
        "{} of {n} lost as floating ({} accepted)",
        out.floating,
        out.accepted.len()
    );
    assert!(
        out.accepted.len() >= n / 2,
        "{} accepted",
        out.accepted.len()
    );
    assert_in_band(&world, &out.accepted);
}

/// A square tube along x, 0.4 m long, its channel `width` wide, of four
/// box walls; and the 0.16 x 0.05 x 0.05 m bar of narrow_tunnels.
fn tube(width: Real) -> CollisionWorld {
    let h = width / 2.0;
    let wall = |name: &str, size: [Real; 3], at: [Real; 3]| {
        Obstacle::new(
            name,
            Solid::cuboid(size),
            Isometry3::translation(at[0], at[1], at[2]),
        )
    };
    CollisionWorld::new(
        Solid::cuboid([0.16, 0.05, 0.05]),
        vec![
            wall("bottom", [0.4, 0.3, 0.1], [0.0, 0.0, -h - 0.05]),
            wall("top", [0.4, 0.3, 0.1], [0.0, 0.0, h + 0.05]),
            wall("left", [0.4, 0.1, width], [0.0, -h - 0.05, 0.0]),
            wall("right", [0.4, 0.1, width], [0.0, h + 0.05, 0.0]),
        ],
    )
}

/// Every accepted sample stays within the band plus the contact threshold
/// of each touched wall.
fn assert_keeps(world: &CollisionWorld, s: &OperatorState, accepted: &[Config]) {
    let keep = DELTA / 2.0 + ShooterParams::default().tolerance + DEFAULT_CONTACT_THRESHOLD;
    for q in accepted {
        for t in s.touched.iter() {
            let d = world.distance_to(q, t.obstacle, 1.0).unwrap();
            assert!(d <= keep + 1e-4, "wall {} left: {d} m", t.obstacle);
        }
    }
}

#[test]
fn a_bar_in_a_tube_keeps_the_two_and_the_four_walls_it_touches() {
    // 60 mm channel, the bar 1 mm from the bottom and left walls (9 mm from
    // the others); 54 mm channel, the bar centred (2 mm from each wall).
    for (width, at, walls) in [
        (0.060, Vector3::new(0.0, -0.004, -0.004), 2),
        (0.054, Vector3::zeros(), 4),
    ] {
        let world = tube(width);
        let q = Config::from_parts(Translation3::from(at), UnitQuaternion::identity());
        let s = state_at(&world, &q, Vector3::new(2.0, 0.0, -2.0));
        assert_eq!(s.touched.len(), walls, "{width} m tube: {:?}", s.touched);
        let multi = draws(&world, &s, true, 2000);
        let single = draws(&world, &s, false, 2000);
        assert!(
            multi.accepted.len() >= 200 && multi.accepted.len() >= 5 * single.accepted.len(),
            "{width} m tube: multi-surface {} accepted ({} penetrating), one plane {}",
            multi.accepted.len(),
            multi.penetrating,
            single.accepted.len()
        );
        assert_in_band(&world, &multi.accepted);
        assert_keeps(&world, &s, &multi.accepted);
    }
}

/// H-RRT-C in the 54 mm tube with `extensions`, its operator the bar
/// centred in the tube, after `n` iterations: the contact samples drawn
/// and accepted, and the spread's scale.
fn in_the_tube(extensions: Extensions, n: usize) -> (u64, u64, Real) {
    let world = tube(0.054);
    let q = Config::identity();
    let state = state_at(&world, &q, Vector3::new(2.0, 0.0, -2.0));
    let problem = Problem {
        space: ConfigSpace::new(
            Point3::new(-0.6, -0.2, -0.2),
            Point3::new(0.6, 0.2, 0.2),
            0.09,
        ),
        start: Config::translation(-0.5, 0.0, 0.0),
        goal: Config::translation(0.5, 0.1, 0.1),
    };
    let settings = PlannerSettings {
        resolution: DELTA,
        range: Some(0.1),
        goal_bias: 0.0,
        seed: 3,
        shortcut_iterations: 0,
        connect_neighbors: 1,
    };
    let interactive = InteractiveSettings {
        extensions,
        ..InteractiveSettings::default()
    };
    let mut p = InteractivePlanner::new(problem, &world, settings, interactive).unwrap();
    p.set_operator_state(Some(state));
    for _ in 0..n {
        p.step();
    }
    let c = p.counters().contact;
    (c.drawn, c.accepted, p.spread_scale())
}

#[test]
fn the_planner_draws_in_the_tube_with_every_wall_kept_and_a_spread_that_adapts() {
    // Without insertion probes, which take a quarter of the contact
    // iterations and are not drawn in the ellipse (tests/insertion.rs).
    let all = Extensions {
        insertion: false,
        ..Extensions::default()
    };
    let (drawn, accepted, scale) = in_the_tube(all, 3000);
    let (drawn_1, accepted_1, scale_1) = in_the_tube(Extensions::single_plane(), 3000);
    // An operator who never moves is stuck: the adaptive α gives half the
    // iterations to machine samples (one plane keeps α = 0.1).
    assert!(
        drawn > 400 && drawn_1 > 2000,
        "{drawn} and {drawn_1} contact draws"
    );
    assert!(drawn_1 > 2 * drawn, "{drawn} and {drawn_1} contact draws");
    assert_eq!(scale_1, 1.0);
    // The tube refuses most of the paper's spread: it narrows.
    assert!(scale < 0.9, "scale {scale}");
    let (rate, rate_1) = (
        accepted as f64 / drawn as f64,
        accepted_1 as f64 / drawn_1 as f64,
    );
    assert!(
        rate > 0.15 && rate > 10.0 * rate_1,
        "accepted {accepted}/{drawn} against one plane's {accepted_1}/{drawn_1}"
    );
}
