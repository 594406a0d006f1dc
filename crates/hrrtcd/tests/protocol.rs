//! What PROTOCOL.md promises a front-end author, checked over loopback the
//! way such an author would meet it: contact is the daemon's (the device's
//! `contact` field is informative) and a quarter of its contact iterations
//! are insertion probes, I-RRT-C shows its plane and no ellipse,
//! a device pose outside the bounds never becomes a node, a refused state is
//! not counted as missing, and `get_params` says what is in force. And what
//! it answers of an integrator's questions (issue 26): `set_params` is all
//! or nothing and survives `load_scene`; with `shooter: none` touching a
//! wall is not contact; after the solution `guiding` wins over contact; a
//! state of another version moves the sequence on; a path's `length` is the
//! documented metric with the part's radius from `get_scene`.

mod common;

use std::time::{Duration, Instant};

use common::{Control, Device};
use hrrtc_proto::{
    Command, Contact, DeviceState, Dropped, Event, Feedback, Mode, Params, Pose, Response, Shooter,
};

const LONG: Duration = Duration::from_secs(20);

/// wall_hole's cube centred `gap` metres in front of the wall's face
/// (x = -0.025), left of the hole.
fn before_the_wall(gap: f64) -> Pose {
    Pose::new([-0.075 - gap, -0.2, 0.0], [0.0, 0.0, 0.0, 1.0])
}

/// Sends `state` (renumbered) until a feedback answers one of the states
/// sent, and returns that feedback.
fn answer(device: &mut Device, watch: &zmq::Socket, state: &DeviceState) -> Feedback {
    let until = Instant::now() + LONG;
    let first = device.seq;
    while Instant::now() < until {
        device.send_state(state);
        while let Some(ev) = common::next_event_now(watch) {
            if let Event::Feedback(f) = ev {
                if f.device_seq >= first {
                    return f;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(4));
    }
    panic!("no feedback answered the states sent");
}

fn set(control: &mut Control, params: Params) {
    assert!(matches!(
        control.ok(Command::SetParams(params)),
        Response::SetParams
    ));
}

#[test]
fn contact_is_the_daemons_and_the_feedback_shows_the_plane_it_samples() {
    let daemon = common::start(Some("wall_hole"), true);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["feedback"]);
    let mut device = Device::new(&ctx, &e.device);

    // 5 mm from the wall, reporting a contact and a 4 N push: the daemon's
    // geometry says free space.
    let mut far = DeviceState::resting(0, 0.0, before_the_wall(0.005));
    far.force = [4.0, 0.0, 0.0];
    far.contact = Some(Contact {
        point: [-0.025, -0.2, 0.0],
        normal: [-1.0, 0.0, 0.0],
        depth: 0.0,
    });
    let f = answer(&mut device, &watch, &far);
    assert_eq!(f.mode, Mode::Operator, "{f:?}");
    assert!(f.plane.is_none() && f.ellipse.is_none());
    // When the daemon read the state, on its own clock: before it answered.
    let received = f.received_t.expect("the receive time");
    assert!(received > 0.0 && received <= f.t, "{f:?}");

    // 2 mm from the wall (within the 3 mm threshold), reporting nothing, a
    // wrong normal would not matter either: contact, on the wall's plane.
    let mut near = DeviceState::resting(0, 0.0, before_the_wall(0.002));
    near.force = [4.0, 0.0, 0.0];
    let f = answer(&mut device, &watch, &near);
    assert_eq!(f.mode, Mode::Contact, "{f:?}");
    let plane = f.plane.expect("the plane in contact mode");
    // The daemon's exact contact query, in single precision.
    let near_to = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-4);
    assert!(near_to(plane.normal, [-1.0, 0.0, 0.0]), "{plane:?}");
    // |n.x| ≥ 0.9: t_c is the y axis made orthogonal to n.
    assert!(near_to(plane.tangent, [0.0, 1.0, 0.0]), "{plane:?}");
    let ellipse = f.ellipse.expect("an ellipse with the hrrtc shooter");
    assert_eq!(
        (ellipse.normal, ellipse.tangent),
        (plane.normal, plane.tangent)
    );
    // A push straight into the wall: a disk whose area is gain × 4 N.
    assert_eq!(ellipse.phi, 0.0);
    assert!((ellipse.area - 0.004 * 4.0).abs() < 1e-6, "{ellipse:?}");

    // The daemon's planner runs the insertion probes too: a quarter of its
    // contact iterations (all of them come after the device reached the
    // wall), counted in status.sources.inserted.
    let mut last = None;
    let quarter = common::wait_until(LONG, || {
        answer(&mut device, &watch, &near);
        let s = control.status().sources;
        last = Some(s);
        s.contact.drawn > 400
    });
    let s = last.expect("a status");
    assert!(quarter, "{s:?}");
    let share = s.inserted.drawn as f64 / s.contact.drawn as f64;
    assert!((0.15..0.35).contains(&share), "{s:?}");

    // I-RRT-C samples the whole plane: the plane, and no ellipse.
    set(
        &mut control,
        Params {
            shooter: Some(Shooter::Irrtc),
            ..Params::default()
        },
    );
    let f = answer(&mut device, &watch, &near);
    assert_eq!(f.mode, Mode::Contact, "{f:?}");
    assert!(near_to(
        f.plane.expect("the plane").normal,
        [-1.0, 0.0, 0.0]
    ));
    assert!(f.ellipse.is_none(), "{f:?}");
    daemon.stop();
}

#[test]
fn a_device_pose_outside_the_bounds_never_becomes_a_node() {
    let mut config = common::config(Some("wall_hole"), true);
    config.params.alpha = hrrtc_core::contact::Alpha::new(0.0).unwrap();
    common::logs();
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["roadmap", "feedback"]);
    let mut device = Device::new(&ctx, &e.device);
    // 25 cm beyond bounds.min.x = -0.5, in free space, moving so that each
    // state is a new q_device.
    let state = |k: u64| {
        DeviceState::resting(
            0,
            0.0,
            Pose::new([-0.75, -0.3 + 0.01 * k as f64, 0.0], [0.0, 0.0, 0.0, 1.0]),
        )
    };
    answer(&mut device, &watch, &state(0));
    let before = control.status().sources.operator;
    // New poses until the planner has drawn some of them: on a busy machine
    // its thread may not run an iteration for a while.
    let mut k = 0;
    let drawn = common::wait_until(LONG, || {
        k += 1;
        answer(&mut device, &watch, &state(k % 40));
        control.status().sources.operator.drawn > before.drawn
    });
    let s = control.status();
    assert!(drawn, "the states were drawn: {s:?}");
    assert_eq!(
        s.sources.operator.accepted, before.accepted,
        "none became a node: {s:?}"
    );
    let mut nodes = 0;
    while let Some(ev) = common::next_event_now(&watch) {
        if let Event::Roadmap(d) = ev {
            for n in d.nodes {
                nodes += 1;
                assert!(n.position[0] >= -0.5, "a node outside the bounds: {n:?}");
            }
        }
    }
    eprintln!("{nodes} roadmap nodes received, all within the bounds");
    daemon.stop();
}

/// A valid state until answered, then one spoilt by `spoil` (written by
/// hand, since the publisher refuses to send it) with the next `seq`, then
/// a valid one again: the dropped counters before and after.
fn around_a_spoilt_state(spoil: impl Fn(&mut serde_json::Value)) -> (Dropped, Dropped) {
    let daemon = common::start(Some("wall_hole"), false);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["feedback"]);
    let mut device = Device::new(&ctx, &e.device);
    let good = DeviceState::resting(0, 0.0, before_the_wall(0.05));
    answer(&mut device, &watch, &good);
    let before = control.status().dropped;
    let mut bad = serde_json::to_value(DeviceState {
        seq: device.seq,
        ..good.clone()
    })
    .unwrap();
    bad["v"] = hrrtc_proto::PROTOCOL_VERSION.into();
    spoil(&mut bad);
    let payload = rmp_serde::to_vec_named(&bad).unwrap();
    device
        .publisher
        .socket()
        .send_multipart([&b"device"[..], &payload], 0)
        .unwrap();
    device.seq += 1;
    answer(&mut device, &watch, &good);
    let after = control.status().dropped;
    daemon.stop();
    (before, after)
}

#[test]
fn a_refused_state_is_not_missing_from_the_sequence() {
    // A 2 kN force: invalid.
    let (before, after) =
        around_a_spoilt_state(|s| s["force"] = serde_json::json!([2000.0, 0.0, 0.0]));
    assert_eq!(after.invalid, before.invalid + 1, "{after:?}");
    assert_eq!(after.seq_gaps, before.seq_gaps, "{after:?}");
}

#[test]
fn get_params_says_what_is_in_force() {
    let daemon = common::start(Some("wall_hole"), false);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let values = |control: &mut Control| match control.ok(Command::GetParams) {
        Response::GetParams(v) => v,
        other => panic!("get_params answered {other:?}"),
    };
    let v = values(&mut control);
    // common::config sets α = 0.5; the rest are the documented defaults.
    assert_eq!((v.alpha, v.ellipse_gain, v.seed), (0.5, 0.004, 1));
    assert_eq!((v.ellipse_min_area, v.ellipse_max_area), (1e-4, 0.1));
    assert_eq!((v.contact, v.shooter), (true, Shooter::Hrrtc));
    assert_eq!((v.ellipse_max_phi, v.contact_threshold), (1.0, 0.003));
    assert_eq!(
        (v.contact_band, v.yaw_spread, v.tilt_spread),
        (0.002, 0.2, 0.05)
    );
    // wall_hole's file sets no resolution: the default δ.
    assert_eq!(v.resolution, Some(0.005));
    set(
        &mut control,
        Params {
            alpha: Some(0.25),
            shooter: Some(Shooter::None),
            ..Params::default()
        },
    );
    let v = values(&mut control);
    assert_eq!((v.alpha, v.shooter), (0.25, Shooter::None));
    daemon.stop();
}

// What PROTOCOL.md answers of the questions an integrator asked (issue 26).

fn param_values(control: &mut Control) -> hrrtc_proto::ParamValues {
    match control.ok(Command::GetParams) {
        Response::GetParams(p) => p,
        other => panic!("get_params answered {other:?}"),
    }
}

#[test]
fn set_params_is_all_or_nothing_and_survives_a_scene_load() {
    let daemon = common::start(Some("wall_hole"), false);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let alpha = param_values(&mut control).alpha;
    // A valid α beside a gain out of range (written by hand: the encoder
    // refuses it): refused whole.
    let request = serde_json::json!({
        "v": hrrtc_proto::PROTOCOL_VERSION, "id": 77, "cmd": "set_params",
        "alpha": 0.3, "ellipse_gain": 0.0,
    });
    let refused = control
        .raw(&[&rmp_serde::to_vec_named(&request).unwrap()])
        .expect("a reply");
    assert_eq!(
        refused.outcome.unwrap_err().code,
        hrrtc_proto::ErrorCode::InvalidParam
    );
    assert_eq!(param_values(&mut control).alpha, alpha);
    set(
        &mut control,
        Params {
            alpha: Some(0.3),
            seed: Some(9),
            ..Params::default()
        },
    );
    control.ok(Command::LoadScene {
        path: "wall_hole".into(),
    });
    let after = param_values(&mut control);
    assert_eq!((after.alpha, after.seed), (0.3, 9));
    daemon.stop();
}

#[test]
fn with_shooter_none_touching_a_wall_is_not_contact_and_has_no_plane() {
    let daemon = common::start(Some("wall_hole"), true);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["feedback"]);
    let mut device = Device::new(&ctx, &e.device);
    set(
        &mut control,
        Params {
            shooter: Some(Shooter::None),
            ..Params::default()
        },
    );
    let near = DeviceState::resting(0, 0.0, before_the_wall(0.002));
    let f = answer(&mut device, &watch, &near);
    // α is 0.5 in these tests: `operator`, planned on as in free space.
    assert!(matches!(f.mode, Mode::Operator | Mode::Guiding), "{f:?}");
    assert!(f.plane.is_none() && f.ellipse.is_none(), "{f:?}");
    daemon.stop();
}

#[test]
fn after_the_solution_guiding_wins_over_contact() {
    let daemon = common::start(Some("wall_hole"), true);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["feedback"]);
    let mut device = Device::new(&ctx, &e.device);
    assert!(
        common::wait_until(LONG, || control.status().solved),
        "wall_hole not solved"
    );
    let near = DeviceState::resting(0, 0.0, before_the_wall(0.002));
    let f = answer(&mut device, &watch, &near);
    assert_eq!(f.mode, Mode::Guiding, "{f:?}");
    assert!(f.plane.is_none() && f.ellipse.is_none(), "{f:?}");
    daemon.stop();
}

#[test]
fn a_state_of_another_version_still_moves_the_sequence_on() {
    let (before, after) = around_a_spoilt_state(|s| s["v"] = 1.into());
    assert_eq!(after.bad_version, before.bad_version + 1, "{after:?}");
    assert_eq!(after.seq_gaps, before.seq_gaps, "{after:?}");
}

#[test]
fn a_paths_length_is_translation_plus_the_parts_radius_times_rotation() {
    let daemon = common::start(Some("wall_hole"), true);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    assert!(common::wait_until(LONG, || control.status().solved));
    let Response::GetPath(path) = control.ok(Command::GetPath) else {
        panic!("no path")
    };
    let Response::GetScene(scene) = control.ok(Command::GetScene { first: 0 }) else {
        panic!("no scene")
    };
    // The part's radius about its origin: half a box's diagonal, or the
    // farthest vertex of its mesh.
    let radius = match scene.part {
        hrrtc_proto::Shape::Box { size } => size.iter().map(|s| s * s).sum::<f64>().sqrt() / 2.0,
        hrrtc_proto::Shape::Mesh { mesh, chunks, .. } => (0..chunks)
            .flat_map(|chunk| {
                let Response::GetMesh(c) = control.ok(Command::GetMesh { mesh, chunk }) else {
                    panic!("no chunk")
                };
                c.positions
                    .chunks(3)
                    .map(|p| p.iter().map(|&x| (x as f64).powi(2)).sum::<f64>().sqrt())
                    .collect::<Vec<_>>()
            })
            .fold(0.0, f64::max),
    };
    let mut length = 0.0;
    for w in path.waypoints.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let d: f64 = (0..3)
            .map(|i| (a.position[i] - b.position[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let dot: f64 = (0..4).map(|i| a.orientation[i] * b.orientation[i]).sum();
        let angle = 2.0 * dot.abs().min(1.0).acos();
        length += d + radius * angle;
    }
    assert!(
        (length - path.length).abs() <= 1e-4 * path.length.max(1.0),
        "recomputed {length}, sent {}",
        path.length
    );
    daemon.stop();
}
