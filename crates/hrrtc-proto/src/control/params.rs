//! `set_params` and `get_params`: the planner parameters a client may
//! change ([`Params`], every key optional), every parameter's value
//! ([`ParamValues`], the changeable ones and the fixed ones), and the two
//! enums they carry, [`Shooter`] and [`ContactRule`] (PROTOCOL.md section 10).

use hrrtc_params::{Alpha, EllipseGain, EllipseMaxArea, EllipseMinArea};
use serde::{Deserialize, Serialize};

use crate::validate::{self as check, invalid, Invalid, Problem};

/// Planner parameters for `set_params`; an absent (or nil) one is unchanged.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Params {
    /// α, in [0, 1]: the share of machine (random) iterations, in contact
    /// too (paper, algorithm 2; PROTOCOL.md section 7, α in practice).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Ellipse area per newton of operator force (m²/N, > 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipse_gain: Option<f64>,
    /// The smallest ellipse area (m², ≥ 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipse_min_area: Option<f64>,
    /// The largest ellipse area (m², > 0, ≥ the smallest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipse_max_area: Option<f64>,
    /// Whether touching an obstacle switches the planner to contact sampling.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<bool>,
    /// How contact configurations are drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shooter: Option<Shooter>,
    /// The seed of the planner's random source, applied at the next start
    /// from scratch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

impl Params {
    /// The argument keys of `set_params`.
    pub const FIELDS: [&'static str; 7] = [
        "alpha",
        "ellipse_gain",
        "ellipse_min_area",
        "ellipse_max_area",
        "contact",
        "shooter",
        "seed",
    ];

    /// The ranges of PROTOCOL.md section 10 for the values given (each
    /// parameter's one check, in `hrrtc-params`), and the two area limits'
    /// order when both are.
    pub fn check(&self) -> Result<(), Invalid> {
        if let Some(a) = self.alpha {
            check::param(Alpha::NAME, a, Alpha::new)?;
        }
        if let Some(g) = self.ellipse_gain {
            check::param(EllipseGain::NAME, g, EllipseGain::new)?;
        }
        if let Some(a) = self.ellipse_min_area {
            check::param(EllipseMinArea::NAME, a, EllipseMinArea::new)?;
        }
        if let Some(a) = self.ellipse_max_area {
            check::param(EllipseMaxArea::NAME, a, EllipseMaxArea::new)?;
        }
        if let (Some(min), Some(max)) = (self.ellipse_min_area, self.ellipse_max_area) {
            if min > max {
                return Err(invalid(
                    "ellipse_min_area",
                    Problem::Inconsistent("larger than ellipse_max_area"),
                ));
            }
        }
        Ok(())
    }
}

/// Every planner parameter's value, the result of `get_params`: the ones
/// `set_params` changes, then the fixed ones a client may want to show or
/// reproduce.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ParamValues {
    pub alpha: f64,
    pub ellipse_gain: f64,
    pub ellipse_min_area: f64,
    pub ellipse_max_area: f64,
    pub contact: bool,
    pub shooter: Shooter,
    pub seed: u64,
    /// φ's cap (rad): the ellipse is at most exp(4 · this) times longer than
    /// it is wide.
    pub ellipse_max_phi: f64,
    /// The part is in contact when it collides or comes closer than this to
    /// any obstacle, box or mesh (m).
    pub contact_threshold: f64,
    /// Contact configurations rest between δ/2 and δ/2 + this from the
    /// surface (m).
    pub contact_band: f64,
    /// `follow_surfaces`: the sampling plane moves to the surface the part
    /// touches once it has left the first one; `first_plane`: the paper's
    /// rule, the first contact's plane until contact ends.
    pub contact_rule: ContactRule,
    /// The edge-validation step δ of the loaded scene (m), nil without one.
    /// `q_device` must move by more than δ to be drawn again.
    pub resolution: Option<f64>,
    /// The spread of a contact sample's orientation (rad, standard
    /// deviations): about the normal, and about an in-plane axis.
    pub yaw_spread: f64,
    pub tilt_spread: f64,
}

/// Which plane contact samples are drawn on during a contact episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ContactRule {
    FollowSurfaces,
    FirstPlane,
}

/// The rules of PROTOCOL.md section 11 for a `get_params` result: `alpha` in
/// [0, 1], every other real finite and not negative.
pub(super) fn validate_param_values(p: &ParamValues) -> Result<(), Invalid> {
    check::param(Alpha::NAME, p.alpha, Alpha::new)?;
    for (field, x) in [
        ("ellipse_gain", p.ellipse_gain),
        ("ellipse_min_area", p.ellipse_min_area),
        ("ellipse_max_area", p.ellipse_max_area),
        ("ellipse_max_phi", p.ellipse_max_phi),
        ("contact_threshold", p.contact_threshold),
        ("contact_band", p.contact_band),
        ("yaw_spread", p.yaw_spread),
        ("tilt_spread", p.tilt_spread),
    ] {
        check::non_negative(field, x)?;
    }
    match p.resolution {
        Some(r) => check::non_negative("resolution", r),
        None => Ok(()),
    }
}

/// The contact shooter: how configurations are drawn while in contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Shooter {
    /// H-RRT-C: inside the ellipse shaped by the operator's force, its angle
    /// to the normal and Δp (paper, algorithm 1).
    Hrrtc,
    /// I-RRT-C: anywhere on the contact plane within the scene's bounds.
    Irrtc,
    /// No contact shooter: in contact the planner takes the device's own
    /// configuration, as outside contact.
    None,
}

impl Shooter {
    /// The values on the wire, exactly (lower case).
    pub const NAMES: [&'static str; 3] = ["hrrtc", "irrtc", "none"];

    /// The shooter a wire name names, exactly.
    pub fn from_name(name: &str) -> Option<Shooter> {
        [Shooter::Hrrtc, Shooter::Irrtc, Shooter::None]
            .into_iter()
            .zip(Self::NAMES)
            .find_map(|(s, n)| (n == name).then_some(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_params_takes_exactly_the_fields_of_params() {
        let all = Params {
            alpha: Some(0.5),
            ellipse_gain: Some(1e-3),
            ellipse_min_area: Some(1e-4),
            ellipse_max_area: Some(1e-2),
            contact: Some(true),
            shooter: Some(Shooter::Hrrtc),
            seed: Some(1),
        };
        let json = serde_json::to_value(&all).unwrap();
        let keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        // In the order the request carries them.
        assert_eq!(keys, Params::FIELDS.to_vec());
        assert_eq!(
            serde_json::to_value(Params::default()).unwrap(),
            serde_json::json!({})
        );
    }

    #[test]
    fn shooter_names_are_the_wire_values() {
        for name in Shooter::NAMES {
            let s = Shooter::from_name(name).unwrap();
            assert_eq!(serde_json::to_value(s).unwrap(), name);
        }
        assert_eq!(Shooter::from_name("HRRTC"), None);
    }
}
