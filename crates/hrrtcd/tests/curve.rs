//! The daemon with CURVE keys: a Python front end on libzmq's own CURVE
//! (pyzmq) plans a whole session; peers without an allowed key, and NULL
//! peers, are refused and counted; with a device key, only that key may be
//! the device.

mod common;

use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::time::Duration;

use common::wait_until;
use hrrtc_link::guard::curve::KeyPair;
use hrrtc_link::guard::{z85, CurveClient, Security};
use hrrtc_link::{keys, ControlClient, DevicePublisher, LinkError, SocketOptions};
use hrrtcd::config::DaemonCurve;

const LONG: Duration = Duration::from_secs(20);

struct Keys {
    daemon: KeyPair,
    front_end: KeyPair,
    arm: KeyPair,
    stranger: KeyPair,
    dir: std::path::PathBuf,
}

/// Key files as `hrrtc keygen` writes them, and the allow-list of the front
/// end and the arm (`cat *.pub`).
fn keys(test: &str) -> Keys {
    let dir = common::scratch(test);
    for f in std::fs::read_dir(&dir).unwrap().flatten() {
        let _ = std::fs::remove_file(f.path());
    }
    let k = |n: &str| keys::write_pair(&dir.join(n)).unwrap();
    let (daemon, front_end, arm, stranger) = (k("daemon"), k("front_end"), k("arm"), k("stranger"));
    let list = ["front_end.pub", "arm.pub"]
        .iter()
        .map(|f| std::fs::read_to_string(dir.join(f)).unwrap())
        .collect::<String>();
    std::fs::write(dir.join("clients"), list).unwrap();
    Keys {
        daemon,
        front_end,
        arm,
        stranger,
        dir,
    }
}

fn curve(k: &Keys, device: Option<&Path>) -> DaemonCurve {
    DaemonCurve::load(
        &k.dir.join("daemon.key"),
        &k.dir.join("clients"),
        device.and_then(Path::to_str),
    )
    .unwrap()
}

fn client(keys: &KeyPair, server: &KeyPair) -> Security {
    Security::Client(Arc::new(CurveClient {
        keys: keys.clone(),
        server: server.public,
    }))
}

fn text(k: &[u8; 32]) -> String {
    z85::encode(k).unwrap()
}

#[test]
fn a_python_front_end_plans_over_curve() {
    let k = keys("curve-python");
    let mut config = common::config(None, false);
    config.scene_dir = Some(common::workspace().join("scenes"));
    config.curve = Some(curve(&k, None));
    common::logs();
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let e = daemon.endpoints().clone();
    let out = Command::new(common::python())
        .arg(common::workspace().join("crates/hrrtcd/tests/python/client.py"))
        .args([&e.device, &e.publish, &e.control])
        .arg("wall_hole")
        .env("HRRTC_SERVER_KEY", text(&k.daemon.public))
        .env("HRRTC_CLIENT_SECRET", text(&k.front_end.secret_bytes()))
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "the Python client failed over CURVE:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(daemon.wait_stop(LONG));
    let summary = daemon.join().unwrap();
    assert!(summary.status.solved);
    assert!(summary.feedback_sent > 0);
    assert_eq!(summary.status.connections.authentication, 0);
}

#[test]
fn peers_without_an_allowed_key_are_refused_and_counted() {
    let k = keys("curve-refused");
    let mut config = common::config(Some("wall_hole"), false);
    config.curve = Some(curve(&k, None));
    common::logs();
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let short = Duration::from_millis(500);
    let no_reply = |security: Security| {
        let mut c = ControlClient::connect_with(&ctx, &e.control, short, security).unwrap();
        matches!(c.hello("intruder"), Err(LinkError::NoReply { .. }))
    };
    assert!(no_reply(Security::Null), "a NULL client was answered");
    assert!(
        no_reply(client(&k.stranger, &k.daemon)),
        "a key not on the list was answered"
    );
    assert!(
        no_reply(client(&k.front_end, &k.stranger)),
        "a client expecting another server key was answered"
    );
    let mut allowed =
        ControlClient::connect_with(&ctx, &e.control, LONG, client(&k.front_end, &k.daemon))
            .unwrap();
    let info = allowed.hello("allowed").unwrap();
    assert_eq!(info.scene.as_deref(), Some("wall_hole"));
    let c = daemon.status().connections;
    assert!(c.greeting >= 1 && c.authentication >= 2, "{c:?}");
    drop(allowed);
    daemon.join().unwrap();
}

#[test]
fn with_a_device_key_only_that_key_is_the_device() {
    let k = keys("curve-device");
    let mut config = common::config(Some("wall_hole"), true);
    config.curve = Some(curve(&k, Some(&k.dir.join("arm.pub"))));
    common::logs();
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    // The front end's key is allowed on the other sockets, not as the device.
    let options = |keys: &KeyPair| SocketOptions {
        immediate: true,
        security: client(keys, &k.daemon),
        ..SocketOptions::client()
    };
    let publish = |p: &mut DevicePublisher, n: u64| {
        for i in 0..n {
            let pose = hrrtc_proto::Pose::new([-0.35, -0.25, -0.2], [0.0, 0.0, 0.0, 1.0]);
            p.send_resting(i as f64 * 0.004, pose).unwrap();
            std::thread::sleep(Duration::from_millis(4));
        }
    };
    let mut front_end =
        DevicePublisher::connect_with(&ctx, &e.device, &options(&k.front_end)).unwrap();
    let before = daemon.status().connections.authentication;
    assert!(wait_until(LONG, || {
        publish(&mut front_end, 5);
        daemon.status().connections.authentication > before
    }));
    assert_eq!(
        daemon.status().device_states,
        0,
        "the front end was taken as the device"
    );
    let mut arm = DevicePublisher::connect_with(&ctx, &e.device, &options(&k.arm)).unwrap();
    assert!(wait_until(LONG, || {
        publish(&mut arm, 5);
        daemon.status().device_states > 0
    }));
    daemon.join().unwrap();
}

#[test]
fn a_flood_of_keyless_stalled_handshakes_keeps_neither_the_device_nor_a_client_out() {
    // Under CURVE a peer without a key can open connections but never
    // finish a handshake. They wait in the guard's handshake pool and hold
    // no connection slot, so the keyed device (the socket's one slot) gets
    // in while the flood goes on, and the control socket still answers.
    let k = keys("curve-flood");
    let mut config = common::config(Some("wall_hole"), false);
    config.curve = Some(curve(&k, None));
    common::logs();
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let e = daemon.endpoints().clone();
    let port = |ep: &str| ep.rsplit(':').next().unwrap().parse::<u16>().unwrap();
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flood = {
        let (stop, device) = (stop.clone(), port(&e.device));
        std::thread::spawn(move || {
            // Half a greeting, then silence; 400 held open, the oldest
            // replaced by a new one as fast as the loopback takes them.
            let mut held = std::collections::VecDeque::new();
            let mut opened = 0u64;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                if let Ok(mut s) = std::net::TcpStream::connect(("127.0.0.1", device)) {
                    use std::io::Write;
                    let _ = s.write_all(&[0xff, 0, 0, 0, 0, 0, 0, 0]);
                    held.push_back(s);
                    opened += 1;
                }
                if held.len() > 400 {
                    held.pop_front();
                }
            }
            opened
        })
    };
    // Let the flood fill the pool first.
    assert!(wait_until(LONG, || daemon.status().connections.evicted > 200));
    let ctx = zmq::Context::new();
    let options = SocketOptions {
        immediate: true,
        security: client(&k.arm, &k.daemon),
        ..SocketOptions::client()
    };
    let pose = hrrtc_proto::Pose::new([-0.35, -0.25, -0.2], [0.0, 0.0, 0.0, 1.0]);
    let mut waits = Vec::new();
    let mut answers = Vec::new();
    let mut control =
        ControlClient::connect_with(&ctx, &e.control, LONG, client(&k.front_end, &k.daemon))
            .unwrap();
    for trial in 0..20 {
        let before = daemon.status().device_states;
        let started = std::time::Instant::now();
        let mut arm = DevicePublisher::connect_with(&ctx, &e.device, &options).unwrap();
        let mut t = 0.0;
        let counted = wait_until(LONG, || {
            t += 0.004;
            let _ = arm.send_resting(t, pose);
            std::thread::sleep(Duration::from_millis(2));
            daemon.status().device_states > before
        });
        assert!(counted, "trial {trial}: the device never got in");
        waits.push(started.elapsed());
        drop(arm);
        // The next trial's device is a new one: this one gone quiet first.
        assert!(wait_until(LONG, || daemon.status().link == hrrtc_proto::Link::Stale));
        let asked = std::time::Instant::now();
        control.hello("during the flood").unwrap();
        answers.push(asked.elapsed());
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let opened = flood.join().unwrap();
    let slowest = waits.iter().max().unwrap();
    let slowest_answer = answers.iter().max().unwrap();
    eprintln!(
        "flood: {opened} connections; the device's states counted after at most {slowest:?}; \
         the control socket answered within {slowest_answer:?}"
    );
    assert!(*slowest <= Duration::from_secs(1), "{waits:?}");
    assert!(*slowest_answer <= Duration::from_secs(1), "{answers:?}");
    daemon.join().unwrap();
}
