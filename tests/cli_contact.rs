//! `hrrtc contact-samples` and `hrrtc figures` as a user runs them.

mod common;

use common::hrrtc;

/// The cube of wall_hole resting on the wall's start side (x = −0.025),
/// pushed into it and sliding along +y.
const ON_WALL: [&str; 14] = [
    "contact-samples",
    "--scene",
    "scenes/wall_hole.toml",
    "--pose",
    "-0.0755,-0.2,-0.2,0,0,0,1",
    "--force",
    "5,1,0",
    "--motion",
    "0,0.002,0",
    "-n",
    "300",
    "--seed",
    "3",
    "--json",
];

#[test]
fn contact_samples_reports_the_contact_the_ellipse_and_settled_configurations() {
    let out = hrrtc(&ON_WALL);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n: Vec<f64> = serde_json::from_value(v["normal"].clone()).unwrap();
    assert!(
        (n[0] + 1.0).abs() < 1e-4,
        "the wall's face looks towards −x: {n:?}"
    );
    let e = &v["ellipse"];
    assert!(e["semi_major"].as_f64().unwrap() >= e["semi_minor"].as_f64().unwrap());
    // Motion along +y: the major axis lies along y (θ measured from t_c).
    let axis: Vec<f64> = serde_json::from_value(e["major_axis"].clone()).unwrap();
    assert!(axis[1].abs() > 0.99, "{axis:?}");
    let band: Vec<f64> = serde_json::from_value(v["contact_band"].clone()).unwrap();
    let accepted = v["accepted"].as_array().unwrap();
    assert!(accepted.len() > 100, "{} accepted", accepted.len());
    assert_eq!(accepted.len() as u64 + v["rejected"].as_u64().unwrap(), 300);
    for a in accepted {
        let d = a["distance_to_surface"].as_f64().unwrap();
        assert!(
            d >= band[0] - 1e-4 && d <= band[1] + 1e-4,
            "{d} outside {band:?}"
        );
    }
    // Same seed, same samples.
    assert_eq!(hrrtc(&ON_WALL).stdout, out.stdout);
}

#[test]
fn contact_samples_refuses_a_pose_in_the_air_and_bad_numbers() {
    let mut args = ON_WALL;
    args[4] = "-0.3,-0.2,-0.2,0,0,0,1";
    let out = hrrtc(&args);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("touches nothing"));
    args[4] = "-0.0755,-0.2,-0.2,0,0,0,2";
    let out = hrrtc(&args);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unit quaternion"));
    args[4] = "-0.0755,-0.2,nan,0,0,0,1";
    assert_eq!(hrrtc(&args).status.code(), Some(1));
}

#[test]
fn figures_draws_every_figure_from_the_shooter() {
    let dir = std::env::temp_dir().join(format!("hrrtc-figures-{}", std::process::id()));
    let out = hrrtc(&["figures", "--out", dir.to_str().unwrap(), "-n", "200"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 8);
    for f in files {
        let svg = std::fs::read_to_string(&f).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        if !name.starts_with("multi_surface") {
            assert!(
                svg.matches("<circle").count() >= 200,
                "{}: every draw is plotted",
                f.display()
            );
            continue;
        }
        // The multi-surface figures plot the accepted samples of both
        // shooters, and say how many: multi-surface accepts more.
        let accepted: Vec<usize> = svg
            .split(" of 200 accepted")
            .filter_map(|before| before.rsplit(' ').next()?.parse().ok())
            .collect();
        assert_eq!(accepted.len(), 2, "{name}: {accepted:?}");
        assert!(accepted[1] > accepted[0], "{name}: {accepted:?}");
        assert!(svg.matches("<circle").count() >= accepted[1], "{name}");
    }
}

/// wall_hole's wall as one tilted slab, once a box and once the same box as
/// an OBJ mesh, in a scene written to a temporary directory.
fn slab_scene(dir: &std::path::Path, as_mesh: bool) -> std::path::PathBuf {
    let (x, y, z) = (0.4, 0.3, 0.05);
    let mut obj = String::new();
    for i in 0..8 {
        let s = |bit: usize, h: f64| if i & bit == 0 { -h } else { h };
        obj += &format!("v {} {} {}\n", s(1, x), s(2, y), s(4, z));
    }
    for f in [
        [1, 3, 4],
        [1, 4, 2],
        [5, 6, 8],
        [5, 8, 7],
        [1, 2, 6],
        [1, 6, 5],
        [3, 7, 8],
        [3, 8, 4],
        [1, 5, 7],
        [1, 7, 3],
        [2, 4, 8],
        [2, 8, 6],
    ] {
        obj += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    std::fs::write(dir.join("slab.obj"), obj).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(root.join("scenes/parts/cube.obj"), dir.join("cube.obj")).unwrap();
    let shape = if as_mesh {
        "mesh = \"slab.obj\""
    } else {
        "box = [0.8, 0.6, 0.1]"
    };
    // 30° about x: the top face's normal is (0, -0.5, 0.866).
    let text = format!(
        "resolution = 0.004\n[part]\nmesh = \"cube.obj\"\n[bounds]\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\n\
         [start]\nposition = [-0.8, -0.8, -0.8]\n[goal]\nposition = [0.8, 0.8, 0.8]\n\
         [[obstacles]]\nname = \"slab\"\n{shape}\norientation = [0.258819, 0, 0, 0.9659258]\n"
    );
    let file = dir.join(if as_mesh { "mesh.toml" } else { "box.toml" });
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn contact_samples_on_a_mesh_face_match_the_same_box() {
    let dir = std::env::temp_dir().join(format!("hrrtc-cli-slab-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The cube resting 0.5 mm above the top face, aligned with the slab.
    let (n, half) = ([0.0, -0.5, 0.8660254], 0.05 + 0.05 + 0.0005);
    let pose = format!(
        "{},{},{},0.258819,0,0,0.9659258",
        0.05,
        n[1] * half,
        n[2] * half
    );
    let mut accepted = Vec::new();
    for as_mesh in [false, true] {
        let file = slab_scene(&dir, as_mesh);
        let out = hrrtc(&[
            "contact-samples",
            "--scene",
            file.to_str().unwrap(),
            "--pose",
            &pose,
            "--force",
            "2,2.5,-4.3",
            "--motion",
            "0.002,0,0",
            "-n",
            "1000",
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let normal: Vec<f64> = serde_json::from_value(v["normal"].clone()).unwrap();
        let dot: f64 = normal.iter().zip(n).map(|(a, b)| a * b).sum();
        assert!(dot > 0.99999, "mesh={as_mesh}: normal {normal:?}");
        let band: Vec<f64> = serde_json::from_value(v["contact_band"].clone()).unwrap();
        let list = v["accepted"].as_array().unwrap();
        for a in list {
            let d = a["distance_to_surface"].as_f64().unwrap();
            assert!(
                d >= band[0] - 1e-4 && d <= band[1] + 1e-4,
                "mesh={as_mesh}: {d} outside {band:?}"
            );
        }
        accepted.push(list.len() as f64);
    }
    assert!(accepted[0] > 200.0, "{accepted:?}");
    assert!(
        (accepted[1] / accepted[0] - 1.0).abs() < 0.1,
        "box, mesh: {accepted:?}"
    );
}
