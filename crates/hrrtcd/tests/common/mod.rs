//! Helpers shared by the daemon's tests: a daemon on free loopback ports,
//! a client with the three sockets, device states, bounded waiting on a
//! condition, and raw ZMTP peers for the hostile cases.

#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::time::Duration;

use hrrtc_link::{ControlClient, DevicePublisher, LinkError};
use hrrtc_proto::{decode_event, Command, DeviceState, Event, Pose, Reply, Response, Status};
use hrrtcd::{Daemon, DaemonConfig, DaemonHandle, Endpoints, PlannerParams};

pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn scene(name: &str) -> PathBuf {
    workspace().join("scenes").join(format!("{name}.toml"))
}

/// A fresh directory under the target directory for one test's files.
pub fn scratch(test: &str) -> PathBuf {
    let dir = workspace()
        .join("target/hrrtcd-tests")
        .join(format!("{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn config(scene_name: Option<&str>, start: bool) -> DaemonConfig {
    DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: scene_name.map(scene),
        start,
        params: PlannerParams {
            alpha: hrrtc_core::contact::Alpha::new(0.5).unwrap(),
            ..PlannerParams::default()
        },
        ..DaemonConfig::default()
    }
}

/// Logs of the daemon under test, filtered by `RUST_LOG` (nothing by default).
pub fn logs() {
    hrrtc_link::logging::init_for_tests();
}

pub fn start(scene_name: Option<&str>, start: bool) -> DaemonHandle {
    logs();
    Daemon::start(config(scene_name, start)).expect("daemon starts")
}

/// Polls `cond` every 10 ms until it holds or `timeout` passes.
#[allow(unused_imports)]
pub use hrrtc_link::testing::wait_until;

pub fn port(endpoint: &str) -> u16 {
    endpoint.rsplit(':').next().unwrap().parse().unwrap()
}

/// A device state of the part at `position`, upright.
pub fn device_state(seq: u64, position: [f64; 3]) -> DeviceState {
    DeviceState::resting(
        seq,
        seq as f64 * 0.004,
        Pose::new(position, [0.0, 0.0, 0.0, 1.0]),
    )
}

/// A control client: a REQ socket that is replaced after a timeout (the
/// protocol's lazy pirate), so a lost reply never wedges a test.
pub struct Control(ControlClient);

impl Control {
    pub fn new(ctx: &zmq::Context, endpoint: &str) -> Self {
        Control(ControlClient::connect(ctx, endpoint, Duration::from_secs(5)).unwrap())
    }

    /// The reply to a hand-made request, `None` when none came (the socket
    /// is then replaced).
    pub fn raw(&mut self, frames: &[&[u8]]) -> Option<Reply> {
        match self.0.raw(frames) {
            Ok(r) => Some(r),
            Err(LinkError::NoReply { .. }) => None,
            Err(e) => panic!("{e}"),
        }
    }

    /// The reply to `command`, its id checked.
    pub fn request(&mut self, command: Command) -> Reply {
        self.0.reply(command).expect("the daemon answers")
    }

    pub fn ok(&mut self, command: Command) -> Response {
        let name = command.name();
        match self.request(command).outcome {
            Ok(r) => r,
            Err(e) => panic!("{name}: {}: {}", e.code, e.message),
        }
    }

    pub fn status(&mut self) -> Status {
        match self.ok(Command::GetStatus) {
            Response::GetStatus(s) => *s,
            other => panic!("get_status answered {other:?}"),
        }
    }
}

pub struct Device {
    pub publisher: DevicePublisher,
    pub seq: u64,
}

impl Device {
    pub fn new(ctx: &zmq::Context, endpoint: &str) -> Self {
        Device {
            publisher: DevicePublisher::connect(ctx, endpoint).unwrap(),
            seq: 0,
        }
    }

    pub fn send(&mut self, position: [f64; 3]) {
        self.send_state(&device_state(self.seq, position));
    }

    /// Sends `state` with this device's next `seq`.
    pub fn send_state(&mut self, state: &DeviceState) {
        let state = DeviceState {
            seq: self.seq,
            ..state.clone()
        };
        self.publisher.send(&state).unwrap();
        self.seq += 1;
    }
}

/// A watcher: a SUB socket on the daemon's output.
pub fn watcher(ctx: &zmq::Context, endpoint: &str, topics: &[&str]) -> zmq::Socket {
    let s = ctx.socket(zmq::SUB).unwrap();
    s.set_linger(0).unwrap();
    s.set_rcvtimeo(200).unwrap();
    for t in topics {
        s.set_subscribe(t.as_bytes()).unwrap();
    }
    s.connect(endpoint).unwrap();
    s
}

/// The next stream message, or None after the socket's receive timeout.
pub fn next_event(s: &zmq::Socket) -> Option<Event> {
    let frames = s.recv_multipart(0).ok()?;
    Some(decode_event(&frames).expect("the daemon sends valid messages"))
}

/// A stream message already waiting, without blocking.
pub fn next_event_now(s: &zmq::Socket) -> Option<Event> {
    let frames = s.recv_multipart(zmq::DONTWAIT).ok()?;
    Some(decode_event(&frames).expect("the daemon sends valid messages"))
}

/// A raw TCP peer that completes ZMTP 3.0's NULL handshake as a socket of
/// type `socket_type`, so that what it sends next reaches the framing layer.
pub fn zmtp_peer(port: u16, socket_type: &str) -> TcpStream {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(&zmtp_greeting()).unwrap();
    let mut theirs = [0u8; 64];
    s.read_exact(&mut theirs).unwrap();
    assert_eq!(theirs[0], 0xff, "a ZMTP greeting");
    s.write_all(&zmtp_ready(socket_type)).unwrap();
    s
}

pub fn zmtp_greeting() -> Vec<u8> {
    hrrtc_link::attack::greeting()
}

pub fn zmtp_ready(socket_type: &str) -> Vec<u8> {
    hrrtc_link::attack::ready(socket_type)
}

/// The header of a long frame claiming `len` bytes.
pub fn long_frame_header(len: u64) -> Vec<u8> {
    let mut h = vec![0x02];
    h.extend(len.to_be_bytes());
    h
}

/// Deterministic pseudo-random bytes from the project's seeded source
/// (`hrrtc_core::rng`), so a failure reproduces.
pub fn noise(seed: u64, len: usize) -> Vec<u8> {
    let mut rng = hrrtc_core::rng::Rng::new(seed);
    (0..len).map(|_| rng.next_u64() as u8).collect()
}

/// Python with the tests' packages (see `hrrtc_link::pyenv`).
pub fn python() -> PathBuf {
    hrrtc_link::pyenv::python()
}
