//! The person's parameters, each from its source or marked as an
//! assumption. Set from the literature, never tuned to make a result pass:
//! docs/RESULTS.md reports what they give.

use hrrtc_core::Real;

use crate::handle::HandImpedance;

/// How a simulated person perceives, moves and pushes. Lengths are scene
/// metres unless said otherwise (perception is of the scene on the screen;
/// motor noise is of the hand, in device metres).
#[derive(Clone, Copy, Debug)]
pub struct PersonParams {
    // Perception: persistent, biased errors, redrawn only when the person
    // looks again.
    /// Depth error (along the line of sight), σ: 15 mm. Near-field distance
    /// judgements in virtual environments scatter by centimetres at arm's
    /// length and are biased (Napieralski et al. 2011; review: Renner,
    /// Velichkovsky and Helmert 2013).
    pub depth_sigma: Real,
    /// Error across the line of sight, σ: 3 mm. Lateral placement on a
    /// screen is several times finer than depth (Zhai and Milgram 1998,
    /// 6-DoF docking, final position errors of a few millimetres).
    pub lateral_sigma: Real,
    /// Orientation error per axis, σ: 4° (Zhai and Milgram 1998: residual
    /// orientation errors of a few degrees at the end of docking trials).
    pub orientation_sigma: Real,
    /// Where the person looks from, relative to the scene's centre
    /// (direction only): the viewer's default camera, above, in front and to
    /// the right. Assumption.
    pub view_from: [Real; 3],

    // Movement: minimum-jerk submovements (Flash and Hogan 1985), their
    // durations by Fitts' law, with pauses between them.
    /// Fitts' law MT = a + b log2(D/W + 1): a = 0.1 s, b = 0.15 s/bit, in the
    /// range reported for pointing with a mouse (MacKenzie 1992).
    pub fitts_a: f64,
    pub fitts_b: f64,
    /// W, the precision the person aims at (scene m): 10 mm. Assumption:
    /// the passages' clearances are a few millimetres and not known to the
    /// person.
    pub target_width: Real,
    /// A submovement lasts 0.3–0.6 s (Meyer et al. 1988; Flash and Hogan
    /// 1985); longer moves are made of several.
    pub submovement_min: f64,
    pub submovement_max: f64,
    /// Pause between submovements: 0.1–0.3 s, uniform. Assumption.
    pub pause_min: f64,
    pub pause_max: f64,
    /// Hesitation: before a submovement, with this probability, an extra
    /// pause of 0.3–1.0 s. Assumption.
    pub hesitation_chance: f64,
    pub hesitation_min: f64,
    pub hesitation_max: f64,

    // Motor noise.
    /// Endpoint scatter grows with the movement: σ = 4 % of its length plus
    /// 1 mm of the hand (device m), per axis (Harris and Wolpert 1998,
    /// signal-dependent noise; van Beers, Haggard and Wolpert 2004).
    pub noise_fraction: Real,
    pub noise_floor: Real,
    /// Rotational endpoint scatter: the same 4 % of the turn plus 0.5°.
    /// Assumption, by analogy with the translation.
    pub turn_noise_floor: Real,
    /// Physiological tremor: 0.2 mm at 8–12 Hz, hand (Elble and Koller
    /// 1990).
    pub tremor_amplitude: Real,

    // Contact.
    /// A person pushing a part onto a surface holds 2–5 N, drawn uniformly
    /// for each contact (assumption: the range set for this model, not a
    /// measurement), varying by about 10 % (the order of force-matching
    /// variability in Jones 1989; the value for this task is an
    /// assumption). Device N.
    pub push_min: Real,
    pub push_max: Real,
    pub push_variation: Real,
    /// Touch reaches awareness 150 ms late: the route operator's value, of
    /// the order of simple reaction times to touch. Assumption (no source
    /// for this task).
    pub reaction_lag: f64,
    /// A force in the hand counts as a touch from 0.5 N (device N).
    /// Assumption, above the arm's own drag.
    pub touch_threshold: Real,

    // Being stuck.
    /// No progress (the part 2 mm closer to where the person is going) for
    /// 2 s: the person wiggles, backs off, pauses and looks again.
    /// Assumption.
    pub patience: f64,
    pub progress_step: Real,
    /// Wiggle: 0.8 s of ±3° about a random axis at 2 Hz. Assumption.
    pub wiggle_time: f64,
    pub wiggle_angle: Real,
    /// Back off 5 mm (scene) over 0.4 s, then pause 0.5 s. Assumption.
    pub back_off: Real,
    pub back_off_time: f64,
    pub stuck_pause: f64,

    // Fatigue.
    /// Motor noise grows by 5 % per minute of work. Assumption (fatigue
    /// raises endpoint variability; no rate for this task is published).
    pub fatigue_per_minute: Real,

    /// The grasp on the handle.
    pub hand: HandImpedance,
}

impl Default for PersonParams {
    fn default() -> Self {
        PersonParams {
            depth_sigma: 0.015,
            lateral_sigma: 0.003,
            orientation_sigma: 4.0_f32.to_radians(),
            view_from: [1.1, -1.6, 1.0],
            fitts_a: 0.1,
            fitts_b: 0.15,
            target_width: 0.010,
            submovement_min: 0.3,
            submovement_max: 0.6,
            pause_min: 0.1,
            pause_max: 0.3,
            hesitation_chance: 0.15,
            hesitation_min: 0.3,
            hesitation_max: 1.0,
            noise_fraction: 0.04,
            noise_floor: 0.001,
            turn_noise_floor: 0.5_f32.to_radians(),
            tremor_amplitude: 2.0e-4,
            push_min: 2.0,
            push_max: 5.0,
            push_variation: 0.10,
            reaction_lag: 0.15,
            touch_threshold: 0.5,
            patience: 2.0,
            progress_step: 0.002,
            wiggle_time: 0.8,
            wiggle_angle: 3.0_f32.to_radians(),
            back_off: 0.005,
            back_off_time: 0.4,
            stuck_pause: 0.5,
            fatigue_per_minute: 0.05,
            hand: HandImpedance::default(),
        }
    }
}

impl PersonParams {
    /// Fitts' movement time for a move of `distance` (s), before the
    /// submovement bounds.
    pub fn fitts_time(&self, distance: Real) -> f64 {
        let w = f64::from(self.target_width.max(1.0e-6));
        self.fitts_a + self.fitts_b * (f64::from(distance.max(0.0)) / w + 1.0).log2()
    }

    /// The longest move one submovement makes (scene m): the distance whose
    /// Fitts time is the longest submovement.
    pub fn longest_submovement(&self) -> Real {
        let bits = (self.submovement_max - self.fitts_a) / self.fitts_b;
        (f64::from(self.target_width) * (2f64.powf(bits) - 1.0)) as Real
    }
}
