//! What makes a message acceptable once it has decoded: finite numbers, unit
//! quaternions and directions, magnitudes a real device can produce, bounded
//! lists and strings. [`crate::decode`] applies these rules to everything it
//! accepts and [`crate::encode`] to everything it sends, so a NaN or a
//! runaway force never reaches a planner or a haptic device.
//!
//! The limits below are sanity bounds against corrupt or hostile input, not
//! the physical limits of a device; the daemon checks poses against the
//! scene's own bounds on top of them.

use crate::geometry::{Pose, Quat, Vec3};

/// The largest accepted deviation of a quaternion's norm from 1.
/// Single-precision senders (Unity) normalise to about 1e-7.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// The largest accepted deviation of a unit direction's norm from 1.
pub const UNIT_VECTOR_TOLERANCE: f64 = 1e-3;

/// The largest accepted distance from the scene origin (m), for positions,
/// displacements and contact depths.
pub const MAX_COORDINATE_M: f64 = 1.0e3;

/// The largest accepted force magnitude (N), operator force and feedback alike.
pub const MAX_FORCE_N: f64 = 1.0e3;

/// The largest accepted torque magnitude (N·m).
pub const MAX_TORQUE_NM: f64 = 1.0e2;

/// The longest accepted string (bytes of UTF-8): frame ids, client and scene
/// names, scene paths, error messages.
pub const MAX_TEXT_BYTES: usize = 1024;

/// The most nodes in one roadmap delta; the daemon splits larger additions.
pub const MAX_DELTA_NODES: usize = 256;

/// The most edges in one roadmap delta.
pub const MAX_DELTA_EDGES: usize = 1024;

/// The most waypoints in a solution path (the daemon sends the path's
/// vertices, not a dense sampling of it).
pub const MAX_PATH_WAYPOINTS: usize = 512;

/// A message that decoded but breaks one of the rules: which field, and how.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct Invalid {
    /// The field's path in the message, e.g. `pose.orientation` or `nodes[3]`.
    pub field: String,
    pub problem: Problem,
}

/// How a field breaks the rules.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Problem {
    #[error("not a finite number")]
    NotFinite,
    #[error("not of unit length (norm {norm}, tolerance {tolerance})")]
    NotUnit { norm: f64, tolerance: f64 },
    #[error("magnitude {} is over the limit {}", Short(*.value), Short(*.max))]
    TooLarge { value: f64, max: f64 },
    #[error("{} is outside [{}, {}]", Short(*.value), Short(*.min), Short(*.max))]
    OutOfRange { value: f64, min: f64, max: f64 },
    #[error("{} is negative", Short(*.value))]
    Negative { value: f64 },
    #[error("{len} long, over the limit {max}")]
    TooLong { len: usize, max: usize },
    #[error("empty")]
    Empty,
    #[error("{found:?} is not one of {expected:?}")]
    NotOneOf {
        found: String,
        expected: &'static [&'static str],
    },
    #[error("node index {index} is not below {limit}, the node count after this delta")]
    NoSuchNode { index: u64, limit: u64 },
    #[error("an edge from a node to itself")]
    SelfLoop,
    #[error("frame {found:?} is not \"scene\", the only frame of the protocol")]
    UnknownFrame { found: String },
    #[error("{0}")]
    Inconsistent(&'static str),
}

/// A number as a person reads it in an error message: plain for everyday
/// magnitudes, with an exponent otherwise (never 300 digits).
struct Short(f64);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

pub(crate) fn invalid(field: impl Into<String>, problem: Problem) -> Invalid {
    Invalid {
        field: field.into(),
        problem,
    }
}

pub(crate) fn finite(field: &str, x: f64) -> Result<(), Invalid> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, Problem::NotFinite))
    }
}

/// A planner parameter's one range check (`hrrtc-params`), reported as the
/// protocol reports every other value: under the wire's field name.
pub(crate) fn param<T>(
    field: &str,
    x: f64,
    check: fn(f64) -> Result<T, hrrtc_params::ParamError>,
) -> Result<(), Invalid> {
    use hrrtc_params::ParamError;
    match check(x) {
        Ok(_) => Ok(()),
        Err(ParamError::OutOfRange {
            value, min, max, ..
        }) => Err(invalid(field, Problem::OutOfRange { value, min, max })),
        Err(ParamError::NotFinite { .. } | ParamError::NotANumber { .. }) => {
            Err(invalid(field, Problem::NotFinite))
        }
    }
}

pub(crate) fn in_range(field: &str, x: f64, min: f64, max: f64) -> Result<(), Invalid> {
    finite(field, x)?;
    if (min..=max).contains(&x) {
        Ok(())
    } else {
        Err(invalid(field, Problem::OutOfRange { value: x, min, max }))
    }
}

/// Finite and not negative (times, lengths, rates).
pub(crate) fn non_negative(field: &str, x: f64) -> Result<(), Invalid> {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, Problem::Negative { value: x }))
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|c| c * c).sum::<f64>().sqrt()
}

/// Finite components and a magnitude of at most `max`.
pub(crate) fn vector(field: &str, v: &Vec3, max: f64) -> Result<(), Invalid> {
    if !v.iter().all(|c| c.is_finite()) {
        return Err(invalid(field, Problem::NotFinite));
    }
    let n = norm(v);
    if n <= max {
        Ok(())
    } else {
        Err(invalid(field, Problem::TooLarge { value: n, max }))
    }
}

fn unit(field: &str, v: &[f64], tolerance: f64) -> Result<(), Invalid> {
    if !v.iter().all(|c| c.is_finite()) {
        return Err(invalid(field, Problem::NotFinite));
    }
    let n = norm(v);
    if (n - 1.0).abs() <= tolerance {
        Ok(())
    } else {
        Err(invalid(field, Problem::NotUnit { norm: n, tolerance }))
    }
}

pub(crate) fn unit_vector(field: &str, v: &Vec3) -> Result<(), Invalid> {
    unit(field, v, UNIT_VECTOR_TOLERANCE)
}

pub(crate) fn quaternion(field: &str, q: &Quat) -> Result<(), Invalid> {
    unit(field, q, QUATERNION_NORM_TOLERANCE)
}

pub(crate) fn position(field: &str, p: &Vec3) -> Result<(), Invalid> {
    vector(field, p, MAX_COORDINATE_M)
}

pub(crate) fn pose(field: &str, p: &Pose) -> Result<(), Invalid> {
    let within =
        |part: &'static str| move |e: Invalid| invalid(format!("{field}.{part}"), e.problem);
    position("", &p.position).map_err(within("position"))?;
    quaternion("", &p.orientation).map_err(within("orientation"))
}

/// At most [`MAX_TEXT_BYTES`], and not empty unless `may_be_empty`.
pub(crate) fn text(field: &str, s: &str, may_be_empty: bool) -> Result<(), Invalid> {
    if s.is_empty() && !may_be_empty {
        return Err(invalid(field, Problem::Empty));
    }
    count(field, s.len(), MAX_TEXT_BYTES)
}

pub(crate) fn count(field: &str, len: usize, max: usize) -> Result<(), Invalid> {
    if len <= max {
        Ok(())
    } else {
        Err(invalid(field, Problem::TooLong { len, max }))
    }
}

/// The dot product of two vectors, for perpendicularity checks.
pub(crate) fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_print_numbers_short() {
        let e = in_range("ellipse_gain", 0.0, 1e-9, 1e3)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "ellipse_gain: 0 is outside [1e-9, 1000]");
        let e = non_negative("t", -1.0).unwrap_err().to_string();
        assert_eq!(e, "t: -1 is negative");
        let e = vector("force", &[3e30, 0.0, 0.0], MAX_FORCE_N)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "force: magnitude 3e30 is over the limit 1000");
    }
}
