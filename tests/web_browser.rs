//! The viewer in a real browser (headless Chromium with SwiftShader, through
//! selenium: tests/browser_page.py). During `hrrtc demo --view` the page
//! draws the scene and the roadmap and its HUD follows the daemon; keys
//! pressed in the page move the part and the planner draws from them.
//!
//! Needs Debian's chromium, chromium-driver and libjs-three (`.ci/run`
//! installs them).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// One browser at a time: two software renderers and a planner on a
/// two-core machine starve each other.
static ONE_BROWSER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn need_browser() {
    for file in [
        "/usr/bin/chromium",
        "/usr/bin/chromedriver",
        "/usr/share/javascript/three/build/three.module.js",
    ] {
        assert!(
            Path::new(file).exists(),
            "{file} is missing: apt install chromium chromium-driver libjs-three (as .ci/run does)"
        );
    }
}

/// Runs tests/browser_page.py and reads its findings.
fn page(args: &[&str]) -> serde_json::Value {
    let out = Command::new(hrrtc_link::pyenv::python())
        .arg(root().join("tests/browser_page.py"))
        .args(args)
        // The client package, from the source tree.
        .env("PYTHONPATH", root().join("clients/python"))
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "browser_page.py {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn no_errors(found: &serde_json::Value) {
    assert_eq!(
        found["errors"].as_array().map(Vec::len),
        Some(0),
        "console errors: {}",
        found["errors"]
    );
}

/// The demo process, killed however the test ends.
struct Demo(std::process::Child);

impl Drop for Demo {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn the_demo_view_draws_the_scene_and_the_roadmap_and_follows_the_daemon() {
    need_browser();
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let scratch = root().join("target/web-browser-test");
    std::fs::create_dir_all(&scratch).unwrap();
    let mut demo = Command::new(env!("CARGO_BIN_EXE_hrrtc"))
        .current_dir(root())
        .args(["demo", "--view", "127.0.0.1:0", "--hold", "300", "--output"])
        .arg(scratch.join("path.json"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hrrtc demo starts");
    let stderr = demo.stderr.take().unwrap();
    let demo = Demo(demo);
    let (lines, got) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = lines.send(line);
        }
    });
    let (mut url, mut control) = (None, None);
    while url.is_none() || control.is_none() {
        let line = got
            .recv_timeout(Duration::from_secs(60))
            .expect("the demo prints its view and endpoints");
        if let Some(u) = line.strip_prefix("view: ") {
            url = Some(u.to_string());
        }
        if let Some(rest) = line.strip_prefix("daemon on ") {
            let c = rest.split(", ").nth(2).unwrap();
            control = Some(c.trim_end_matches(" (control)").to_string());
        }
    }
    let shot = std::env::var("HRRTC_SCREENSHOT").unwrap_or_default();
    let found = page(&["watch", &url.unwrap(), &control.unwrap(), &shot]);
    drop(demo);

    no_errors(&found);
    // Every obstacle of the demo's scene shows.
    let scene = hrrtc_core::scene::Scene::load(root().join("scenes/crossing_planes.toml")).unwrap();
    assert_eq!(found["obstacles"], scene.world.obstacles.len(), "{found}");
    for fill in found["obstacle_fill"].as_array().unwrap() {
        assert!(fill.as_f64().unwrap() > 0.5, "{found}");
    }
    assert!(found["corner_fill"].as_f64().unwrap() < 0.05, "{found}");
    // The HUD never shows fewer nodes than the daemon had before the look,
    // nor more than it had after.
    let samples = found["hud_samples"].as_array().unwrap();
    assert!(samples.len() >= 3, "{found}");
    for s in samples {
        let [before, shown, after] = [0, 1, 2].map(|i| s[i].as_u64().unwrap());
        assert!(before <= shown && shown <= after, "{s}");
    }
    assert_eq!(found["hud_final"], found["final_nodes"]);
    assert_eq!(found["hud_state"], "solved");
    // The page lost deltas (their `seq` shows it), noticed, and caught up:
    // one line per edge of the daemon's roadmap, as in a page opened after
    // the solve.
    assert!(found["lost"].as_u64().unwrap() > 10, "{found}");
    let deltas = &found["deltas"];
    let span = deltas["last"].as_u64().unwrap() + 1 - deltas["first"].as_u64().unwrap();
    assert!(deltas["received"].as_u64().unwrap() < span, "{found}");
    assert_eq!(found["edges_drawn"], found["final_edges"], "{found}");
    assert_eq!(found["late_edges_drawn"], found["final_edges"], "{found}");
    assert!(found["roadmap_pixels"].as_f64().unwrap() > 0.01, "{found}");
}

#[test]
fn keys_pressed_in_the_page_move_the_part_and_the_planner_draws_from_them() {
    need_browser();
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    hrrtc_link::logging::init_for_tests();
    // A scene the planner does not solve alone in the test's time.
    let daemon = hrrtcd::Daemon::start(hrrtcd::DaemonConfig {
        endpoints: hrrtcd::Endpoints::loopback_any_port(),
        scene: Some(root().join("scenes/narrow_tunnels.toml")),
        start: true,
        params: hrrtcd::PlannerParams {
            alpha: hrrtc_core::contact::Alpha::new(0.5).unwrap(),
            ..Default::default()
        },
        web: Some(hrrtcd::web::WebConfig {
            listen: "127.0.0.1:0".parse().unwrap(),
            three: hrrtcd::web::DEFAULT_THREE.into(),
        }),
        ..Default::default()
    })
    .expect("daemon starts");
    let url = format!("http://{}/", daemon.web_address().unwrap());
    let found = page(&["drive", &url, &daemon.endpoints().control]);
    daemon.stop();

    no_errors(&found);
    // Two seconds of `d` at 10 cm/s moves the device about 20 cm along x.
    // The page moves it for as long as it saw the key held; on a busy
    // machine the key's events reach the page late, by up to seconds, so
    // the distance is checked loosely: along +x, and not the whole scene.
    let moved = found["moved"].as_f64().unwrap();
    assert!((0.05..0.8).contains(&moved), "{found}");
    // The daemon heard the page, answered with feedback at the new pose,
    // and drew the operator's configurations.
    assert!(
        found["feedback_x"].as_f64().unwrap() > found["start_x"].as_f64().unwrap() + 0.05,
        "{found}"
    );
    assert!(
        found["web_device_states"].as_u64().unwrap() > 100,
        "{found}"
    );
    assert!(found["device_states"].as_u64().unwrap() > 100, "{found}");
    // Near the tunnels' walls the part is in contact, and the planner
    // draws contact configurations about the device's pose; in free space
    // it takes the pose itself. Without the page it drew neither.
    let drawn =
        found["operator_drawn"].as_u64().unwrap() + found["contact_drawn"].as_u64().unwrap();
    assert!(drawn > 10, "{found}");
    assert!(
        ["operator", "contact"].contains(&found["mode"].as_str().unwrap()),
        "{found}"
    );
    assert_eq!(found["link"], "up");
    assert_eq!(found["hud_driving"], "yes");
}
