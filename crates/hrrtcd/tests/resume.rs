//! Nothing lost: the real binary is killed with SIGKILL while it plans, and
//! again in the middle of writing a checkpoint; `--resume` continues from
//! the last whole checkpoint each time: the same nodes, edges, components
//! and counters, and planning goes on from there.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};

use common::{wait_until, Control};
use hrrtcd::checkpoint::Checkpoint;

const LONG: Duration = Duration::from_secs(30);

struct Run {
    child: Child,
    control: String,
}

/// The binary on narrow_tunnels (a roadmap that grows for minutes),
/// checkpointing every 0.2 s into `dir`.
fn spawn(dir: &Path, resume: bool) -> Run {
    let scene = common::scene("narrow_tunnels");
    let mut cmd = Process::new(env!("CARGO_BIN_EXE_hrrtcd"));
    cmd.args(["--device", "tcp://127.0.0.1:*"])
        .args(["--publish", "tcp://127.0.0.1:*"])
        .args(["--control", "tcp://127.0.0.1:*"])
        .arg("--scene")
        .arg(&scene)
        .arg("--start")
        .arg("--checkpoint")
        .arg(dir.join("ck.bin"))
        .args(["--checkpoint-every", "0.2"])
        .arg("--path-out")
        .arg(dir.join("path.json"))
        .arg("--summary-out")
        .arg(dir.join("summary.json"))
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    if resume {
        cmd.arg("--resume");
    }
    let mut child = cmd.spawn().unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let control = line
        .split_whitespace()
        .find_map(|w| w.strip_prefix("control="))
        .unwrap_or_else(|| panic!("no ready line: {line:?}"))
        .to_string();
    Run { child, control }
}

fn kill_9(run: &mut Run) {
    run.child.kill().unwrap();
    run.child.wait().unwrap();
}

fn checkpoint(dir: &Path) -> Checkpoint {
    Checkpoint::load(&dir.join("ck.bin"), hrrtcd::config::DEFAULT_MAX_NODES)
        .expect("a readable checkpoint")
        .expect("a checkpoint")
}

fn temporaries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "tmp"))
        .collect()
}

/// `later` continues `earlier`: the same first nodes and edges, and no
/// counter went back.
fn continues(later: &Checkpoint, earlier: &Checkpoint) {
    let (a, b) = (&earlier.roadmap, &later.roadmap);
    assert!(b.nodes.len() >= a.nodes.len() && b.edges.len() >= a.edges.len());
    assert!(
        b.nodes[..a.nodes.len()] == a.nodes[..],
        "the resumed roadmap's first nodes differ"
    );
    assert!(b.edges[..a.edges.len()] == a.edges[..], "edges differ");
    assert!(b.iterations >= a.iterations && b.collision_checks >= a.collision_checks);
    let (x, y) = (&earlier.counters, &later.counters);
    assert!(y.random.drawn >= x.random.drawn && y.random.accepted >= x.random.accepted);
    assert!(later.elapsed_s >= earlier.elapsed_s);
    assert_eq!(later.run, earlier.run);
}

/// Waits until the checkpoint on disk has grown past `nodes`.
fn checkpoint_past(dir: &Path, nodes: usize) -> Checkpoint {
    let mut last = None;
    assert!(wait_until(LONG, || {
        last = Checkpoint::load(&dir.join("ck.bin"), hrrtcd::config::DEFAULT_MAX_NODES)
            .ok()
            .flatten();
        last.as_ref().is_some_and(|c| c.roadmap.nodes.len() > nodes)
    }));
    last.unwrap()
}

#[test]
fn a_killed_daemon_resumes_from_its_last_checkpoint() {
    let dir = common::scratch("resume");
    let _ = std::fs::remove_file(dir.join("ck.bin"));
    let ctx = zmq::Context::new();

    // 1. Killed while planning.
    let mut run = spawn(&dir, false);
    let before = checkpoint_past(&dir, 5_000);
    kill_9(&mut run);
    let saved = checkpoint(&dir);
    continues(&saved, &before);

    let mut run = spawn(&dir, true);
    let mut control = Control::new(&ctx, &run.control);
    let status = control.status();
    assert!(
        status.nodes as usize >= saved.roadmap.nodes.len(),
        "{} nodes after resuming a checkpoint of {}",
        status.nodes,
        saved.roadmap.nodes.len()
    );
    assert!(status.iterations >= saved.roadmap.iterations);
    assert!(status.elapsed_s >= saved.elapsed_s);
    assert_eq!(status.state, hrrtc_proto::PlannerState::Running);
    let resumed = checkpoint_past(&dir, saved.roadmap.nodes.len() + 1_000);
    continues(&resumed, &saved);

    // 2. Killed in the middle of writing a checkpoint: as soon as the
    // temporary file shows. A kill that lands after the rename does not
    // count; try again.
    let mut caught = false;
    for attempt in 1..=20 {
        let last_whole = checkpoint(&dir);
        let until = Instant::now() + LONG;
        while temporaries(&dir).is_empty() && Instant::now() < until {
            std::hint::spin_loop();
        }
        kill_9(&mut run);
        let left = temporaries(&dir);
        let on_disk = checkpoint(&dir);
        continues(&on_disk, &last_whole);
        run = spawn(&dir, true);
        if !left.is_empty() {
            eprintln!(
                "attempt {attempt}: killed mid-write, {:?} left; the checkpoint on disk has {} nodes",
                left,
                on_disk.roadmap.nodes.len()
            );
            caught = true;
            // The resumed daemon removes what the cut write left.
            assert!(wait_until(LONG, || temporaries(&dir)
                .iter()
                .all(|t| !left.contains(t))));
            let next = checkpoint_past(&dir, on_disk.roadmap.nodes.len());
            continues(&next, &on_disk);
            break;
        }
    }
    assert!(caught, "no kill landed during a checkpoint write");

    // 3. A clean stop writes a last checkpoint, which continues the others.
    let last = checkpoint(&dir);
    let ok = Process::new("kill")
        .args(["-TERM", &run.child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
    assert_eq!(run.child.wait().unwrap().code(), Some(0));
    continues(&checkpoint(&dir), &last);
}

#[test]
fn a_checkpoint_of_another_scene_is_refused_in_one_line() {
    let dir = common::scratch("resume-other-scene");
    let _ = std::fs::remove_file(dir.join("ck.bin"));
    let mut run = spawn(&dir, false);
    checkpoint_past(&dir, 100);
    kill_9(&mut run);
    let other = common::scene("wall_hole");
    let out = Process::new(env!("CARGO_BIN_EXE_hrrtcd"))
        .args(["--device", "tcp://127.0.0.1:*"])
        .args(["--publish", "tcp://127.0.0.1:*"])
        .args(["--control", "tcp://127.0.0.1:*"])
        .arg("--scene")
        .arg(&other)
        .arg("--checkpoint")
        .arg(dir.join("ck.bin"))
        .arg("--resume")
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("narrow_tunnels"), "{err}");
    // A damaged checkpoint: refused, not half-used.
    let mut bytes = std::fs::read(dir.join("ck.bin")).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0xff;
    std::fs::write(dir.join("ck.bin"), bytes).unwrap();
    let out = Process::new(env!("CARGO_BIN_EXE_hrrtcd"))
        .args(["--device", "tcp://127.0.0.1:*"])
        .args(["--publish", "tcp://127.0.0.1:*"])
        .args(["--control", "tcp://127.0.0.1:*"])
        .arg("--checkpoint")
        .arg(dir.join("ck.bin"))
        .arg("--resume")
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("hash"), "{err}");
}
