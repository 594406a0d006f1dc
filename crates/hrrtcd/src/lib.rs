//! `hrrtcd`, the H-RRT-C planner daemon: the core's interactive planner
//! behind ZeroMQ sockets, for a haptic device or VR front end on another
//! computer (paper, section IV; the protocol is `proto/PROTOCOL.md`).
//!
//! Threads, named as in the paper:
//! - [`device`]: DeviceThread, the SUB socket: decode, validate, count
//!   drops and sequence gaps, keep the newest state;
//! - [`operator`]: OperatorThread, the operator state at device rate, the
//!   feedback for each state, and the link's staleness;
//! - [`planner`]: the InteractivePlanner on its own thread, on the newest
//!   operator state, never waiting for the network;
//! - [`publisher`]: the PUB socket (feedback, status, roadmap, path);
//! - [`control`]: the control socket (REQ/REP semantics), one
//!   structured reply per request;
//! - [`checkpoint`]: the roadmap written periodically and atomically, off
//!   the planner thread, for `--resume`;
//! - [`web`]: with `--web`, the browser front end and its WebSocket, a
//!   protocol client of the daemon's own sockets.
//!
//! Between them: latest-value slots ([`latest`]) where only the newest
//! matters, bounded channels that are offered to without blocking
//! elsewhere, and for the status what each thread publishes and alone
//! writes (the planner's board, the device counters, the link's report, the
//! gateway's counters), which [`status`] puts together. One broadcast
//! signal ([`shutdown`]) stops them all. A run is prepared from its
//! [`DaemonConfig`] before anything is bound (`prepared`). The sockets are
//! made by `hrrtc-link`, the same on both ends of the link; [`guidance`] is
//! the spring law that leads the operator along the solution.
//!
//! Embedding: [`Daemon::start`] with a [`DaemonConfig`] returns a
//! [`DaemonHandle`] to read the status, stop, and [`DaemonHandle::join`].

pub mod checkpoint;
mod clock;
pub mod config;
mod control;
mod daemon;
mod device;
mod endpoints;
mod error;
pub mod guidance;
mod latest;
mod operator;
mod outgoing;
mod params;
mod planner;
mod prepared;
mod publisher;
mod scene;
mod scene_wire;
mod shutdown;
mod sockets;
mod status;
mod summary;
pub mod web;

/// The most frames the daemon keeps of one message: its messages have at
/// most three (a control request behind its envelope), and a longer one is
/// read to its end and refused.
const MAX_PARTS: usize = 8;

pub use config::{DaemonConfig, Endpoints, FileConfig, GuidanceParams, PlannerParams};
pub use control::SERVER;
pub use daemon::{Daemon, DaemonHandle, Stopper};
pub use error::DaemonError;
pub use summary::Summary;
