//! What a daemon is started with: the endpoints it binds, the scene, the
//! planner parameters (the ones `set_params` changes at run time), the
//! guidance spring, the transport limits and where the run's results go.
//! [`FileConfig`] is the same as an optional TOML file for the binary.

use std::path::PathBuf;
use std::time::Duration;

use hrrtc_core::contact::EllipseParams;
use hrrtc_core::contact::DEFAULT_CONTACT_THRESHOLD;
use hrrtc_core::contact::{Alpha, InteractiveSettings};
use hrrtc_core::contact::{ShooterKind, ShooterParams};
use hrrtc_core::planner::PlannerSettings;
use hrrtc_core::scene::Scene;
use hrrtc_core::Real;
use hrrtc_link::convert::wide;
use hrrtc_proto::{ContactRule, ParamValues, Params, Shooter};
use serde::{Deserialize, Serialize};

/// The three endpoints the daemon binds. A port of `*` (e.g.
/// `tcp://127.0.0.1:*`) binds a free port; [`crate::DaemonHandle::endpoints`]
/// then tells which.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Endpoints {
    /// SUB: device states in.
    pub device: String,
    /// PUB: feedback, status, roadmap deltas and the path out.
    pub publish: String,
    /// ROUTER (answering as REP does): control requests.
    pub control: String,
}

impl Default for Endpoints {
    fn default() -> Self {
        Endpoints {
            device: hrrtc_proto::DEVICE_ENDPOINT.into(),
            publish: hrrtc_proto::PUBLISH_ENDPOINT.into(),
            control: hrrtc_proto::CONTROL_ENDPOINT.into(),
        }
    }
}

impl Endpoints {
    /// Three free ports on the loopback interface, as tests and embedded
    /// daemons want.
    pub fn loopback_any_port() -> Self {
        let any = || "tcp://127.0.0.1:*".to_string();
        Endpoints {
            device: any(),
            publish: any(),
            control: any(),
        }
    }
}

/// The planner parameters of the protocol's `set_params`, with their values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerParams {
    /// α: outside contact, the probability of a random sample.
    pub alpha: Alpha,
    pub shooter: Shooter,
    /// Whether touching an obstacle switches to contact sampling.
    pub contact: bool,
    /// Ellipse area per newton of ‖f_u‖ (m²/N).
    pub ellipse_gain: f64,
    pub ellipse_min_area: f64,
    pub ellipse_max_area: f64,
    /// Applied at the next start from scratch.
    pub seed: u64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        let e = EllipseParams::default();
        PlannerParams {
            alpha: InteractiveSettings::default().alpha,
            shooter: Shooter::Hrrtc,
            contact: true,
            ellipse_gain: wide(e.gain),
            ellipse_min_area: wide(e.min_area),
            ellipse_max_area: wide(e.max_area),
            seed: 1,
        }
    }
}

impl PlannerParams {
    /// These parameters changed by a `set_params` request (already checked
    /// for types and ranges by the protocol), or why the result is refused.
    pub fn with(&self, p: &Params) -> Result<PlannerParams, String> {
        // The given values first, with the protocol's messages; then the
        // merged set, for the two area limits' order.
        p.check().map_err(|e| e.to_string())?;
        let mut n = self.clone();
        if let Some(a) = p.alpha {
            n.alpha = Alpha::new(a).map_err(|e| e.to_string())?;
        }
        n.shooter = p.shooter.unwrap_or(n.shooter);
        n.contact = p.contact.unwrap_or(n.contact);
        n.ellipse_gain = p.ellipse_gain.unwrap_or(n.ellipse_gain);
        n.ellipse_min_area = p.ellipse_min_area.unwrap_or(n.ellipse_min_area);
        n.ellipse_max_area = p.ellipse_max_area.unwrap_or(n.ellipse_max_area);
        n.seed = p.seed.unwrap_or(n.seed);
        n.check()?;
        Ok(n)
    }

    /// The ranges of PROTOCOL.md section 10, for values from flags or files:
    /// the protocol's own check of `set_params`, on every value.
    pub fn check(&self) -> Result<(), String> {
        Params {
            alpha: Some(self.alpha.get()),
            ellipse_gain: Some(self.ellipse_gain),
            ellipse_min_area: Some(self.ellipse_min_area),
            ellipse_max_area: Some(self.ellipse_max_area),
            contact: Some(self.contact),
            shooter: Some(self.shooter),
            seed: Some(self.seed),
        }
        .check()
        .map_err(|e| e.to_string())
    }

    /// The contact shooter in effect: none when contact sampling is off.
    pub fn shooter_kind(&self) -> ShooterKind {
        match (self.contact, self.shooter) {
            (false, _) | (_, Shooter::None) => ShooterKind::None,
            (true, Shooter::Hrrtc) => ShooterKind::Hrrtc,
            (true, Shooter::Irrtc) => ShooterKind::Irrtc,
        }
    }

    pub fn ellipse(&self) -> EllipseParams {
        EllipseParams {
            gain: self.ellipse_gain as Real,
            min_area: self.ellipse_min_area as Real,
            max_area: self.ellipse_max_area as Real,
            ..EllipseParams::default()
        }
    }

    pub fn interactive(&self) -> InteractiveSettings {
        InteractiveSettings {
            alpha: self.alpha,
            shooter: self.shooter_kind(),
            shooter_params: ShooterParams::default(),
            ellipse: self.ellipse(),
            device_min_motion: None,
        }
    }

    /// Every parameter's value, as `get_params` returns them: these, then
    /// the fixed ones of the core's defaults and the scene's δ.
    pub fn values(&self, scene: Option<&Scene>) -> ParamValues {
        let e = self.ellipse();
        let shooter = ShooterParams::default();
        ParamValues {
            alpha: self.alpha.get(),
            ellipse_gain: self.ellipse_gain,
            ellipse_min_area: self.ellipse_min_area,
            ellipse_max_area: self.ellipse_max_area,
            contact: self.contact,
            shooter: self.shooter,
            seed: self.seed,
            ellipse_max_phi: wide(e.max_phi),
            contact_threshold: wide(DEFAULT_CONTACT_THRESHOLD),
            contact_band: wide(shooter.tolerance),
            contact_rule: ContactRule::FollowSurfaces,
            resolution: scene.map(|s| wide(self.planner(s).resolution)),
            yaw_spread: wide(shooter.yaw_spread),
            tilt_spread: wide(shooter.tilt_spread),
        }
    }

    pub fn planner(&self, scene: &Scene) -> PlannerSettings {
        PlannerSettings {
            seed: self.seed,
            ..PlannerSettings::for_scene(scene)
        }
    }
}

/// The guidance spring that pulls the operator's part towards the solution
/// path once there is one (see [`crate::guidance`] for the law).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GuidanceParams {
    /// Pull towards the nearest point of the path per metre away (N/m).
    pub stiffness: f64,
    /// Constant push along the path towards the goal (N), faded out over the
    /// last `fade_length` metres.
    pub along: f64,
    pub fade_length: f64,
    /// The force is clamped to this magnitude (N).
    pub max_force: f64,
    /// Twist towards the path's orientation there, per radian (N·m/rad).
    pub angular_stiffness: f64,
    /// The torque is clamped to this magnitude (N·m).
    pub max_torque: f64,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        GuidanceParams {
            stiffness: 200.0,
            along: 1.0,
            fade_length: 0.05,
            max_force: 5.0,
            angular_stiffness: 0.5,
            max_torque: 0.2,
        }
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

/// The binary's optional TOML configuration file: every key is optional and
/// command-line flags override it. Unknown keys are refused, so a misspelt
/// setting is never ignored.
///
/// ```toml
/// scene = "scenes/wall_hole.toml"
/// start = true
/// device = "tcp://0.0.0.0:5560"
/// alpha = 0.3
/// shooter = "hrrtc"
/// seed = 7
/// path_out = "path.json"
/// summary_out = "summary.json"
/// [guidance]
/// max_force = 3.0
/// ```
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileConfig {
    pub scene: Option<PathBuf>,
    pub scene_dir: Option<PathBuf>,
    pub max_nodes: Option<usize>,
    pub max_devices: Option<usize>,
    pub checkpoint: Option<PathBuf>,
    pub checkpoint_every_s: Option<f64>,
    pub curve_secret: Option<PathBuf>,
    pub curve_clients: Option<PathBuf>,
    pub device_key: Option<String>,
    pub start: Option<bool>,
    pub device: Option<String>,
    pub publish: Option<String>,
    pub control: Option<String>,
    pub alpha: Option<f64>,
    pub shooter: Option<Shooter>,
    pub contact: Option<bool>,
    pub ellipse_gain: Option<f64>,
    pub ellipse_min_area: Option<f64>,
    pub ellipse_max_area: Option<f64>,
    pub seed: Option<u64>,
    pub max_transport_frame: Option<usize>,
    pub stale_after_s: Option<f64>,
    pub path_out: Option<PathBuf>,
    pub summary_out: Option<PathBuf>,
    pub guidance: Option<GuidanceParams>,
}

/// A checkpoint period from seconds: 0.1 s to an hour.
pub fn checkpoint_every(s: f64) -> Result<Duration, String> {
    if s.is_finite() && (0.1..=3600.0).contains(&s) {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(format!(
            "checkpoint_every_s (--checkpoint-every) must be from 0.1 to 3600 s, got {s}"
        ))
    }
}

impl FileConfig {
    /// `config` with this file's settings applied over it.
    pub fn apply(self, mut config: DaemonConfig) -> Result<DaemonConfig, String> {
        let params = config.params.with(&Params {
            alpha: self.alpha,
            ellipse_gain: self.ellipse_gain,
            ellipse_min_area: self.ellipse_min_area,
            ellipse_max_area: self.ellipse_max_area,
            contact: self.contact,
            shooter: self.shooter,
            seed: self.seed,
        })?;
        config.params = params;
        config.scene = self.scene.or(config.scene);
        config.scene_dir = self.scene_dir.or(config.scene_dir);
        config.max_nodes = self.max_nodes.unwrap_or(config.max_nodes);
        config.max_devices = self.max_devices.unwrap_or(config.max_devices);
        config.checkpoint = self.checkpoint.or(config.checkpoint);
        match (&self.curve_secret, &self.curve_clients) {
            (Some(secret), Some(clients)) => {
                config.curve = Some(
                    DaemonCurve::load(secret, clients, self.device_key.as_deref())
                        .map_err(|e| e.to_string())?,
                )
            }
            (None, None) if self.device_key.is_none() => {}
            _ => {
                return Err(
                    "curve_secret and curve_clients go together (device_key needs both)".into(),
                )
            }
        }
        if let Some(s) = self.checkpoint_every_s {
            config.checkpoint_every = checkpoint_every(s)?;
        }
        config.start = self.start.unwrap_or(config.start);
        let e = &mut config.endpoints;
        e.device = self.device.unwrap_or(e.device.clone());
        e.publish = self.publish.unwrap_or(e.publish.clone());
        e.control = self.control.unwrap_or(e.control.clone());
        config.max_transport_frame = self
            .max_transport_frame
            .unwrap_or(config.max_transport_frame);
        if let Some(s) = self.stale_after_s {
            if !(s.is_finite() && s > 0.0 && s <= 3600.0) {
                return Err(format!(
                    "stale_after_s must be > 0 and at most 3600, got {s}"
                ));
            }
            config.stale_after = Duration::from_secs_f64(s);
        }
        config.path_out = self.path_out.or(config.path_out);
        config.summary_out = self.summary_out.or(config.summary_out);
        config.guidance = self.guidance.unwrap_or(config.guidance);
        Ok(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_params_checks_the_merged_ellipse_clamps() {
        let p = PlannerParams::default();
        let bigger_min = Params {
            ellipse_min_area: Some(p.ellipse_max_area * 2.0),
            ..Params::default()
        };
        assert!(p.with(&bigger_min).is_err());
        let alpha = Params {
            alpha: Some(0.5),
            ..Params::default()
        };
        assert_eq!(p.with(&alpha).unwrap().alpha.get(), 0.5);
    }

    #[test]
    fn contact_off_means_no_contact_shooter() {
        let p = PlannerParams {
            contact: false,
            ..PlannerParams::default()
        };
        assert_eq!(p.shooter_kind(), ShooterKind::None);
        assert_eq!(PlannerParams::default().shooter_kind(), ShooterKind::Hrrtc);
    }

    #[test]
    fn a_config_file_is_strict_and_applies_over_the_defaults() {
        let f: FileConfig = toml::from_str("alpha = 0.4\nseed = 3\n").unwrap();
        let c = f.apply(DaemonConfig::default()).unwrap();
        assert_eq!((c.params.alpha.get(), c.params.seed), (0.4, 3));
        assert!(toml::from_str::<FileConfig>("alpah = 0.4\n").is_err());
    }
}
