//! What a daemon is started with, as flags and files give it: the
//! endpoints it binds, the scene, the planner parameters, the guidance
//! spring, the transport limits and where the run's results go. Nothing
//! here is checked: `Daemon::start` prepares a run from it (see
//! `prepared`), and refuses it there. [`FileConfig`] is the same as an
//! optional TOML file for the binary.

mod file;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

pub use crate::endpoints::Endpoints;
pub use crate::guidance::GuidanceParams;
pub use crate::params::{ParamsError, PlannerParams};
pub use file::FileConfig;

/// Why a configuration is refused, before or while the daemon starts.
/// None of these carries a `source`: each message already says all, and
/// `error: {e:#}` prints it once.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{0}")]
    Params(ParamsError),
    #[error("the status rate must be > 0 Hz, got {0}")]
    StatusRate(f64),
    #[error("--resume needs a checkpoint file (--checkpoint)")]
    ResumeWithoutCheckpoint,
    /// A scene the planner refuses (a start within δ/2 of an obstacle, say).
    #[error("scene {}: {why}", path.display())]
    SceneRefused {
        path: PathBuf,
        why: hrrtc_core::planner::PlannerError,
    },
    #[error("--web {listen}: cannot listen: {why}")]
    WebListen {
        listen: SocketAddr,
        why: std::io::Error,
    },
    #[error("{0}")]
    Keys(hrrtc_link::keys::KeyError),
    #[error("curve_secret and curve_clients go together (device_key needs both)")]
    CurveHalf,
    #[error("checkpoint_every_s (--checkpoint-every) must be from 0.1 to 3600 s, got {0}")]
    CheckpointEvery(f64),
    #[error("stale_after_s must be > 0 and at most 3600, got {0}")]
    StaleAfter(f64),
}

/// A checkpoint period from seconds: 0.1 s to an hour.
pub fn checkpoint_every(s: f64) -> Result<Duration, ConfigError> {
    if s.is_finite() && (0.1..=3600.0).contains(&s) {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(ConfigError::CheckpointEvery(s))
    }
}

/// Everything a daemon starts with. `Default` is the protocol's default
/// endpoints, no scene, planner parameters of the core, nothing written.
#[derive(Clone, Debug)]
pub struct DaemonConfig {
    pub endpoints: Endpoints,
    /// A scene to load before the first request.
    pub scene: Option<PathBuf>,
    /// The only directory `load_scene` reads scenes from (names relative to
    /// it); `None`: the directory of `scene`, else `scenes`.
    pub scene_dir: Option<PathBuf>,
    /// Start planning as soon as the scene is loaded.
    pub start: bool,
    pub params: PlannerParams,
    pub guidance: GuidanceParams,
    /// libzmq closes the connection of a peer that sends a frame larger than
    /// this (bytes), before reading it. Frames between
    /// `hrrtc_proto::MAX_FRAME_BYTES` and this are read and counted as
    /// `oversized` (or answered `bad_request` on the control socket).
    pub max_transport_frame: usize,
    /// No device state for this long makes the link stale.
    pub stale_after: Duration,
    /// Status messages per second on the PUB socket.
    pub status_rate_hz: f64,
    /// The most roadmap nodes; reaching it pauses planning, with
    /// `roadmap_full` in the status. A node with its edges and its place in
    /// the nearest-neighbour index takes about 340 bytes.
    pub max_nodes: usize,
    /// CURVE on every TCP socket: the daemon's keys and the clients it lets
    /// in; `None`: the NULL mechanism (loopback only, unless `--insecure`).
    pub curve: Option<DaemonCurve>,
    /// Devices connected at once over TCP; one by default, so the device
    /// that connected first owns the link and others are refused until it
    /// leaves.
    pub max_devices: usize,
    /// Where the roadmap is checkpointed, and how often; `None`: never.
    pub checkpoint: Option<PathBuf>,
    pub checkpoint_every: Duration,
    /// Continue from the checkpoint, when there is one.
    pub resume: bool,
    /// Where to write the solution path (JSON) when the daemon stops.
    pub path_out: Option<PathBuf>,
    /// Where to write the run summary (JSON) when the daemon stops.
    pub summary_out: Option<PathBuf>,
    /// The web gateway: the page and its WebSocket; `None`: off.
    pub web: Option<crate::web::WebConfig>,
}

/// The default transport frame limit: 16 times the protocol's.
pub const DEFAULT_MAX_TRANSPORT_FRAME: usize = 16 * hrrtc_proto::MAX_FRAME_BYTES;

/// The daemon's CURVE keys and its allow-lists.
#[derive(Clone, Debug)]
pub struct DaemonCurve {
    pub keys: hrrtc_link::guard::curve::KeyPair,
    /// Client keys let in on the publish and control sockets, and on the
    /// device socket when `device` is `None`.
    pub clients: std::collections::HashSet<[u8; 32]>,
    /// The only key that may connect as the device.
    pub device: Option<[u8; 32]>,
}

impl DaemonCurve {
    /// The keys from their files: the daemon's key pair, the allow-list,
    /// and the device's key (Z85 or a file).
    pub fn load(
        secret: &std::path::Path,
        clients: &std::path::Path,
        device: Option<&str>,
    ) -> Result<DaemonCurve, hrrtc_link::keys::KeyError> {
        Ok(DaemonCurve {
            keys: hrrtc_link::keys::load_pair(secret)?,
            clients: hrrtc_link::keys::load_allowed(clients)?,
            device: device.map(hrrtc_link::keys::public_key).transpose()?,
        })
    }

    /// The security of one of the daemon's sockets.
    pub fn security(&self, device_socket: bool) -> hrrtc_link::guard::Security {
        let allowed = match (device_socket, self.device) {
            (true, Some(key)) => [key].into_iter().collect(),
            _ => self.clients.clone(),
        };
        hrrtc_link::guard::Security::Server(std::sync::Arc::new(hrrtc_link::guard::CurveServer {
            keys: self.keys.clone(),
            allowed,
        }))
    }
}

/// How often the roadmap is checkpointed by default.
pub const DEFAULT_CHECKPOINT_EVERY: Duration = Duration::from_secs(5);

/// The default node cap: about a gigabyte of roadmap.
pub const DEFAULT_MAX_NODES: usize = 3_000_000;

impl DaemonConfig {
    /// Where `load_scene` reads from (see [`DaemonConfig::scene_dir`]).
    pub fn scene_dir(&self) -> PathBuf {
        self.scene_dir.clone().unwrap_or_else(|| {
            self.scene
                .as_deref()
                .and_then(|s| s.parent())
                .filter(|d| !d.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("scenes"), PathBuf::from)
        })
    }
}

impl Default for DaemonConfig {
    fn default() -> Self {
        DaemonConfig {
            endpoints: Endpoints::default(),
            scene: None,
            scene_dir: None,
            max_nodes: DEFAULT_MAX_NODES,
            max_devices: 1,
            curve: None,
            checkpoint: None,
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            resume: false,
            start: false,
            params: PlannerParams::default(),
            guidance: GuidanceParams::default(),
            max_transport_frame: DEFAULT_MAX_TRANSPORT_FRAME,
            stale_after: Duration::from_secs_f64(hrrtc_proto::LINK_STALE_AFTER_S),
            status_rate_hz: hrrtc_proto::STATUS_RATE_HZ,
            path_out: None,
            summary_out: None,
            web: None,
        }
    }
}
