//! The route operator: a person moving the part along the poses they have in
//! mind (the scene's route), at a human speed, with tremor, imprecise
//! orientation and reaction lag.
//!
//! The person aims at a point that runs ahead along the route but waits for
//! the part (they watch the screen). When they see the part on a face and
//! feel it pressed there (late, by their reaction time), they switch the
//! normal direction to force control: they keep pushing with `push_force`
//! against the face while still aiming at the route along it, so they
//! slide. When the part leaves the face (out of a tube's mouth), the lean
//! stays where the face was until the late feel catches up, so the hand
//! does not run off after a surface that is gone. Without force feedback
//! (a 6D mouse) nothing is felt, so none of this happens: the hand wanders
//! off the surface or into it, as the paper's mouse users did. A person who
//! makes no progress for a while backs off a little, looks again at where
//! they are going (their misjudgment of that part of the route halves) and
//! tries again a little to the side. At the end of the route they watch the
//! part settle and correct their aim by the error they see (fine
//! positioning).

use hrrtc_core::na::{Isometry3, UnitQuaternion, Vector3};
use hrrtc_core::rng::Rng;
use hrrtc_core::space::rotation_angle;
use hrrtc_core::{Config, Real};

use super::human::{Drift, HumanModel, Perception, Tremor};
use super::{Observation, Operator};
use crate::handle::HandCommand;
use crate::proxy::Wrench;

/// Defaults: 0.15 m/s along the route in the scene (0.06 m/s of the hand
/// at the shipped scenes' scale of about 2.5: people move parts slowly when
/// they aim, 0.05–0.3 m/s); a 3 N push on contact, a touch noticed from
/// 0.5 N, or 0.17 N when the part is seen touching (smoothed over 50 ms); the aim runs at most 3 cm ahead of the part.
#[derive(Clone, Copy, Debug)]
pub struct RouteParams {
    /// Speed along the route (scene m/s).
    pub speed: Real,
    /// Push held against a felt surface (device N).
    pub push_force: Real,
    /// Felt force that counts as a touch (device N).
    pub touch_threshold: Real,
    /// How far the aim may run ahead of the part (scene m).
    pub lead: Real,
    /// Done when the part is this close to the last pose (scene m, rad).
    pub goal_distance: Real,
    pub goal_angle: Real,
    /// Stuck for this long (s) → back off and retry to the side.
    pub patience: f64,
    /// After the last felt touch, keep pushing along its normal this long
    /// (s): a person sliding on a surface leans on it and only gives up
    /// when nothing has been felt for a while.
    pub touch_memory: f64,
    pub human: HumanModel,
}

impl Default for RouteParams {
    fn default() -> Self {
        RouteParams {
            speed: 0.15,
            push_force: 3.0,
            touch_threshold: 0.5,
            lead: 0.03,
            goal_distance: 0.01,
            goal_angle: 5.0_f32.to_radians(),
            patience: 1.5,
            touch_memory: 0.6,
            human: HumanModel::default(),
        }
    }
}

/// A surface the operator leans on: its normal (device frame) and when the
/// lean was last renewed.
#[derive(Clone, Copy, Debug)]
struct Touch {
    normal: Vector3<Real>,
    time: f64,
    /// Where the hand met the surface: the handle's depth along the normal
    /// (device m) when the part was last seen on it.
    depth: Real,
}

/// Time constant of the visual correction at the end of the route (s).
const SETTLE_TIME: Real = 0.4;

pub struct RouteOperator {
    route: Vec<Config>,
    /// Arc length at each pose (m, translation plus radius × angle).
    at: Vec<Real>,
    radius: Real,
    params: RouteParams,
    progress: Real,
    rng: Rng,
    tremor: Tremor,
    drift: Drift,
    turn: Drift,
    /// A fixed position (device m) and orientation error per route pose:
    /// how the person misjudges it.
    misplaced: Vec<Vector3<Real>>,
    misjudged: Vec<UnitQuaternion<Real>>,
    perception: Perception,
    last_progress: f64,
    retry_until: f64,
    retry_offset: Vector3<Real>,
    /// The surface leaned on, if any.
    touch: Option<Touch>,
    /// Whether any force has been felt yet.
    feels_forces: bool,
    /// Fine positioning at the end of the route (scene m): the person
    /// watches the part settle and corrects the aim by what they see.
    settle: Vector3<Real>,
    done: bool,
}

impl RouteOperator {
    /// `route` in scene poses (at least one); `radius` weighs rotation into
    /// route length (the part's radius).
    pub fn new(route: Vec<Config>, radius: Real, params: RouteParams, seed: u64) -> RouteOperator {
        let mut rng = Rng::new(seed);
        let route = if route.is_empty() {
            vec![Config::identity()]
        } else {
            route
        };
        let mut at = vec![0.0];
        for w in route.windows(2) {
            let d = (w[1].translation.vector - w[0].translation.vector).norm()
                + radius * rotation_angle(&w[0].rotation, &w[1].rotation);
            at.push(at.last().copied().unwrap_or(0.0) + d);
        }
        let h = params.human;
        let misjudged = (0..route.len())
            .map(|_| {
                let axis = rng.unit_quaternion() * Vector3::x();
                UnitQuaternion::from_scaled_axis(axis * (h.orientation_sigma * rng.normal()))
            })
            .collect();
        let misplaced = (0..route.len())
            .map(|_| Vector3::new(rng.normal(), rng.normal(), rng.normal()) * h.position_sigma)
            .collect();
        RouteOperator {
            misplaced,
            tremor: Tremor::new(h.tremor_amplitude, &mut rng),
            drift: Drift::new(h.drift_sigma, h.drift_time),
            turn: Drift::new(h.orientation_drift, h.drift_time),
            perception: Perception::new(h.reaction_lag),
            misjudged,
            route,
            at,
            radius,
            params,
            progress: 0.0,
            rng,
            last_progress: 0.0,
            retry_until: -1.0,
            retry_offset: Vector3::zeros(),
            touch: None,
            feels_forces: false,
            settle: Vector3::zeros(),
            done: false,
        }
    }

    fn length(&self) -> Real {
        self.at.last().copied().unwrap_or(0.0)
    }

    /// The pose the person has in mind at arc length `s`, its segment and
    /// where along it (0..1).
    fn intended(&self, s: Real) -> (Config, usize, Real) {
        let last = self.route.len() - 1;
        let i = self
            .at
            .partition_point(|&a| a <= s)
            .saturating_sub(1)
            .min(last.saturating_sub(1));
        if last == 0 {
            return (self.route[0], 0, 0.0);
        }
        let len = self.at[i + 1] - self.at[i];
        let u = if len > 0.0 {
            ((s - self.at[i]) / len).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let (a, b) = (&self.route[i], &self.route[i + 1]);
        let p = a.translation.vector.lerp(&b.translation.vector, u);
        let q = a
            .rotation
            .try_slerp(&b.rotation, u, 1.0e-6)
            .unwrap_or(b.rotation);
        (Config::from_parts(p.into(), q), i, u)
    }

    /// Whether the part ended at the last route pose.
    pub fn reached_end(&self, proxy: &Config) -> bool {
        let end = self.route[self.route.len() - 1];
        self.progress >= self.length()
            && (proxy.translation.vector - end.translation.vector).norm()
                <= self.params.goal_distance
            && rotation_angle(&proxy.rotation, &end.rotation) <= self.params.goal_angle
    }

    /// Fraction of the route the aim has covered.
    pub fn fraction(&self) -> Real {
        if self.length() > 0.0 {
            self.progress / self.length()
        } else {
            1.0
        }
    }
}

/// The operator stops leaning on a surface whose normal is within 60° of the
/// route's heading (the surface is behind the motion).
const RELEASE_COSINE: Real = 0.5;
/// How far ahead along the route (metres of route length) the heading is read.
const LOOK_AHEAD: Real = 0.02;

impl Operator for RouteOperator {
    fn act(&mut self, seen: &Observation) -> HandCommand {
        let felt = self.perception.feel(seen.time, seen.felt_force);
        self.advance(seen);
        let (aim, segment, u) = self.intended(self.progress);
        let next = (segment + 1).min(self.route.len() - 1);
        let (aim, mut target) = self.hand_target(seen, aim, (segment, next, u));
        self.retry_if_stuck(seen, &felt, segment, next);
        if seen.time < self.retry_until {
            target.translation.vector += self.retry_offset;
        }
        self.feel_touch(seen, &felt);
        self.lean(seen, &aim, &mut target);
        HandCommand::Hold {
            target,
            push: Wrench::default(),
            hand: self.params.human.hand,
        }
    }

    fn finished(&self) -> bool {
        self.done
    }
}

impl RouteOperator {
    /// Moves the aim on along the route while the part keeps up with it
    /// (within `lead`), and notes the end once the part is there.
    fn advance(&mut self, seen: &Observation) {
        let p = self.params;
        let (aim, _, _) = self.intended(self.progress);
        let gap = (seen.proxy.translation.vector - aim.translation.vector).norm();
        if gap <= p.lead && self.progress < self.length() {
            self.progress = (self.progress + p.speed * seen.dt).min(self.length());
            self.last_progress = seen.time;
        }
        if self.reached_end(&seen.proxy) {
            self.done = true;
        }
    }

    /// Where the hand goes for the pose in mind `aim` (on segment
    /// `segment` toward `next`, `u` along it): misjudged in position and
    /// orientation, drifting, trembling, and at the end of the route
    /// corrected by the error seen. Returns the aim with that correction,
    /// and the target in the device frame.
    fn hand_target(
        &mut self,
        seen: &Observation,
        aim: Config,
        (segment, next, u): (usize, usize, Real),
    ) -> (Config, Isometry3<Real>) {
        let misplaced = self.misplaced[segment].lerp(&self.misplaced[next], u);
        let drift = self.drift.step(seen.dt, &mut self.rng);
        self.turn.step(seen.dt, &mut self.rng);
        if self.progress >= self.length() {
            let error = aim.translation.vector - seen.proxy.translation.vector;
            self.settle += error * (seen.dt / SETTLE_TIME);
            self.settle = crate::params::saturate(self.settle, 0.03);
        }
        let mut aim = aim;
        aim.translation.vector += self.settle;
        let rotation = self.misjudged[segment] * self.turn.as_rotation() * aim.rotation;
        let mut target: Isometry3<Real> = seen
            .map
            .to_device(&Config::from_parts(aim.translation, rotation));
        target.translation.vector += misplaced + drift + self.tremor.offset(seen.time);
        (aim, target)
    }

    /// Stuck: back off along the felt force and sideways, look again at
    /// where this part of the route goes (the misjudgment of its poses
    /// halves: a person corrects an aim they see failing), then try again.
    fn retry_if_stuck(
        &mut self,
        seen: &Observation,
        felt: &Vector3<Real>,
        segment: usize,
        next: usize,
    ) {
        let stuck = !self.done
            && seen.time - self.last_progress > self.params.patience
            && seen.time > self.retry_until;
        if !stuck {
            return;
        }
        let side = self.rng.unit_quaternion() * Vector3::x();
        let back = felt.try_normalize(1.0e-6).unwrap_or(Vector3::zeros());
        self.retry_offset = back * 0.004 + side * 0.003;
        self.retry_until = seen.time + 0.6;
        self.last_progress = seen.time;
        for k in [segment, next] {
            self.misplaced[k] *= 0.5;
            self.misjudged[k] = UnitQuaternion::identity()
                .try_slerp(&self.misjudged[k], 0.5, 1.0e-6)
                .unwrap_or_else(UnitQuaternion::identity);
        }
    }

    /// Starts, renews or ends the lean on a surface from what is felt and
    /// seen.
    fn feel_touch(&mut self, seen: &Observation, felt: &Vector3<Real>) {
        let p = self.params;
        // A force is taken for a touch at `touch_threshold`, or at a third of
        // it when the part is also seen on a surface.
        let seen_on = seen.contact_normal.is_some_and(|n| n.dot(felt) > 0.0);
        let threshold = if seen_on {
            p.touch_threshold / 3.0
        } else {
            p.touch_threshold
        };
        // Once anything has been felt, the person knows the device renders
        // contact (a 6D mouse never teaches them that).
        self.feels_forces |= felt.norm() > p.touch_threshold;
        let pressed = felt.norm() > threshold;
        // A lean not renewed within `touch_memory` is over for good.
        if self
            .touch
            .is_some_and(|t| seen.time - t.time > p.touch_memory)
        {
            self.touch = None;
        }
        let leaning_now = self.touch.is_some();
        let touch_at = |normal: Vector3<Real>| Touch {
            normal,
            time: seen.time,
            depth: normal.dot(&seen.handle.translation.vector),
        };
        match seen.contact_normal {
            // A person leans on the face they see the part on and feel it
            // pressed against; a force felt with the part seen free is drag
            // or inertia, not a surface.
            Some(n) if pressed && seen_on => self.touch = Some(touch_at(n)),
            // Seen on a face and leaning on none: one who expects to feel
            // it presses to find it.
            Some(n) if self.feels_forces && !leaning_now => self.touch = Some(touch_at(n)),
            None if pressed => {
                // The part is seen to have left the surface, and the force
                // in the hand, felt late and still against that surface,
                // says it is there: the lean goes on but where the surface
                // was, so the hand stops a push's spring travel past it
                // instead of chasing it into the void.
                if let Some(t) = self.touch.as_mut().filter(|t| t.normal.dot(felt) > 0.0) {
                    t.time = seen.time;
                }
            }
            _ => {}
        }
    }

    /// Leaning on a surface (not while retrying): force control along its
    /// normal, unless the route leads away from it.
    fn lean(&mut self, seen: &Observation, aim: &Config, target: &mut Isometry3<Real>) {
        let p = self.params;
        let leaning = self
            .touch
            .filter(|t| seen.time - t.time <= p.touch_memory && seen.time >= self.retry_until);
        let Some(Touch {
            normal: n, depth, ..
        }) = leaning
        else {
            return;
        };
        let k = p.human.hand.stiffness;
        // Where the route goes next, in scene axes (= device axes).
        let ahead = self
            .intended((self.progress + LOOK_AHEAD).min(self.length()))
            .0;
        let heading = (ahead.translation.vector - aim.translation.vector)
            .try_normalize(1.0e-6)
            .unwrap_or(Vector3::zeros());
        if n.dot(&heading) > RELEASE_COSINE {
            // The route leads away from this surface (out of a slot's
            // mouth, say): a person stops pushing on what is behind.
            self.touch = None;
        } else {
            // Force control along the normal: the hand's spring supplies
            // `push_force` into the surface where the hand met it,
            // whatever the aim's depth.
            let along = n.dot(&target.translation.vector) - depth;
            target.translation.vector -= n * (along + p.push_force / k);
        }
    }
}

impl RouteOperator {
    /// The part's radius the route length was measured with.
    pub fn radius(&self) -> Real {
        self.radius
    }
}
