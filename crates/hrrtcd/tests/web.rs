//! The web gateway over real sockets: the page's files and nothing else,
//! the protocol's streams and replies on the WebSocket, device states from
//! a browser reaching the planner, and hostile or stalled clients refused,
//! counted and kept to bounded memory while the daemon plans on.

mod common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use common::{wait_until, Control};
use hrrtc_proto::{decode, encode, Command, Reply, Request, Response, Status};
use hrrtcd::web::WebConfig;
use hrrtcd::{Daemon, DaemonHandle};
use tungstenite::Message;

const THREE: &[u8] = b"export const REVISION = 'hrrtc-test';\n";

fn daemon(
    scene: Option<&str>,
    start: bool,
    max_nodes: Option<usize>,
) -> (DaemonHandle, SocketAddr) {
    common::logs();
    let three = common::scratch("web-three");
    std::fs::create_dir_all(three.join("build")).unwrap();
    std::fs::write(three.join("build/three.module.js"), THREE).unwrap();
    let mut config = common::config(scene, start);
    config.web = Some(WebConfig {
        listen: "127.0.0.1:0".parse().unwrap(),
        three,
    });
    if let Some(n) = max_nodes {
        config.max_nodes = n;
    }
    let d = Daemon::start(config).expect("daemon starts");
    let web = d.web_address().expect("the gateway listens");
    (d, web)
}

/// One HTTP exchange: the status code and the body.
fn http(web: SocketAddr, request: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(web).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out);
    let code = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = match out.windows(4).position(|w| w == b"\r\n\r\n") {
        Some(i) => out[i + 4..].to_vec(),
        None => Vec::new(),
    };
    (code, body)
}

fn get(web: SocketAddr, path: &str) -> (u16, Vec<u8>) {
    http(web, &format!("GET {path} HTTP/1.1\r\nHost: {web}\r\n\r\n"))
}

type Ws = tungstenite::WebSocket<TcpStream>;

fn ws(web: SocketAddr) -> Ws {
    let stream = TcpStream::connect(web).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let (ws, _) = tungstenite::client(format!("ws://{web}/ws"), stream).expect("handshake");
    ws
}

/// `str(topic) ++ payload`, as PROTOCOL.md section 15 lays it out.
fn envelope(topic: &str, payload: &[u8]) -> Vec<u8> {
    let mut out = rmp_serde::to_vec(topic).unwrap();
    out.extend_from_slice(payload);
    out
}

fn split(message: &[u8]) -> (String, Vec<u8>) {
    let mut rest = message;
    let topic: String = rmp_serde::decode::from_read(&mut rest).expect("a topic first");
    (topic, rest.to_vec())
}

/// The next message on `topic`, skipping others.
fn next_on(ws: &mut Ws, topic: &str) -> Vec<u8> {
    for _ in 0..10_000 {
        if let Message::Binary(b) = ws.read().expect("a message") {
            let (t, payload) = split(&b);
            if t == topic {
                return payload;
            }
        }
    }
    panic!("no {topic} message");
}

fn request(ws: &mut Ws, id: u64, command: Command) -> Reply {
    let payload = encode(&Request { id, command }).unwrap();
    ws.send(Message::Binary(envelope("control", &payload).into()))
        .unwrap();
    let reply: Reply = decode(&next_on(ws, "reply")).unwrap();
    assert_eq!(reply.id, Some(id));
    reply
}

fn web_counters(control: &mut Control) -> hrrtc_proto::Web {
    control.status().web
}

#[test]
fn the_page_and_three_js_are_served_and_nothing_else() {
    let (d, web) = daemon(Some("wall_hole"), false, None);
    let (code, page) = get(web, "/");
    assert_eq!(code, 200);
    assert!(String::from_utf8_lossy(&page).contains("/app/main.js"));
    for file in ["/app/main.js", "/app/roadmap.js", "/style.css"] {
        let (code, body) = get(web, file);
        assert_eq!(code, 200, "{file}");
        assert!(!body.is_empty(), "{file}");
    }
    assert_eq!(
        get(web, "/three/build/three.module.js"),
        (200, THREE.to_vec())
    );
    // three.js's directory serves the listed files only.
    for path in [
        "/three/../../Cargo.toml",
        "/three/build/../../../etc/passwd",
        "/etc/passwd",
        "/three/examples/jsm/controls/OrbitControls.js",
    ] {
        assert_eq!(get(web, path).0, 404, "{path}");
    }
    assert_eq!(http(web, "POST / HTTP/1.1\r\n\r\n").0, 405);
    assert_eq!(http(web, "HELLO\r\n\r\n").0, 400);
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &d.endpoints().control);
    assert_eq!(web_counters(&mut control).refused, 6);
    d.stop();
}

#[test]
fn a_websocket_client_sees_the_streams_asks_the_daemon_and_drives() {
    // A scene the planner does not solve alone in the test's time.
    let (d, web) = daemon(Some("narrow_tunnels"), true, None);
    let mut ws = ws(web);
    let status: Status = decode(&next_on(&mut ws, "status")).unwrap();
    assert_eq!(status.scene.as_deref(), Some("narrow_tunnels"));
    // A status made just before this client was counted may still reach
    // it first; a later one counts it.
    assert!(wait_until(Duration::from_secs(10), || {
        let status: Status = decode(&next_on(&mut ws, "status")).unwrap();
        status.web.clients == 1
    }));
    let reply = request(&mut ws, 7, Command::GetScene { first: 0 });
    let Ok(Response::GetScene(scene)) = reply.outcome else {
        panic!("{reply:?}")
    };
    assert_eq!(scene.name, "narrow_tunnels");
    let start = scene.start.position;
    // A refused request comes back as the daemon's own error reply.
    let e = request(&mut ws, 8, Command::GetMesh { mesh: 9, chunk: 0 });
    assert!(e.outcome.is_err());

    // Device states from the page reach the planner: the link comes up and
    // the operator's configurations are drawn.
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &d.endpoints().control);
    let mut seq = 0;
    let moved = wait_until(Duration::from_secs(20), || {
        seq += 1;
        let x = start[0] + 0.0002 * (seq % 100) as f64;
        let state = common::device_state(seq, [x, start[1], start[2]]);
        let frame = envelope("device", &encode(&state).unwrap());
        ws.send(Message::Binary(frame.into())).unwrap();
        std::thread::sleep(Duration::from_millis(4));
        let s = control.status();
        s.link == hrrtc_proto::Link::Up && s.sources.operator.drawn > 20
    });
    let s = control.status();
    assert!(moved, "{s:?}");
    assert!(s.web.device_states > 20);
    assert!(s.device_states > 20);
    // Feedback echoes the page's poses.
    let fb: hrrtc_proto::Feedback = decode(&next_on(&mut ws, "feedback")).unwrap();
    assert!(fb.pose.unwrap().position[0] >= start[0]);
    d.stop();
}

#[test]
fn hostile_websocket_input_is_refused_and_counted_and_planning_goes_on() {
    let (d, web) = daemon(Some("narrow_tunnels"), true, None);
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &d.endpoints().control);

    // Garbage inside a well-formed frame is dropped; the client stays.
    let mut w = ws(web);
    for garbage in [
        &b"\x93\x01\x02\x03"[..],
        b"\xa6device\xc1",
        b"\xa4nope\x80",
        b"",
    ] {
        w.send(Message::Binary(garbage.to_vec().into())).unwrap();
    }
    let reply = request(&mut w, 1, Command::GetStatus);
    assert!(reply.outcome.is_ok());
    assert_eq!(web_counters(&mut control).dropped_in, 4);

    // A text frame, a frame with a reserved opcode, and a frame announcing
    // a gigabyte close their connections, without the gigabyte being read.
    let before = hrrtc_link::attack::rss();
    let closed = |control: &mut Control| web_counters(control).closed;
    w.send(Message::Text("hello".into())).unwrap();
    assert!(wait_until(Duration::from_secs(5), || closed(&mut control) == 1));
    // Each raw client is kept until the gateway has closed it: one dropped
    // at once resets its connection (the streams it never read are still
    // queued), and on a busy machine the reset can reach the gateway
    // before the frame does, which is a client gone, not a refusal.
    let mut raws = Vec::new();
    for frame in [
        vec![0x83u8, 0x80, 0, 0, 0, 0],
        [
            &[0x82u8, 0xff][..],
            &(1u64 << 30).to_be_bytes(),
            &[0, 0, 0, 0],
        ]
        .concat(),
    ] {
        let mut raw = ws(web);
        let _ = raw.get_mut().write_all(&frame);
        let _ = raw.get_mut().write_all(&[0u8; 4096]);
        raws.push(raw);
    }
    assert!(wait_until(Duration::from_secs(30), || closed(&mut control) == 3));
    drop(raws);
    assert!(hrrtc_link::attack::rss() < before + (16 << 20));

    // A page of another origin may not open the socket.
    let (code, _) = http(
        web,
        &format!(
            "GET /ws HTTP/1.1\r\nHost: {web}\r\nOrigin: http://evil.example\r\nUpgrade: websocket\r\n\
             Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        ),
    );
    assert_eq!(code, 403);
    // Nor one that rebound its own name to the gateway's address.
    let port = web.port();
    let (code, _) = http(
        web,
        &format!(
            "GET /ws HTTP/1.1\r\nHost: evil.example:{port}\r\nOrigin: http://evil.example:{port}\r\n\
             Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\
             Sec-WebSocket-Version: 13\r\n\r\n"
        ),
    );
    assert_eq!(code, 403);

    // A thousand connections at once: the gateway keeps 64, refuses the
    // rest at once, and serves the page again once they are gone.
    let refused_before = web_counters(&mut control).refused;
    let flood: Vec<TcpStream> = (0..1000)
        .filter_map(|_| TcpStream::connect(web).ok())
        .collect();
    assert!(wait_until(Duration::from_secs(10), || {
        web_counters(&mut control).refused >= refused_before + 900
    }));
    drop(flood);
    assert!(wait_until(Duration::from_secs(10), || get(web, "/").0 == 200));

    // WebSocket clients are capped too.
    drop(w);
    assert!(wait_until(Duration::from_secs(5), || web_counters(
        &mut control
    )
    .clients
        == 0));
    // (From two hosts: one address holds at most half the places.)
    let clients: Vec<Ws> = (0..hrrtcd::web::MAX_CLIENTS)
        .map(|i| ws_from([127, 0, 0, 5 + (i % 2) as u8], web))
        .collect();
    // A newcomer finds every holder speaking lately (they just came).
    let extra = connect_from([127, 0, 0, 7], web).unwrap();
    assert!(tungstenite::client(format!("ws://{web}/ws"), extra).is_err());
    drop(clients);

    let s = control.status();
    let later = wait_until(Duration::from_secs(5), || {
        control.status().iterations > s.iterations
    });
    assert!(later, "the planner goes on");
    d.stop();
}

#[test]
fn clients_that_never_read_lose_messages_not_the_daemons_memory() {
    // The node cap stops the roadmap, so the planner's memory stops too;
    // what grows after that would be the gateway's.
    let (d, web) = daemon(Some("narrow_tunnels"), true, Some(60_000));
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &d.endpoints().control);
    let stalled: Vec<Ws> = (0..8).map(|_| ws_from([127, 0, 0, 8], web)).collect();
    assert!(wait_until(Duration::from_secs(60), || control
        .status()
        .roadmap_full));
    let full = hrrtc_link::attack::rss();
    let dropped = web_counters(&mut control).dropped_out;
    // A second of status and feedback to each stalled client after the
    // roadmap stopped.
    let mut fresh = ws(web);
    for _ in 0..20 {
        let s: Status = decode(&next_on(&mut fresh, "status")).unwrap();
        assert!(s.roadmap_full);
    }
    let w = web_counters(&mut control);
    assert!(w.dropped_out > dropped, "{w:?}");
    let grown = hrrtc_link::attack::rss().saturating_sub(full);
    assert!(grown < 8 << 20, "grew {grown} bytes with 8 stalled clients");
    drop(stalled);
    d.stop();
}

/// 100 connections from `source` that send a request head one byte at a
/// time (the slowloris attack), held open and renewed until dropped.
struct SlowHeads {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SlowHeads {
    /// Returns once the first 100 are connected.
    fn start(source: [u8; 4], web: SocketAddr) -> SlowHeads {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let (ready, in_place) = std::sync::mpsc::channel();
        let thread = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut held: Vec<TcpStream> = Vec::new();
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    held.retain_mut(|s| s.write_all(b"X").is_ok());
                    while held.len() < 100 {
                        let Ok(mut s) = connect_from(source, web) else {
                            break;
                        };
                        let _ = s.write_all(b"GET / HTTP/1.1\r\nX-Slow: ");
                        held.push(s);
                    }
                    let _ = ready.send(());
                    // A byte a fifth of a second from each: slow, never silent.
                    std::thread::sleep(Duration::from_millis(200));
                }
            })
        };
        in_place
            .recv_timeout(Duration::from_secs(30))
            .expect("the slow heads connect");
        SlowHeads {
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for SlowHeads {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// `n` page loads in a row: how many were served within 2 s, and the
/// slowest.
fn page_loads(web: SocketAddr, n: usize) -> (usize, Duration) {
    let (mut served, mut slowest) = (0, Duration::ZERO);
    for _ in 0..n {
        let asked = std::time::Instant::now();
        let (code, body) = get(web, "/");
        let took = asked.elapsed();
        if code == 200 && !body.is_empty() && took <= Duration::from_secs(2) {
            served += 1;
        }
        slowest = slowest.max(took);
    }
    (served, slowest)
}

#[test]
fn slow_request_heads_do_not_keep_page_loads_out() {
    // 100 connections that send a request head one byte at a time (the
    // slowloris attack) held open and renewed, while real page loads come:
    // the slow heads hold no connection slot, only places in the pool of
    // heads, which a newcomer takes from the oldest.
    let (d, web) = daemon(Some("wall_hole"), false, None);
    let slow = SlowHeads::start([127, 0, 0, 1], web);
    let (served, slowest) = page_loads(web, 60);
    drop(slow);
    assert!(
        served >= 57,
        "{served} of 60 page loads served, the slowest in {slowest:?}"
    );
    d.stop();
}

/// A TCP connection to `web` from the loopback address `source`, so that
/// one test plays several hosts.
fn connect_from(source: [u8; 4], web: SocketAddr) -> std::io::Result<TcpStream> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()?;
    let stream = rt.block_on(async {
        let s = tokio::net::TcpSocket::new_v4()?;
        s.bind(SocketAddr::from((source, 0)))?;
        s.connect(web).await
    })?;
    let stream = stream.into_std()?;
    stream.set_nonblocking(false)?;
    stream.set_read_timeout(Some(Duration::from_secs(5)))?;
    Ok(stream)
}

/// A WebSocket client from the loopback address `source`.
fn ws_from(source: [u8; 4], web: SocketAddr) -> Ws {
    let stream = connect_from(source, web).unwrap();
    let (ws, _) = tungstenite::client(format!("ws://{web}/ws"), stream).expect("handshake");
    ws
}

/// A WebSocket from `source` that, once open, says nothing; `None` when
/// the gateway refused it.
fn silent_ws(source: [u8; 4], web: SocketAddr) -> Option<Ws> {
    let stream = connect_from(source, web).ok()?;
    tungstenite::client(format!("ws://{web}/ws?streams=none"), stream)
        .ok()
        .map(|(ws, _)| ws)
}

#[test]
fn silent_websockets_and_slow_heads_do_not_keep_a_page_or_a_client_out() {
    let (d, web) = daemon(Some("wall_hole"), false, None);
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &d.endpoints().control);
    // 100 slow request heads from one host, renewed.
    let slow = SlowHeads::start([127, 0, 0, 3], web);
    // 100 silent WebSockets from another host: it gets half the places.
    let mut silent: Vec<Ws> = (0..100)
        .filter_map(|_| silent_ws([127, 0, 0, 2], web))
        .collect();
    assert_eq!(silent.len(), 8, "one address holds half the places");
    // Page loads and a real client, from a third host, each within 2 s.
    let (served, slowest) = page_loads(web, 40);
    eprintln!("{served} of 40 page loads within 2 s, the slowest in {slowest:?}");
    assert!(
        served >= 38,
        "{served} of 40 page loads, the slowest in {slowest:?}"
    );
    let asked = std::time::Instant::now();
    let mut real = ws(web);
    let status = request(&mut real, 1, Command::GetStatus);
    assert!(status.outcome.is_ok() && asked.elapsed() <= Duration::from_secs(2));
    drop(real);

    // Every place taken by silent clients of two hosts: once they have
    // been silent a while, a newcomer closes the one silent longest.
    silent.extend((0..100).filter_map(|_| silent_ws([127, 0, 0, 4], web)));
    assert_eq!(silent.len(), 16, "two addresses fill the places");
    assert!(wait_until(Duration::from_secs(30), || web_counters(
        &mut control
    )
    .clients
        == 16));
    let closed = web_counters(&mut control).closed;
    let mut fastest_in = None;
    assert!(
        wait_until(Duration::from_secs(60), || {
            let asked = std::time::Instant::now();
            match connect_from([127, 0, 0, 1], web)
                .ok()
                .and_then(|s| tungstenite::client(format!("ws://{web}/ws"), s).ok())
            {
                Some(_) => {
                    fastest_in = Some(asked.elapsed());
                    true
                }
                None => false,
            }
        }),
        "no newcomer got a place from the silent clients"
    );
    eprintln!("a newcomer got a silent client's place in {fastest_in:?}");
    assert!(
        fastest_in.unwrap() <= Duration::from_secs(2),
        "{fastest_in:?}"
    );
    assert!(
        web_counters(&mut control).closed > closed,
        "no silent client was closed"
    );
    drop(slow);
    d.stop();
}
