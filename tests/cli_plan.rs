//! `hrrtc plan` as a user runs it: exit codes, the JSON report, the path file.

mod common;

use common::hrrtc;

#[test]
fn solved_run_prints_one_json_object_and_exits_0() {
    let out = hrrtc(&[
        "plan",
        "--scene",
        "scenes/wall_hole.toml",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["solved"], true);
    for key in [
        "time_s",
        "iterations",
        "nodes",
        "edges",
        "collision_checks",
        "path_length",
        "waypoints",
    ] {
        assert!(v[key].is_number(), "{key} missing in {v}");
    }
    let path = v["path"].as_array().unwrap();
    assert_eq!(path.len() as u64, v["waypoints"].as_u64().unwrap());
    assert_eq!(path[0]["position"], serde_json::json!([-0.35, -0.25, -0.2]));
    assert_eq!(path[0]["orientation"].as_array().unwrap().len(), 4);
}

#[test]
fn output_writes_the_path_file() {
    let file = std::env::temp_dir().join(format!("hrrtc-path-{}.json", std::process::id()));
    let f = file.to_str().unwrap();
    let out = hrrtc(&[
        "plan",
        "--scene",
        "scenes/free.toml",
        "--json",
        "--output",
        f,
    ]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        v.get("path").is_none(),
        "the path goes to the file, not stdout"
    );
    let poses: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(poses.len(), 2);
    assert_eq!(poses[1]["position"], serde_json::json!([0.3, 0.3, 0.3]));
}

#[test]
fn unsolved_within_the_limit_exits_2() {
    let out = hrrtc(&[
        "plan",
        "--scene",
        "scenes/wall_hole.toml",
        "--planner",
        "rrt",
        "--max-iterations",
        "3",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["solved"], false);
    assert_eq!(v["iterations"], 3);
}

#[test]
fn errors_exit_1_with_a_message() {
    let out = hrrtc(&["plan", "--scene", "scenes/absent.toml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read scene scenes/absent.toml"));
    let out = hrrtc(&[
        "plan",
        "--scene",
        "scenes/wall_hole.toml",
        "--resolution=-1",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("resolution"));
    let out = hrrtc(&[
        "plan",
        "--scene",
        "scenes/wall_hole.toml",
        "--planner",
        "prm",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "usage errors are errors, not 'unsolved'"
    );
    // A resolution whose δ/2 margin swallows the start's clearance.
    let out = hrrtc(&[
        "plan",
        "--scene",
        "scenes/wall_hole.toml",
        "--resolution",
        "0.6",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("within δ/2"));
}

/// A scene file with `part` as its part's mesh line, in `dir`.
fn scene_with_part(dir: &std::path::Path, part: &str) -> std::path::PathBuf {
    let file = dir.join("scene.toml");
    std::fs::write(
        &file,
        format!(
            "[part]\n{part}\n[bounds]\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\n\
             [start]\nposition = [0, 0, 0]\n[goal]\nposition = [0.5, 0, 0]\n"
        ),
    )
    .unwrap();
    file
}

#[test]
fn bad_files_give_one_line_exit_1_and_never_block_or_echo() {
    let dir = std::env::temp_dir().join(format!("hrrtc-bad-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("fifo.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    let secret = dir.join("secret.txt");
    std::fs::write(&secret, "SECRET-TOKEN-4711 = nope nope\n").unwrap();
    // Binary STLs of ten million and of 2,000,001 triangles (sparse files:
    // a header, then zeros): too large a file, and too many triangles.
    let stl = |name: &str, count: u32| {
        use std::io::{Seek, SeekFrom, Write};
        let mut f = std::fs::File::create(dir.join(name)).unwrap();
        f.set_len(84 + 50 * count as u64).unwrap();
        f.seek(SeekFrom::Start(80)).unwrap();
        f.write_all(&count.to_le_bytes()).unwrap();
    };
    stl("huge.stl", 10_000_000);
    stl("many.stl", 2_000_001);
    let many = dir.join("many");
    std::fs::create_dir_all(&many).unwrap();
    std::fs::rename(dir.join("many.stl"), many.join("many.stl")).unwrap();
    let mut cases: Vec<(String, &str)> = vec![
        ("/dev/zero".into(), "not a regular file"),
        (dir.to_string_lossy().into_owned(), "not a regular file"),
        (secret.to_string_lossy().into_owned(), "line 1, column"),
        (
            scene_with_part(&dir, "mesh = \"huge.stl\"")
                .to_string_lossy()
                .into_owned(),
            "bytes allowed",
        ),
        (
            scene_with_part(&many, "mesh = \"many.stl\"")
                .to_string_lossy()
                .into_owned(),
            "triangles or more",
        ),
    ];
    if made.is_ok_and(|s| s.success()) {
        cases.push((fifo.to_string_lossy().into_owned(), "not a regular file"));
    }
    for (scene, expect) in &cases {
        let out = hrrtc(&["plan", "--scene", scene, "--time-limit", "5"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{scene}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{scene}: {err}");
        assert!(err.contains(expect), "{scene}: {err}");
        assert!(!err.contains("SECRET"), "{scene} echoed the file: {err}");
    }
    // Numbers past what a limit can mean are refused, not a panic.
    let out = hrrtc(&[
        "plan",
        "--scene",
        "scenes/free.toml",
        "--time-limit",
        "1e300",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--time-limit"));
}
