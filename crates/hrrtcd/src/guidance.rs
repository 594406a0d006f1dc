//! Guidance along the solution (the authors' earlier free-space work): once
//! a path exists, the feedback pulls the operator's part towards it and
//! along it, so the operator is led from start to goal.
//!
//! The law, with `p` the part's position and `q` its orientation:
//! - `c` is the point of the path's translation polyline nearest to `p`,
//!   on segment `i` at parameter `s`, and `u` that segment's direction;
//! - the force is `k (c − p) + f_a · w · u`, clamped to `max_force`, where
//!   `w = min(1, L / fade_length)` with `L` the path length left after `c`,
//!   so the push along the path fades out at the goal;
//! - the torque is `k_r · θ a`, clamped to `max_torque`, where `θ a` is the
//!   rotation vector from `q` to the path's orientation at `c` (the slerp of
//!   segment `i` at `s`), in the scene frame.
//!
//! Defaults ([`GuidanceParams`]): `k` 200 N/m (2.5 cm off the path reaches
//! the 5 N limit), `f_a` 1 N faded over the last 5 cm, `k_r` 0.5 N·m/rad
//! clamped to 0.2 N·m.

use hrrtc_core::na::{UnitQuaternion, Vector3};
use hrrtc_core::Config;
use serde::{Deserialize, Serialize};

/// The guidance spring that pulls the operator's part towards the solution
/// path once there is one (the law above).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GuidanceParams {
    /// Pull towards the nearest point of the path per metre away (N/m).
    pub stiffness: f64,
    /// Constant push along the path towards the goal (N), faded out over the
    /// last `fade_length` metres.
    pub along: f64,
    pub fade_length: f64,
    /// The force is clamped to this magnitude (N).
    pub max_force: f64,
    /// Twist towards the path's orientation there, per radian (N·m/rad).
    pub angular_stiffness: f64,
    /// The torque is clamped to this magnitude (N·m).
    pub max_torque: f64,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        GuidanceParams {
            stiffness: 200.0,
            along: 1.0,
            fade_length: 0.05,
            max_force: 5.0,
            angular_stiffness: 0.5,
            max_torque: 0.2,
        }
    }
}

/// The force (N) and torque (N·m) guiding a part at `q` along `waypoints`.
pub fn guidance(waypoints: &[Config], q: &Config, g: &GuidanceParams) -> ([f64; 3], [f64; 3]) {
    let zero = ([0.0; 3], [0.0; 3]);
    let pos = |c: &Config| c.translation.vector.cast::<f64>();
    let p = pos(q);
    let Some(first) = waypoints.first() else {
        return zero;
    };
    // Nearest point: (segment, parameter, point, distance²).
    let mut best = (0usize, 0.0f64, pos(first), (pos(first) - p).norm_squared());
    for (i, w) in waypoints.windows(2).enumerate() {
        let (a, b) = (pos(&w[0]), pos(&w[1]));
        let ab = b - a;
        let len2 = ab.norm_squared();
        let s = if len2 > 0.0 {
            ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let c = a + ab * s;
        let d2 = (c - p).norm_squared();
        if d2 < best.3 {
            best = (i, s, c, d2);
        }
    }
    let (i, s, c, _) = best;
    let mut force = (c - p) * g.stiffness;
    if let Some(w) = waypoints.get(i..i + 2) {
        let ab = pos(&w[1]) - pos(&w[0]);
        if ab.norm() > 0.0 {
            let rest: f64 = (1.0 - s) * ab.norm()
                + waypoints[i + 1..]
                    .windows(2)
                    .map(|w| (pos(&w[1]) - pos(&w[0])).norm())
                    .sum::<f64>();
            let fade = if g.fade_length > 0.0 {
                (rest / g.fade_length).min(1.0)
            } else {
                1.0
            };
            force += ab.normalize() * (g.along * fade);
        }
    }
    let force = clamp(force, g.max_force);

    let target: UnitQuaternion<f64> = match waypoints.get(i..i + 2) {
        Some(w) => {
            let (a, b) = (w[0].rotation.cast::<f64>(), w[1].rotation.cast::<f64>());
            a.try_slerp(&b, s, 1e-9).unwrap_or(a)
        }
        None => first.rotation.cast::<f64>(),
    };
    let error = target * q.rotation.cast::<f64>().inverse();
    let torque = clamp(error.scaled_axis() * g.angular_stiffness, g.max_torque);
    (array(force), array(torque))
}

fn clamp(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n.is_finite() && n <= max {
        v
    } else if n.is_finite() && n > 0.0 {
        v * (max / n)
    } else {
        Vector3::zeros()
    }
}

fn array(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::na::{Translation3, UnitQuaternion};

    fn at(x: f32, y: f32, z: f32) -> Config {
        Config::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
    }

    #[test]
    fn the_spring_pulls_towards_the_path_and_along_it_within_the_limit() {
        let path = [at(0.0, 0.0, 0.0), at(1.0, 0.0, 0.0)];
        let g = GuidanceParams::default();
        // 1 cm above the middle: 2 N down, 1 N along +x.
        let (f, t) = guidance(&path, &at(0.5, 0.0, 0.01), &g);
        assert!((f[2] + 2.0).abs() < 1e-3, "{f:?}");
        assert!((f[0] - 1.0).abs() < 1e-3, "{f:?}");
        assert!(t.iter().all(|c| c.abs() < 1e-6));
        // Far away: clamped to the limit.
        let (f, _) = guidance(&path, &at(0.5, 3.0, 0.0), &g);
        let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!((n - g.max_force).abs() < 1e-9 && f[1] < 0.0, "{f:?}");
        // On the path at the goal: nothing left to push.
        let (f, _) = guidance(&path, &at(1.0, 0.0, 0.0), &g);
        assert!(f.iter().all(|c| c.abs() < 1e-6), "{f:?}");
    }

    #[test]
    fn the_torque_turns_the_part_towards_the_path_orientation() {
        let path = [at(0.0, 0.0, 0.0), at(1.0, 0.0, 0.0)];
        let turned = Config::from_parts(
            Translation3::new(0.5, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2),
        );
        let (_, t) = guidance(&path, &turned, &GuidanceParams::default());
        // Turned +0.2 rad about z: the torque turns it back, about -z.
        assert!((t[2] + 0.1).abs() < 1e-4, "{t:?}");
    }
}
