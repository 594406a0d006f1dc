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
        (&["--max-nodes", "1"][..], None, "--max-nodes"),
        (&[][..], Some("max_nodes = 0\n"), "max_nodes"),
        (&[][..], Some("stale_after_s = 1e300\n"), "stale_after_s"),
        (&[][..], Some("stale_after_s = -1\n"), "stale_after_s"),
        (&["--checkpoint-every", "0"][..], None, "--checkpoint-every"),
        (
            &["--checkpoint-every", "1e300"][..],
            None,
            "--checkpoint-every",
        ),
        (
            &[][..],
            Some("checkpoint_every_s = nan\n"),
            "checkpoint_every_s",
        ),
        (&["--max-devices", "0"][..], None, "--max-devices"),
        (&["--max-devices", "1000"][..], None, "--max-devices"),
        (
            &["--resume", "--no-checkpoint"][..],
            None,
            "--no-checkpoint",
        ),
        (
            &["--curve-secret", "daemon.key"][..],
            None,
            "--curve-clients",
        ),
        (
            &[][..],
            Some("curve_secret = \"daemon.key\"\n"),
            "curve_clients",
        ),
        (
            &[
                "--curve-secret",
                "/nonexistent.key",
                "--curve-clients",
                "/nonexistent",
            ][..],
            None,
            "/nonexistent.key",
        ),
    ] {
        let out = hrrtcd(args, config);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?} {config:?}: {err}");
        assert!(err.contains(expect), "{args:?} {config:?}: {err}");
    }
}

#[test]
fn a_scene_the_planner_refuses_is_refused_at_start_not_by_start() {
    // wall_hole with its start 1.5 mm from the wall: the file loads, but
    // edge validation keeps δ/2 = 2.5 mm from every obstacle.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = std::env::temp_dir().join(format!("hrrtcd-near-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    std::fs::copy(
        root.join("scenes/parts/cube.obj"),
        dir.join("parts/cube.obj"),
    )
    .unwrap();
    let text = std::fs::read_to_string(root.join("scenes/wall_hole.toml"))
        .unwrap()
        .replacen(
            "position = [-0.35, -0.25, -0.2]",
            "position = [-0.0765, -0.25, -0.2]",
            1,
        );
    assert!(text.contains("-0.0765"));
    let scene = dir.join("near.toml");
    std::fs::write(&scene, text).unwrap();
    let out = hrrtcd(&["--scene", scene.to_str().unwrap(), "--start"], None);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("within δ/2"), "{err}");
}

#[test]
fn an_endpoint_other_hosts_reach_needs_insecure() {
    let out = Command::new(env!("CARGO_BIN_EXE_hrrtcd"))
        .args([
            "--device",
            "tcp://0.0.0.0:*",
            "--publish",
            "tcp://127.0.0.1:*",
        ])
        .args(["--control", "tcp://127.0.0.1:*"])
        .output()
        .expect("hrrtcd runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("tcp://0.0.0.0:*") && err.contains("--insecure"),
        "{err}"
    );
}

#[test]
fn an_error_gives_its_reason_once() {
    let out = hrrtcd(&["--scene", "/nonexistent/scene.toml"], None);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
    assert!(err.contains("/nonexistent/scene.toml"), "{err}");
}

#[test]
fn an_endpoint_the_guard_cannot_cover_is_refused_in_one_line() {
    for (flag, endpoint) in [
        ("--control", "ipc:///tmp/hrrtcd-flags-control"),
        ("--device", "inproc://device"),
    ] {
        let mut args = vec![
            ("--device", "tcp://127.0.0.1:*"),
            ("--publish", "tcp://127.0.0.1:*"),
            ("--control", "tcp://127.0.0.1:*"),
        ];
        args.retain(|(f, _)| *f != flag);
        args.push((flag, endpoint));
        // A daemon that binds the endpoint after all would serve for ever:
        // it gets a generous deadline, then is stopped and the test fails.
        let mut child = Command::new(env!("CARGO_BIN_EXE_hrrtcd"))
            .args(args.iter().flat_map(|(f, e)| [*f, *e]))
            .env("RUST_LOG", "error")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("hrrtcd runs");
        let exited = hrrtc_link::testing::wait_until(std::time::Duration::from_secs(60), || {
            matches!(child.try_wait(), Ok(Some(_)))
        });
        if !exited {
            let _ = child.kill();
        }
        let out = child.wait_with_output().unwrap();
        assert!(exited, "hrrtcd served {endpoint}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{endpoint}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{endpoint}: {err}");
        assert!(
            err.contains("only tcp:// endpoints are guarded"),
            "{endpoint}: {err}"
        );
        assert!(err.contains(endpoint), "{err}");
    }
}
