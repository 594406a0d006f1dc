//! Paths re-checked with independent geometry code: hrrtc plans on the mesh
//! scenes, and python-fcl (tests/fcl_recheck.py, its own scene and mesh
//! readers) checks every raw and shortcut path at a tenth of the step.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn recheck(scene: &str, paths: &[PathBuf]) -> Vec<serde_json::Value> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(hrrtc_link::pyenv::python())
        .arg(root.join("tests/fcl_recheck.py"))
        .arg(root.join(format!("scenes/{scene}.toml")))
        .args(paths)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect()
}

#[test]
fn mesh_scene_paths_pass_fcl_at_a_tenth_of_the_step() {
    let dir = std::env::temp_dir().join(format!("hrrtc-fcl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (scene, seeds) in [
        ("ring_puzzle", &[1u64, 2, 3][..]),
        ("peg_in_hole", &[4][..]),
    ] {
        let mut paths = Vec::new();
        for &seed in seeds {
            let (raw, short) = (
                dir.join(format!("{scene}-{seed}-raw.json")),
                dir.join(format!("{scene}-{seed}.json")),
            );
            let out = common::hrrtc(&[
                "plan",
                "--scene",
                &format!("scenes/{scene}.toml"),
                "--seed",
                &seed.to_string(),
                "--time-limit",
                "300",
                "--json",
                "--output",
                short.to_str().unwrap(),
                "--raw-output",
                raw.to_str().unwrap(),
            ]);
            assert!(
                out.status.success(),
                "{scene} seed {seed} not solved: {}",
                String::from_utf8_lossy(&out.stdout)
            );
            paths.extend([raw, short]);
        }
        for r in recheck(scene, &paths) {
            assert!(r["states"].as_u64().unwrap() > 100, "{r}");
            assert_eq!(r["colliding"].as_u64(), Some(0), "{r}");
        }
    }
}

#[test]
fn the_recheck_finds_a_path_through_the_block() {
    // The straight motion from start to goal of peg_in_hole goes through the
    // block beside the hole.
    let dir = std::env::temp_dir().join(format!("hrrtc-fcl-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("straight.json");
    std::fs::write(
        &path,
        r#"[{"position": [0.15, 0.1, 0.15], "orientation": [0.3420201, 0, 0, 0.9396926]},
            {"position": [-0.05, -0.1, -0.15], "orientation": [0, 0, 0, 1]}]"#,
    )
    .unwrap();
    let r = &recheck("peg_in_hole", &[path])[0];
    assert!(r["colliding"].as_u64().unwrap() > 10, "{r}");
    assert_eq!(r["first"]["obstacle"], "block with a chamfered hole");
}
