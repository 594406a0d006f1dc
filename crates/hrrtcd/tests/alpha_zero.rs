//! `--alpha 0` is "operator only": before a device connects and while its
//! link is stale, the planner draws no random sample (an "operator only"
//! real-time run once drew 146,257 of them), and it samples the operator's
//! configurations when states flow.

mod common;

use std::time::Duration;

use common::{wait_until, Control, Device};
use hrrtc_proto::Link;

const LONG: Duration = Duration::from_secs(20);

#[test]
fn alpha_zero_draws_no_random_sample_without_a_live_device() {
    common::logs();
    let mut config = common::config(Some("narrow_tunnels"), true);
    config.params.alpha = hrrtc_core::contact::Alpha::new(0.0).unwrap();
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);

    // Planning, no device yet: half a second of planning time, no sample.
    assert!(wait_until(LONG, || control.status().elapsed_s > 0.5));
    let s = control.status();
    assert_eq!(s.link, Link::Never);
    assert_eq!(s.sources.random.drawn, 0, "{:?}", s.sources);
    assert_eq!(s.iterations, 0);

    // A device moving through free space: its configurations are sampled.
    let mut device = Device::new(&ctx, &e.device);
    let mut x = -0.3;
    assert!(wait_until(LONG, || {
        x = if x > 0.2 { -0.3 } else { x + 0.01 };
        device.send([x, -0.25, -0.2]);
        std::thread::sleep(Duration::from_millis(4));
        control.status().sources.operator.drawn > 5
    }));
    // The device goes silent: stale, and still no random sample.
    drop(device);
    assert!(wait_until(LONG, || control.status().link == Link::Stale));
    let stale_at = control.status().elapsed_s;
    assert!(wait_until(LONG, || control.status().elapsed_s > stale_at + 0.5));
    let s = control.status();
    assert_eq!(s.sources.random.drawn, 0, "{:?}", s.sources);
    daemon.join().unwrap();
}
