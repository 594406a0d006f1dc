//! HapticSampling, the paper's Algorithm 1 (section II-C), as one function:
//! in contact, the operator's force f_u, the normal n_c and the motion Δp
//! give φ and θ (lines 2–6, the ellipse of [`super::ellipse`]), and the
//! contact shooter draws a configuration in that ellipse (line 7).
//!
//! Lines 2–6 are computed where the operator state is made, once per device
//! reading ([`OperatorState::update`]), not once per sample: the daemon's
//! feedback shows the operator that same ellipse, so the region the operator
//! sees is always the one the planner draws in.

use super::operator::OperatorState;
use super::shooter::{ContactShooter, Draw, Shot};
use crate::rng::Rng;
use crate::validation::Validator;
use crate::Real;

/// Algorithm 1: one contact configuration drawn for the operator state
/// `state`, or `None` out of contact (line 1). The shot says where in the
/// plane it was drawn and whether it settled in the contact band. `scale`
/// is hrrtc's adaptive spread (the ellipse and the orientation spread times
/// it; 1 is the paper's), and a multi-surface shooter keeps every surface
/// of `state.touched`.
pub fn haptic_sampling(
    state: &OperatorState,
    shooter: &ContactShooter,
    scale: Real,
    validator: &Validator,
    rng: &mut Rng,
) -> Option<Shot> {
    // Line 1: HapticSampling runs only while the part touches a surface.
    let contact = state.contact.as_ref()?;
    // Lines 2–6: f_u, n_c and Δp from the arm, φ (equation 1, 2) and θ
    // (equation 3): the ellipse that arrived with the state.
    let ellipse = state.ellipse.as_ref();
    // Lines 7–8: ContactShooter(φ, θ, f_u) returns q_current.
    let draw = Draw {
        contact,
        ellipse,
        touched: &state.touched,
        scale,
    };
    Some(shooter.shoot_in(&draw, &state.q_device, validator, rng))
}
