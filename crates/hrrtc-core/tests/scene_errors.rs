//! Bad scene files get the documented, specific errors — never a panic.

use std::path::{Path, PathBuf};

use hrrtc_core::scene::{Scene, SceneError};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("hrrtc-scene-errors-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const GOOD: &str = r#"
name = "t"
[part]
box = [0.1, 0.1, 0.1]
[bounds]
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
[start]
position = [-0.5, 0.0, 0.0]
[goal]
position = [0.5, 0.0, 0.0]
[[obstacles]]
name = "pillar"
box = [0.1, 0.1, 0.1]
position = [0.0, 0.5, 0.0]
"#;

fn load_text(text: &str) -> Result<Scene, SceneError> {
    let d = dir();
    Scene::from_toml(text, &d, Path::new("test.toml"))
}

fn err(text: &str) -> String {
    match load_text(text) {
        Ok(_) => panic!("scene accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_good_scene_loads() {
    let s = load_text(GOOD).unwrap();
    assert_eq!(s.world.obstacles.len(), 1);
    assert_eq!(s.name, "t");
}

#[test]
fn missing_file() {
    let Err(e) = Scene::load("/nonexistent/scene.toml") else {
        panic!("a missing file loaded")
    };
    assert!(matches!(e, SceneError::Io { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/scene.toml"));
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let e = err("[part]\nbox = [0.1, 0.1\n");
    assert!(e.contains("line 2"), "{e}");
    assert!(e.contains("column"), "{e}");
    let e = err(&GOOD.replace("[bounds]", "[bounds]\nmargin = 3"));
    assert!(e.contains("unknown field `margin`"), "{e}");
}

#[test]
fn bad_meshes() {
    let d = dir();
    std::fs::write(d.join("empty.obj"), "v 0 0 0\n").unwrap();
    std::fs::write(d.join("nan.obj"), "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(d.join("range.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    for (file, expect) in [
        ("empty.obj", "no triangles"),
        ("nan.obj", "NaN, infinite"),
        ("range.obj", "out of range"),
        ("absent.obj", "cannot read mesh"),
    ] {
        let text = GOOD.replace(
            "box = [0.1, 0.1, 0.1]\n[bounds]",
            &format!("mesh = \"{file}\"\n[bounds]"),
        );
        let e = err(&text);
        assert!(e.contains(expect), "{file}: {e}");
        assert!(e.contains(file), "{file}: the message names the file: {e}");
    }
}

#[test]
fn bad_quaternions() {
    for q in [
        "[0.0, 0.0, 0.0, 0.0]",
        "[0.0, 0.0, 0.5, 0.5]",
        "[0.0, 0.0, 0.0, 2.0]",
        "[0.0, 0.0, 0.0, nan]",
    ] {
        let text = GOOD.replace(
            "position = [0.5, 0.0, 0.0]",
            &format!("position = [0.5, 0.0, 0.0]\norientation = {q}"),
        );
        let e = err(&text);
        assert!(
            e.contains("goal") && e.contains("unit quaternion"),
            "{q}: {e}"
        );
    }
    // A quaternion rounded to 7 digits is accepted and normalised.
    let text = GOOD.replace(
        "position = [0.5, 0.0, 0.0]",
        "position = [0.5, 0.0, 0.0]\norientation = [0.0, 0.0, 0.7071068, 0.7071068]",
    );
    let s = load_text(&text).unwrap();
    assert!((s.goal.rotation.coords.norm() - 1.0).abs() < 1e-6);
}

#[test]
fn start_or_goal_out_of_bounds_or_in_collision() {
    let e = err(&GOOD.replace("position = [-0.5, 0.0, 0.0]", "position = [-1.5, 0.0, 0.0]"));
    assert!(
        e.contains("start") && e.contains("outside the bounds"),
        "{e}"
    );
    let e = err(&GOOD.replace("position = [0.5, 0.0, 0.0]", "position = [0.02, 0.48, 0.0]"));
    assert!(
        e.contains("goal") && e.contains("collides") && e.contains("pillar"),
        "{e}"
    );
}

#[test]
fn bad_shapes_and_parameters() {
    let cases = [
        (
            GOOD.replace(
                "box = [0.1, 0.1, 0.1]\nposition = [0.0, 0.5",
                "box = [0.1, -0.1, 0.1]\nposition = [0.0, 0.5",
            ),
            "pillar",
        ),
        (
            GOOD.replace(
                "name = \"pillar\"\nbox = [0.1, 0.1, 0.1]",
                "name = \"pillar\"",
            ),
            "needs a shape",
        ),
        (
            GOOD.replace("name = \"t\"", "name = \"t\"\nresolution = -1.0"),
            "resolution",
        ),
        (
            GOOD.replace("max = [1.0, 1.0, 1.0]", "max = [1.0, -1.0, 1.0]"),
            "bounds",
        ),
    ];
    for (text, expect) in cases {
        let e = err(&text);
        assert!(e.contains(expect), "{expect}: {e}");
    }
}

/// Random, often broken meshes as the part and as an obstacle: each loads or
/// is refused with an error, and a loaded one answers every query.
#[test]
fn random_meshes_never_panic() {
    use hrrtc_core::rng::Rng;
    let d = dir();
    let mut rng = Rng::new(99);
    let (mut loaded, mut refused) = (0, 0);
    for case in 0..300 {
        let nv = 3 + rng.below(20);
        let mut obj = String::new();
        for _ in 0..nv {
            let c: Vec<String> = (0..3)
                .map(|_| match rng.below(200) {
                    0 => "nan".to_string(),
                    1 => "1e30".to_string(),
                    _ => format!("{}", rng.range(-0.1, 0.1)),
                })
                .collect();
            obj += &format!("v {}\n", c.join(" "));
        }
        for _ in 0..rng.below(30) {
            // Repeated and out-of-range indices on purpose.
            let i: Vec<String> = (0..3)
                .map(|_| {
                    format!(
                        "{}",
                        if rng.below(100) == 0 {
                            nv + 1
                        } else {
                            1 + rng.below(nv)
                        }
                    )
                })
                .collect();
            obj += &format!("f {}\n", i.join(" "));
        }
        let file = format!("random{case}.obj");
        std::fs::write(d.join(&file), obj).unwrap();
        let as_part = GOOD.replace(
            "box = [0.1, 0.1, 0.1]\n[bounds]",
            &format!("mesh = \"{file}\"\n[bounds]"),
        );
        let as_obstacle = GOOD.replace(
            "name = \"pillar\"\nbox = [0.1, 0.1, 0.1]",
            &format!("name = \"pillar\"\nmesh = \"{file}\""),
        );
        for text in [as_part, as_obstacle] {
            match load_text(&text) {
                Err(e) => {
                    refused += 1;
                    assert!(!e.to_string().is_empty());
                }
                Ok(s) => {
                    loaded += 1;
                    for _ in 0..50 {
                        let q = s.space.sample_uniform(&mut rng);
                        let _ = s.world.first_collision(&q);
                        let _ = s.world.contacts(&q, 0.01);
                        let _ = s.world.distance(&q, 0.05);
                    }
                }
            }
        }
    }
    assert!(
        loaded > 50 && refused > 50,
        "{loaded} loaded, {refused} refused"
    );
}

#[test]
fn bad_passages() {
    let with = |p: &str| format!("{GOOD}\n[[passages]]\n{p}\n");
    // A well-formed one loads, named by default.
    let s = load_text(&with("box = [0.1, 0.2, 0.2]\nposition = [0.0, 0.0, 0.0]")).unwrap();
    assert_eq!(s.passages.len(), 1);
    assert_eq!(s.passages[0].name, "passage 1");
    for (p, expect) in [
        (
            "box = [0.0, 0.2, 0.2]\nposition = [0.0, 0.0, 0.0]",
            "box edges must be positive",
        ),
        (
            "box = [0.1, -0.2, 0.2]\nposition = [0.0, 0.0, 0.0]",
            "box edges must be positive",
        ),
        ("box = [0.1, 0.2, 0.2]\nposition = [0.0, nan, 0.0]", "NaN"),
        (
            "box = [0.1, 0.2, 0.2]\nposition = [0.0, 0.0, 0.0]\norientation = [0.0, 0.0, 0.0, 2.0]",
            "unit quaternion",
        ),
        ("box = [0.1, 0.2, 0.2]", "position"),
    ] {
        let e = err(&with(p));
        assert!(e.contains(expect), "{p}: {e}");
    }
}

#[test]
fn a_route_pose_outside_the_bounds_is_refused_by_number() {
    let text = format!(
        "{GOOD}\n[[route]]\nposition = [-0.5, 0.0, 0.0]\n[[route]]\nposition = [40.0, 0.0, 0.0]\n"
    );
    let e = err(&text);
    assert!(
        e.contains("route pose 2") && e.contains("outside the bounds"),
        "{e}"
    );
    let inside = format!(
        "{GOOD}\n[[route]]\nposition = [-0.5, 0.0, 0.0]\n[[route]]\nposition = [0.9, 0.0, 0.0]\n"
    );
    assert_eq!(load_text(&inside).unwrap().route.len(), 2);
}

#[test]
fn a_scene_loaded_for_a_peer_reads_no_mesh_outside_its_directory_and_names_no_directory() {
    let root = dir().join("confined");
    let scenes = root.join("scenes");
    std::fs::create_dir_all(scenes.join("parts")).unwrap();
    // A file outside the scene directory that is not a mesh.
    std::fs::write(root.join("secret.obj"), "v 0 0 0\nv SECRET-TOKEN-2 1 2\n").unwrap();
    let cube = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::fs::write(scenes.join("parts/part.obj"), cube).unwrap();
    let scene = |mesh: &str| {
        GOOD.replace(
            "box = [0.1, 0.1, 0.1]\n[bounds]",
            &format!("mesh = \"{mesh}\"\n[bounds]"),
        )
    };
    std::fs::write(scenes.join("outside.toml"), scene("../secret.obj")).unwrap();
    std::fs::write(scenes.join("inside.toml"), scene("parts/part.obj")).unwrap();
    std::fs::write(scenes.join("broken.toml"), scene("parts/missing.obj")).unwrap();

    // Loaded locally, the outside mesh is read and its bad line quoted.
    let local = Scene::load(scenes.join("outside.toml"))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(local.contains("SECRET-TOKEN-2"), "{local}");
    // For a peer: refused before it is read, and no directory named.
    let absolute = root.canonicalize().unwrap().display().to_string();
    for (name, expected) in [
        ("outside.toml", "is not a file inside the scene directory"),
        ("broken.toml", "is not a file inside the scene directory"),
    ] {
        let e = Scene::load_within(&scenes.join(name), &scenes)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(expected), "{e}");
        assert!(!e.contains("SECRET") && !e.contains(&absolute), "{e}");
        assert!(e.starts_with(&format!("scene {name}:")), "{e}");
    }
    assert!(Scene::load_within(&scenes.join("inside.toml"), &scenes).is_ok());
}
