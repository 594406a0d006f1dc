//! The arm on the wire against the real daemon over loopback TCP: together
//! they solve wall_hole, and what the status stream said matches the
//! daemon's final summary; the arm survives the daemon restarting; the
//! servo loop runs on when no daemon is there.
//!
//! Every wait is a bounded poll on a condition, never a sleep that hopes
//! for timing.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use hrrtc_link::testing::{planner_counts, wait_until};

use hrrtc_arm::net::{self, NetArm, NetConfig};
use hrrtc_arm::operator::{RouteOperator, RouteParams, StillOperator};
use hrrtc_arm::servo::ServoConfig;
use hrrtc_arm::{ArmParams, ArmWorld, VirtualArm};
use hrrtc_core::scene::Scene;
use hrrtc_proto::{decode_event, Command, Event, Link, Path, PlannerState, Status, Topic};
use hrrtcd::{Daemon, DaemonConfig, DaemonHandle, Endpoints, PlannerParams};

fn scene_file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml"))
}

fn logs() {
    hrrtc_link::logging::init_for_tests();
}

fn daemon(endpoints: Endpoints) -> DaemonHandle {
    Daemon::start(DaemonConfig {
        endpoints,
        scene: Some(scene_file("wall_hole")),
        start: false,
        params: PlannerParams {
            alpha: hrrtc_core::contact::Alpha::new(0.5).unwrap(),
            seed: 3,
            ..PlannerParams::default()
        },
        ..DaemonConfig::default()
    })
    .expect("the daemon starts")
}

/// An arm in wall_hole with a coarse field (5 mm cells, a 2 cm shell), which
/// is all the link needs and keeps the test quick.
fn arm(scene: &Scene) -> VirtualArm {
    let world = Arc::new(ArmWorld::with_resolution(scene, 0.005, 0.02).expect("field"));
    VirtualArm::new(world, ArmParams::for_scene(scene), scene.start).expect("arm")
}

fn link(
    endpoints: &Endpoints,
    arm: VirtualArm,
    operator: Box<dyn hrrtc_arm::operator::Operator>,
) -> NetArm {
    NetArm::spawn(
        arm,
        operator,
        ServoConfig::default(),
        NetConfig::for_endpoints(&endpoints.device, &endpoints.publish),
    )
    .expect("the arm connects")
}

/// A SUB socket on the daemon's publish endpoint, for status and path.
fn watcher(ctx: &zmq::Context, endpoint: &str) -> zmq::Socket {
    let s = ctx.socket(zmq::SUB).unwrap();
    s.set_linger(0).unwrap();
    s.set_rcvhwm(10_000).unwrap();
    s.set_subscribe(Topic::Status.as_bytes()).unwrap();
    s.set_subscribe(Topic::Path.as_bytes()).unwrap();
    s.connect(endpoint).unwrap();
    s
}

/// The next status or path on the watcher, waiting up to `timeout`.
fn next_event(s: &zmq::Socket, timeout: Duration) -> Option<Event> {
    if !matches!(s.poll(zmq::POLLIN, timeout.as_millis() as i64), Ok(n) if n > 0) {
        return None;
    }
    let frames = s.recv_multipart(0).ok()?;
    Some(decode_event(&frames).expect("the daemon publishes valid messages"))
}

#[test]
fn daemon_and_arm_solve_wall_hole_and_the_status_stream_matches_the_summary() {
    logs();
    let scene = Scene::load(scene_file("wall_hole")).unwrap();
    let daemon = daemon(Endpoints::loopback_any_port());
    let endpoints = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let watch = watcher(&ctx, &endpoints.publish);

    let info = net::hello(&endpoints.control, "daemon test", Duration::from_secs(5)).unwrap();
    assert_eq!(info.scene.as_deref(), Some("wall_hole"));
    let route = scene.route.clone();
    let operator = RouteOperator::new(route, scene.space.radius, RouteParams::default(), 3);
    let arm = link(&endpoints, arm(&scene), Box::new(operator));
    // The planner starts with the arm's states already flowing, so its
    // operator source has something to draw from.
    assert!(
        wait_until(Duration::from_secs(10), || daemon.status().link == Link::Up),
        "the daemon never saw the arm: {:?}",
        arm.stats()
    );
    net::request(&endpoints.control, Command::Start, Duration::from_secs(5)).unwrap();

    // Read the stream until a status says solved (generous bound: wall_hole
    // takes well under a second here).
    let until = Instant::now() + Duration::from_secs(60);
    let (mut solved, mut path): (Option<Status>, Option<Path>) = (None, None);
    let mut statuses = 0;
    while solved.is_none() && Instant::now() < until {
        match next_event(&watch, Duration::from_millis(200)) {
            Some(Event::Status(s)) => {
                statuses += 1;
                if s.solved {
                    solved = Some(s);
                }
            }
            Some(Event::Path(p)) => path = Some(p),
            _ => {}
        }
    }
    let streamed = solved.unwrap_or_else(|| {
        panic!(
            "not solved within 60 s ({statuses} statuses): {:?}",
            daemon.status()
        )
    });
    // The path may come after the status that reports it.
    while path.is_none() && Instant::now() < until {
        if let Some(Event::Path(p)) = next_event(&watch, Duration::from_millis(200)) {
            path = Some(p);
        }
    }
    let report = arm.stop();
    let solution = daemon.path().expect("a solved daemon has a path");
    let summary = daemon.join().unwrap();

    assert_eq!(streamed.state, PlannerState::Solved);
    assert_eq!(planner_counts(&streamed), planner_counts(&summary.status));
    let s = &summary.status;
    assert!(s.nodes >= 2 && s.edges >= 1, "{s:?}");
    assert!(
        s.sources.operator.drawn > 0,
        "the arm's states were used: {s:?}"
    );
    assert!(s.device_states > 0 && report.stats.sent > 0);
    assert!(report.stats.feedback > 0, "{:?}", report.stats);
    assert_eq!(report.stats.invalid, 0);
    // With one arm, every feedback answers a state it sent: the state is
    // remembered before it goes out, so a quick answer is not foreign.
    assert_eq!(report.stats.feedback_foreign, 0, "{:?}", report.stats);
    let streamed_path = path.expect("the path was published");
    assert_eq!(streamed_path.waypoints, solution.waypoints);
    assert_eq!(summary.path_waypoints, Some(solution.waypoints.len()));
    // The start as the scene file wrote it, without single-precision noise.
    assert_eq!(
        solution.waypoints.first().map(|p| p.position),
        Some([-0.35, -0.25, -0.2])
    );
    assert_eq!(
        solution.waypoints[0].position,
        hrrtc_link::convert::pose_from_config(&scene.start).position
    );
}

#[test]
fn the_arm_survives_a_daemon_restart_on_the_same_ports() {
    logs();
    let scene = Scene::load(scene_file("wall_hole")).unwrap();
    let first = daemon(Endpoints::loopback_any_port());
    // The second daemon binds the ports the first one resolved.
    let endpoints = first.endpoints().clone();
    let arm = link(&endpoints, arm(&scene), Box::new(StillOperator::default()));
    assert!(
        wait_until(Duration::from_secs(10), || {
            first.status().device_states > 20 && arm.stats().feedback > 20
        }),
        "no states or feedback with the first daemon: {:?} {:?}",
        first.status(),
        arm.stats()
    );
    first.join().unwrap();
    // While no daemon is there the arm runs on and its feedback goes stale.
    assert!(
        wait_until(Duration::from_secs(10), || !arm.stats().feedback_fresh),
        "{:?}",
        arm.stats()
    );
    let feedback_before = arm.stats().feedback;
    assert!(!arm.is_finished());

    // The ports are free again at once (linger 0); retry briefly in case the
    // kernel takes a moment.
    let mut second = None;
    assert!(wait_until(Duration::from_secs(5), || {
        second = Daemon::start(DaemonConfig {
            endpoints: endpoints.clone(),
            scene: Some(scene_file("wall_hole")),
            ..DaemonConfig::default()
        })
        .ok();
        second.is_some()
    }));
    let second = second.unwrap();
    assert!(
        wait_until(Duration::from_secs(15), || {
            second.status().link == Link::Up
                && second.status().device_states > 20
                && arm.stats().feedback > feedback_before + 20
                && arm.stats().feedback_fresh
        }),
        "states and feedback did not flow again: {:?} {:?}",
        second.status(),
        arm.stats()
    );
    let report = arm.stop();
    assert_eq!(report.stats.invalid, 0);
    assert_eq!(report.stats.feedback_refused, 0);
    second.join().unwrap();
}

#[test]
fn without_a_daemon_the_servo_loop_keeps_its_rate_and_nothing_blocks() {
    logs();
    let scene = Scene::load(scene_file("wall_hole")).unwrap();
    // A port nothing listens on: bind one and let it go.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let config = NetConfig {
        rate_hz: 1000.0,
        ..NetConfig::for_ports("127.0.0.1", port, port)
    };
    let started = Instant::now();
    let arm = NetArm::spawn(
        arm(&scene),
        Box::new(StillOperator::default()),
        ServoConfig {
            ticks: Some(500),
            ..ServoConfig::default()
        },
        config,
    )
    .unwrap();
    let report = arm.join();
    assert_eq!(report.servo.ticks, 500);
    // 500 ticks of 1 ms: the loop was never held up by the network (a
    // generous bound, not a timing benchmark).
    assert!(started.elapsed() < Duration::from_secs(10));
    let s = &report.stats;
    assert_eq!(s.rate_hz, 1000.0);
    assert_eq!(s.queued + s.dropped_queue, 501, "{s:?}");
    assert_eq!(s.feedback, 0);
    assert!(!s.feedback_fresh);
}

/// The arm with its CURVE keys against a daemon with CURVE on: the link
/// comes up and feedback flows, encrypted both ways.
#[test]
fn the_arm_links_to_a_curve_daemon() {
    logs();
    let daemon_keys = hrrtc_link::guard::curve::KeyPair::generate();
    let arm_keys = hrrtc_link::guard::curve::KeyPair::generate();
    let daemon = Daemon::start(DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: Some(scene_file("wall_hole")),
        start: true,
        curve: Some(hrrtcd::config::DaemonCurve {
            keys: daemon_keys.clone(),
            clients: [arm_keys.public].into_iter().collect(),
            device: Some(arm_keys.public),
        }),
        ..DaemonConfig::default()
    })
    .expect("the daemon starts");
    let e = daemon.endpoints().clone();
    let scene = Scene::load(scene_file("wall_hole")).unwrap();
    let config = NetConfig {
        security: hrrtc_link::guard::Security::Client(Arc::new(hrrtc_link::guard::CurveClient {
            keys: arm_keys,
            server: daemon_keys.public,
        })),
        ..NetConfig::for_endpoints(&e.device, &e.publish)
    };
    let link = NetArm::spawn(
        arm(&scene),
        Box::new(StillOperator::default()),
        ServoConfig::default(),
        config,
    )
    .unwrap();
    assert!(
        wait_until(Duration::from_secs(20), || link.stats().feedback > 50),
        "{:?}",
        link.stats()
    );
    let s = daemon.status();
    assert_eq!(s.link, Link::Up);
    assert_eq!(s.connections.authentication, 0);
    link.stop();
    daemon.join().unwrap();
}
