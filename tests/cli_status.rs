//! `hrrtc status`: one JSON line from a running daemon, exit 1 when none
//! answers.

mod common;

use common::hrrtc;

#[test]
fn status_prints_the_daemons_status_or_exits_1() {
    let daemon = hrrtcd::Daemon::start(hrrtcd::DaemonConfig {
        endpoints: hrrtcd::Endpoints::loopback_any_port(),
        scene: Some("scenes/wall_hole.toml".into()),
        ..hrrtcd::DaemonConfig::default()
    })
    .unwrap();
    let port = daemon
        .endpoints()
        .control
        .rsplit(':')
        .next()
        .unwrap()
        .to_string();
    let out = hrrtc(&["status", "--control-port", &port]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(s["scene"], "wall_hole");
    assert_eq!(s["state"], "idle");
    drop(daemon);
    let out = hrrtc(&["status", "--control-port", &port, "--timeout", "0.3"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no reply"));
}
