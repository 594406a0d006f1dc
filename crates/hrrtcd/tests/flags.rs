//! Numbers given on the command line or in a config file are range-checked:
//! a value no run can mean is one error line and exit 1, never a panic, a
//! hang or a silently deaf daemon.

use std::process::Command;

fn hrrtcd(args: &[&str], config: Option<&str>) -> std::process::Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hrrtcd"));
    cmd.args([
        "--device",
        "tcp://127.0.0.1:*",
        "--publish",
        "tcp://127.0.0.1:*",
    ])
    .args(["--control", "tcp://127.0.0.1:*"])
    .args(args)
    .env("RUST_LOG", "error");
    if let Some(text) = config {
        let file = std::env::temp_dir().join(format!("hrrtcd-flags-{}.toml", std::process::id()));
        std::fs::write(&file, text).unwrap();
        cmd.arg("--config").arg(file);
    }
    cmd.output().expect("hrrtcd runs")
}

#[test]
fn out_of_range_numbers_are_refused() {
    for (args, config, expect) in [
        (&["--max-frame", "0"][..], None, "--max-frame"),
        (&["--max-frame", "100"][..], None, "--max-frame"),
        (&[][..], Some("stale_after_s = 1e300\n"), "stale_after_s"),
        (&[][..], Some("stale_after_s = -1\n"), "stale_after_s"),
    ] {
        let out = hrrtcd(args, config);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?} {config:?}: {err}");
        assert!(err.contains(expect), "{args:?} {config:?}: {err}");
    }
}
