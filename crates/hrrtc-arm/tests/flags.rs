//! The arm's command line: numbers are range-checked (a servo rate of 10⁹ Hz
//! would never end, and is refused at once), and an arm started on another
//! scene than the daemon's is told so.

use std::process::Command;

#[test]
fn servo_rates_and_durations_no_run_can_mean_are_refused() {
    for args in [
        ["--rate", "1e9", "--duration", "1"],
        ["--rate", "0", "--duration", "1"],
        ["--rate", "1000", "--duration", "1e300"],
        ["--rate", "nan", "--duration", "1"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_hrrtc-arm"))
            .args(args)
            .env("RUST_BACKTRACE", "0")
            .output()
            .expect("hrrtc-arm runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("--rate") || err.contains("--duration"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn a_usage_error_is_one_line_without_a_backtrace_whatever_rust_backtrace_says() {
    for args in [
        vec!["--rate", "0", "--duration", "1"],
        vec!["--scene", "/nonexistent/scene.toml", "--duration", "0.1"],
        vec!["--no-such-flag"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_hrrtc-arm"))
            .args(&args)
            .env("RUST_BACKTRACE", "1")
            .output()
            .expect("hrrtc-arm runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(!err.to_lowercase().contains("backtrace"), "{args:?}: {err}");
        let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
        assert_eq!(errors.len(), 1, "{args:?}: {err}");
        // The reason is given once.
        if let Some(reason) = ["No such file", "--rate"].iter().find(|r| err.contains(*r)) {
            assert_eq!(err.matches(reason).count(), 1, "{args:?}: {err}");
        }
    }
}

#[test]
fn an_arm_on_another_scene_than_the_daemons_is_warned() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let daemon = hrrtcd::Daemon::start(hrrtcd::DaemonConfig {
        endpoints: hrrtcd::Endpoints::loopback_any_port(),
        scene: Some(root.join("scenes/free.toml")),
        ..hrrtcd::DaemonConfig::default()
    })
    .expect("the daemon starts");
    let port = |e: &str| e.rsplit(':').next().unwrap().to_string();
    let e = daemon.endpoints().clone();
    // The arm's device port is the daemon's SUB, its feedback port the PUB.
    let out = Command::new(env!("CARGO_BIN_EXE_hrrtc-arm"))
        .current_dir(&root)
        .args(["--scene", "scenes/wall_hole.toml", "--duration", "0.2"])
        .args(["--connect", "127.0.0.1", "--device-port", &port(&e.device)])
        .args([
            "--feedback-port",
            &port(&e.publish),
            "--control-port",
            &port(&e.control),
        ])
        .env("RUST_LOG", "warn")
        .output()
        .expect("hrrtc-arm runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("the daemon plans in scene 'free' but this arm renders 'wall_hole'"),
        "{err}"
    );
}
