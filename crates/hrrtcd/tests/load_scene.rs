//! `load_scene` reads scenes from the daemon's scene directory only: a peer
//! on the control socket can neither read the host's files, nor learn
//! their content from the error, nor escape through `..` or a symlink.

mod common;

use common::Control;
use hrrtc_proto::{Command, ErrorCode};

#[test]
fn load_scene_takes_names_in_the_scene_directory_and_nothing_else() {
    common::logs();
    // The scene directory: a copy of two shipped scenes, and a symlink that
    // points out of it.
    let dir = common::scratch("load-scene");
    let scenes = common::workspace().join("scenes");
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    for f in ["wall_hole.toml", "free.toml", "parts/cube.obj"] {
        std::fs::copy(scenes.join(f), dir.join(f)).unwrap();
    }
    let secret = common::scratch("load-scene-outside").join("secret.toml");
    std::fs::write(&secret, "SECRET-4711 = [\n").unwrap();
    std::os::unix::fs::symlink(&secret, dir.join("escape.toml")).unwrap();
    // A scene in the directory whose mesh is a file outside it.
    let secret_mesh = secret.with_file_name("secret.obj");
    std::fs::write(&secret_mesh, "v 0 0 0\nv SECRET-4712 1 2\n").unwrap();
    let wall = std::fs::read_to_string(dir.join("wall_hole.toml")).unwrap();
    let borrowed = wall.replace("parts/cube.obj", secret_mesh.to_str().unwrap());
    assert_ne!(wall, borrowed, "wall_hole's part is parts/cube.obj");
    std::fs::write(dir.join("borrowed.toml"), borrowed).unwrap();

    let mut config = common::config(None, false);
    config.scene_dir = Some(dir.clone());
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &daemon.endpoints().control);
    let load = |control: &mut Control, path: &str| {
        control.request(Command::LoadScene {
            path: path.to_string(),
        })
    };

    for name in ["wall_hole", "free.toml", "./wall_hole.toml"] {
        assert!(load(&mut control, name).outcome.is_ok(), "{name}");
    }
    assert_eq!(control.status().scene.as_deref(), Some("wall_hole"));
    let outside = secret.to_str().unwrap().to_string();
    for name in [
        outside.as_str(),
        "../load-scene-outside-x/secret.toml",
        "parts/../../secret",
        "escape.toml",
        "/etc/passwd",
        "borrowed",
    ] {
        let reply = load(&mut control, name);
        let e = reply.outcome.expect_err(name);
        assert_eq!(e.code, ErrorCode::SceneError, "{name}: {}", e.message);
        assert!(!e.message.contains("SECRET"), "{name}: {}", e.message);
        // No directory of the daemon's host is named.
        for d in [&dir, &secret_mesh.parent().unwrap().to_path_buf()] {
            let d = d.canonicalize().unwrap();
            assert!(
                !e.message.contains(d.to_str().unwrap()),
                "{name}: {}",
                e.message
            );
        }
    }
    assert!(load(&mut control, "borrowed")
        .outcome
        .unwrap_err()
        .message
        .contains("not a file inside the scene directory"));
    assert!(load(&mut control, "escape.toml")
        .outcome
        .unwrap_err()
        .message
        .contains("scene directory"));
    daemon.stop();
}
