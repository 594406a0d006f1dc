//! The arm applies only feedback that answers a state it sent: a daemon
//! that also hears an intruding device computes guidance for that device's
//! pose, and the hand must never feel it. A fake daemon here publishes both
//! kinds; every wait is a bounded poll.

use std::sync::Arc;
use std::time::Duration;

use hrrtc_arm::net::{NetArm, NetConfig};
use hrrtc_arm::operator::StillOperator;
use hrrtc_arm::servo::ServoConfig;
use hrrtc_arm::{ArmParams, ArmWorld, VirtualArm};
use hrrtc_core::scene::Scene;
use hrrtc_link::testing::wait_until;
use hrrtc_proto::{decode_stream, encode_stream, DeviceState, Feedback, Mode};

fn feedback(device_seq: u64, device_t: f64, seq: u64) -> Vec<Vec<u8>> {
    let fb = Feedback {
        seq,
        t: 0.0,
        device_seq,
        device_t,
        force: [3.0, 0.0, 0.0],
        torque: [0.0, 0.0, 0.0],
        mode: Mode::Operator,
        plane: None,
        ellipse: None,
        pose: None,
        handle: None,
        received_t: None,
    };
    encode_stream(&fb).unwrap().to_vec()
}

#[test]
fn feedback_for_another_devices_states_is_counted_and_never_applied() {
    hrrtc_link::logging::init_for_tests();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene = Scene::load(root.join("scenes/free.toml")).unwrap();
    let world = Arc::new(ArmWorld::with_resolution(&scene, 0.01, 0.02).unwrap());
    let arm = VirtualArm::new(world, ArmParams::for_scene(&scene), scene.start).unwrap();

    // The fake daemon: SUB for device states, PUB for feedback.
    let ctx = zmq::Context::new();
    let states = ctx.socket(zmq::SUB).unwrap();
    states.set_subscribe(b"").unwrap();
    states.bind("tcp://127.0.0.1:*").unwrap();
    let out = ctx.socket(zmq::PUB).unwrap();
    out.bind("tcp://127.0.0.1:*").unwrap();
    let (device, publish) = (
        states.get_last_endpoint().unwrap().unwrap(),
        out.get_last_endpoint().unwrap().unwrap(),
    );
    let link = NetArm::spawn(
        arm,
        Box::new(StillOperator::default()),
        ServoConfig::default(),
        NetConfig::for_endpoints(&device, &publish),
    )
    .unwrap();
    let send = |frames: &[Vec<u8>]| out.send_multipart(frames, 0).unwrap();

    // Feedback for states this arm never sent: counted, no force.
    let mut seq = 0;
    assert!(wait_until(Duration::from_secs(10), || {
        seq += 1;
        send(&feedback(1_000_000 + seq, 12.5, seq));
        link.stats().feedback_foreign > 10
    }));
    let s = link.stats();
    assert_eq!(s.feedback, 0);
    assert_eq!(s.guidance_force, [0.0; 3]);

    // Feedback echoing a state the arm did send: applied.
    assert!(wait_until(Duration::from_secs(10), || {
        if states.poll(zmq::POLLIN, 10).unwrap_or(0) > 0 {
            let frames = states.recv_multipart(0).unwrap();
            let state: DeviceState = decode_stream(&frames).unwrap();
            seq += 1;
            send(&feedback(state.seq, state.t, seq));
        }
        link.stats().guidance_force[0] > 0.0
    }));
    assert!(link.stats().feedback > 0);
    link.stop();
}
