//! Hostile bytes on every socket while a device streams valid states: the
//! daemon keeps planning, keeps answering, counts what it refused, and never
//! dies (an abort would take this test process with it).

mod common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use common::{wait_until, Control};
use hrrtc_proto::{encode, Command, Dropped, ErrorCode, Response, Status};

const LONG: Duration = Duration::from_secs(20);

/// Streams valid states at about 250 Hz from a libzmq PUB with ZMTP
/// heartbeats every 100 ms, until told to stop; returns how many it sent.
fn streamer(
    ctx: zmq::Context,
    endpoint: String,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut d = common::Device::new(&ctx, &endpoint);
        d.publisher.socket().set_heartbeat_ivl(100).unwrap();
        d.publisher.socket().set_heartbeat_timeout(300).unwrap();
        while !stop.load(Ordering::Acquire) {
            let a = d.seq as f64 * 0.01;
            d.send([-0.35 + 0.02 * a.cos(), -0.25 + 0.02 * a.sin(), -0.2]);
            std::thread::sleep(Duration::from_millis(4));
        }
        d.seq
    })
}

/// Sends `frames` from `pub_socket` until `counter` of the daemon's dropped
/// counters passes `before` (the PUB connection may still be joining).
fn refused(
    control: &mut Control,
    socket: &zmq::Socket,
    frames: &[&[u8]],
    counter: fn(&Dropped) -> u64,
    what: &str,
) {
    let before = counter(&control.status().dropped);
    let rose = wait_until(LONG, || {
        socket.send_multipart(frames, 0).unwrap();
        counter(&control.status().dropped) > before
    });
    assert!(rose, "{what}: not counted");
}

/// A device state whose `t` (192.852 in the fixture) is replaced by NaN.
fn nan_state() -> Vec<u8> {
    let mut bytes =
        std::fs::read(common::workspace().join("proto/fixtures/device_state.msgpack")).unwrap();
    let t = [&[0xcb][..], &192.852f64.to_be_bytes()].concat();
    let at = bytes
        .windows(9)
        .position(|w| w == t)
        .expect("t in the fixture");
    bytes[at + 1..at + 9].copy_from_slice(&f64::NAN.to_be_bytes());
    bytes
}

fn rmp(v: serde_json::Value) -> Vec<u8> {
    rmp_serde::to_vec_named(&v).unwrap()
}

fn iterations_rise(control: &mut Control) -> bool {
    let before = control.status().iterations;
    wait_until(LONG, || control.status().iterations > before)
}

#[test]
fn garbage_on_every_socket_is_counted_and_planning_goes_on() {
    // Hostile devices (a publisher, raw peers) beside the streaming one.
    common::logs();
    let daemon = hrrtcd::Daemon::start(hrrtcd::config::DaemonConfig {
        max_devices: 8,
        ..common::config(Some("narrow_tunnels"), true)
    })
    .expect("daemon starts");
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let stop = Arc::new(AtomicBool::new(false));
    let stream = streamer(ctx.clone(), e.device.clone(), stop.clone());
    assert!(wait_until(LONG, || control.status().device_states > 0));

    // Stream frames that are not valid device states.
    let bad = ctx.socket(zmq::PUB).unwrap();
    bad.set_linger(0).unwrap();
    bad.connect(&e.device).unwrap();
    let good = encode(&common::device_state(0, [0.0, 0.0, 0.0])).unwrap();
    let noise = common::noise(1, 300);
    refused(
        &mut control,
        &bad,
        &[b"device", &noise],
        |d| d.undecodable,
        "random bytes",
    );
    refused(
        &mut control,
        &bad,
        &[b"device", &good[..good.len() / 2]],
        |d| d.undecodable,
        "truncated",
    );
    let wrong_types = rmp(
        serde_json::json!({"v": hrrtc_proto::PROTOCOL_VERSION, "frame_id": 7, "seq": "x", "t": [1]}),
    );
    refused(
        &mut control,
        &bad,
        &[b"device", &wrong_types],
        |d| d.undecodable,
        "wrong types",
    );
    refused(
        &mut control,
        &bad,
        &[b"device", &good, &good],
        |d| d.undecodable,
        "three frames",
    );
    refused(
        &mut control,
        &bad,
        &[b"devices", &good],
        |d| d.unknown_topic,
        "unknown topic",
    );
    let v3 = rmp(serde_json::json!({"v": 3, "seq": 1}));
    refused(
        &mut control,
        &bad,
        &[b"device", &v3],
        |d| d.bad_version,
        "version 3",
    );
    refused(
        &mut control,
        &bad,
        &[b"device", &nan_state()],
        |d| d.invalid,
        "NaN",
    );
    let far = encode(&common::device_state(0, [900.0, 0.0, 0.0])).unwrap();
    refused(
        &mut control,
        &bad,
        &[b"device", &far],
        |d| d.invalid,
        "far outside the scene",
    );
    let big = vec![0x80u8; 100_000];
    refused(
        &mut control,
        &bad,
        &[b"device", &big],
        |d| d.oversized,
        "100 kB frame",
    );
    // Over the transport limit: libzmq closes the connection unread.
    let huge = vec![0u8; 2 * hrrtcd::config::DEFAULT_MAX_TRANSPORT_FRAME];
    bad.send_multipart([&b"device"[..], &huge], 0).unwrap();

    // Control: every malformed request gets a structured error.
    for (frames, code) in [
        (vec![noise.clone()], ErrorCode::BadRequest),
        (
            vec![encode(&hrrtc_proto::Request {
                id: 1,
                command: Command::Start,
            })
            .unwrap()[..5]
                .to_vec()],
            ErrorCode::BadRequest,
        ),
        (
            vec![rmp(
                serde_json::json!({"v": hrrtc_proto::PROTOCOL_VERSION, "id": "x", "cmd": 5}),
            )],
            ErrorCode::BadRequest,
        ),
        (
            vec![rmp(
                serde_json::json!({"v": hrrtc_proto::PROTOCOL_VERSION, "id": 3, "cmd": "fly"}),
            )],
            ErrorCode::UnknownCommand,
        ),
        (
            vec![rmp(
                serde_json::json!({"v": hrrtc_proto::PROTOCOL_VERSION, "id": 3, "cmd": "set_params", "alpha": 7.0}),
            )],
            ErrorCode::InvalidParam,
        ),
        (
            vec![rmp(serde_json::json!({"v": 3, "id": 3, "cmd": "start"}))],
            ErrorCode::BadVersion,
        ),
        (vec![vec![0x80u8; 100_000]], ErrorCode::BadRequest),
        (vec![good.clone(), good.clone()], ErrorCode::BadRequest),
    ] {
        let refs: Vec<&[u8]> = frames.iter().map(|f| &f[..]).collect();
        let reply = control.raw(&refs).expect("an answer to garbage");
        let err = reply.outcome.expect_err("an error reply");
        assert_eq!(err.code, code, "{}", err.message);
    }

    // DEALER clients: with the empty delimiter (as REQ sends) the reply
    // comes back behind it; without one, in the client's own framing.
    let dealer = ctx.socket(zmq::DEALER).unwrap();
    dealer.set_linger(0).unwrap();
    dealer.set_rcvtimeo(5000).unwrap();
    dealer.connect(&e.control).unwrap();
    let hello = encode(&hrrtc_proto::Request {
        id: 9,
        command: Command::Hello {
            client: "dealer".into(),
        },
    })
    .unwrap();
    dealer.send_multipart([&b""[..], &hello], 0).unwrap();
    let reply = dealer
        .recv_multipart(0)
        .expect("a reply behind the delimiter");
    assert_eq!(reply.len(), 2);
    assert!(reply[0].is_empty());
    let r: hrrtc_proto::Reply = hrrtc_proto::decode(&reply[1]).unwrap();
    assert!(r.outcome.is_ok() && r.id == Some(9));
    dealer.send(&hello[..], 0).unwrap();
    let reply = dealer.recv_multipart(0).expect("a reply without delimiter");
    assert_eq!(reply.len(), 1);
    assert!(hrrtc_proto::decode::<hrrtc_proto::Reply>(&reply[0]).is_ok());

    // Raw TCP on each port, before and after the handshake.
    let ports = [
        (common::port(&e.device), "PUB"),
        (common::port(&e.publish), "SUB"),
        (common::port(&e.control), "REQ"),
    ];
    for (i, &(port, kind)) in ports.iter().enumerate() {
        eprintln!("raw TCP on {port} ({kind} peer)");
        // Garbage instead of a greeting.
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        let _ = s.write_all(&common::noise(10 + i as u64, 4096));
        drop(s);
        // Garbage after the handshake.
        let mut s = common::zmtp_peer(port, kind);
        let _ = s.write_all(&common::noise(20 + i as u64, 4096));
        drop(s);
        // A frame header claiming 2^40 bytes: the daemon must not try to
        // allocate it. It closes the connection.
        let mut s = common::zmtp_peer(port, kind);
        s.write_all(&common::long_frame_header(1 << 40)).unwrap();
        let mut rest = Vec::new();
        let _ = s.read_to_end(&mut rest);
        // A peer that vanishes in the middle of a frame.
        let mut s = common::zmtp_peer(port, kind);
        s.write_all(&common::long_frame_header(1000)).unwrap();
        s.write_all(&[7u8; 10]).unwrap();
        drop(s);
        // A burst of half-open connections, held while the daemon is used.
        let burst: Vec<TcpStream> = (0..200)
            .filter_map(|_| TcpStream::connect(("127.0.0.1", port)).ok())
            .map(|mut s| {
                let _ = s.write_all(&common::zmtp_greeting()[..10]);
                s
            })
            .collect();
        assert_eq!(burst.len(), 200);
        eprintln!("burst of 200 half-open connections on {port}");
        assert!(matches!(
            control.ok(Command::Hello {
                client: "during a burst".into()
            }),
            Response::Hello(_)
        ));
        assert!(
            iterations_rise(&mut control),
            "planning stalled during a burst on {port}"
        );
        drop(burst);
    }

    // A subscriber with ZMTP heartbeats keeps receiving.
    let hb = common::watcher(&ctx, &e.publish, &["status"]);
    hb.set_heartbeat_ivl(100).unwrap();
    let statuses = AtomicU64::new(0);
    assert!(wait_until(LONG, || {
        if common::next_event(&hb).is_some() {
            statuses.fetch_add(1, Ordering::Relaxed);
        }
        statuses.load(Ordering::Relaxed) >= 20
    }));

    // After all that: still planning, still answering, still taking states.
    assert!(iterations_rise(&mut control));
    let states = control.status().device_states;
    assert!(wait_until(LONG, || control.status().device_states > states));
    stop.store(true, Ordering::Release);
    let sent = stream.join().unwrap();
    let s: Status = control.status();
    assert_eq!(s.state, hrrtc_proto::PlannerState::Running);
    // The heartbeating device kept its link. (`seq_gaps` cannot tell
    // whether it lost states here: the hostile publisher's states, refused
    // or not, carry numbers of their own, which the daemon takes as seen.)
    assert!(s.device_states >= sent.min(1), "{s:?}");
    let summary = daemon.join().unwrap();
    assert!(
        summary.status.dropped.refused() >= 9,
        "{:?}",
        summary.status.dropped
    );
}
