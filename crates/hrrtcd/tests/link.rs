//! The device link: a device that goes quiet makes the link stale and the
//! planner goes on alone; a restarted device (new sockets, seq from 0)
//! brings it back up without restarting the daemon.

mod common;

use std::time::Duration;

use common::{wait_until, Control, Device};
use hrrtc_proto::{Event, Link, Mode};

const LONG: Duration = Duration::from_secs(20);

/// The start of narrow_tunnels, in free space.
fn start() -> [f64; 3] {
    let scene = hrrtc_core::scene::Scene::load(common::scene("narrow_tunnels")).unwrap();
    hrrtc_link::convert::pose_from_config(&scene.start).position
}

/// States along a small circle around the start, so that q_device moves.
fn stream_until(device: &mut Device, mut done: impl FnMut() -> bool) -> bool {
    let [x, y, z] = start();
    wait_until(LONG, || {
        let a = device.seq as f64 * 0.05;
        device.send([x + 0.01 * a.cos(), y + 0.01 * a.sin(), z]);
        done()
    })
}

#[test]
fn a_quiet_device_goes_stale_and_a_restarted_one_reconnects() {
    let daemon = common::start(Some("narrow_tunnels"), true);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    assert_eq!(control.status().link, Link::Never);

    let watch = common::watcher(&ctx, &e.publish, &["feedback"]);
    let mut device = Device::new(&ctx, &e.device);
    // Up, with operator samples drawn and feedback answering the states.
    let mut answered = false;
    assert!(stream_until(&mut device, || {
        while let Some(ev) = common::next_event_now(&watch) {
            if let Event::Feedback(f) = ev {
                assert_eq!(f.mode, Mode::Operator);
                answered = true;
            }
        }
        let s = control.status();
        answered && s.link == Link::Up && s.sources.operator.drawn > 0
    }));

    // Quiet: stale, and planning goes on with random samples.
    assert!(wait_until(LONG, || control.status().link == Link::Stale));
    let s = control.status();
    assert!(wait_until(LONG, || {
        let now = control.status();
        now.iterations > s.iterations && now.sources.random.drawn > s.sources.random.drawn
    }));
    assert_eq!(control.status().link, Link::Stale);

    // The device restarts: new context, new socket, seq from 0.
    drop(device);
    let ctx2 = zmq::Context::new();
    let mut device = Device::new(&ctx2, &e.device);
    let before = control.status().device_states;
    assert!(stream_until(&mut device, || {
        let s = control.status();
        s.link == Link::Up && s.device_states > before
    }));
    // Its new feedback answers its own sequence numbers.
    let seq_now = device.seq;
    assert!(stream_until(&mut device, || {
        std::iter::from_fn(|| common::next_event_now(&watch))
            .any(|ev| matches!(ev, Event::Feedback(f) if f.device_seq < seq_now + 1000 && f.device_seq >= 1))
    }));
    // A restart is not a gap.
    assert_eq!(control.status().dropped.seq_gaps, 0);
    daemon.join().unwrap();
}
