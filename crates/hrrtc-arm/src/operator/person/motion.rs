//! A minimum-jerk submovement (Flash and Hogan 1985): the hand goes from one
//! pose to another along a straight line, and turns along the shorter arc,
//! with the fifth-order time profile that minimises jerk.

use hrrtc_core::Config;
use hrrtc_core::Real;

#[derive(Clone, Copy, Debug)]
pub struct Submovement {
    pub from: Config,
    pub to: Config,
    pub start: f64,
    pub duration: f64,
}

/// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ for τ in [0, 1]: 0 to 1 with zero velocity and
/// acceleration at both ends.
pub fn minimum_jerk(tau: f64) -> Real {
    let t = tau.clamp(0.0, 1.0);
    (t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)) as Real
}

impl Submovement {
    /// Where the movement has the hand at `time`.
    pub fn at(&self, time: f64) -> Config {
        let s = minimum_jerk((time - self.start) / self.duration.max(1.0e-6));
        let p = self
            .from
            .translation
            .vector
            .lerp(&self.to.translation.vector, s);
        let q = self
            .from
            .rotation
            .try_slerp(&self.to.rotation, s, 1.0e-6)
            .unwrap_or(self.to.rotation);
        Config::from_parts(p.into(), q)
    }

    pub fn done(&self, time: f64) -> bool {
        time >= self.start + self.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profile_starts_and_ends_at_rest_and_peaks_mid_way() {
        let v = |t: f64| (minimum_jerk(t + 1e-4) - minimum_jerk(t - 1e-4)) / 2e-4;
        assert_eq!(minimum_jerk(0.0), 0.0);
        assert!((minimum_jerk(1.0) - 1.0).abs() < 1e-6);
        assert!((minimum_jerk(0.5) - 0.5).abs() < 1e-6);
        assert!(v(0.0001).abs() < 1e-2 && v(0.9999).abs() < 1e-2);
        // The peak speed of a minimum-jerk move is 1.875 times the mean.
        assert!((v(0.5) - 1.875).abs() < 1e-2, "{}", v(0.5));
    }
}
