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
//! Between them: latest-value slots (`latest`) where only the newest
//! matters, bounded channels that are offered to without blocking elsewhere,
//! and `shared` state for the status. The sockets are made by `hrrtc-link`,
//! the same on both ends of the link; [`guidance`] is the spring law that
//! leads the operator along the solution.
//!
//! Embedding: [`Daemon::start`] with a [`DaemonConfig`] returns a
//! [`DaemonHandle`] to read the status, stop, and [`DaemonHandle::join`].

pub mod checkpoint;
pub mod config;
mod control;
mod daemon;
mod device;
pub mod guidance;
mod latest;
mod operator;
mod planner;
mod publisher;
mod scene_wire;
mod shared;
pub mod web;

/// The most frames the daemon keeps of one message: its messages have at
/// most three (a control request behind its envelope), and a longer one is
/// read to its end and refused.
const MAX_PARTS: usize = 8;

use std::path::PathBuf;

pub use config::{DaemonConfig, Endpoints, FileConfig, GuidanceParams, PlannerParams};
pub use control::SERVER;
pub use daemon::{Daemon, DaemonHandle, Stopper, Summary};

/// Why a daemon could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("cannot load scene {}: {source}", path.display())]
    Scene {
        path: PathBuf,
        source: hrrtc_core::scene::SceneError,
    },
    #[error(transparent)]
    Link(#[from] hrrtc_link::LinkError),
    #[error(transparent)]
    Checkpoint(#[from] checkpoint::CheckpointError),
    #[error("cannot resume {}: {why}", path.display())]
    Resume { path: PathBuf, why: String },
    #[error("cannot start a thread: {0}")]
    Thread(std::io::Error),
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}
