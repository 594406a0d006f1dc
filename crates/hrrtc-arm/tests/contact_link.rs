//! The paper's contribution at the daemon's boundary: the virtual arm over
//! loopback pushes the part against wall_hole's wall, and the daemon enters
//! contact mode, shows the contact plane and the sampling ellipse in its
//! feedback, counts contact samples, and the nodes it adds in contact lie
//! inside the ellipses that the feedback showed (the ellipse grows and
//! shrinks with the push, the impact's included, so a node is checked
//! against every ellipse shown). Every wait is a bounded poll on a
//! condition.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use hrrtc_arm::net::{NetArm, NetConfig};
use hrrtc_arm::operator::StillOperator;
use hrrtc_arm::servo::ServoConfig;
use hrrtc_arm::{ArmParams, ArmWorld, VirtualArm};
use hrrtc_core::contact::contact_point;
use hrrtc_core::na::{Point3, Translation3, Unit, UnitQuaternion, Vector3};
use hrrtc_core::scene::Scene;
use hrrtc_core::{Config, Real};
use hrrtc_link::convert::config_from_pose;
use hrrtc_link::testing::{wait_until, Watcher};
use hrrtc_link::ControlClient;
use hrrtc_proto::{Command, Ellipse, Event, Mode, Pose, Response, Status, Topic};
use hrrtcd::{Daemon, DaemonConfig, Endpoints, PlannerParams};

fn scene_file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml"))
}

fn point(v: &[f64; 3]) -> Point3<Real> {
    Point3::new(v[0] as Real, v[1] as Real, v[2] as Real)
}

/// Whether the contact point of the part at `q` lies inside `e` (within
/// `tolerance` metres), measured in the ellipse's own axes.
fn inside(vertices: &[Point3<Real>], q: &Config, e: &Ellipse, tolerance: f64) -> bool {
    let centre = point(&e.center);
    let n = Unit::new_normalize(point(&e.normal).coords);
    let (c, _) = contact_point(vertices, q, &centre, &n);
    let d = c - centre;
    let a = point(&e.major_axis).coords;
    let b = n.cross(&a);
    let (u, v) = (d.dot(&a) as f64, d.dot(&b) as f64);
    let (ra, rb) = (e.semi_major + tolerance, e.semi_minor + tolerance);
    (u / ra).powi(2) + (v / rb).powi(2) <= 1.0
}

fn status(control: &mut ControlClient) -> Status {
    match control.request(Command::GetStatus).unwrap() {
        Response::GetStatus(s) => *s,
        other => panic!("get_status answered {other:?}"),
    }
}

#[test]
fn pushing_on_a_wall_puts_the_daemon_in_contact_and_its_nodes_in_the_ellipse_it_shows() {
    hrrtc_link::logging::init_for_tests();
    let scene = Scene::load(scene_file("wall_hole")).unwrap();
    let daemon = Daemon::start(DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: Some(scene_file("wall_hole")),
        start: false,
        params: PlannerParams {
            alpha: hrrtc_core::contact::Alpha::new(0.5).unwrap(),
            seed: 5,
            ..PlannerParams::default()
        },
        ..DaemonConfig::default()
    })
    .expect("the daemon starts");
    let endpoints = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let watch = Watcher::connect(&ctx, &endpoints.publish, &[Topic::Feedback, Topic::Roadmap]);
    let mut control =
        ControlClient::connect(&ctx, &endpoints.control, Duration::from_secs(5)).unwrap();

    // The cube 5 mm in front of the wall's face (x = -0.025), left of the
    // hole, pushed into the wall with 4 N.
    let near_wall = Config::from_parts(
        Translation3::new(-0.08, -0.2, 0.0),
        UnitQuaternion::identity(),
    );
    let world = Arc::new(ArmWorld::with_resolution(&scene, 0.005, 0.02).expect("field"));
    let arm = VirtualArm::new(world, ArmParams::for_scene(&scene), near_wall).expect("arm");
    let link = NetArm::spawn(
        arm,
        Box::new(StillOperator::pushing(Vector3::new(4.0, 0.0, 0.0))),
        ServoConfig::default(),
        NetConfig::for_endpoints(&endpoints.device, &endpoints.publish),
    )
    .expect("the arm connects");
    assert!(
        wait_until(Duration::from_secs(10), || status(&mut control)
            .device_states
            > 0),
        "no device state reached the daemon"
    );
    control.request(Command::Start).unwrap();

    // Contact mode, with the plane of the wall's face and an ellipse on it.
    let started = Instant::now();
    let mut ellipse = None;
    let mut shown: Vec<Ellipse> = Vec::new();
    let mut nodes: Vec<Pose> = Vec::new();
    let mut sources: Vec<hrrtc_proto::WaypointSource> = Vec::new();
    let mut deltas = 0u64;
    while ellipse.is_none() && started.elapsed() < Duration::from_secs(15) {
        match watch.next(Duration::from_millis(200)) {
            Some(Event::Feedback(f)) if f.mode == Mode::Contact => {
                let plane = f.plane.expect("a contact plane in contact mode");
                let e = f.ellipse.expect("an ellipse in contact mode with hrrtc");
                assert!(
                    plane.normal[0] < -0.999,
                    "the wall's normal: {:?}",
                    plane.normal
                );
                assert_eq!(e.normal, plane.normal);
                assert_eq!(e.tangent, plane.tangent);
                ellipse = Some(e);
                shown.push(e);
            }
            Some(Event::Roadmap(d)) => {
                deltas += 1;
                assert_eq!(d.first_node as usize, nodes.len(), "deltas in order");
                assert_eq!(d.sources.len(), d.nodes.len(), "a source per node");
                nodes.extend(d.nodes);
                sources.extend(d.sources);
            }
            _ => {}
        }
    }
    assert!(ellipse.is_some(), "the daemon never reported contact");
    // From a status that has counted contact draws on, the part stays
    // pressed on the wall: every new contact node is drawn on it.
    let mut first_contact_node = 0;
    assert!(wait_until(Duration::from_secs(10), || {
        let s = status(&mut control);
        first_contact_node = s.nodes as usize;
        s.sources.contact.drawn > 0
    }));
    assert!(wait_until(Duration::from_secs(20), || {
        status(&mut control).nodes as usize >= first_contact_node + 100
    }));
    let s = status(&mut control);
    let elapsed = started.elapsed();
    assert_eq!(
        s.iterations,
        s.sources.random.drawn
            + s.sources.operator.drawn
            + s.sources.contact.drawn
            + s.sources.unchanged,
        "each iteration draws one sample or is idle: {s:?}"
    );

    // Collect the deltas up to the status's node count, and the newest
    // ellipse shown while they came.
    let wanted = s.nodes as usize;
    let until = Instant::now() + Duration::from_secs(10);
    while nodes.len() < wanted && Instant::now() < until {
        match watch.next(Duration::from_millis(200)) {
            Some(Event::Roadmap(d)) => {
                deltas += 1;
                assert_eq!(d.first_node as usize, nodes.len(), "deltas in order");
                assert_eq!(d.sources.len(), d.nodes.len(), "a source per node");
                nodes.extend(d.nodes);
                sources.extend(d.sources);
            }
            Some(Event::Feedback(f)) if f.mode == Mode::Contact => {
                shown.extend(f.ellipse);
                ellipse = f.ellipse;
            }
            _ => {}
        }
    }
    let e = ellipse.unwrap();
    let _ = link.stop();
    daemon.stop();
    assert!(
        nodes.len() >= wanted,
        "{} of {wanted} nodes received",
        nodes.len()
    );
    // At most 4 deltas per 50 ms report, whatever the roadmap's growth.
    let periods = (started.elapsed().as_secs_f64() / 0.05).ceil() as u64;
    assert!(
        deltas <= 4 * (periods + 2),
        "{deltas} deltas in {elapsed:?}"
    );

    let d = hrrtc_core::contact::ContactDetector::new(
        &scene.world,
        hrrtc_core::contact::DEFAULT_CONTACT_THRESHOLD,
    );
    // With hrrtc's extensions (the daemon's default) the random share in
    // contact and the projected device configurations add nodes too: the
    // contact shooter's are those with the contact source.
    let contact_nodes: Vec<_> = nodes[first_contact_node..wanted]
        .iter()
        .zip(&sources[first_contact_node..wanted])
        .filter(|(_, s)| **s == hrrtc_proto::WaypointSource::Contact)
        .map(|(n, _)| *n)
        .collect();
    assert!(
        contact_nodes.len() >= 30,
        "{} contact nodes from {first_contact_node}: {s:?}",
        contact_nodes.len()
    );
    // The held part drifts by well under a millimetre: 2 mm of tolerance.
    let outside: Vec<_> = contact_nodes
        .iter()
        .map(config_from_pose)
        .filter(|q| !shown.iter().any(|e| inside(d.vertices(), q, e, 0.002)))
        .collect();
    assert!(
        outside.is_empty(),
        "{} of {} contact nodes outside the {} ellipses shown (the last {e:?}): {:?}",
        outside.len(),
        contact_nodes.len(),
        shown.len(),
        outside.first()
    );
    // And they rest on the wall's face, in the contact band.
    for q in contact_nodes.iter().map(config_from_pose) {
        let (c, low) = contact_point(
            d.vertices(),
            &q,
            &point(&e.center),
            &Unit::new_normalize(point(&e.normal).coords),
        );
        assert!(
            (-0.001..0.01).contains(&low),
            "{low} m off the face at {c:?}"
        );
    }
}
