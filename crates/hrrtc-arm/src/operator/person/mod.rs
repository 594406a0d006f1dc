//! A simulated person, within what the motor-control literature says, for
//! measuring the planner rather than the operator.
//!
//! The person knows what someone in front of the scene knows: roughly where
//! each opening is and roughly how the part must be turned, from the
//! scene's route seen through a persistent, biased perception error (depth
//! worse than lateral). They see the part through the same kind of error.
//! They move in minimum-jerk submovements timed by Fitts' law, with endpoint
//! noise that grows with the movement, tremor, pauses and hesitations, and
//! get less precise as they tire. On a surface they feel (late), they push
//! with 2–5 N. When the part makes no progress they wiggle it, back off,
//! pause and look again: a fresh error is drawn, never a smaller one, so
//! they do not converge to the free line. They know nothing of the planner.
//!
//! [`PersonParams`] holds every parameter with its source.

mod motion;
mod params;

use motion::Submovement;
pub use params::PersonParams;

use hrrtc_core::na::{UnitQuaternion, Vector3};
use hrrtc_core::rng::Rng;
use hrrtc_core::space::rotation_angle;
use hrrtc_core::{Config, Real};

use super::human::{Perception, Tremor};
use super::{Observation, Operator};
use crate::handle::HandCommand;
use crate::proxy::Wrench;

/// The person thinks the part is at a route pose when their view of the two
/// agrees within the target width and this angle.
const ARRIVAL_ANGLE: Real = 0.14; // 8°
/// A lean not renewed by a felt push for this long is over (s).
const TOUCH_MEMORY: f64 = 0.6;
/// Correlation time of the push's variation (s).
const PUSH_DRIFT_TIME: f64 = 0.5;
/// The wiggle's frequency (Hz).
const WIGGLE_HZ: f64 = 2.0;
/// A surface whose normal is within 60° of where the person is going is
/// behind the motion: they stop pushing on it.
const RELEASE_COSINE: Real = 0.5;

#[derive(Clone, Copy, Debug)]
enum Phase {
    Moving,
    Wiggle { since: f64, axis: Vector3<Real> },
    BackOff(Submovement),
    Pause { until: f64 },
}

#[derive(Clone, Copy, Debug)]
struct Touch {
    normal: Vector3<Real>,
    depth: Real,
    time: f64,
    push: Real,
}

/// How the person misjudges one pose: an offset and a turn.
#[derive(Clone, Copy, Debug)]
struct Misjudgment {
    offset: Vector3<Real>,
    turn: UnitQuaternion<Real>,
}

impl Misjudgment {
    fn apply(&self, q: &Config) -> Config {
        let mut seen = *q;
        seen.translation.vector += self.offset;
        seen.rotation = self.turn * q.rotation;
        seen
    }
}

pub struct PersonOperator {
    route: Vec<Config>,
    /// The route poses as the person sees them.
    perceived: Vec<Config>,
    /// How the person sees the part, until they look again.
    part: Misjudgment,
    /// The line of sight and two directions across it.
    view: [Vector3<Real>; 3],
    p: PersonParams,
    rng: Rng,
    tremor: Tremor,
    perception: Perception,
    /// The route pose aimed at.
    target: usize,
    /// Where the person sends the part (scene): the end of the last
    /// submovement, or the current one's course.
    aim: Config,
    movement: Option<Submovement>,
    rest_until: f64,
    phase: Phase,
    best: Real,
    best_time: f64,
    touch: Option<Touch>,
    push_drift: Real,
    started: Option<f64>,
    looks: u32,
    done: bool,
}

fn unit(v: [Real; 3]) -> Vector3<Real> {
    Vector3::from(v)
        .try_normalize(1.0e-9)
        .unwrap_or(Vector3::x())
}

impl PersonOperator {
    /// A person who means to take the part along `route` (scene poses, at
    /// least one), drawn from `seed`.
    pub fn new(route: Vec<Config>, params: PersonParams, seed: u64) -> PersonOperator {
        let route = if route.is_empty() {
            vec![Config::identity()]
        } else {
            route
        };
        let depth = -unit(params.view_from);
        let across = depth
            .cross(&Vector3::z())
            .try_normalize(1.0e-6)
            .unwrap_or(Vector3::x());
        let view = [depth, across, depth.cross(&across)];
        let mut rng = Rng::new(seed);
        let tremor = Tremor::new(params.tremor_amplitude, &mut rng);
        let mut person = PersonOperator {
            perceived: route.clone(),
            part: Misjudgment {
                offset: Vector3::zeros(),
                turn: UnitQuaternion::identity(),
            },
            view,
            p: params,
            tremor,
            perception: Perception::new(params.reaction_lag),
            target: 1.min(route.len() - 1),
            aim: route[0],
            route,
            rng,
            movement: None,
            rest_until: 0.0,
            phase: Phase::Moving,
            best: Real::INFINITY,
            best_time: 0.0,
            touch: None,
            push_drift: 0.0,
            started: None,
            looks: 0,
            done: false,
        };
        for i in 0..person.route.len() {
            person.perceived[i] = person.misjudgment().apply(&person.route[i]);
        }
        person.part = person.misjudgment();
        person
    }

    /// A fresh perception error: depth along the line of sight, lateral
    /// across it, and a turn about each axis.
    fn misjudgment(&mut self) -> Misjudgment {
        let p = self.p;
        let [depth, a, b] = self.view;
        let offset = depth * (p.depth_sigma * self.rng.normal())
            + a * (p.lateral_sigma * self.rng.normal())
            + b * (p.lateral_sigma * self.rng.normal());
        let axis = Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal());
        Misjudgment {
            offset,
            turn: UnitQuaternion::from_scaled_axis(axis * p.orientation_sigma),
        }
    }

    /// How often the person has looked again.
    pub fn looks(&self) -> u32 {
        self.looks
    }

    /// The route pose the person is going for.
    pub fn target(&self) -> usize {
        self.target
    }

    fn fatigue(&self, time: f64) -> Real {
        let minutes = (time - self.started.unwrap_or(time)) / 60.0;
        1.0 + self.p.fatigue_per_minute * minutes as Real
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.rng.uniform()
    }

    /// The next submovement towards the perceived target, from where the
    /// person last sent the part, or none when they think it is there.
    fn plan(&mut self, time: f64, scale: Real) -> Option<Submovement> {
        let p = self.p;
        let goal = self.perceived[self.target];
        let from = self.aim;
        let distance = (goal.translation.vector - from.translation.vector).norm();
        let angle = rotation_angle(&from.rotation, &goal.rotation);
        if distance < p.target_width / 2.0 && angle < ARRIVAL_ANGLE / 2.0 {
            return None;
        }
        let longest = p.longest_submovement();
        let f = if distance > longest {
            longest / distance
        } else {
            1.0
        };
        let d = distance * f;
        let turn = angle * f;
        let noise = self.fatigue(time);
        let sigma = (p.noise_fraction * d + p.noise_floor * scale) * noise;
        let turn_sigma = (p.noise_fraction * turn + p.turn_noise_floor) * noise;
        let mut to = from;
        to.translation.vector = from.translation.vector.lerp(&goal.translation.vector, f)
            + Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal()) * sigma;
        let q = from
            .rotation
            .try_slerp(&goal.rotation, f, 1.0e-6)
            .unwrap_or(goal.rotation);
        let wobble = Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal());
        to.rotation = UnitQuaternion::from_scaled_axis(wobble * turn_sigma) * q;
        let duration = p
            .fitts_time(d.max(p.target_width * turn / ARRIVAL_ANGLE))
            .clamp(p.submovement_min, p.submovement_max);
        Some(Submovement {
            from,
            to,
            start: time,
            duration,
        })
    }

    /// Where the hand is being sent now (scene), moving the person's state
    /// on: submovements, pauses and what they do when stuck.
    fn steer(&mut self, seen: &Observation, felt: Vector3<Real>) -> Config {
        let t = seen.time;
        let p = self.p;
        match self.phase {
            Phase::Moving => {
                if let Some(m) = self.movement {
                    if m.done(t) {
                        self.aim = m.to;
                        self.movement = None;
                        let mut rest = self.uniform(p.pause_min, p.pause_max);
                        if self.rng.uniform() < p.hesitation_chance {
                            rest += self.uniform(p.hesitation_min, p.hesitation_max);
                        }
                        self.rest_until = t + rest;
                    } else {
                        return m.at(t);
                    }
                }
                if t >= self.rest_until {
                    self.movement = self.plan(t, seen.map.scale);
                }
                if t - self.best_time > p.patience && !self.done {
                    let axis =
                        Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal())
                            .try_normalize(1.0e-6)
                            .unwrap_or(Vector3::z());
                    self.phase = Phase::Wiggle { since: t, axis };
                }
                self.movement.map_or(self.aim, |m| m.at(t))
            }
            Phase::Wiggle { since, axis } => {
                if t - since >= p.wiggle_time {
                    // Back off along the felt push, or back along the route.
                    let back = felt.try_normalize(1.0e-6).unwrap_or_else(|| {
                        let previous = self.perceived[self.target.saturating_sub(1)];
                        (previous.translation.vector - self.aim.translation.vector)
                            .try_normalize(1.0e-6)
                            .unwrap_or(Vector3::zeros())
                    });
                    let mut to = self.aim;
                    to.translation.vector += back * p.back_off;
                    self.phase = Phase::BackOff(Submovement {
                        from: self.aim,
                        to,
                        start: t,
                        duration: p.back_off_time,
                    });
                    return self.aim;
                }
                let swing = p.wiggle_angle
                    * (std::f64::consts::TAU * WIGGLE_HZ * (t - since)).sin() as Real;
                let mut q = self.aim;
                q.rotation = UnitQuaternion::from_scaled_axis(axis * swing) * q.rotation;
                q
            }
            Phase::BackOff(m) => {
                if m.done(t) {
                    self.aim = m.to;
                    self.phase = Phase::Pause {
                        until: t + p.stuck_pause,
                    };
                }
                m.at(t)
            }
            Phase::Pause { until } => {
                if t >= until {
                    self.look_again(seen);
                    self.phase = Phase::Moving;
                }
                self.aim
            }
        }
    }

    /// A fresh look at the part and at where it is going: new errors for
    /// the poses around the target and for the part, and the aim put where
    /// the part is seen.
    fn look_again(&mut self, seen: &Observation) {
        self.looks += 1;
        let last = self.route.len() - 1;
        for i in self.target.saturating_sub(1)..=(self.target + 1).min(last) {
            self.perceived[i] = self.misjudgment().apply(&self.route[i]);
        }
        self.part = self.misjudgment();
        self.aim = self.part.apply(&seen.proxy);
        self.movement = None;
        self.best = Real::INFINITY;
        self.best_time = seen.time;
    }
}

impl Operator for PersonOperator {
    fn act(&mut self, seen: &Observation) -> HandCommand {
        let t = seen.time;
        let p = self.p;
        if self.started.is_none() {
            self.started = Some(t);
            self.best_time = t;
            self.aim = self.part.apply(&seen.proxy);
        }
        let felt = self.perception.feel(t, seen.felt_force);

        // Progress as the person sees it: the part against where it goes.
        let part = self.part.apply(&seen.proxy);
        let goal = self.perceived[self.target];
        let gap = (part.translation.vector - goal.translation.vector).norm();
        if gap < self.best - p.progress_step {
            self.best = gap;
            self.best_time = t;
        }
        if gap <= p.target_width && rotation_angle(&part.rotation, &goal.rotation) <= ARRIVAL_ANGLE
        {
            if self.target + 1 < self.route.len() {
                self.target += 1;
                self.best = Real::INFINITY;
                self.best_time = t;
            } else {
                self.done = true;
            }
        }

        let aim = self.steer(seen, felt);
        let mut target = seen.map.to_device(&aim);
        target.translation.vector += self.tremor.offset(t);

        // A push on the surface the part is seen on and felt against, held
        // by force control along its normal.
        if self.touch.is_some_and(|c| t - c.time > TOUCH_MEMORY) {
            self.touch = None;
        }
        let pressed = felt.norm() > p.touch_threshold;
        if let Some(n) = seen
            .contact_normal
            .filter(|n| pressed && n.dot(&felt) > 0.0)
        {
            let push = match self.touch {
                Some(c) => c.push,
                None => self.uniform(f64::from(p.push_min), f64::from(p.push_max)) as Real,
            };
            self.touch = Some(Touch {
                normal: n,
                depth: n.dot(&seen.handle.translation.vector),
                time: t,
                push,
            });
        }
        let heading = (goal.translation.vector - part.translation.vector)
            .try_normalize(1.0e-6)
            .unwrap_or(Vector3::zeros());
        if self
            .touch
            .is_some_and(|c| c.normal.dot(&heading) > RELEASE_COSINE)
        {
            self.touch = None;
        }
        let kick = (2.0 * f64::from(seen.dt) / PUSH_DRIFT_TIME).sqrt() as Real;
        self.push_drift +=
            -self.push_drift * seen.dt / PUSH_DRIFT_TIME as Real + kick * self.rng.normal();
        if let (Some(c), false) = (
            self.touch,
            matches!(self.phase, Phase::BackOff(_) | Phase::Pause { .. }),
        ) {
            let force = c.push * (1.0 + p.push_variation * self.push_drift.clamp(-3.0, 3.0));
            let along = c.normal.dot(&target.translation.vector) - c.depth;
            target.translation.vector -= c.normal * (along + force / p.hand.stiffness);
        }
        HandCommand::Hold {
            target,
            push: Wrench::default(),
            hand: p.hand,
        }
    }

    fn finished(&self) -> bool {
        self.done
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sd(x: &[Real]) -> Real {
        let n = x.len() as Real;
        let m = x.iter().sum::<Real>() / n;
        (x.iter().map(|v| (v - m).powi(2)).sum::<Real>() / (n - 1.0)).sqrt()
    }

    /// 4,000 draws: a standard deviation is then within ±5 % of its true
    /// value with probability above 99.8 % (its standard error is 1.1 %).
    #[test]
    fn perception_errors_have_the_documented_spreads_along_and_across_the_line_of_sight() {
        let p = PersonParams::default();
        let mut person = PersonOperator::new(vec![Config::identity(); 2], p, 7);
        let [depth, across, up] = person.view;
        let (mut d, mut a, mut u, mut turn) = (vec![], vec![], vec![], vec![]);
        for _ in 0..4000 {
            let m = person.misjudgment();
            d.push(m.offset.dot(&depth));
            a.push(m.offset.dot(&across));
            u.push(m.offset.dot(&up));
            turn.push(m.turn.scaled_axis().x);
        }
        for (name, x, want) in [
            ("depth", &d, p.depth_sigma),
            ("across", &a, p.lateral_sigma),
            ("up", &u, p.lateral_sigma),
            ("turn about x", &turn, p.orientation_sigma),
        ] {
            let got = sd(x);
            assert!(
                (got / want - 1.0).abs() < 0.05,
                "{name}: σ {got}, want {want}"
            );
        }
    }

    #[test]
    fn looking_again_draws_a_fresh_error_not_a_smaller_one() {
        // Over 400 people, the error of the pose they aim at after ten
        // looks is as large as before any: it does not shrink by looking.
        let route = vec![Config::identity(); 3];
        let (mut first, mut later) = (vec![], vec![]);
        for seed in 0..400 {
            let mut person = PersonOperator::new(route.clone(), PersonParams::default(), seed);
            let error = |p: &PersonOperator| {
                (p.perceived[1].translation.vector - p.route[1].translation.vector).norm()
            };
            first.push(error(&person));
            let seen = Observation {
                time: 0.0,
                dt: 0.001,
                handle: hrrtc_core::na::Isometry3::identity(),
                felt_force: Vector3::zeros(),
                felt_torque: Vector3::zeros(),
                proxy: Config::identity(),
                in_contact: false,
                contact_normal: None,
                map: crate::handle::WorkspaceMap {
                    centre: hrrtc_core::na::Point3::origin(),
                    scale: 1.0,
                    radius: 1.0,
                },
            };
            for _ in 0..10 {
                person.look_again(&seen);
            }
            later.push(error(&person));
        }
        let mean = |x: &[Real]| x.iter().sum::<Real>() / x.len() as Real;
        let (a, b) = (mean(&first), mean(&later));
        // The mean of |error| has a standard error of about 3 % here.
        assert!(
            (b / a - 1.0).abs() < 0.15,
            "{a} before, {b} after ten looks"
        );
    }

    #[test]
    fn the_longest_submovement_takes_the_longest_time_fitts_allows() {
        let p = PersonParams::default();
        let d = p.longest_submovement();
        assert!((p.fitts_time(d) - p.submovement_max).abs() < 1e-6);
        // About 9 cm with the defaults: a 15 cm move takes two.
        assert!((0.05..0.15).contains(&d), "{d}");
        assert!(p.fitts_time(0.0) < p.submovement_min);
    }
}
