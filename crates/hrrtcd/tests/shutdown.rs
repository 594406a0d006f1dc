//! Stopping: a `shutdown` request and SIGTERM/SIGINT to the real binary both
//! stop the daemon cleanly, write the path (when solved) and the summary,
//! and the binary exits 0.

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command as Process, Stdio};
use std::time::Duration;

use common::{wait_until, Control};
use hrrtc_proto::{Command, Response};
use hrrtcd::Daemon;

const LONG: Duration = Duration::from_secs(30);

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap()
}

#[test]
fn a_shutdown_request_stops_the_daemon_and_writes_the_path_and_summary() {
    common::logs();
    let dir = common::scratch("shutdown-request");
    let mut config = common::config(Some("wall_hole"), true);
    config.path_out = Some(dir.join("path.json"));
    config.summary_out = Some(dir.join("summary.json"));
    let daemon = Daemon::start(config).unwrap();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &daemon.endpoints().control);
    assert!(wait_until(LONG, || control.status().solved));
    let path = match control.ok(Command::GetPath) {
        Response::GetPath(p) => p,
        other => panic!("{other:?}"),
    };
    assert!(matches!(control.ok(Command::Shutdown), Response::Shutdown));
    assert!(daemon.wait_stop(LONG));
    let summary = daemon.join().unwrap();
    let written = json(&dir.join("path.json"));
    assert_eq!(
        written["waypoints"].as_array().unwrap().len(),
        path.waypoints.len()
    );
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["status"]["solved"], true);
    assert_eq!(s["status"]["nodes"], summary.status.nodes);
    assert_eq!(s["path_waypoints"], path.waypoints.len());
}

/// Starts the binary on free ports; returns it and its control endpoint.
fn spawn(args: &[&str]) -> (std::process::Child, String) {
    let mut child = Process::new(env!("CARGO_BIN_EXE_hrrtcd"))
        .args(["--device", "tcp://127.0.0.1:*"])
        .args(["--publish", "tcp://127.0.0.1:*"])
        .args(["--control", "tcp://127.0.0.1:*"])
        // Checkpoints are tested in resume.rs; none in the working directory.
        .arg("--no-checkpoint")
        .args(args)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let control = line
        .split_whitespace()
        .find_map(|w| w.strip_prefix("control="))
        .unwrap_or_else(|| panic!("no ready line: {line:?}"))
        .to_string();
    (child, control)
}

fn signal(child: &std::process::Child, name: &str) {
    let ok = Process::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

fn exit_code(child: &mut std::process::Child) -> Option<i32> {
    let mut code = None;
    wait_until(LONG, || {
        code = child.try_wait().unwrap().map(|s| s.code().unwrap_or(-1));
        code.is_some()
    });
    if code.is_none() {
        let _ = child.kill();
    }
    code
}

/// The binary planning on `scene` from the start, writing its path and
/// summary into a scratch directory of its own.
fn spawn_planning(
    name: &str,
    scene: &str,
) -> (
    std::process::Child,
    String,
    std::path::PathBuf,
    std::path::PathBuf,
) {
    let dir = common::scratch(name);
    let (path, summary) = (dir.join("path.json"), dir.join("summary.json"));
    let scene = common::scene(scene);
    let (child, endpoint) = spawn(&[
        "--scene",
        scene.to_str().unwrap(),
        "--start",
        "--path-out",
        path.to_str().unwrap(),
        "--summary-out",
        summary.to_str().unwrap(),
    ]);
    (child, endpoint, path, summary)
}

#[test]
fn sigterm_stops_the_binary_which_writes_the_path_and_summary_and_exits_0() {
    let (mut child, endpoint, path, summary) = spawn_planning("sigterm", "wall_hole");
    // A symlink planted at the path's name is replaced, not written through.
    let precious = path.with_file_name("precious.txt");
    std::fs::write(&precious, "keep me").unwrap();
    std::os::unix::fs::symlink(&precious, &path).unwrap();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &endpoint);
    assert!(wait_until(LONG, || control.status().solved));
    signal(&child, "TERM");
    assert_eq!(exit_code(&mut child), Some(0));
    let written = json(&path);
    let waypoints = written["waypoints"].as_array().unwrap().len();
    assert!(waypoints >= 2);
    // The source of each waypoint: from the start, to the goal.
    let sources = written["sources"].as_array().unwrap();
    assert_eq!(sources.len(), waypoints);
    assert_eq!(sources[0], "start");
    assert_eq!(sources[waypoints - 1], "goal");
    let s = json(&summary);
    assert_eq!(s["status"]["solved"], true);
    // The summary counts them, and those of the roadmap's own path.
    let counted: u64 = s["path_sources"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(counted as usize, waypoints);
    assert!(s["raw_path_sources"]["start"] == 1 && s["raw_path_sources"]["goal"] == 1);
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "keep me");
    assert!(std::fs::symlink_metadata(&path).unwrap().is_file());
}

#[test]
fn sigint_before_a_solution_writes_the_summary_and_no_path() {
    let (mut child, endpoint, path, summary) = spawn_planning("sigint", "narrow_tunnels");
    // An earlier run's path file, which must not outlive this unsolved run.
    std::fs::write(&path, "{\"waypoints\": []}\n").unwrap();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &endpoint);
    assert!(wait_until(LONG, || control.status().iterations > 0));
    signal(&child, "INT");
    assert_eq!(exit_code(&mut child), Some(0));
    assert!(!path.exists());
    let s = json(&summary);
    assert_eq!(s["status"]["solved"], false);
    assert!(s["status"]["iterations"].as_u64().unwrap() > 0);
}
