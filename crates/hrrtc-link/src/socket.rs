//! ZeroMQ sockets with the same defences on both ends of the link, and the
//! one way a whole message is read.
//!
//! libzmq's sockets block and are not thread-safe, so each one lives on the
//! thread that owns it. Every socket gets linger 0 (stopping never waits on
//! a peer), a maximum message size (a larger frame closes the peer's
//! connection before it is read), ZMTP heartbeats (a peer that vanished is
//! noticed) and bounded queues. Bound sockets also get a handshake timeout
//! (a half-open connection that never completes ZMTP is closed); connecting
//! ones reconnect on their own.
//!
//! A `tcp://` socket is never exposed to its peers directly: the
//! [`guard`](crate::guard) sits between them and libzmq and closes any
//! connection that breaks the limits below (frames and bytes of one message,
//! subscriptions, connections per socket and per peer).

use std::ops::Deref;
use std::sync::Arc;
use std::time::Duration;

use hrrtc_proto::{decode_event, decode_stream, DecodeError, Event, StreamMessage};

use crate::guard::{self, Counters, Dial, Front, Limits, Rules, Security};
use crate::{socket_error, LinkError};

/// How long a peer has to complete the ZMTP handshake.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(2);
/// ZMTP heartbeats on every connection, and how long a silent peer is kept.
pub const HEARTBEAT_INTERVAL: Duration = Duration::from_secs(1);
pub const HEARTBEAT_TIMEOUT: Duration = Duration::from_secs(3);
/// How soon a connecting socket tries again after losing its peer.
pub const RECONNECT_INTERVAL: Duration = Duration::from_millis(100);

/// The options a socket is made with.
#[derive(Clone)]
pub struct SocketOptions {
    /// The largest message accepted (bytes).
    pub max_message: usize,
    /// Send and receive queue, in messages.
    pub queue: i32,
    /// Queue only on live connections (a PUB that should not pile up states
    /// for a peer that is not there).
    pub immediate: bool,
    /// TCP connections a bound socket keeps at once; more are refused (the
    /// daemon's device socket takes one device).
    pub max_connections: usize,
    /// NULL, or CURVE with this side's keys (`tcp://` endpoints only).
    pub security: Security,
}

impl SocketOptions {
    /// A connecting client's socket: a peer cannot make it allocate more
    /// than two protocol frames, and 100 messages queue (PROTOCOL.md, 1).
    pub fn client() -> SocketOptions {
        SocketOptions {
            max_message: 2 * hrrtc_proto::MAX_FRAME_BYTES,
            queue: 100,
            immediate: false,
            max_connections: MAX_CONNECTIONS,
            security: Security::Null,
        }
    }
}

/// The most frames in one message a peer may send: the protocol's messages
/// have two (a stream's topic and payload, a REQ's delimiter and request).
pub const MAX_PARTS: usize = 16;
/// The largest handshake or heartbeat command (READY carries the socket
/// type and identity; libzmq lets a program add metadata).
pub const MAX_COMMAND: usize = 16 * 1024;
/// Subscriptions: the protocol's topics are short words, a subscriber needs
/// a handful, and libzmq keeps each one for the connection's life.
pub const MAX_SUBSCRIPTION: usize = 256;
pub const MAX_SUBSCRIPTIONS: u32 = 256;
/// Connections one socket keeps open at once, and from one address.
pub const MAX_CONNECTIONS: usize = 64;
pub const MAX_PER_PEER: usize = 32;

/// The guard's limits for a socket of `kind` with options `o`.
fn limits(kind: zmq::SocketType, o: &SocketOptions) -> Limits {
    Limits {
        security: o.security.clone(),
        rules: Rules {
            mechanism: b"NULL",
            max_message: o.max_message,
            max_parts: MAX_PARTS,
            max_command: MAX_COMMAND,
            // What a PUB reads from its peers are subscriptions.
            subscriber: matches!(kind, zmq::PUB | zmq::XPUB),
            max_subscription: MAX_SUBSCRIPTION,
            max_subscriptions: MAX_SUBSCRIPTIONS,
        },
        max_connections: o.max_connections,
        max_per_peer: MAX_PER_PEER,
        handshake: HANDSHAKE_TIMEOUT,
    }
}

/// The guard a socket has, kept alive as long as the socket.
enum Guard {
    Front(Front),
    Dial(Dial),
}

/// A libzmq socket and the guard in front of it. It derefs to the socket;
/// dropping it closes the socket, then the guard.
pub struct Guarded {
    socket: zmq::Socket,
    guard: Guard,
}

impl Guarded {
    /// What the guard let in and turned away.
    pub fn guard_counters(&self) -> &Arc<Counters> {
        match &self.guard {
            Guard::Front(f) => f.counters(),
            Guard::Dial(d) => d.counters(),
        }
    }
}

impl Deref for Guarded {
    type Target = zmq::Socket;
    fn deref(&self) -> &zmq::Socket {
        &self.socket
    }
}

pub fn millis(d: Duration) -> i32 {
    i32::try_from(d.as_millis()).unwrap_or(i32::MAX)
}

fn configure(s: &zmq::Socket, o: &SocketOptions) -> Result<(), zmq::Error> {
    s.set_linger(0)?;
    s.set_maxmsgsize(i64::try_from(o.max_message).unwrap_or(i64::MAX))?;
    s.set_heartbeat_ivl(millis(HEARTBEAT_INTERVAL))?;
    s.set_heartbeat_timeout(millis(HEARTBEAT_TIMEOUT))?;
    s.set_rcvhwm(o.queue)?;
    s.set_sndhwm(o.queue)?;
    if o.immediate {
        s.set_immediate(true)?;
    }
    Ok(())
}

/// Every endpoint a program binds or connects to is the guard's: an
/// `ipc://` or `inproc://` one would reach libzmq directly, without the
/// guard's limits (an endless multipart message there grew the daemon by
/// 131 MB at 4 MiB and killed it at 16 MiB) and without CURVE (a client
/// with no key could shut the daemon down). Refused, in one line.
fn guarded(endpoint: &str) -> Result<(), LinkError> {
    if endpoint.starts_with("tcp://") {
        Ok(())
    } else {
        Err(LinkError::Unguarded {
            endpoint: endpoint.to_string(),
        })
    }
}

/// A socket of `kind` bound to `endpoint`, and the endpoint it actually
/// bound (a `*` port resolved). The endpoint is `tcp://` ([`guarded`]),
/// and the guard's: libzmq binds a private `ipc://` endpoint behind it.
pub fn bind(
    ctx: &zmq::Context,
    kind: zmq::SocketType,
    endpoint: &str,
    o: &SocketOptions,
) -> Result<(Guarded, String), LinkError> {
    guarded(endpoint)?;
    let err = socket_error("cannot bind", endpoint);
    let s = ctx.socket(kind).map_err(&err)?;
    configure(&s, o).map_err(&err)?;
    s.set_handshake_ivl(millis(HANDSHAKE_TIMEOUT))
        .map_err(&err)?;
    let (inner, dir) = Front::inner()?;
    s.bind(&inner).map_err(&err)?;
    let front = Front::start(endpoint, dir, limits(kind, o))?;
    let bound = front.endpoint().to_string();
    Ok((
        Guarded {
            socket: s,
            guard: Guard::Front(front),
        },
        bound,
    ))
}

/// A socket of `kind` connected to `endpoint`; to a `tcp://` endpoint
/// through the guard.
pub fn connect(
    ctx: &zmq::Context,
    kind: zmq::SocketType,
    endpoint: &str,
    o: &SocketOptions,
) -> Result<Guarded, LinkError> {
    guarded(endpoint)?;
    let err = socket_error("cannot connect to", endpoint);
    let s = ctx.socket(kind).map_err(&err)?;
    configure(&s, o).map_err(&err)?;
    s.set_reconnect_ivl(millis(RECONNECT_INTERVAL))
        .map_err(&err)?;
    let dial = Dial::start(endpoint, limits(kind, o))?;
    s.connect(dial.endpoint()).map_err(&err)?;
    Ok(Guarded {
        socket: s,
        guard: Guard::Dial(dial),
    })
}

#[doc(hidden)]
pub use guard::GuardError;

/// Waits up to `timeout` for a message to read; false on timeout or error
/// (an interrupted wait is retried by the caller's loop).
pub fn readable(s: &zmq::Socket, timeout: Duration) -> bool {
    matches!(s.poll(zmq::POLLIN, millis(timeout) as i64), Ok(n) if n > 0)
}

/// A message read without blocking: the frames kept, and how many it had.
pub struct Received {
    pub frames: Vec<Vec<u8>>,
    pub parts: usize,
}

impl Received {
    /// Whether every frame was kept.
    pub fn complete(&self) -> bool {
        self.parts == self.frames.len()
    }

    /// The frames, when the message is a whole two-frame stream message.
    fn stream_frames(&self) -> Result<&[Vec<u8>], DecodeError> {
        if self.complete() && self.parts == 2 {
            Ok(&self.frames)
        } else {
            Err(DecodeError::Undecodable {
                kind: "multipart message",
                reason: format!("{} frames, expected 2 (topic, payload)", self.parts),
            })
        }
    }

    /// The stream message on `M`'s topic that this is, or why not.
    pub fn stream<M: StreamMessage>(&self) -> Result<M, DecodeError> {
        decode_stream(self.stream_frames()?)
    }

    /// The stream message on any topic that this is, or why not.
    pub fn event(&self) -> Result<Event, DecodeError> {
        decode_event(self.stream_frames()?)
    }
}

/// Reads one whole message without blocking; `Ok(None)` when none is
/// waiting. At most `max_parts` frames are kept; the rest are read to the
/// message's end, so the next message starts cleanly, and counted.
pub fn recv(s: &zmq::Socket, max_parts: usize) -> Result<Option<Received>, zmq::Error> {
    let mut frames = Vec::with_capacity(2);
    let mut parts = 0;
    loop {
        let flags = if parts == 0 { zmq::DONTWAIT } else { 0 };
        let msg = match s.recv_msg(flags) {
            Ok(m) => m,
            Err(zmq::Error::EAGAIN) if parts == 0 => return Ok(None),
            Err(e) => return Err(e),
        };
        parts += 1;
        if frames.len() < max_parts {
            frames.push(msg.to_vec());
        }
        if !msg.get_more() {
            return Ok(Some(Received { frames, parts }));
        }
    }
}

/// Sends a stream message's two frames without blocking.
pub fn send_frames(s: &zmq::Socket, [topic, payload]: &[Vec<u8>; 2]) -> Result<(), zmq::Error> {
    s.send(&topic[..], zmq::SNDMORE | zmq::DONTWAIT)?;
    s.send(&payload[..], zmq::DONTWAIT)
}
