//! `device`: the [`DeviceState`] that a device or VR front end publishes at
//! the device rate (PROTOCOL.md section 6), the [`Contact`] it may report,
//! and [`seq_gap`], how the daemon counts the states lost between two it
//! received (section 5).

use serde::{Deserialize, Serialize};

use crate::codec::{plain_message, StreamMessage};
use crate::geometry::{Pose, Vec3};
use crate::topic::Topic;
use crate::validate::{self as check, invalid, Invalid, Problem};
use crate::SCENE_FRAME;

/// What the device knows, published at the device rate: the paper's
/// `q_device` and the operator's force `f_u`. The contact and `Δp` that the
/// device may also report are informative: the daemon finds the contact
/// from its own geometry of the scene (the one its roadmap is valid in) and
/// takes `Δp` from consecutive poses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DeviceState {
    /// The frame of every pose and vector here; [`SCENE_FRAME`].
    pub frame_id: String,
    /// One more than in the device's previous state; a restarted device may
    /// start again from 0.
    pub seq: u64,
    /// When the state was sampled (s, the device's monotonic clock).
    pub t: f64,
    /// The pose of the virtual part that the operator moves (`q_device`),
    /// after the device's own collision response: it does not penetrate.
    pub pose: Pose,
    /// The pose of the operator's handle, to which the part is coupled; it
    /// may penetrate obstacles while the part stays in contact.
    pub handle: Pose,
    /// The force the operator applies to the part (N), `f_u`.
    pub force: Vec3,
    /// The torque the operator applies to the part (N·m), about its origin.
    pub torque: Vec3,
    /// Informative: the device's own first contact of the part with an
    /// obstacle, `None` in free space or when the device does not detect
    /// contact. Validated, logged, not planned on.
    #[serde(default)]
    pub contact: Option<Contact>,
    /// Informative: the part's position minus its position in the previous
    /// state (m), as the device measured it. Validated, not planned on.
    #[serde(default)]
    pub delta_p: Option<Vec3>,
}

impl DeviceState {
    /// The part held still at `pose` in the scene frame, the handle on it,
    /// no force and no contact: what a device at rest sends.
    pub fn resting(seq: u64, t: f64, pose: Pose) -> DeviceState {
        DeviceState {
            frame_id: "scene".into(),
            seq,
            t,
            pose,
            handle: pose,
            force: [0.0; 3],
            torque: [0.0; 3],
            contact: None,
            delta_p: None,
        }
    }
}

/// A contact of the part with an obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Contact {
    /// The contact point on the obstacle's surface (m).
    pub point: Vec3,
    /// The obstacle's surface normal at the point, unit, pointing out of the
    /// obstacle (towards the part), `n_c`.
    pub normal: Vec3,
    /// How far the part's collision model penetrates the obstacle (m, ≥ 0).
    pub depth: f64,
}

/// How many device states went missing between two received in a row: the
/// daemon applies it to every state it receives, including those it drains
/// past to reach the newest. A `seq` that does not increase means the device
/// restarted, and counts no gap; so does a jump of more than
/// [`MAX_SEQ_GAP`], which no link that comes back loses (a peer's `seq` is
/// its word, and one state must not add 2⁶⁴ missing ones).
pub fn seq_gap(previous: Option<u64>, next: u64) -> u64 {
    match previous {
        Some(p) if next > p && next - p - 1 <= MAX_SEQ_GAP => next - p - 1,
        _ => 0,
    }
}

/// The largest jump of `seq` counted as missing states: an hour of states
/// at 1 kHz.
pub const MAX_SEQ_GAP: u64 = 3_600_000;

fn validate_device_state(s: &DeviceState) -> Result<(), Invalid> {
    check::text("frame_id", &s.frame_id, false)?;
    if s.frame_id != SCENE_FRAME {
        return Err(invalid(
            "frame_id",
            Problem::UnknownFrame {
                found: s.frame_id.clone(),
            },
        ));
    }
    check::non_negative("t", s.t)?;
    check::pose("pose", &s.pose)?;
    check::pose("handle", &s.handle)?;
    check::vector("force", &s.force, check::MAX_FORCE_N)?;
    check::vector("torque", &s.torque, check::MAX_TORQUE_NM)?;
    if let Some(c) = &s.contact {
        check::position("contact.point", &c.point)?;
        check::unit_vector("contact.normal", &c.normal)?;
        check::in_range("contact.depth", c.depth, 0.0, check::MAX_COORDINATE_M)?;
    }
    match &s.delta_p {
        Some(d) => check::position("delta_p", d),
        None => Ok(()),
    }
}

plain_message!(DeviceState, "device state", validate_device_state);

impl StreamMessage for DeviceState {
    const TOPIC: Topic = Topic::Device;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seq_gaps_count_missing_states_and_a_restart_counts_none() {
        assert_eq!(seq_gap(None, 17), 0);
        assert_eq!(seq_gap(Some(4), 5), 0);
        assert_eq!(seq_gap(Some(4), 8), 3);
        assert_eq!(seq_gap(Some(4), 4), 0);
        assert_eq!(seq_gap(Some(900), 0), 0);
        // An hour of states at 1 kHz is counted; a jump beyond is a restart.
        assert_eq!(seq_gap(Some(10), 10 + MAX_SEQ_GAP + 1), MAX_SEQ_GAP);
        assert_eq!(seq_gap(Some(10), 10 + MAX_SEQ_GAP + 2), 0);
        assert_eq!(seq_gap(Some(1), u64::MAX), 0);
        assert_eq!(seq_gap(Some(u64::MAX), 5), 0);
    }
}
