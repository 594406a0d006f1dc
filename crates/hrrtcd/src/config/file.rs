//! The binary's optional TOML file: the same settings as the flags, each
//! optional, applied over a [`DaemonConfig`].

use std::path::PathBuf;
use std::time::Duration;

use hrrtc_proto::{Params, Shooter};
use serde::Deserialize;

use super::{checkpoint_every, ConfigError, DaemonConfig, DaemonCurve, GuidanceParams};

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

impl FileConfig {
    /// `config` with this file's settings applied over it.
    pub fn apply(self, mut config: DaemonConfig) -> Result<DaemonConfig, ConfigError> {
        let params = config
            .params
            .with(&Params {
                alpha: self.alpha,
                ellipse_gain: self.ellipse_gain,
                ellipse_min_area: self.ellipse_min_area,
                ellipse_max_area: self.ellipse_max_area,
                contact: self.contact,
                shooter: self.shooter,
                seed: self.seed,
            })
            .map_err(ConfigError::Params)?;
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
                        .map_err(ConfigError::Keys)?,
                )
            }
            (None, None) if self.device_key.is_none() => {}
            _ => return Err(ConfigError::CurveHalf),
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
                return Err(ConfigError::StaleAfter(s));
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
    fn a_config_file_is_strict_and_applies_over_the_defaults() {
        let f: FileConfig = toml::from_str("alpha = 0.4\nseed = 3\n").unwrap();
        let c = f.apply(DaemonConfig::default()).unwrap();
        assert_eq!((c.params.alpha.get(), c.params.seed), (0.4, 3));
        assert!(toml::from_str::<FileConfig>("alpah = 0.4\n").is_err());
    }
}
