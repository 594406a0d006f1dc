//! The guard: a ZMTP-reading relay between every TCP peer and libzmq, so no
//! peer can make a process grow without bound.
//!
//! libzmq queues the frames of an unfinished message without limit (its
//! high-water mark counts whole messages, its maximum message size one
//! frame), and keeps every subscription a SUB sends: one peer sending empty
//! frames marked MORE, or distinct large subscriptions, made libzmq abort
//! with "out of memory". libzmq has no option for either, so the guard
//! enforces them in front of it (docs/DECISIONS.md, "The guard").
//!
//! - A bound socket ([`Front`]): libzmq binds an `ipc://` endpoint in a
//!   private directory, the guard listens on the TCP endpoint and relays
//!   each accepted connection to it.
//! - A connecting socket ([`Dial`]): libzmq connects to the guard's `ipc://`
//!   endpoint, and the guard dials the TCP peer for each connection.
//!
//! Either way the peer's bytes go through a [`zmtp::Reader`] before libzmq
//! sees them, and a connection that breaks a limit is closed and counted.
//! Connections are capped per socket and per peer address; a connection
//! that has spent half a second in its handshake is the first to go when
//! the cap is reached, so a flood of half-open connections cannot lock out
//! a real peer, nor a stream of new ones evict a real peer mid-handshake.
//! A peer that takes nothing for 10 s is closed.
//!
//! The relays run as tasks on one tokio runtime thread per process
//! (`hrrtc-guard`), never on the threads that own the sockets.
//!
//! The crate depends on no other hrrtc crate and not on libzmq: it reads
//! and writes bytes, and takes CURVE keys as raw 32-byte arrays (their Z85
//! text form belongs to whoever reads key files).
//!
//! - [`zmtp`]: ZMTP 3 framing, the [`Rules`] and the [`zmtp::Reader`].
//! - [`curve`]: CurveZMQ's commands, as pure functions on bytes.
//! - `secure`: one CURVE connection, its handshake and then its messages.
//! - `relay`: one NULL connection.
//! - `front` and `dial`: the guards of a bound and of a connecting socket;
//!   `accept`, `gate` and `endpoint` what they share.
//! - [`Counters`]: what each socket let in and refused; [`droplog`]: at
//!   most one warning a second about it.
//! - [`fuzz`]: the fuzzer's harness, which an ordinary test also runs.

mod accept;
mod counters;
pub mod curve;
mod dial;
pub mod droplog;
mod endpoint;
mod front;
pub mod fuzz;
mod gate;
mod relay;
mod secure;
pub mod zmtp;

use std::sync::{Arc, OnceLock};
use std::time::Duration;

pub use counters::{total, Counters, Counts};
pub use dial::Dial;
pub use front::{Front, InnerDir};
pub use relay::{Ending, Handshake};
pub use secure::{CurveClient, CurveServer};
pub use zmtp::{Breach, Rules};

/// How a guarded socket's peers are authenticated.
#[derive(Clone, Debug, Default)]
pub enum Security {
    /// ZMTP's NULL mechanism: no authentication, no encryption.
    #[default]
    Null,
    /// CURVE, this side the server (a bound socket).
    Server(Arc<CurveServer>),
    /// CURVE, this side the client (a connecting socket).
    Client(Arc<CurveClient>),
}

/// Why a guard could not start.
#[derive(Debug, thiserror::Error)]
pub enum GuardError {
    #[error("{endpoint}: {reason}")]
    Endpoint { endpoint: String, reason: String },
    #[error("{what} {at}: {source}")]
    Io {
        what: &'static str,
        at: String,
        source: std::io::Error,
    },
}

/// Connection limits of one guarded socket, and its security.
#[derive(Clone)]
pub struct Limits {
    pub rules: Rules,
    pub security: Security,
    /// Connections open at once.
    pub max_connections: usize,
    /// Connections open at once from one address.
    pub max_per_peer: usize,
    /// How long a peer has for its greeting and handshake command.
    pub handshake: Duration,
}

/// The runtime the relays run on, started by the first guard.
fn runtime() -> &'static tokio::runtime::Runtime {
    static RUNTIME: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    RUNTIME.get_or_init(|| {
        tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .max_blocking_threads(2)
            .thread_name("hrrtc-guard")
            .enable_io()
            .enable_time()
            .build()
            .expect("the guard's runtime starts (a thread and an epoll instance)")
    })
}
