//! A run prepared from a [`DaemonConfig`]: every setting checked once and
//! turned into what the threads take (as ripgrep turns its low-level flags
//! into high-level arguments). The checks come in the order they always
//! have, so the first error a bad configuration gets is the same: the
//! parameters, the status rate, the checkpoint, the scene (read, then the
//! planner's own checks), the checkpoint against the scene. Nothing is bound
//! or started here: [`crate::Daemon::start`] then only binds and spawns.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use hrrtc_core::scene::Scene;
use hrrtc_link::guard::{CurveClient, Security};

use crate::checkpoint::Checkpoint;
use crate::config::{ConfigError, DaemonConfig, DaemonCurve};
use crate::endpoints::Endpoints;
use crate::error::DaemonError;
use crate::guidance::GuidanceParams;
use crate::params::PlannerParams;
use crate::planner::Resumed;
use crate::scene::{planner_check, SceneCtx};
use crate::web::WebConfig;

/// Everything the daemon needs to bind its sockets and start its threads.
pub struct PreparedRun {
    pub endpoints: Endpoints,
    pub transport: Transport,
    pub scene: Option<Arc<SceneCtx>>,
    /// `load_scene` reads only below it.
    pub scene_dir: PathBuf,
    pub params: PlannerParams,
    pub start: bool,
    /// The checkpoint's run, rebuilt on `scene`.
    pub resumed: Option<Resumed>,
    pub checkpoint: Option<CheckpointPlan>,
    pub guidance: GuidanceParams,
    pub stale_after: Duration,
    /// The period of the status on the PUB socket.
    pub status_every: Duration,
    pub max_nodes: usize,
    pub web: Option<WebPlan>,
    pub outputs: Outputs,
}

/// How the three sockets are made.
pub struct Transport {
    pub max_frame: usize,
    pub max_devices: usize,
    /// With the web gateway's key among the clients when there is one.
    pub curve: Option<DaemonCurve>,
}

/// Where and how often the roadmap is checkpointed.
pub struct CheckpointPlan {
    pub path: PathBuf,
    pub every: Duration,
    /// The checkpoint resumed, which the checkpoint thread starts from.
    pub resumed: Option<Checkpoint>,
}

/// The web gateway, and how it connects to the daemon's own sockets.
pub struct WebPlan {
    pub config: WebConfig,
    pub security: Security,
}

/// Where the run's results are written when the daemon stops.
pub struct Outputs {
    pub path: Option<PathBuf>,
    pub summary: Option<PathBuf>,
}

impl PreparedRun {
    pub fn new(config: DaemonConfig) -> Result<PreparedRun, DaemonError> {
        let invalid = DaemonError::Config;
        config
            .params
            .check()
            .map_err(|e| invalid(ConfigError::Params(e)))?;
        let rate = config.status_rate_hz;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(invalid(ConfigError::StatusRate(rate)));
        }
        let checkpoint = load_checkpoint(&config)?;
        // A checkpoint names its scene; --scene, when given, must be it.
        let scene_path = config
            .scene
            .clone()
            .or_else(|| checkpoint.as_ref().map(|c| c.run.scene_path.clone()));
        let scene = match &scene_path {
            Some(path) => Some(Arc::new(load_scene(path, &config.params)?)),
            None => None,
        };
        let resumed = match (&checkpoint, &scene) {
            (Some(c), Some(ctx)) => {
                Some(Resumed::new(ctx, c).map_err(|why| DaemonError::Resume {
                    path: config.checkpoint.clone().unwrap_or_default(),
                    why,
                })?)
            }
            _ => None,
        };
        let scene_dir = config.scene_dir();
        let DaemonConfig {
            endpoints,
            params,
            start,
            guidance,
            max_transport_frame,
            stale_after,
            max_nodes,
            curve,
            max_devices,
            checkpoint: checkpoint_path,
            checkpoint_every,
            path_out,
            summary_out,
            web,
            ..
        } = config;
        let checkpoint = checkpoint_path.map(|path| CheckpointPlan {
            path,
            every: checkpoint_every,
            resumed: checkpoint,
        });
        let (curve, web) = gateway(curve, web);
        Ok(PreparedRun {
            endpoints,
            transport: Transport {
                max_frame: max_transport_frame,
                max_devices,
                curve,
            },
            scene,
            scene_dir,
            params,
            start,
            resumed,
            checkpoint,
            guidance,
            stale_after,
            status_every: Duration::from_secs_f64(1.0 / rate),
            max_nodes,
            web,
            outputs: Outputs {
                path: path_out,
                summary: summary_out,
            },
        })
    }
}

/// The checkpoint to resume, if `--resume` and there is one.
fn load_checkpoint(config: &DaemonConfig) -> Result<Option<Checkpoint>, DaemonError> {
    match (&config.checkpoint, config.resume) {
        (Some(path), true) => {
            let c = Checkpoint::load(path, config.max_nodes)?;
            if c.is_none() {
                tracing::info!(file = %path.display(), "--resume: no checkpoint yet, starting afresh");
            }
            Ok(c)
        }
        (None, true) => Err(DaemonError::Config(ConfigError::ResumeWithoutCheckpoint)),
        _ => Ok(None),
    }
}

/// The scene at `path`, with the checks `load_scene` makes: a scene the
/// planner refuses (a start within δ/2 of an obstacle, say) is refused
/// here, not later by `start`.
fn load_scene(path: &std::path::Path, params: &PlannerParams) -> Result<SceneCtx, DaemonError> {
    let scene = Scene::load(path).map_err(|source| DaemonError::Scene {
        path: path.to_owned(),
        source,
    })?;
    planner_check(&scene, params).map_err(|why| {
        DaemonError::Config(ConfigError::SceneRefused {
            path: path.to_owned(),
            why,
        })
    })?;
    Ok(SceneCtx::new(scene, path))
}

/// The web gateway connects to the daemon's own sockets with the daemon's
/// own keys: they are let in, and it authenticates with them.
fn gateway(
    curve: Option<DaemonCurve>,
    web: Option<WebConfig>,
) -> (Option<DaemonCurve>, Option<WebPlan>) {
    let curve = curve.map(|mut c| {
        if web.is_some() {
            c.clients.insert(c.keys.public);
        }
        c
    });
    let web = web.map(|config| WebPlan {
        config,
        security: curve.as_ref().map_or(Security::Null, |c| {
            Security::Client(Arc::new(CurveClient {
                keys: c.keys.clone(),
                server: c.keys.public,
            }))
        }),
    });
    (curve, web)
}
