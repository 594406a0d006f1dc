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
//! (in the configuration metric) since the last one inserted. Without an
//! operator state (no device, or a stale link) every iteration is a machine
//! one.
//!
//! hrrtc extends the algorithm as written where a person at the device
//! showed it failing (issue 22), each extension a switch of [`Extensions`]
//! so that [`Extensions::paper`] is Algorithm 2 exactly:
//! - in contact, q_device is offered too, beside the contact samples (an
//!   iteration whose q_device moved offers it, the others draw a contact
//!   sample), and a q_device that penetrates or lies within the clearance is
//!   projected onto the free space ([`crate::projection`]): the paper's operator can only
//!   show a passage that way, since inside one the part is always in contact;
//! - in contact, the α draw applies too ([`ContactShare`]), so that random
//!   sampling is not starved while the part touches something;
//! - an iteration whose q_device has not moved draws a machine sample
//!   instead of doing nothing (but for α = 0, which asks for none);
//! - operator and contact nodes connect greedily, islands grow, and an
//!   operator node blocked at a mouth tries a local plan
//!   ([`crate::planner::PlannerBase::add_configuration_greedy`]).
//! - in contact, a quarter of the contact iterations are insertion
//!   probes: the part squared to the wall the operator presses it on and
//!   pushed straight in ([`super::insertion`]), where a person jams at an
//!   opening's mouth.
//!
//! and, from the paper's future work (section VI, issue 23):
//! - contact samples keep every surface the part touches, not one plane
//!   ([`super::multi_surface`]);
//! - their spread follows the acceptance of recent draws, and α rises
//!   while the operator is stuck ([`super::adaptive`]).

use super::adaptive::{AlphaAdapter, SpreadAdapter};
use super::ellipse::{Ellipse, EllipseParams};
use super::haptic_sampling::haptic_sampling;
use super::insertion::Insertion;
use super::operator::OperatorState;
use super::shooter::{ContactShooter, Rejection, ShooterKind, ShooterParams};
use crate::geometry::collision::CollisionWorld;
use crate::planner::{Added, BiRrt, Planner, PlannerBase, PlannerError, PlannerSettings, Problem};
use crate::projection::{Projected, ProjectionMode, Projector};
use crate::rng::Rng;
use crate::roadmap::NodeSource;
use crate::validation::EdgeCheck;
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
    /// hrrtc's extensions of Algorithm 2 (absent from settings saved before
    /// they existed, which then get the paper's algorithm).
    #[serde(default = "Extensions::paper")]
    pub extensions: Extensions,
}

/// hrrtc's extensions of Algorithm 2 (see the module documentation); the
/// default turns them all on, [`Extensions::paper`] all off.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Extensions {
    /// In contact, q_device is offered beside the contact sample.
    pub device_in_contact: bool,
    /// How a q_device that is not free is corrected.
    pub projection: ProjectionMode,
    /// In contact, the probability of a random iteration.
    pub contact_share: ContactShare,
    /// An unchanged q_device draws a machine sample instead of an idle
    /// iteration (except at α = 0, which asks for no machine sample).
    pub no_idle: bool,
    /// Operator and contact nodes try this many nearest nodes of each
    /// component (1: the paper's Add_Tree), islands grow, and operator
    /// nodes try a local plan; `None`: the paper's Add_Tree with the
    /// planner's `connect_neighbors`.
    pub greedy_neighbors: Option<usize>,
    /// Contact samples keep every touched surface
    /// ([`super::multi_surface`]); off: the one plane of the paper. Absent
    /// from settings saved before issue 23, which then had it off, as the
    /// two below.
    #[serde(default)]
    pub multi_surface: bool,
    /// The contact samples' spread follows their acceptance
    /// ([`SpreadAdapter`]); off: the paper's fixed spread.
    #[serde(default)]
    pub adaptive_spread: bool,
    /// α rises while the operator is stuck ([`AlphaAdapter`]); off: the
    /// operator's α throughout.
    #[serde(default)]
    pub adaptive_alpha: bool,
    /// In contact, a share of the contact iterations squares the part to
    /// the touched wall and pushes it in ([`super::insertion`]). Absent
    /// from settings saved before it existed, which then had it off.
    #[serde(default)]
    pub insertion: bool,
}

/// The share of random iterations while the part is in contact.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactShare {
    /// None: every iteration in contact is a contact one (the paper).
    None,
    /// α, as outside contact (the default: α = 0 stays operator only, α = 1
    /// stays BiRRT).
    Alpha,
    /// A share of its own (the oracle runs that chose the default).
    Fixed(Alpha),
}

impl ContactShare {
    /// The probability of a random iteration in contact, for authority α.
    pub fn share(self, alpha: Alpha) -> Option<Alpha> {
        match self {
            ContactShare::None => None,
            ContactShare::Alpha => Some(alpha),
            ContactShare::Fixed(a) => Some(a),
        }
    }
}
/// Nearest nodes per component a greedy connection tries.
pub const GREEDY_NEIGHBORS: usize = 3;
/// The share of contact iterations that are insertion probes (with the
/// `insertion` extension): a quarter, so that the paper's contact samples
/// keep three quarters of what they had.
pub const INSERTION_SHARE: f64 = 0.25;

impl Extensions {
    /// Algorithm 2 as the paper writes it.
    pub fn paper() -> Extensions {
        Extensions {
            device_in_contact: false,
            projection: ProjectionMode::Off,
            contact_share: ContactShare::None,
            no_idle: false,
            greedy_neighbors: None,
            multi_surface: false,
            adaptive_spread: false,
            adaptive_alpha: false,
            insertion: false,
        }
    }

    /// The planner of issue 22: the extensions on, but contact on one plane
    /// with the paper's fixed spread and α (the baseline of issue 23's rows).
    pub fn single_plane() -> Extensions {
        Extensions {
            multi_surface: false,
            adaptive_spread: false,
            adaptive_alpha: false,
            insertion: false,
            ..Extensions::default()
        }
    }
}

impl Default for Extensions {
    fn default() -> Self {
        Extensions {
            device_in_contact: true,
            projection: ProjectionMode::Full,
            contact_share: ContactShare::Alpha,
            no_idle: true,
            greedy_neighbors: Some(GREEDY_NEIGHBORS),
            multi_surface: true,
            adaptive_spread: true,
            adaptive_alpha: true,
            insertion: true,
        }
    }
}

impl Default for InteractiveSettings {
    fn default() -> Self {
        InteractiveSettings {
            alpha: Alpha::DEFAULT,
            shooter: ShooterKind::Hrrtc,
            shooter_params: ShooterParams::default(),
            ellipse: EllipseParams::default(),
            device_min_motion: None,
            extensions: Extensions::default(),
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
    /// q_device configurations that were not free, projected onto the free
    /// space (drawn), freed and added (accepted), or not (rejected); their
    /// nodes are operator nodes, also counted in `operator`.
    pub projected: SourceCounter,
    /// Insertion probes (contact iterations, also counted in `contact`):
    /// drawn, pushed in by more than δ and the push's end added
    /// (accepted), or not (rejected: the squared part not free or out of
    /// the bounds, or the push not past δ). A probe whose squared part was
    /// refused counts in `contact.rejected` with no `contact_*` reason.
    #[serde(default)]
    pub inserted: SourceCounter,
    /// How far the accepted projections moved the part: sums and largest,
    /// in micrometres and millidegrees.
    pub projected_um_sum: u64,
    pub projected_um_max: u64,
    pub projected_mdeg_sum: u64,
    pub projected_mdeg_max: u64,
    /// Idle iterations: human mode with a q_device that had not moved, so
    /// nothing was drawn (none with the `no_idle` extension, which draws a
    /// machine sample instead).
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
            (&mut self.projected, c.projected),
            (&mut self.inserted, c.inserted),
        ] {
            a.drawn += b.drawn;
            a.accepted += b.accepted;
            a.rejected += b.rejected;
        }
        self.projected_um_sum += c.projected_um_sum;
        self.projected_mdeg_sum += c.projected_mdeg_sum;
        self.projected_um_max = self.projected_um_max.max(c.projected_um_max);
        self.projected_mdeg_max = self.projected_mdeg_max.max(c.projected_mdeg_max);
        self.operator_unchanged += c.operator_unchanged;
        self.contact_out_of_bounds += c.contact_out_of_bounds;
        self.contact_penetrating += c.contact_penetrating;
        self.contact_floating += c.contact_floating;
        self.contact_no_point += c.contact_no_point;
    }
}

impl SourceCounters {
    /// Counts one accepted projection's motion.
    fn add_projection(&mut self, p: &Projected) {
        let um = (p.translation as f64 * 1.0e6).round() as u64;
        let mdeg = (p.rotation.to_degrees() as f64 * 1.0e3).round() as u64;
        self.projected_um_sum += um;
        self.projected_mdeg_sum += mdeg;
        self.projected_um_max = self.projected_um_max.max(um);
        self.projected_mdeg_max = self.projected_mdeg_max.max(mdeg);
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
    projector: Projector,
    /// Draws a; a stream apart from the random configurations', so that
    /// α = 1 reproduces BiRRT's stream exactly.
    authority: Rng,
    contact_rng: Rng,
    operator: Option<OperatorState>,
    last_device: Option<Config>,
    counters: SourceCounters,
    mode: Option<Mode>,
    spread: SpreadAdapter,
    progress: AlphaAdapter,
    insertion: Insertion,
    /// Whether a contact iteration is a probe, and where it is placed: a
    /// stream apart, so that without the extension nothing else changes.
    insertion_rng: Rng,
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
        if settings.extensions.greedy_neighbors == Some(0) {
            return Err(PlannerError::Setting(
                "greedy_neighbors must be at least 1".into(),
            ));
        }
        let seed = planner.seed;
        let base = PlannerBase::new(problem, world, planner)?;
        let shooter = ContactShooter::new(
            settings.shooter,
            settings.shooter_params,
            world,
            &base.validator,
        );
        let shooter = if settings.extensions.multi_surface {
            shooter.with_multi_surface(base.problem.space.radius)
        } else {
            shooter
        };
        let projector = Projector::new(
            world,
            base.settings.resolution / 2.0,
            base.problem.space.radius,
            settings.extensions.projection,
        );
        let insertion = Insertion::new(world, base.settings.resolution, base.problem.space.radius);
        Ok(InteractivePlanner {
            insertion,
            insertion_rng: Rng::new(seed ^ 0x1A5E_471A_5E47_1A5E),
            birrt: BiRrt::from_base(base),
            settings,
            shooter,
            projector,
            authority: Rng::new(seed ^ 0x0A17_0A17_0A17_0A17),
            contact_rng: Rng::new(seed ^ 0xC0C0_C0C0_C0C0_C0C0),
            operator: None,
            last_device: None,
            counters: SourceCounters::default(),
            mode: None,
            spread: SpreadAdapter::default(),
            progress: AlphaAdapter::default(),
        })
    }

    /// The latest operator state; `None` when there is no device or the link
    /// is stale.
    pub fn set_operator_state(&mut self, state: Option<OperatorState>) {
        if state.is_none() {
            self.progress.reset();
        }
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
    /// the H-RRT-C shooter: the operator state's, times the adaptive
    /// spread's scale.
    pub fn ellipse(&self) -> Option<Ellipse> {
        let state = self.operator.as_ref()?;
        (self.mode_for(Some(state)) == Mode::Contact && self.shooter.kind == ShooterKind::Hrrtc)
            .then_some(state.ellipse)
            .flatten()
            .map(|e| e.scaled(self.spread_scale()))
    }

    /// The scale of the paper's spread contact samples are drawn with (1
    /// without the adaptive spread).
    pub fn spread_scale(&self) -> Real {
        if self.settings.extensions.adaptive_spread {
            self.spread.scale()
        } else {
            1.0
        }
    }

    /// Whether the adaptive α finds the operator stuck now.
    pub fn operator_stuck(&self) -> bool {
        self.settings.extensions.adaptive_alpha && self.progress.stuck()
    }

    /// The α the next draw uses: the operator's, or more while they are
    /// stuck (with the adaptive α).
    pub fn effective_alpha(&self) -> Alpha {
        if self.settings.extensions.adaptive_alpha {
            self.progress.effective(self.settings.alpha)
        } else {
            self.settings.alpha
        }
    }

    /// Lines 2–4 of Algorithm 2: HapticSampling, then Add_Tree; or, with
    /// the `insertion` extension, a share of them an insertion probe.
    fn contact_iteration(&mut self, state: OperatorState) {
        if state.contact.is_none() {
            return;
        }
        if self.settings.extensions.insertion && self.insertion_rng.uniform() < INSERTION_SHARE {
            self.probe_iteration(state);
            return;
        }
        self.mode = Some(Mode::Contact);
        self.counters.contact.drawn += 1;
        let base = self.birrt.base();
        let Some(shot) = haptic_sampling(
            &state,
            &self.shooter,
            self.spread_scale(),
            &base.validator,
            &mut self.contact_rng,
        ) else {
            return;
        };
        self.spread.record(shot.outcome.is_ok());
        match shot.outcome {
            Ok(q) if self.insert(&q, NodeSource::Contact).node.is_some() => {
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

    /// An insertion probe ([`super::insertion`]): the part squared to the
    /// touched wall in front of it, added as a contact node, and pushed in
    /// as far as it goes free; the node it reaches is added and joined to
    /// the first.
    fn probe_iteration(&mut self, state: OperatorState) {
        let Some(wall) = self.insertion.wall(&state) else {
            return;
        };
        self.mode = Some(Mode::Contact);
        self.counters.contact.drawn += 1;
        self.counters.inserted.drawn += 1;
        let probe = self
            .insertion
            .draw(&state.q_device, &wall, &mut self.insertion_rng)
            .within(&self.birrt.base().problem.space);
        let Some(entry) = self.insert(&probe.entry, NodeSource::Contact).node else {
            self.counters.contact.rejected += 1;
            self.counters.inserted.rejected += 1;
            return;
        };
        self.counters.contact.accepted += 1;
        let base = self.birrt.base();
        let space = &base.problem.space;
        let reached = match base.validator.check_edge(&probe.entry, &probe.target) {
            EdgeCheck::Valid => Some(probe.target),
            EdgeCheck::Blocked { t } if t > 0.0 => {
                Some(space.interpolate(&probe.entry, &probe.target, t))
            }
            EdgeCheck::Blocked { .. } => None,
        }
        .filter(|r| space.distance(&probe.entry, r) > base.settings.resolution);
        let Some(reached) = reached else {
            self.counters.inserted.rejected += 1;
            return;
        };
        match self.insert(&reached, NodeSource::Contact).node {
            Some(inner) => {
                let roadmap = &mut self.birrt.base_mut().roadmap;
                if !roadmap.same_component(entry, inner) {
                    roadmap.connect(entry, inner);
                }
                self.counters.inserted.accepted += 1;
            }
            None => self.counters.inserted.rejected += 1,
        }
    }

    /// Add_Tree for a node from `source`: the paper's, or with the
    /// extensions the greedy connection (a local plan for operator nodes).
    fn insert(&mut self, q: &Config, source: NodeSource) -> Added {
        let base = self.birrt.base_mut();
        match self.settings.extensions.greedy_neighbors {
            None => base.add_configuration(q, source),
            Some(k) => {
                let local = (source == NodeSource::Operator).then_some(&self.projector);
                base.add_configuration_greedy(q, source, k, local)
            }
        }
    }

    /// Whether q_device moved by more than the minimum motion since the
    /// last one offered (the first one always has).
    fn device_moved(&self, q: &Config) -> bool {
        let base = self.birrt.base();
        let min = self
            .settings
            .device_min_motion
            .unwrap_or(base.settings.resolution);
        self.last_device
            .is_none_or(|last| base.problem.space.distance(&last, q) > min)
    }

    /// Human mode, lines 10–12: offers q_device to the roadmap, projected
    /// onto the free space when it is not free (with the extensions).
    fn offer_device(&mut self, q: Config) {
        self.mode = Some(Mode::Operator);
        self.last_device = Some(q);
        self.counters.operator.drawn += 1;
        let Some((q, projected)) = self.free_device(q) else {
            self.counters.operator.rejected += 1;
            return;
        };
        let added = self.insert(&q, NodeSource::Operator).node.is_some();
        let c = &mut self.counters;
        if added {
            c.operator.accepted += 1;
        } else {
            c.operator.rejected += 1;
        }
        if let Some(p) = projected {
            if added {
                c.projected.accepted += 1;
                c.add_projection(&p);
            } else {
                c.projected.rejected += 1;
            }
        }
    }

    /// q_device, or where the projection moved it (with what it did) when
    /// it was not free; `None` when it could not be freed. Without
    /// projection, q_device as it is (Add_Tree then refuses it if needed).
    fn free_device(&mut self, q: Config) -> Option<(Config, Option<Projected>)> {
        let base = self.birrt.base();
        if self.projector.mode() == ProjectionMode::Off || !base.problem.space.contains(&q) {
            return Some((q, None));
        }
        match self.projector.project(&q, &base.validator) {
            Ok(p) if p.steps == 0 => Some((q, None)),
            Ok(p) => {
                self.counters.projected.drawn += 1;
                Some((p.config, Some(p)))
            }
            Err(_) => {
                self.counters.projected.drawn += 1;
                self.counters.projected.rejected += 1;
                None
            }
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
        let base = self.birrt.base_mut();
        if self.settings.extensions.greedy_neighbors.is_some() && !base.solved() {
            base.grow_island(&q_rand);
        }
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
    /// 10–12). With the extensions, the draw a is taken in contact too, and
    /// a human iteration offers q_device when it moved, else a contact
    /// sample in contact and a random one outside (see the module
    /// documentation). Each iteration draws one sample, or is idle.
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
        let ext = self.settings.extensions;
        if let (true, Some(s)) = (ext.adaptive_alpha, state) {
            let base = self.birrt.base();
            self.progress
                .observe(&s.q_device, base.iterations, &base.problem.space);
        }
        let alpha = self.effective_alpha();
        if let (Mode::Contact, Some(s)) = (mode, state) {
            // The extension's α draw in contact, from the same stream.
            if let Some(c) = ext.contact_share.share(alpha) {
                if c.is_machine(self.authority.uniform()) {
                    self.random_iteration();
                    return;
                }
            }
            self.birrt.base_mut().iterations += 1;
            // The extension: a q_device that moved comes first, the contact
            // sample otherwise.
            if ext.device_in_contact && self.device_moved(&s.q_device) {
                self.offer_device(s.q_device);
            } else {
                self.contact_iteration(s);
            }
            return;
        }
        // Line 6: drawn in every free-space iteration, so that the stream of
        // draws does not depend on when the operator was present.
        let a = self.authority.uniform();
        match state {
            Some(s) if mode == Mode::Operator && !alpha.is_machine(a) => {
                if self.device_moved(&s.q_device) {
                    self.birrt.base_mut().iterations += 1;
                    self.offer_device(s.q_device);
                } else if ext.no_idle && alpha.get() > 0.0 {
                    // Nothing new from the operator: a machine sample.
                    self.random_iteration();
                } else {
                    self.mode = Some(Mode::Operator);
                    self.birrt.base_mut().iterations += 1;
                    self.counters.operator_unchanged += 1;
                }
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
