//! The interactive planner, the paper's Algorithm 2 (H-RRT-C: Haptic RRT in
//! Contact), derived from BiRRT as the authors' InteractivePlanner derives
//! from HPP's.
//!
//! Each iteration, with the latest operator state:
//! - in contact (and with a contact shooter): HapticSampling draws a contact
//!   configuration (Algorithm 1, [`haptic_sampling`])
//!   and Add_Tree inserts it (`PlannerBase::add_configuration`);
//! - otherwise a ~ U(0, 1): a ≤ α is machine mode: a random configuration
//!   drives one BiRRT iteration (extend the start and goal trees towards it,
//!   join them), so α = 1 is exactly BiRRT with the same seed; a > α is
//!   human mode: q_device is inserted with `add_configuration`.
//!
//! q_device is inserted only when it moved by more than `device_min_motion`
//! (in the configuration metric) since the last one inserted; an unchanged
//! q_device makes an idle iteration, counted apart. Without an operator state
//! (no device, or a stale link) every iteration is a machine one.

use super::ellipse::{Ellipse, EllipseParams};
use super::haptic_sampling::haptic_sampling;
use super::operator::OperatorState;
use super::shooter::{ContactShooter, Rejection, ShooterKind, ShooterParams};
use crate::geometry::collision::CollisionWorld;
use crate::planner::{BiRrt, Planner, PlannerBase, PlannerError, PlannerSettings, Problem};
use crate::rng::Rng;
use crate::roadmap::NodeSource;
use crate::{Config, Real};
pub use hrrtc_params::{Alpha, ParamError};

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct InteractiveSettings {
    /// α, the authority-sharing parameter: the probability of a machine
    /// (random) sample when not in contact.
    pub alpha: Alpha,
    pub shooter: ShooterKind,
    pub shooter_params: ShooterParams,
    /// HapticSampling's parameters. The planner samples the ellipse that
    /// arrives with the operator state, so these are applied where that
    /// state is computed ([`OperatorState::update`]); they live here so that
    /// one value describes a whole H-RRT-C configuration.
    pub ellipse: EllipseParams,
    /// q_device must move this far (metres, configuration metric) to be
    /// inserted again; `None`: the edge-validation step δ.
    pub device_min_motion: Option<Real>,
}

impl Default for InteractiveSettings {
    fn default() -> Self {
        InteractiveSettings {
            alpha: Alpha::DEFAULT,
            shooter: ShooterKind::Hrrtc,
            shooter_params: ShooterParams::default(),
            ellipse: EllipseParams::default(),
            device_min_motion: None,
        }
    }
}

/// Samples drawn from one source and what became of them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SourceCounter {
    pub drawn: u64,
    /// Added a node to the roadmap.
    pub accepted: u64,
    pub rejected: u64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SourceCounters {
    pub random: SourceCounter,
    pub operator: SourceCounter,
    pub contact: SourceCounter,
    /// Human-mode iterations skipped because q_device had not moved.
    pub operator_unchanged: u64,
    /// Contact samples rejected, by reason.
    pub contact_out_of_bounds: u64,
    pub contact_penetrating: u64,
    pub contact_floating: u64,
    pub contact_no_point: u64,
}

impl std::ops::AddAssign for SourceCounters {
    /// Adds another planner's counters (a run that replaced its planner
    /// when the parameters changed keeps counting).
    fn add_assign(&mut self, c: SourceCounters) {
        for (a, b) in [
            (&mut self.random, c.random),
            (&mut self.operator, c.operator),
            (&mut self.contact, c.contact),
        ] {
            a.drawn += b.drawn;
            a.accepted += b.accepted;
            a.rejected += b.rejected;
        }
        self.operator_unchanged += c.operator_unchanged;
        self.contact_out_of_bounds += c.contact_out_of_bounds;
        self.contact_penetrating += c.contact_penetrating;
        self.contact_floating += c.contact_floating;
        self.contact_no_point += c.contact_no_point;
    }
}

/// Where the planner's samples come from: of one iteration, or of the
/// iterations an operator state leads to ([`mode_for`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Machine mode only: random configurations.
    Random,
    /// Human mode (q_device), or for an operator state, human and machine
    /// modes shared by α.
    Operator,
    /// Contact configurations from the contact shooter.
    Contact,
}

pub struct InteractivePlanner {
    birrt: BiRrt,
    pub settings: InteractiveSettings,
    shooter: ContactShooter,
    /// Draws a; a stream apart from the random configurations', so that
    /// α = 1 reproduces BiRRT's stream exactly.
    authority: Rng,
    contact_rng: Rng,
    operator: Option<OperatorState>,
    last_device: Option<Config>,
    counters: SourceCounters,
    mode: Option<Mode>,
}

impl InteractivePlanner {
    /// H-RRT-C (or I-RRT-C) for `problem` in `world`, whose part and
    /// obstacles also give the contact shooter its surfaces.
    pub fn new(
        problem: Problem,
        world: &CollisionWorld,
        planner: PlannerSettings,
        settings: InteractiveSettings,
    ) -> Result<Self, PlannerError> {
        if let Some(m) = settings
            .device_min_motion
            .filter(|m| !(m.is_finite() && *m >= 0.0))
        {
            return Err(PlannerError::Setting(format!(
                "device_min_motion must be ≥ 0, got {m}"
            )));
        }
        let seed = planner.seed;
        let base = PlannerBase::new(problem, world, planner)?;
        let shooter = ContactShooter::new(
            settings.shooter,
            settings.shooter_params,
            world,
            &base.validator,
        );
        Ok(InteractivePlanner {
            birrt: BiRrt::from_base(base),
            settings,
            shooter,
            authority: Rng::new(seed ^ 0x0A17_0A17_0A17_0A17),
            contact_rng: Rng::new(seed ^ 0xC0C0_C0C0_C0C0_C0C0),
            operator: None,
            last_device: None,
            counters: SourceCounters::default(),
            mode: None,
        })
    }

    /// The latest operator state; `None` when there is no device or the link
    /// is stale.
    pub fn set_operator_state(&mut self, state: Option<OperatorState>) {
        self.operator = state;
    }

    pub fn operator_state(&self) -> Option<&OperatorState> {
        self.operator.as_ref()
    }

    /// Changes α between iterations (the daemon's set_params).
    pub fn set_alpha(&mut self, alpha: Alpha) {
        self.settings.alpha = alpha;
    }

    pub fn counters(&self) -> &SourceCounters {
        &self.counters
    }

    /// The source of the last iteration's sample.
    pub fn mode(&self) -> Option<Mode> {
        self.mode
    }

    /// Whether `step` does nothing until an operator state arrives: α = 0
    /// means every sample outside contact is the operator's, so with no
    /// operator (none yet, or a stale link) a random one would break it.
    pub fn waiting_for_operator(&self) -> bool {
        self.operator.is_none() && self.settings.alpha.get() == 0.0
    }

    /// Algorithm 2's choice for an operator state: `Contact` (line 2) when
    /// the part touches a surface and there is a contact shooter;
    /// otherwise `Operator` when there is an operator and α < 1, where line
    /// 6's draw then picks machine or human mode; `Random` when every sample
    /// is a machine one (no operator, a stale link, or α = 1).
    pub fn mode_for(&self, state: Option<&OperatorState>) -> Mode {
        mode_for(state, self.shooter.kind, self.settings.alpha)
    }

    /// The ellipse contact samples are drawn in now, when in contact with
    /// the H-RRT-C shooter.
    pub fn ellipse(&self) -> Option<Ellipse> {
        let state = self.operator.as_ref()?;
        (self.mode_for(Some(state)) == Mode::Contact && self.shooter.kind == ShooterKind::Hrrtc)
            .then_some(state.ellipse)
            .flatten()
    }

    /// Lines 2–4 of Algorithm 2: HapticSampling, then Add_Tree.
    fn contact_iteration(&mut self, state: OperatorState) {
        if state.contact.is_none() {
            return;
        }
        self.mode = Some(Mode::Contact);
        self.counters.contact.drawn += 1;
        let base = self.birrt.base_mut();
        let Some(shot) = haptic_sampling(
            &state,
            &self.shooter,
            &base.validator,
            &mut self.contact_rng,
        ) else {
            return;
        };
        match shot.outcome {
            Ok(q)
                if base
                    .add_configuration(&q, NodeSource::Contact)
                    .node
                    .is_some() =>
            {
                self.counters.contact.accepted += 1
            }
            Ok(_) => self.counters.contact.rejected += 1,
            Err(why) => {
                self.counters.contact.rejected += 1;
                *match why {
                    Rejection::OutOfBounds => &mut self.counters.contact_out_of_bounds,
                    Rejection::Penetrating => &mut self.counters.contact_penetrating,
                    Rejection::Floating => &mut self.counters.contact_floating,
                    Rejection::NoPoint => &mut self.counters.contact_no_point,
                } += 1;
            }
        }
    }

    fn operator_iteration(&mut self, q: Config) {
        self.mode = Some(Mode::Operator);
        let base = self.birrt.base_mut();
        let min = self
            .settings
            .device_min_motion
            .unwrap_or(base.settings.resolution);
        if self
            .last_device
            .is_some_and(|last| base.problem.space.distance(&last, &q) <= min)
        {
            self.counters.operator_unchanged += 1;
            return;
        }
        self.last_device = Some(q);
        self.counters.operator.drawn += 1;
        if base
            .add_configuration(&q, NodeSource::Operator)
            .node
            .is_some()
        {
            self.counters.operator.accepted += 1;
        } else {
            self.counters.operator.rejected += 1;
        }
    }

    fn random_iteration(&mut self) {
        self.mode = Some(Mode::Random);
        let before = self.birrt.base().roadmap.node_count();
        // BiRRT's own iteration, drawn from the same stream as BiRrt::step.
        let base = self.birrt.base_mut();
        base.iterations += 1;
        let q_rand = base.problem.space.sample_uniform(&mut base.rng);
        self.birrt.step_towards(&q_rand);
        self.counters.random.drawn += 1;
        if self.birrt.base().roadmap.node_count() > before {
            self.counters.random.accepted += 1;
        } else {
            self.counters.random.rejected += 1;
        }
    }
}

impl Planner for InteractivePlanner {
    fn base(&self) -> &PlannerBase {
        self.birrt.base()
    }

    fn base_mut(&mut self) -> &mut PlannerBase {
        self.birrt.base_mut()
    }

    /// Algorithm 2, one turn of its loop: contact sampling in contact
    /// (lines 2–4), otherwise the draw a (line 6) picks machine mode, a
    /// random configuration (lines 7–9), or human mode, q_device (lines
    /// 10–12).
    fn step(&mut self) {
        if self.birrt.base().solved() {
            return;
        }
        let state = self.operator;
        if self.waiting_for_operator() {
            self.mode = None;
            return;
        }
        let mode = self.mode_for(state.as_ref());
        if let (Mode::Contact, Some(s)) = (mode, state) {
            self.birrt.base_mut().iterations += 1;
            self.contact_iteration(s);
            return;
        }
        // Line 6: drawn in every free-space iteration, so that the stream of
        // draws does not depend on when the operator was present.
        let a = self.authority.uniform();
        match state {
            Some(s) if mode == Mode::Operator && !self.settings.alpha.is_machine(a) => {
                self.birrt.base_mut().iterations += 1;
                self.operator_iteration(s.q_device);
            }
            _ => self.random_iteration(),
        }
    }
}

/// [`InteractivePlanner::mode_for`] for a planner with contact shooter
/// `shooter` and authority `alpha`: the one decision that the planner acts on
/// and that the daemon's feedback reports.
pub fn mode_for(state: Option<&OperatorState>, shooter: ShooterKind, alpha: Alpha) -> Mode {
    match state {
        Some(s) if s.contact.is_some() && shooter != ShooterKind::None => Mode::Contact,
        Some(_) if alpha.get() < 1.0 => Mode::Operator,
        _ => Mode::Random,
    }
}
