//! The planner parameters that `set_params` changes at run time: their
//! values, their ranges (PROTOCOL.md section 10) and what the core makes of
//! them. The planner thread owns the current set; the others read it as an
//! `Arc` it swaps on each change.

use hrrtc_core::contact::EllipseParams;
use hrrtc_core::contact::DEFAULT_CONTACT_THRESHOLD;
use hrrtc_core::contact::{Alpha, Extensions, InteractiveSettings};
use hrrtc_core::contact::{ShooterKind, ShooterParams};
use hrrtc_core::planner::PlannerSettings;
use hrrtc_core::scene::Scene;
use hrrtc_core::Real;
use hrrtc_link::convert::wide;
use hrrtc_proto::{ContactRule, Invalid, ParamValues, Params, Shooter};
use serde::{Deserialize, Serialize};

/// Why a set of parameters is refused: the protocol's own check, whose
/// ranges are each parameter's one check (`hrrtc-params`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamsError {
    #[error("{0}")]
    Protocol(Invalid),
    #[error(transparent)]
    Range(#[from] hrrtc_core::contact::ParamError),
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
    pub fn with(&self, p: &Params) -> Result<PlannerParams, ParamsError> {
        // The given values first, with the protocol's words; then the
        // merged set, for the two area limits' order.
        p.check().map_err(ParamsError::Protocol)?;
        let mut n = self.clone();
        if let Some(a) = p.alpha {
            n.alpha = Alpha::new(a)?;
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
    pub fn check(&self) -> Result<(), ParamsError> {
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
        .map_err(ParamsError::Protocol)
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
            extensions: Extensions::default(),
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
}
