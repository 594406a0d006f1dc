//! A Python front end (pyzmq and msgpack: an independent libzmq peer, written
//! from PROTOCOL.md) drives the daemon through a whole session on wall_hole;
//! and Python's msgpack reads every golden fixture as its JSON twin.

mod common;

use std::process::Command;

#[test]
fn a_python_client_plans_wall_hole_through_the_protocol() {
    let python = common::python();
    let mut config = common::config(None, false);
    config.scene_dir = Some(common::workspace().join("scenes"));
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let e = daemon.endpoints().clone();
    let script = common::workspace().join("crates/hrrtcd/tests/python/client.py");
    let out = Command::new(&python)
        .arg(&script)
        .args([&e.device, &e.publish, &e.control])
        // A scene name, in the daemon's scene directory.
        .arg("wall_hole")
        .output()
        .expect("python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the Python client failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value =
        serde_json::from_str(stdout.lines().last().unwrap_or("")).expect("a JSON line");
    eprintln!("the Python client saw {seen}");
    assert!(seen["waypoints"].as_u64().unwrap() >= 2, "{seen}");
    assert!(seen["feedback"].as_u64().unwrap() > 0, "{seen}");
    assert!(seen["guiding_force"].as_f64().unwrap() > 0.0, "{seen}");
    // The client's shutdown stopped the daemon.
    assert!(daemon.wait_stop(std::time::Duration::from_secs(10)));
    let summary = daemon.join().unwrap();
    assert!(summary.status.solved);
    assert_eq!(summary.status.nodes, seen["nodes"].as_u64().unwrap());
}

#[test]
fn a_generic_msgpack_reader_reads_every_fixture_as_its_twin() {
    let out = Command::new(common::python())
        .arg(common::workspace().join("proto/check_fixtures.py"))
        .output()
        .expect("python runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "proto/check_fixtures.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fixtures = std::fs::read_dir(common::workspace().join("proto/fixtures"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "msgpack"))
        })
        .count();
    assert!(
        stdout.contains(&format!("{fixtures} passed, 0 failed")),
        "{stdout}"
    );
    assert_eq!(
        hrrtc_proto::PROTOCOL_VERSION,
        2,
        "proto/check_fixtures.py checks version 2: update its VERSION"
    );
}
