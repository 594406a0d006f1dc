//! The roadmap has a node cap: reaching it pauses planning and says so in
//! the status, and a reset makes room again.

mod common;

use std::time::Duration;

use common::{wait_until, Control};
use hrrtc_proto::{Command, PlannerState};

#[test]
fn the_node_cap_pauses_planning_and_the_status_says_so() {
    common::logs();
    // narrow_tunnels is not solved by BiRRT in 300 nodes.
    let mut config = common::config(Some("narrow_tunnels"), true);
    config.max_nodes = 300;
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &daemon.endpoints().control);
    assert!(wait_until(Duration::from_secs(30), || control
        .status()
        .roadmap_full));
    let s = control.status();
    assert_eq!(s.state, PlannerState::Paused);
    assert!(s.nodes >= 300 && s.nodes < 350, "{} nodes", s.nodes);
    // Starting again does not grow it.
    control.ok(Command::Start);
    assert!(wait_until(Duration::from_secs(10), || control
        .status()
        .state
        == PlannerState::Paused));
    assert!(control.status().nodes < 350);
    // A reset empties the roadmap: not full any more.
    control.ok(Command::Reset);
    assert!(!control.status().roadmap_full);
    daemon.stop();
}
