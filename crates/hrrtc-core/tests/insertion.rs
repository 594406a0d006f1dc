//! Insertion probes (issue 22): an operator who jams a bar against a wall
//! beside its opening, turned 10° off and 6 mm off the opening's axis, as
//! the simulated person does at narrow_tunnels' plates. The planner squares
//! the bar to the wall and pushes it through; without the probes it does
//! not get through in the same number of iterations.

use std::path::Path;

use hrrtc_core::contact::{
    ContactDetector, DeviceReading, EllipseParams, Extensions, InteractivePlanner,
    InteractiveSettings, OperatorState, DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::na::{Point3, Translation3, UnitQuaternion, Vector3};
use hrrtc_core::planner::{Planner, PlannerSettings, Problem};
use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::scene::Scene;
use hrrtc_core::{Config, Real};

/// Iterations each planner gets.
const ITERATIONS: usize = 20_000;

/// A 10 mm wall at x = 0 turned 30° about z (narrow_tunnels' plate 1, moved
/// to the origin), with a 58 mm square hole at the origin: 4 mm of
/// clearance around the 0.16 × 0.05 × 0.05 m bar, 2.5 mm once the planner
/// grows the boxes by δ/2. Start before it, goal behind it.
fn wall_with_hole() -> Scene {
    let text = r#"
        resolution = 0.003
        [part]
        box = [0.16, 0.05, 0.05]
        [bounds]
        min = [-0.4, -0.2, -0.2]
        max = [0.5, 0.2, 0.2]
        [start]
        position = [-0.3, 0.0, 0.0]
        [goal]
        position = [0.26, 0.15, 0.0]
        orientation = [0.0, 0.0, 0.258819, 0.9659258]
        [[obstacles]]
        name = "above"
        box = [0.010, 0.9, 0.421]
        position = [0.0, 0.0, 0.2395]
        orientation = [0.0, 0.0, 0.258819, 0.9659258]
        [[obstacles]]
        name = "below"
        box = [0.010, 0.9, 0.421]
        position = [0.0, 0.0, -0.2395]
        orientation = [0.0, 0.0, 0.258819, 0.9659258]
        [[obstacles]]
        name = "left"
        box = [0.010, 0.421, 0.058]
        position = [0.11975, -0.207413, 0.0]
        orientation = [0.0, 0.0, 0.258819, 0.9659258]
        [[obstacles]]
        name = "right"
        box = [0.010, 0.421, 0.058]
        position = [-0.11975, 0.207413, 0.0]
        orientation = [0.0, 0.0, 0.258819, 0.9659258]
        "#;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    Scene::from_toml(text, &dir, Path::new("wall_with_hole")).unwrap()
}

fn plate() -> UnitQuaternion<Real> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 30.0_f32.to_radians() as Real)
}

/// The wall's normal, towards the goal.
fn through() -> Vector3<Real> {
    plate() * Vector3::x()
}

/// The bar as the operator jams it: turned 10° off the wall's normal (in
/// the wall's plane of turning), its centre 6 mm off the hole's axis, its
/// nearest corner 1 mm before the wall's face.
fn jammed() -> Config {
    let r = plate() * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1745);
    let corners = (0..8).map(|k| {
        let s = |b: usize| if k & (1 << b) == 0 { -1.0 } else { 1.0 };
        r * Vector3::new(0.08 * s(0), 0.025 * s(1), 0.025 * s(2))
    });
    let lead = corners
        .map(|c| c.dot(&through()))
        .fold(Real::MIN, Real::max);
    let centre = Vector3::new(0.0, 0.0, 0.006) - through() * (0.005 + lead + 0.001);
    Config::from_parts(Translation3::from(centre), r)
}

/// H-RRT-C with `extensions`, held jammed, after [`ITERATIONS`].
fn run(extensions: Extensions) -> InteractivePlanner {
    let scene = wall_with_hole();
    let mut planner = InteractivePlanner::new(
        Problem::of(&scene),
        &scene.world,
        PlannerSettings::for_scene(&scene),
        InteractiveSettings {
            extensions,
            ..InteractiveSettings::default()
        },
    )
    .unwrap();
    let detector = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
    let reading = DeviceReading {
        pose: jammed(),
        force: through() * 3.0,
    };
    let state =
        OperatorState::update(None, &reading, &detector, &EllipseParams::default()).unwrap();
    assert!(state.contact.is_some(), "the jammed bar touches the wall");
    planner.set_operator_state(Some(state));
    for _ in 0..ITERATIONS {
        planner.step();
        if planner.base().solved() {
            break;
        }
    }
    planner
}

/// How far past the wall's far face a configuration's centre lies (m).
fn past_the_wall(q: &Config) -> Real {
    Point3::from(q.translation.vector).coords.dot(&through()) - 0.005
}

#[test]
fn a_jammed_operator_is_helped_through_the_hole_by_insertion_probes() {
    let scene = wall_with_hole();
    assert!(
        scene.world.is_free(&jammed()),
        "the jammed bar is before the wall, not in it"
    );
    let with = run(Extensions::default());
    let c = *with.counters();
    assert!(with.base().solved(), "{c:?}");
    assert!(c.inserted.accepted > 0, "{c:?}");
    // The path goes through the hole on contact nodes: one before the
    // wall and one past it.
    let path = with.base().path().unwrap();
    let sources = with.base().path_sources().unwrap();
    let contact: Vec<Real> = path
        .waypoints
        .iter()
        .zip(&sources)
        .filter(|(_, &s)| s == NodeSource::Contact)
        .map(|(q, _)| past_the_wall(q))
        .collect();
    assert!(contact.iter().any(|&d| d < 0.0), "{contact:?}");
    assert!(contact.iter().any(|&d| d > 0.08), "{contact:?}");
    // Every waypoint is free for the planner.
    let v = &with.base().validator;
    assert!(path.waypoints.iter().all(|q| v.is_free(q)));
    // Without the probes the same iterations, on the same seed, do not get
    // through (a paired claim: one seed, deterministic).
    let without = run(Extensions {
        insertion: false,
        ..Extensions::default()
    });
    let w = without.counters();
    assert!(!without.base().solved(), "{w:?}");
    assert_eq!(w.inserted.drawn, 0, "{w:?}");
    let beyond = without
        .base()
        .roadmap
        .nodes()
        .iter()
        .filter(|n| n.source == NodeSource::Contact && past_the_wall(&n.config) > 0.08)
        .count();
    assert_eq!(beyond, 0);
}
