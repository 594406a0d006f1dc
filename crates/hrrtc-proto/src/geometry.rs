//! Vectors, quaternions and poses as they travel: plain `f64` arrays in the
//! scene frame (right-handed, Z up, metres), with no math library attached so
//! that every client maps them onto its own.

use serde::{Deserialize, Serialize};

/// A vector `[x, y, z]` in the scene frame: a position or displacement (m), a
/// force (N), a torque (N·m) or a unit direction.
pub type Vec3 = [f64; 3];

/// A unit quaternion `[x, y, z, w]` (vector part first, scalar last), the
/// rotation from the body's frame to the scene frame.
pub type Quat = [f64; 4];

/// The pose of a rigid body: where its frame's origin is and how it is turned,
/// both in the scene frame. On the wire: `{position: [x, y, z], orientation:
/// [x, y, z, w]}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Pose {
    /// The origin of the body's frame (m).
    pub position: Vec3,
    /// The body's orientation, a unit quaternion `[x, y, z, w]`.
    pub orientation: Quat,
}

impl Pose {
    /// The scene frame's own pose: at the origin, not rotated.
    pub const IDENTITY: Pose = Pose {
        position: [0.0, 0.0, 0.0],
        orientation: [0.0, 0.0, 0.0, 1.0],
    };

    pub const fn new(position: Vec3, orientation: Quat) -> Self {
        Pose {
            position,
            orientation,
        }
    }
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}
