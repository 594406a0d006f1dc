//! The link between the planner daemon `hrrtcd` and the programs that talk to
//! it (the virtual arm, the command line, tests), so that both ends of a
//! socket are built the same way (protocol: `proto/PROTOCOL.md`).
//!
//! - [`socket`]: sockets with the defences against hostile peers, bound or
//!   connected, and whole-message receive with a cap on the frames kept.
//! - [`guard`]: the ZMTP-reading relay in front of every TCP socket, which
//!   bounds what one peer can make libzmq hold (the `hrrtc-guard` crate).
//! - [`keys`]: CURVE key files (`hrrtc keygen`) and allow-lists, and
//!   [`z85`], their text form.
//! - [`droplog`]: at most one warning a second for refused input (from
//!   `hrrtc-guard`, which rate-limits its own warnings with it).
//! - [`control`]: a control client (REQ, lazy pirate, ids checked).
//! - [`device`]: a device publisher (PUB on the device endpoint).
//! - [`convert`]: the wire's `f64` poses and vectors from and to the core's
//!   `f32` types, without single-precision noise in what goes out.
//! - [`logging`]: the programs' log set-up and command-line reading.
//! - `testing`, `attack` and `pyenv` (feature `test-util`): waiting for a
//!   condition, watching the daemon's streams, raw ZMTP attacks, a Python
//!   with the tests' packages.
//!
//! The planner core stays free of sockets; this crate sits above it and the
//! wire types, and below the daemon, the arm and the command line.

#[cfg(feature = "test-util")]
pub mod attack;
pub mod control;
pub mod convert;
pub mod device;
pub mod guard;
pub mod keys;
pub mod logging;
pub mod process;
#[cfg(feature = "test-util")]
pub mod pyenv;
pub mod socket;
#[cfg(feature = "test-util")]
pub mod testing;
pub mod z85;

/// Rate-limited drop warnings live with the guard, their first user.
pub use hrrtc_guard::droplog;

pub use control::ControlClient;
pub use device::DevicePublisher;
pub use droplog::DropLog;
pub use socket::{Received, SocketOptions};

use std::time::Duration;

/// Why a link operation failed.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("{what} {endpoint}: {source}")]
    Socket {
        what: &'static str,
        endpoint: String,
        source: zmq::Error,
    },
    #[error("no reply from {endpoint} within {timeout:?}: is hrrtcd running there?")]
    NoReply { endpoint: String, timeout: Duration },
    #[error(
        "protocol version mismatch: this side speaks {}, the other {theirs} ({message})",
        hrrtc_proto::PROTOCOL_VERSION
    )]
    Version { theirs: String, message: String },
    #[error("{cmd} refused: {code}: {message}")]
    Refused {
        cmd: &'static str,
        code: hrrtc_proto::ErrorCode,
        message: String,
    },
    #[error("bad reply from {endpoint}: {reason}")]
    BadReply { endpoint: String, reason: String },
    #[error(transparent)]
    Guard(#[from] guard::GuardError),
    #[error("not sent: {0}")]
    Encode(#[from] hrrtc_proto::EncodeError),
    #[error(
        "{endpoint}: only tcp:// endpoints are guarded (the limits on frames, messages and \
         subscriptions, and CURVE); use tcp://127.0.0.1:PORT on one machine"
    )]
    Unguarded { endpoint: String },
}

/// The error of a socket call on `endpoint`, for `map_err`.
pub fn socket_error<'a>(
    what: &'static str,
    endpoint: &'a str,
) -> impl Fn(zmq::Error) -> LinkError + 'a {
    move |source| LinkError::Socket {
        what,
        endpoint: endpoint.to_string(),
        source,
    }
}
