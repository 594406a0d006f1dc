//! `hrrtc demo --operator`: the simulated person drives the arm as the oracle
//! does, through the same daemon, and the demo says who holds the handle.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs the demo with `args`, killed if it has not ended within `limit`:
/// its exit code and what it printed (standard output, then error).
fn demo(args: &[&str], out: &Path, limit: Duration) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hrrtc"))
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")))
        .arg("demo")
        .args(args)
        .arg("--output")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hrrtc demo starts");
    let until = Instant::now() + limit;
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code();
        }
        if Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            panic!("hrrtc demo {args:?} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut printed = String::new();
    child.stdout.unwrap().read_to_string(&mut printed).unwrap();
    child.stderr.unwrap().read_to_string(&mut printed).unwrap();
    (code, printed)
}

#[test]
fn the_person_can_hold_the_handle_and_the_demo_says_so() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/cli-demo-test");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("person_path.json");
    let _ = std::fs::remove_file(&out);
    let (code, stderr) = demo(
        &[
            "--operator",
            "person",
            "--scene",
            "scenes/wall_hole.toml",
            "--time-limit",
            "60",
        ],
        &out,
        Duration::from_secs(300),
    );
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("operator Person"), "{stderr}");
    // The person's states reached the daemon and were answered.
    let link = stderr
        .lines()
        .find(|l| l.starts_with("device link:"))
        .unwrap_or_else(|| panic!("no link summary in {stderr}"));
    let received: u64 = link
        .split(", ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("unreadable link summary {link:?}"));
    assert!(received > 0, "{link}");
    assert!(out.exists(), "no path written");
}

#[test]
fn an_operator_the_demo_does_not_know_is_refused() {
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/cli-demo-none.json");
    let (code, stderr) = demo(&["--operator", "robot"], &out, Duration::from_secs(60));
    // A usage error is an error (1), not a run that did not solve (2).
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("oracle") && stderr.contains("person"),
        "{stderr}"
    );
}
