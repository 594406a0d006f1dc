//! The sampling ellipse 𝓔 of HapticSampling (paper, section II-C, Algorithm
//! 1 lines 2–6): the operator's force and motion in contact shape the
//! ellipse in which contact configurations are drawn. Equations 1, 2 and 3
//! are one function each, in the paper's order: [`phi`], [`axis_ratio`],
//! [`theta`]; [`haptic_ellipse`] composes them.
//!
//! - Equation 1: φ = acos(f_u · n / ‖f_u‖), with n the normal taken towards
//!   the surface, so φ = 0 when the operator pushes straight into it.
//! - Equation 2: major axis b_a = exp(2φ), minor axis s_a = 1 / b_a; only
//!   their ratio b_a / s_a = exp(4φ) is kept, since the area is set apart.
//! - Equation 3: the major axis follows Δ_t, the projection of Δp on the
//!   plane, at the angle θ from t_c.
//! - The area is proportional to ‖f_u‖ ("the surface of 𝓔 is made
//!   proportional to the force"), with a gain in m²/N, clamped.
//!
//! Defined behaviour on degenerate input: f_u = 0 gives φ = 0 (a disk) and the
//! smallest area; f_u parallel to the surface or pointing away from it gives
//! φ clamped to `max_phi`; Δ_t too small to give a direction keeps the last θ.

use std::f64::consts::PI;

use super::surface::Contact;
use crate::na::{Point3, Unit, Vector3};
use crate::rng::Rng;
use crate::Real;

/// How the ellipse's area follows ‖f_u‖.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AreaLaw {
    /// The paper's rule: area = gain × ‖f_u‖.
    Paper,
    /// The authors' code: both semi-axes scale with ‖f_u‖, so the area grows
    /// with ‖f_u‖²: semi-axes = gain × ‖f_u‖ × (b_a, s_a), gain read in m/N.
    AxesScaleWithForce,
}

/// The knobs of HapticSampling; the defaults are documented on each field.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EllipseParams {
    /// Area per newton (m²/N) for `AreaLaw::Paper`; semi-axis per newton
    /// (m/N) for `AreaLaw::AxesScaleWithForce`. Default 0.004 m²/N: a 5 N
    /// push gives 0.02 m², a disk of 8 cm radius.
    pub gain: Real,
    /// Smallest area (m²). Default 1e-4 m² (a disk of 5.6 mm radius).
    pub min_area: Real,
    /// Largest area (m²). Default 0.1 m² (a disk of 18 cm radius).
    pub max_area: Real,
    /// φ is clamped to [0, max_phi] (rad). Default 1.0: an aspect ratio of at
    /// most exp(4) ≈ 55, still a usable ellipse.
    pub max_phi: Real,
    /// Δ_t shorter than this (m) gives no direction; θ keeps its last value.
    /// Default 1e-5 m (10 µm between two readings).
    pub min_motion: Real,
    pub area_law: AreaLaw,
    /// Switches for the ablation study: when false, the force term (area
    /// fixed at `min_area.max(gain × 5 N)`), the φ term (a disk) or the θ
    /// term (major axis along t_c) is left out.
    pub use_force: bool,
    pub use_phi: bool,
    pub use_theta: bool,
}

impl Default for EllipseParams {
    fn default() -> Self {
        EllipseParams {
            gain: 0.004,
            min_area: 1e-4,
            max_area: 0.1,
            max_phi: 1.0,
            min_motion: 1e-5,
            area_law: AreaLaw::Paper,
            use_force: true,
            use_phi: true,
            use_theta: true,
        }
    }
}

/// The sampling ellipse 𝓔 on the contact plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    pub center: Point3<Real>,
    /// n_c, out of the surface.
    pub normal: Unit<Vector3<Real>>,
    /// t_c.
    pub tangent: Unit<Vector3<Real>>,
    /// Unit direction of the major axis, in the plane.
    pub major_axis: Unit<Vector3<Real>>,
    pub semi_major: Real,
    pub semi_minor: Real,
    /// φ after clamping (rad).
    pub phi: Real,
    /// θ: signed angle from t_c to the major axis, about n_c (rad).
    pub theta: Real,
}

impl Ellipse {
    pub fn area(&self) -> Real {
        PI as Real * self.semi_major * self.semi_minor
    }

    /// The in-plane axis at a right angle to the major one (n × major).
    pub fn minor_axis(&self) -> Unit<Vector3<Real>> {
        Unit::new_unchecked(self.normal.cross(&self.major_axis))
    }

    /// The same ellipse with both axes times `scale` (the adaptive spread).
    pub fn scaled(&self, scale: Real) -> Ellipse {
        Ellipse {
            semi_major: self.semi_major * scale,
            semi_minor: self.semi_minor * scale,
            ..*self
        }
    }

    /// A point drawn uniformly over the ellipse's area.
    pub fn sample(&self, rng: &mut Rng) -> Point3<Real> {
        let r = rng.uniform().sqrt() as Real;
        let a = (2.0 * PI * rng.uniform()) as Real;
        self.center
            + self.major_axis.into_inner() * (self.semi_major * r * a.cos())
            + self.minor_axis().into_inner() * (self.semi_minor * r * a.sin())
    }

    /// Whether `p` lies in the ellipse's plane and inside it (tolerance in m).
    pub fn contains(&self, p: &Point3<Real>, tolerance: Real) -> bool {
        let d = p - self.center;
        let (u, v, h) = (
            d.dot(&self.major_axis),
            d.dot(&self.minor_axis()),
            d.dot(&self.normal),
        );
        h.abs() <= tolerance
            && (u / self.semi_major).powi(2) + (v / self.semi_minor).powi(2) <= 1.0 + tolerance
    }
}

/// Equation 1: the angle between f_u and the normal taken towards the
/// surface; 0 for f_u = 0.
pub fn phi(force: &Vector3<Real>, normal: &Unit<Vector3<Real>>) -> Real {
    let f = force.cast::<f64>();
    let norm = f.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return 0.0;
    }
    let towards_surface = -normal.into_inner().cast::<f64>();
    (f.dot(&towards_surface) / norm).clamp(-1.0, 1.0).acos() as Real
}

/// Equation 2: b_a = exp(2φ), s_a = 1 / b_a. Only the ratio of the axes,
/// b_a / s_a = exp(4φ), shapes the ellipse, since its area is set apart by
/// the force; computed as one exponential so that the ratio is exact.
pub fn axis_ratio(phi: Real) -> Real {
    (4.0 * phi).exp()
}

/// ‖f‖ without overflow: in f32 the squares of a 2·10¹⁹ N force are
/// infinite, which would give the smallest ellipse instead of the largest.
fn magnitude(f: &Vector3<Real>) -> Real {
    f.cast::<f64>().norm() as Real
}

/// Equation 3, with a sign: θ = the angle from t_c to Δ_t, measured about
/// n_c. The paper's acos of the normalised dot product gives |θ| only, and so
/// cannot tell a motion to one side of t_c from its mirror; atan2 against t_c
/// and n_c × t_c keeps the side. `None` when Δ_t is too short.
pub fn theta(delta_p: &Vector3<Real>, contact: &Contact, min_motion: Real) -> Option<Real> {
    let n = contact.normal.into_inner();
    let delta_t = delta_p - n * delta_p.dot(&n);
    // Written so that a NaN Δp gives no direction, like a short one.
    if delta_t.norm().partial_cmp(&min_motion) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let t = contact.tangent.into_inner();
    let b = n.cross(&t);
    Some(delta_t.dot(&b).atan2(delta_t.dot(&t)))
}

/// HapticSampling's ellipse for the current contact (Algorithm 1, lines
/// 2–6: equations 1, 2 and 3, and the area from ‖f_u‖). `last_theta` is kept when Δ_t gives no direction; the θ used is
/// returned in the ellipse.
pub fn haptic_ellipse(contact: &Contact, params: &EllipseParams, last_theta: Real) -> Ellipse {
    // Lines 2–4: f_u, n_c and Δp come with the contact.
    let f = magnitude(&contact.force);
    let f = if f.is_finite() { f } else { 0.0 };
    // Line 5 and equation 2.
    let phi = if params.use_phi {
        phi(&contact.force, &contact.normal).min(params.max_phi)
    } else {
        0.0
    };
    let ratio = axis_ratio(phi);
    // Line 6 and equation 3.
    let theta = if params.use_theta {
        theta(&contact.delta_p, contact, params.min_motion).unwrap_or(last_theta)
    } else {
        0.0
    };
    let force = if params.use_force { f } else { 5.0 };
    let area = match params.area_law {
        AreaLaw::Paper => params.gain * force,
        // π (k b_a)(k s_a) with b_a s_a = 1.
        AreaLaw::AxesScaleWithForce => PI as Real * (params.gain * force).powi(2),
    }
    .clamp(params.min_area, params.max_area);
    let semi_minor = (area / (PI as Real * ratio)).sqrt();
    let semi_major = semi_minor * ratio;
    let (t, b) = (
        contact.tangent.into_inner(),
        contact.normal.cross(&contact.tangent),
    );
    Ellipse {
        center: contact.point,
        normal: contact.normal,
        tangent: contact.tangent,
        major_axis: Unit::new_normalize(t * theta.cos() + b * theta.sin()),
        semi_major,
        semi_minor,
        phi,
        theta,
    }
}
