//! The Python client printed in proto/PROTOCOL.md section 13, taken from the
//! document as it is and run against the daemon, without and with CURVE:
//! a front end written from the document alone connects.

mod common;

use std::process::Command;

/// The first ```python block after the section's heading.
fn example() -> String {
    let doc = std::fs::read_to_string(common::workspace().join("proto/PROTOCOL.md")).unwrap();
    let section = doc
        .split("## 13. A Python client")
        .nth(1)
        .expect("section 13");
    let code = section.split("```python\n").nth(1).expect("a python block");
    code.split("\n```").next().unwrap().to_string()
}

/// A daemon on three consecutive free ports, as the example expects.
fn daemon(curve: Option<hrrtcd::config::DaemonCurve>) -> (hrrtcd::DaemonHandle, u16) {
    for attempt in 0..50u16 {
        let base = 20_000 + (std::process::id() as u16 % 20_000) + attempt * 7;
        let ep = |i: u16| format!("tcp://127.0.0.1:{}", base + i);
        let mut config = common::config(None, false);
        config.endpoints = hrrtcd::Endpoints {
            device: ep(0),
            publish: ep(1),
            control: ep(2),
        };
        config.scene_dir = Some(common::workspace().join("scenes"));
        config.curve = curve.clone();
        if let Ok(d) = hrrtcd::Daemon::start(config) {
            return (d, base);
        }
    }
    panic!("no three free ports");
}

fn run(base: u16, keys: Option<(&str, &str)>) -> std::process::Output {
    let mut cmd = Command::new(common::python());
    cmd.arg("-c")
        .arg(example())
        .env("HRRTC_PORT_BASE", base.to_string());
    if let Some((server, secret)) = keys {
        cmd.env("HRRTC_SERVER_KEY", server)
            .env("HRRTC_CLIENT_SECRET", secret);
    }
    cmd.output().expect("python runs")
}

fn check(out: &std::process::Output, daemon: hrrtcd::DaemonHandle) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the document's example failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // It printed status lines and the final sources.
    assert!(stdout.contains("link=up"), "{stdout}");
    assert!(stdout.contains("'operator'"), "{stdout}");
    let s = daemon.status();
    assert!(s.device_states > 100, "{} device states", s.device_states);
    daemon.join().unwrap();
}

#[test]
fn the_documents_python_client_runs_as_printed() {
    let (d, base) = daemon(None);
    let out = run(base, None);
    check(&out, d);
}

#[test]
fn the_documents_python_client_runs_over_curve() {
    let (daemon_keys, me) = (
        hrrtc_link::guard::curve::KeyPair::generate(),
        hrrtc_link::guard::curve::KeyPair::generate(),
    );
    let z = |k: &[u8; 32]| hrrtc_link::guard::z85::encode(k).unwrap();
    let (d, base) = daemon(Some(hrrtcd::config::DaemonCurve {
        keys: daemon_keys.clone(),
        clients: [me.public].into_iter().collect(),
        device: None,
    }));
    let out = run(
        base,
        Some((&z(&daemon_keys.public), &z(&me.secret_bytes()))),
    );
    check(&out, d);
}
