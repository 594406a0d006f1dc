//! The adaptive rules of the paper's future work (section VI: "adapt the
//! ellipse's size and α in real time from the user's behaviour"), each a
//! small deterministic controller the interactive planner feeds.
//!
//! - [`SpreadAdapter`]: the contact samples' spread (the ellipse's axes and
//!   the orientation's yaw and tilt) follows the acceptance of recent draws.
//!   A chamber accepts 19–48 % of the paper's spread, a tube or a hole's
//!   mouth 0.1–0.9 %: there the samples are drawn closer to the operator's
//!   contact until about a third are accepted, and the spread grows back
//!   when the surface allows it. The scale s multiplies the paper's ellipse
//!   (same centre, same axes' directions) and both orientation spreads, in
//!   [`MIN_SCALE`, 1]: never wider than the paper's.
//! - [`AlphaAdapter`]: α rises while the operator is stuck (q_device stayed
//!   within [`STUCK_RADIUS`] over the last [`STUCK_WINDOW`] iterations) and
//!   goes back to the operator's α as soon as they make progress: machine
//!   samples then explore where the operator cannot go, and stay out of
//!   the way while the operator shows a passage.

use hrrtc_params::Alpha;

use crate::space::ConfigSpace;
use crate::{Config, Real};

/// The smallest scale of the spread: a tenth of the paper's (a 6 mm disk
/// and 1.1° of yaw for a 3 N push).
pub const MIN_SCALE: Real = 0.1;
/// The acceptance the spread aims at.
pub const TARGET_ACCEPTANCE: Real = 0.3;
/// How fast the scale follows: ln s moves by this per draw, times the
/// difference between the draw's outcome (1 or 0) and the target. About
/// 50 rejected draws in a row shrink the paper's spread to the smallest.
pub const ADAPTATION_RATE: Real = 0.15;

/// The contact samples' scale, from the acceptance of recent draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpreadAdapter {
    log_scale: Real,
}

impl Default for SpreadAdapter {
    fn default() -> Self {
        SpreadAdapter { log_scale: 0.0 }
    }
}

impl SpreadAdapter {
    /// The scale of the paper's spread to draw with now, in [`MIN_SCALE`, 1].
    pub fn scale(&self) -> Real {
        self.log_scale.exp()
    }

    /// Records one contact draw: accepted (a free contact configuration) or
    /// not.
    pub fn record(&mut self, accepted: bool) {
        let outcome = if accepted { 1.0 } else { 0.0 };
        self.log_scale = (self.log_scale + ADAPTATION_RATE * (outcome - TARGET_ACCEPTANCE))
            .clamp(MIN_SCALE.ln(), 0.0);
    }
}

/// Iterations over which the operator's progress is measured: about half
/// a second of the bench's lockstep runs at 10 iterations per device tick,
/// and a fraction of a second in the daemon.
pub const STUCK_WINDOW: u64 = 5_000;
/// An operator whose q_device stayed within this distance (configuration
/// metric, metres) over a window is stuck: 2 cm, a quarter of the bar's
/// length, a slow but steady hand covers in well under a second.
pub const STUCK_RADIUS: Real = 0.02;
/// α while the operator is stuck: half the samples are machine ones.
pub const STUCK_ALPHA: f64 = 0.5;

/// α from the operator's progress.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AlphaAdapter {
    /// q_device at the start of the current window, and the iteration then.
    anchor: Option<(Config, u64)>,
    stuck: bool,
}

impl AlphaAdapter {
    /// Observes q_device at `iteration`: closes a window every
    /// [`STUCK_WINDOW`] iterations.
    pub fn observe(&mut self, q_device: &Config, iteration: u64, space: &ConfigSpace) {
        match self.anchor {
            None => self.anchor = Some((*q_device, iteration)),
            Some((q0, i0)) if iteration >= i0 + STUCK_WINDOW => {
                self.stuck = space.distance(&q0, q_device) < STUCK_RADIUS;
                self.anchor = Some((*q_device, iteration));
            }
            Some(_) => {}
        }
    }

    /// Forgets the operator (a stale link, a new device).
    pub fn reset(&mut self) {
        *self = AlphaAdapter::default();
    }

    pub fn stuck(&self) -> bool {
        self.stuck
    }

    /// The α to draw with: the operator's, or [`STUCK_ALPHA`] while they are
    /// stuck if that is more. α = 0 (operator only) is kept as it is.
    pub fn effective(&self, alpha: Alpha) -> Alpha {
        if self.stuck && alpha.get() > 0.0 && alpha.get() < STUCK_ALPHA {
            Alpha::new(STUCK_ALPHA).unwrap_or(alpha)
        } else {
            alpha
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::na::Point3;

    #[test]
    fn the_spread_narrows_on_refusals_and_widens_back_within_its_bounds() {
        let mut a = SpreadAdapter::default();
        assert_eq!(a.scale(), 1.0);
        for _ in 0..40 {
            a.record(false);
        }
        let narrowed = a.scale();
        assert!(narrowed < 0.2, "{narrowed}");
        for _ in 0..1000 {
            a.record(false);
        }
        assert!((a.scale() - MIN_SCALE).abs() < 1e-4, "{}", a.scale());
        for _ in 0..40 {
            a.record(true);
        }
        assert!(a.scale() > narrowed);
        for _ in 0..1000 {
            a.record(true);
        }
        assert_eq!(a.scale(), 1.0);
    }

    #[test]
    fn at_the_target_acceptance_the_spread_holds() {
        let mut a = SpreadAdapter::default();
        for _ in 0..200 {
            a.record(false);
        }
        let start = a.scale();
        // 3 accepted in 10: the target, in a fixed order.
        for k in 0..1000 {
            a.record(k % 10 < 3);
        }
        assert!(
            (a.scale() / start - 1.0).abs() < 0.5,
            "{start} → {}",
            a.scale()
        );
    }

    fn space() -> ConfigSpace {
        ConfigSpace::new(
            Point3::new(-1.0, -1.0, -1.0),
            Point3::new(1.0, 1.0, 1.0),
            0.1,
        )
    }

    #[test]
    fn alpha_rises_while_the_operator_stays_put_and_falls_back_when_they_move() {
        let space = space();
        let alpha = Alpha::new(0.1).unwrap();
        let mut a = AlphaAdapter::default();
        let still = Config::translation(0.0, 0.0, 0.0);
        for i in 0..=STUCK_WINDOW {
            a.observe(&still, i, &space);
        }
        assert!(a.stuck());
        assert_eq!(a.effective(alpha).get(), STUCK_ALPHA);
        // α = 0 (operator only) and an α above the stuck one are kept.
        assert_eq!(a.effective(Alpha::new(0.0).unwrap()).get(), 0.0);
        assert_eq!(a.effective(Alpha::new(0.8).unwrap()).get(), 0.8);
        // 5 cm over the next window: progress.
        for i in 0..=STUCK_WINDOW {
            let x = 0.05 * i as Real / STUCK_WINDOW as Real;
            a.observe(&Config::translation(x, 0.0, 0.0), STUCK_WINDOW + i, &space);
        }
        assert!(!a.stuck());
        assert_eq!(a.effective(alpha), alpha);
        a.reset();
        assert!(!a.stuck());
    }
}
