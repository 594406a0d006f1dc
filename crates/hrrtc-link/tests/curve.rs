//! The guard's CURVE against ZeroMQ's own (libzmq with libsodium, through
//! pyzmq): a libzmq client authenticates to a guarded socket and its
//! requests, subscriptions and messages arrive; the guard authenticates to
//! a libzmq CURVE server; a client whose key is not allowed, or that does
//! not know the server's key, is refused and counted.

use std::collections::HashSet;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use hrrtc_link::guard::curve::KeyPair;
use hrrtc_link::guard::{z85, CurveClient, CurveServer, Security};
use hrrtc_link::socket::{self, SocketOptions};
use hrrtc_link::testing::wait_until;

fn script() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/curve_peer.py")
}

fn text(k: &[u8; 32]) -> String {
    z85::encode(k).unwrap()
}

fn server(allowed: &[&KeyPair]) -> (KeyPair, SocketOptions) {
    let keys = KeyPair::generate();
    let options = SocketOptions {
        security: Security::Server(Arc::new(CurveServer {
            keys: keys.clone(),
            allowed: allowed.iter().map(|k| k.public).collect::<HashSet<_>>(),
        })),
        ..SocketOptions::client()
    };
    (keys, options)
}

fn peer(args: &[&str]) -> std::process::Output {
    Command::new(hrrtc_link::pyenv::python())
        .arg(script())
        .args(args)
        .output()
        .expect("python runs")
}

/// Answers `b"ping K"` requests on a ROUTER with `b"pong K"` until told to stop.
fn answer(router: &zmq::Socket, until: impl Fn() -> bool) {
    while !until() {
        if router.poll(zmq::POLLIN, 20).unwrap_or(0) == 0 {
            continue;
        }
        let mut frames = router.recv_multipart(0).unwrap();
        // identity, delimiter, request, padding
        assert_eq!(frames.len(), 4, "{} frames", frames.len());
        frames[2] = String::from_utf8_lossy(&frames[2])
            .replace("ping", "pong")
            .into_bytes();
        frames.truncate(3);
        router.send_multipart(frames, 0).unwrap();
    }
}

#[test]
fn a_libzmq_curve_client_gets_its_answers_through_the_guard() {
    hrrtc_link::logging::init_for_tests();
    let client = KeyPair::generate();
    let (keys, options) = server(&[&client]);
    let ctx = zmq::Context::new();
    let (router, endpoint) =
        socket::bind(&ctx, zmq::ROUTER, "tcp://127.0.0.1:*", &options).unwrap();
    let done = std::sync::atomic::AtomicBool::new(false);
    let child = std::thread::scope(|scope| {
        let py = scope.spawn(|| {
            let out = peer(&[
                "client",
                &endpoint,
                &text(&keys.public),
                &text(&client.secret_bytes()),
                "20",
            ]);
            done.store(true, Ordering::Release);
            out
        });
        answer(&router, || done.load(Ordering::Acquire));
        py.join().unwrap()
    });
    assert!(
        child.status.success(),
        "{}",
        String::from_utf8_lossy(&child.stderr)
    );
    let c = router.guard_counters().snapshot();
    assert_eq!(c.authentication, 0, "{c:?}");
    assert!(c.accepted >= 1);
}

#[test]
fn subscriptions_and_messages_cross_the_guard_both_ways() {
    let client = KeyPair::generate();
    let (keys, options) = server(&[&client]);
    let ctx = zmq::Context::new();
    let (publisher, endpoint) =
        socket::bind(&ctx, zmq::PUB, "tcp://127.0.0.1:*", &options).unwrap();
    let mut sub = Command::new(hrrtc_link::pyenv::python())
        .arg(script())
        .args([
            "subscriber",
            &endpoint,
            &text(&keys.public),
            &text(&client.secret_bytes()),
            "50",
        ])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // The subscription must arrive (as a SUBSCRIBE inside a box) before
    // the PUB sends anything to it; then 50 messages on the topic, and
    // others it must not get.
    let mut sent = 0;
    let done = wait_until(Duration::from_secs(20), || {
        publisher.send_multipart([&b"other"[..], b"x"], 0).unwrap();
        publisher.send_multipart([&b"topic"[..], b"y"], 0).unwrap();
        sent += 1;
        std::thread::sleep(Duration::from_millis(5));
        matches!(sub.try_wait(), Ok(Some(_)))
    });
    assert!(done, "the subscriber did not finish");
    let mut out = String::new();
    BufReader::new(sub.stdout.take().unwrap())
        .read_line(&mut out)
        .unwrap();
    assert_eq!(out.trim(), "50", "after {sent} sent");

    // A libzmq CURVE publisher into a guarded SUB.
    let (receiver, endpoint) = socket::bind(&ctx, zmq::SUB, "tcp://127.0.0.1:*", &options).unwrap();
    receiver.set_subscribe(b"device").unwrap();
    let mut publisher = Command::new(hrrtc_link::pyenv::python())
        .arg(script())
        .args([
            "publisher",
            &endpoint,
            &text(&keys.public),
            &text(&client.secret_bytes()),
            "0",
        ])
        .spawn()
        .unwrap();
    let mut got = 0;
    assert!(wait_until(Duration::from_secs(10), || {
        while let Ok(Some(m)) = socket::recv(&receiver, 4) {
            assert_eq!(m.frames[0], b"device");
            got += 1;
        }
        got >= 20
    }));
    let _ = publisher.kill();
    let _ = publisher.wait();
}

#[test]
fn the_guard_authenticates_to_a_libzmq_curve_server() {
    let server_keys = KeyPair::generate();
    let mut child = Command::new(hrrtc_link::pyenv::python())
        .arg(script())
        .args(["server", &text(&server_keys.secret_bytes()), "5"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let endpoint = lines.next().unwrap().unwrap();
    let options = SocketOptions {
        security: Security::Client(Arc::new(CurveClient {
            keys: KeyPair::generate(),
            server: server_keys.public,
        })),
        ..SocketOptions::client()
    };
    let ctx = zmq::Context::new();
    let req = socket::connect(&ctx, zmq::REQ, &endpoint, &options).unwrap();
    req.set_rcvtimeo(5000).unwrap();
    for k in 0..5 {
        req.send(format!("ping {k}").as_bytes(), 0).unwrap();
        let reply = req.recv_bytes(0).expect("a reply through CURVE");
        assert_eq!(reply, format!("pong {k}").into_bytes());
    }
    assert_eq!(lines.next().unwrap().unwrap(), "ok");
    child.wait().unwrap();
}

#[test]
fn unknown_clients_and_clients_without_the_server_key_are_refused() {
    let allowed = KeyPair::generate();
    let (keys, options) = server(&[&allowed]);
    let ctx = zmq::Context::new();
    let (router, endpoint) =
        socket::bind(&ctx, zmq::ROUTER, "tcp://127.0.0.1:*", &options).unwrap();
    let stranger = KeyPair::generate();
    for (server_public, secret, what) in [
        (keys.public, stranger.secret_bytes(), "a key not allowed"),
        (
            KeyPair::generate().public,
            allowed.secret_bytes(),
            "a wrong server key",
        ),
    ] {
        let before = router.guard_counters().snapshot().authentication;
        // A second is plenty for a reply on loopback; none must come.
        let out = peer(&[
            "client",
            &endpoint,
            &text(&server_public),
            &text(&secret),
            "1",
            "1000",
        ]);
        assert!(!out.status.success(), "{what}: answered");
        assert!(
            router.poll(zmq::POLLIN, 0).unwrap() == 0,
            "{what}: a request got through"
        );
        assert!(
            router.guard_counters().snapshot().authentication > before,
            "{what}: not counted"
        );
    }
    // A NULL peer is refused at the greeting.
    let before = router.guard_counters().snapshot().greeting;
    let mut s = std::net::TcpStream::connect(endpoint.trim_start_matches("tcp://")).unwrap();
    let _ = hrrtc_link::attack::handshake(&mut s, "REQ");
    assert!(wait_until(Duration::from_secs(5), || router
        .guard_counters()
        .snapshot()
        .greeting
        > before));
}
