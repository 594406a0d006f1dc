//! Why a daemon could not start or finish, as [`crate::Daemon::start`] and
//! [`crate::DaemonHandle::join`] report it.

use std::path::PathBuf;

use crate::checkpoint;
use crate::config;
use crate::planner;

/// Why a daemon could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// No `source`: the message says all, once.
    #[error("invalid configuration: {0}")]
    Config(config::ConfigError),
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
    Resume {
        path: PathBuf,
        why: planner::ResumeError,
    },
    #[error("cannot start a thread: {0}")]
    Thread(std::io::Error),
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}
