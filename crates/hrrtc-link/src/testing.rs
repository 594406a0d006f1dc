//! Helpers for tests that drive a daemon over loopback (feature
//! `test-util`): waiting for a condition without sleeping blindly, and
//! watching the daemon's streams.

use std::time::{Duration, Instant};

use hrrtc_proto::{Event, Status, Topic};

use crate::socket::{self, Guarded, SocketOptions};

/// Polls `condition` every millisecond until it holds or `timeout` passes;
/// whether it held.
pub fn wait_until(timeout: Duration, mut condition: impl FnMut() -> bool) -> bool {
    let until = Instant::now() + timeout;
    loop {
        if condition() {
            return true;
        }
        if Instant::now() >= until {
            return false;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// A SUB socket on the daemon's publish endpoint.
pub struct Watcher {
    socket: Guarded,
}

impl Watcher {
    pub fn connect(ctx: &zmq::Context, endpoint: &str, topics: &[Topic]) -> Watcher {
        let options = SocketOptions {
            queue: 10_000,
            ..SocketOptions::client()
        };
        let socket = socket::connect(ctx, zmq::SUB, endpoint, &options).expect("a SUB socket");
        for t in topics {
            socket.set_subscribe(t.as_bytes()).expect("a subscription");
        }
        Watcher { socket }
    }

    /// The next decodable event within `timeout`.
    pub fn next(&self, timeout: Duration) -> Option<Event> {
        let until = Instant::now() + timeout;
        loop {
            let left = until.saturating_duration_since(Instant::now());
            if !socket::readable(&self.socket, left) {
                return None;
            }
            if let Ok(Some(Ok(e))) = socket::recv(&self.socket, 2).map(|r| r.map(|r| r.event())) {
                return Some(e);
            }
            if left.is_zero() {
                return None;
            }
        }
    }
}

/// What a status says of the planner's work, which stops changing once
/// start and goal are connected: two statuses of a solved run, however
/// taken, agree on it.
pub fn planner_counts(s: &Status) -> impl PartialEq + std::fmt::Debug {
    (
        (
            s.state,
            s.solved,
            s.iterations,
            s.nodes,
            s.edges,
            s.components,
        ),
        (s.collision_checks, s.sources, s.elapsed_s, s.alpha),
        s.scene.clone(),
    )
}
