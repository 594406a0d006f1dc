//! The arm's state and the daemon's feedback as the protocol carries them
//! (`proto/PROTOCOL.md`, sections 6 and 7): the arm's `f32` nalgebra types
//! and virtual-clock tick numbers on one side, the wire's `f64` arrays, the
//! sender's monotonic clock and per-message sequence numbers on the other.
//!
//! Frames and units. The device workspace maps to the scene by a translation
//! and a uniform scale `s` only ([`crate::handle::WorkspaceMap`]), so scene
//! axes and device axes are the same and every vector keeps its direction.
//! Poses go out in scene metres. Forces are the operator's: `f_u` is what
//! the device measures in the hand (newtons, as the arm reports it), and the
//! feedback force is added to what the hand feels in the same newtons, then
//! saturated at the device's limit by the arm. Keeping both in hand newtons
//! makes the daemon's thresholds (ellipse gain per newton, guidance force
//! limit) mean the same for a scaled desktop arm and an unscaled VR front
//! end. Torques are never scaled (rotations are not).

use hrrtc_core::na::Vector3;
use hrrtc_core::Real;
use hrrtc_proto::{Contact, Feedback, SCENE_FRAME};

use crate::proxy::Wrench;
use crate::state::DeviceState;

pub use hrrtc_link::convert::{pose_from_config as pose, vec3, vector};

/// The protocol's device state for one sampled arm state.
///
/// `seq` and `t` are the link's, not the arm's: the wire's `seq` goes up by
/// one per published state (the arm's counts servo ticks, several per state
/// at 250 Hz) and `t` is the sender's monotonic clock in seconds. `delta_p`
/// is measured from `previous`, the position in the previous published
/// state, as the protocol defines it.
pub fn device_state(
    s: &DeviceState,
    seq: u64,
    t: f64,
    previous: Option<&Vector3<Real>>,
) -> hrrtc_proto::DeviceState {
    let p = s.proxy.translation.vector;
    let delta_p = previous.map_or(s.delta_p, |prev| p - prev);
    hrrtc_proto::DeviceState {
        frame_id: SCENE_FRAME.into(),
        seq,
        t: t.max(0.0),
        pose: pose(&s.proxy),
        handle: pose(&s.handle),
        force: vec3(&s.force),
        torque: vec3(&s.torque),
        contact: s.contact.map(|c| {
            let n = vec3(&c.normal.into_inner());
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            Contact {
                point: vec3(&c.point.coords),
                normal: [n[0] / len, n[1] / len, n[2] / len],
                // The arm reports a gap within its report distance as a
                // negative depth; on the wire that is a touch, depth 0.
                depth: (c.depth as f64).max(0.0),
            }
        }),
        delta_p: Some(vec3(&delta_p)),
    }
}

/// The guidance wrench a feedback message asks the arm to add to what the
/// hand feels (see the module's note on units).
pub fn guidance(f: &Feedback) -> Wrench {
    Wrench {
        force: vector(&f.force),
        torque: vector(&f.torque),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::na::{Point3, Translation3, Unit, UnitQuaternion};
    use hrrtc_core::Config;
    use hrrtc_proto::{encode_stream, Message};

    use crate::state::ContactReport;

    fn state() -> DeviceState {
        let q = Config::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        DeviceState {
            time: 1.0,
            seq: 1000,
            proxy: q,
            handle: q,
            force: Vector3::new(1.0, 2.0, 3.0),
            torque: Vector3::new(0.0, 0.0, 0.1),
            feedback_force: Vector3::zeros(),
            feedback_torque: Vector3::zeros(),
            contact: Some(ContactReport {
                point: Point3::new(0.1, -0.2, 0.25),
                normal: Unit::new_normalize(Vector3::new(0.0, 0.0, 1.0)),
                depth: -0.0002,
                points: 3,
                force: Vector3::new(0.0, 0.0, 2.0),
            }),
            delta_p: Vector3::new(0.001, 0.0, 0.0),
        }
    }

    #[test]
    fn a_state_goes_out_valid_in_the_scene_frame_with_the_links_numbers() {
        let prev = Vector3::new(0.09, -0.2, 0.3);
        let w = device_state(&state(), 7, 2.5, Some(&prev));
        w.validate().unwrap();
        encode_stream(&w).unwrap();
        assert_eq!((w.frame_id.as_str(), w.seq, w.t), ("scene", 7, 2.5));
        assert!(
            (w.delta_p.unwrap()[0] - 0.01).abs() < 1e-6,
            "{:?}",
            w.delta_p
        );
        let c = w.contact.unwrap();
        assert_eq!(c.depth, 0.0);
        assert_eq!(w.force, [1.0, 2.0, 3.0]);
        // Without a previous state, the arm's own per-tick Δp.
        let first = device_state(&state(), 0, 0.0, None);
        assert!((first.delta_p.unwrap()[0] - 0.001).abs() < 1e-9);
    }

    #[test]
    fn feedback_that_is_not_finite_adds_nothing() {
        let mut f = Feedback {
            seq: 0,
            t: 0.0,
            device_seq: 0,
            device_t: 0.0,
            force: [1.0, 0.0, 0.0],
            torque: [0.0, 0.0, 0.5],
            mode: hrrtc_proto::Mode::Guiding,
            plane: None,
            ellipse: None,
            pose: None,
            handle: None,
            received_t: None,
        };
        let g = guidance(&f);
        assert_eq!((g.force.x, g.torque.z), (1.0, 0.5));
        f.force[1] = f64::NAN;
        assert_eq!(guidance(&f).force, Vector3::zeros());
    }
}
