//! Everything that can be wrong with a scene, worded for the person who wrote it.
//!
//! Each message carries its cause in its own text (the fields are named
//! `cause`, not `source`), so printing an error chain does not repeat it.

use std::path::{Path, PathBuf};

use crate::geometry::mesh::MeshError;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene {path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("scene {path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("scene {path}: {cause}")]
    Mesh { path: PathBuf, cause: MeshError },
    #[error("scene {path}: {what}: {message}")]
    Invalid {
        path: PathBuf,
        what: String,
        message: String,
    },
    #[error("scene {path}: the {which} pose is outside the bounds {min:?} .. {max:?}")]
    OutOfBounds {
        path: PathBuf,
        which: &'static str,
        min: [f32; 3],
        max: [f32; 3],
    },
    #[error("scene {path}: the {which} pose collides with obstacle '{obstacle}'")]
    InCollision {
        path: PathBuf,
        which: &'static str,
        obstacle: String,
    },
}

impl SceneError {
    /// The same error with every file named relative to `root` (those
    /// outside it by their file name only), for a reply to a remote peer.
    pub fn relative_to(self, root: &Path) -> SceneError {
        let r = |p: PathBuf| crate::files::relative(p, root);
        match self {
            SceneError::Io { path, cause } => SceneError::Io {
                path: r(path),
                cause,
            },
            SceneError::Toml { path, message } => SceneError::Toml {
                path: r(path),
                message,
            },
            SceneError::Mesh { path, cause } => SceneError::Mesh {
                path: r(path),
                cause: cause.relative_to(root),
            },
            SceneError::Invalid {
                path,
                what,
                message,
            } => SceneError::Invalid {
                path: r(path),
                what,
                message,
            },
            SceneError::OutOfBounds {
                path,
                which,
                min,
                max,
            } => SceneError::OutOfBounds {
                path: r(path),
                which,
                min,
                max,
            },
            SceneError::InCollision {
                path,
                which,
                obstacle,
            } => SceneError::InCollision {
                path: r(path),
                which,
                obstacle,
            },
        }
    }
}
