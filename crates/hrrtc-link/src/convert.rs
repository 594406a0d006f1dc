//! Between the wire's `f64` arrays (scene frame, SI units, quaternions
//! `[x, y, z, w]`) and the core's `f32` nalgebra types.
//!
//! Going out, each `f32` becomes the `f64` of its shortest decimal form, so
//! a client reads -0.35 where the core holds -0.35f32, not
//! -0.3499999940395355; quaternions and unit directions are renormalised in
//! `f64`, so a normal reads -1, not -1.0000001192. Coming in, the wire has
//! already been validated (finite, unit within 1e-3): only renormalised.

use std::io::Write;

use hrrtc_core::na::{Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use hrrtc_core::{Config, Real};
use hrrtc_proto::{Pose, Vec3};

/// The `f64` whose shortest decimal form is that of `x`.
pub fn wide(x: Real) -> f64 {
    if !x.is_finite() {
        return x as f64;
    }
    // `{:e}` of an f32 is its shortest round-trip form, at most 15 bytes.
    let mut buf = [0u8; 32];
    let mut at = std::io::Cursor::new(&mut buf[..]);
    if write!(at, "{x:e}").is_err() {
        return x as f64;
    }
    let len = at.position() as usize;
    std::str::from_utf8(&buf[..len])
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(x as f64)
}

pub fn vec3(v: &Vector3<Real>) -> Vec3 {
    [wide(v.x), wide(v.y), wide(v.z)]
}

/// A unit direction, renormalised after widening.
pub fn unit3(v: &Unit<Vector3<Real>>) -> Vec3 {
    let w = vec3(v);
    let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if n.is_finite() && n > 0.0 {
        [w[0] / n, w[1] / n, w[2] / n]
    } else {
        w
    }
}

/// A scene pose in the wire's form.
pub fn pose_from_config(q: &Config) -> Pose {
    // nalgebra stores a quaternion as [i, j, k, w]: the wire's order.
    let c = q.rotation.coords;
    let r = [wide(c.x), wide(c.y), wide(c.z), wide(c.w)];
    let n = r.iter().map(|x| x * x).sum::<f64>().sqrt();
    let n = if n.is_finite() && n > 0.0 { n } else { 1.0 };
    Pose::new(
        vec3(&q.translation.vector),
        [r[0] / n, r[1] / n, r[2] / n, r[3] / n],
    )
}

/// A validated wire pose as a configuration.
pub fn config_from_pose(p: &Pose) -> Config {
    let [x, y, z] = p.position;
    let [qx, qy, qz, qw] = p.orientation;
    let q = Quaternion::new(qw as Real, qx as Real, qy as Real, qz as Real);
    Config::from_parts(
        Translation3::new(x as Real, y as Real, z as Real),
        UnitQuaternion::from_quaternion(q),
    )
}

/// A wire vector as the core's type; anything not finite becomes zero, so
/// a bad value never reaches a force loop or a planner.
pub fn vector(v: &Vec3) -> Vector3<Real> {
    let r = Vector3::new(v[0] as Real, v[1] as Real, v[2] as Real);
    if r.iter().all(|c| c.is_finite()) {
        r
    } else {
        Vector3::zeros()
    }
}

/// A roadmap node's source as the wire names it.
pub fn waypoint_source(s: hrrtc_core::roadmap::NodeSource) -> hrrtc_proto::WaypointSource {
    use hrrtc_core::roadmap::NodeSource as N;
    use hrrtc_proto::WaypointSource as W;
    match s {
        N::Start => W::Start,
        N::Goal => W::Goal,
        N::Random => W::Random,
        N::Operator => W::Operator,
        N::Contact => W::Contact,
        N::Shortcut => W::Shortcut,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_go_out_as_their_shortest_decimals() {
        assert_eq!(wide(-0.35), -0.35);
        assert_eq!(wide(0.1), 0.1);
        assert_eq!(wide(1.175_494_4e-38), 1.175_494_4e-38);
        assert_eq!(wide(Real::MAX), 3.402_823_5e38);
        assert!(wide(Real::NAN).is_nan());
        let n = Unit::new_unchecked(Vector3::new(-1.000_000_1, 0.0, 0.0));
        assert_eq!(unit3(&n), [-1.0, 0.0, 0.0]);
    }

    #[test]
    fn poses_survive_the_round_trip_through_the_core() {
        let s = 0.5f64.sqrt();
        let p = Pose::new([0.1, -0.2, 0.3], [0.0, 0.0, s, s]);
        let back = pose_from_config(&config_from_pose(&p));
        assert_eq!(back.position, p.position);
        for i in 0..4 {
            assert!((back.orientation[i] - p.orientation[i]).abs() < 1e-7);
        }
    }
}
