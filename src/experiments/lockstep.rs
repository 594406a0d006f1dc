//! One lockstep run: the virtual arm (device model and simulated operator)
//! and a planner in one process on a virtual clock.
//!
//! At each 1 ms servo tick the arm steps once, the operator state is updated
//! from the device state (q_device = the proxy pose, f_u = the operator's
//! force through the coupling), exactly as the daemon's OperatorThread does,
//! and the planner runs a fixed number of iterations. The results therefore
//! do not depend on the machine's speed, and a seed reproduces a run. The
//! time reported is the operator's (virtual) time to solve, as the paper's
//! times are; the planner's CPU time is reported beside it.

use std::sync::Arc;
use std::time::Instant;

use hrrtc_arm::operator::{BackAndForth, PersonOperator, PersonParams, RouteParams};
use hrrtc_arm::{ArmParams, ArmWorld, VirtualArm};
use hrrtc_core::contact::EllipseParams;
use hrrtc_core::contact::{
    ContactDetector, DeviceReading, InteractivePlanner, InteractiveSettings, OperatorState,
    SourceCounters, DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::na::Point3;
use hrrtc_core::planner::{BiRrt, Planner, PlannerSettings, Problem, Rrt};
use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::scene::{PassageProgress, Scene};
use hrrtc_core::validation::Validator;
use hrrtc_core::Real;

/// Planner iterations per 1 ms servo tick: 10,000 iterations per second of
/// operator time. The interactive planner runs 20,000–60,000 iterations per
/// second on one core of the 2-core reference machine (docs/BENCHMARKS.md),
/// so this rate is one the real daemon sustains with room to spare.
pub const ITERATIONS_PER_TICK: u32 = 10;

/// The servo period of the lockstep clock (s).
pub const TICK: f64 = 0.001;

/// Who holds the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operator {
    /// No operator: an automatic planner alone.
    None,
    /// The oracle: the route operator (the scene's verified route, errors
    /// that shrink when stuck) on the haptic arm (force feedback).
    Haptic,
    /// The oracle on a non-actuated 6D mouse (no feedback, no collision
    /// response).
    Mouse,
    /// The simulated person ([`hrrtc_arm::operator::PersonOperator`]) on
    /// the haptic arm.
    Person,
    /// The simulated person on the 6D mouse.
    PersonMouse,
}

impl Operator {
    /// Whether the device renders contact forces.
    pub fn feedback(self) -> bool {
        matches!(self, Operator::Haptic | Operator::Person)
    }

    /// The simulated operator for `scene`, drawn from `seed`.
    pub fn make(self, scene: &Scene, seed: u64) -> Option<Box<dyn hrrtc_arm::operator::Operator>> {
        let route = if scene.route.is_empty() {
            vec![scene.start, scene.goal]
        } else {
            scene.route.clone()
        };
        match self {
            Operator::None => None,
            Operator::Haptic | Operator::Mouse => Some(Box::new(BackAndForth::new(
                route,
                scene.space.radius,
                RouteParams::default(),
                seed,
            ))),
            Operator::Person | Operator::PersonMouse => Some(Box::new(PersonOperator::new(
                route,
                PersonParams::default(),
                seed,
            ))),
        }
    }
}

/// Which planner grows the roadmap.
#[derive(Clone, Debug)]
pub enum PlannerKind {
    Rrt,
    BiRrt,
    Interactive(InteractiveSettings),
    /// No planner: the operator's own part trajectory, checked edge by edge
    /// as the planner checks edges, solves when it joins start to goal.
    Trajectory,
}

#[derive(Clone)]
pub struct RunConfig {
    pub scene: Arc<Scene>,
    /// Shared by every run on the scene: building it takes about a second.
    pub world: Option<Arc<ArmWorld>>,
    pub planner: PlannerKind,
    pub operator: Operator,
    pub seed: u64,
    /// Virtual seconds after which the run counts as unsolved.
    pub cap: f64,
    /// The paper's contact rule (see `scenarios::Row`).
    pub keep_first_plane: bool,
    /// The arm reports its sunk proxy (see `scenarios::Row`).
    pub sunk_proxy: bool,
    /// Planner iterations per 1 ms servo tick ([`ITERATIONS_PER_TICK`]
    /// by default).
    pub iterations_per_tick: u32,
}

#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    pub solved: bool,
    /// Virtual (operator) time until solved, or the cap (s).
    pub time_s: f64,
    /// CPU time of the run (planner, arm and operator) (s).
    pub cpu_s: f64,
    pub iterations: u64,
    pub nodes: usize,
    pub edges: usize,
    pub collision_checks: u64,
    pub counters: SourceCounters,
    /// Fraction of ticks the arm was in contact.
    pub contact_fraction: f64,
    /// Whether the operator reached the end of its route (at least once).
    pub route_done: bool,
    /// Waypoints of the solution path (the roadmap's own, before
    /// shortcutting) from each source: start, goal, random, operator,
    /// contact. Empty when unsolved.
    pub path_sources: std::collections::BTreeMap<String, usize>,
    /// Where the part was when the run ended: its route progress, the
    /// fraction of the route's poses it had come within reach of (a pose
    /// counts once the part came within 2 cm of it, in order).
    pub route_reached: f64,
    /// For trajectory runs: how far the part's own trajectory stayed valid
    /// (s of operator time), and whether it broke (an edge the planner
    /// would refuse).
    pub trajectory_valid_s: f64,
    pub trajectory_broken: bool,
    /// How many of the scene's passages (its openings, in order) the part
    /// had gone through when the run ended, and how many there are (0 for
    /// a run without a device).
    pub passages_passed: usize,
    pub passages: usize,
    /// Per passage, in order: what the planner did while the part was in it.
    pub passage_tallies: Vec<PassageTally>,
}

/// What the planner did inside one passage (the part's reference point in
/// the opening's box).
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct PassageTally {
    /// Operator nodes of the final roadmap inside the passage.
    pub operator_nodes: usize,
    /// Contact samples drawn, and added, while the device was inside it.
    pub contact_drawn: u64,
    pub contact_accepted: u64,
}

/// How many of `sources` are of each kind.
pub fn tally(
    sources: &[hrrtc_core::roadmap::NodeSource],
) -> std::collections::BTreeMap<String, usize> {
    let mut t = std::collections::BTreeMap::new();
    for s in sources {
        *t.entry(s.as_str().to_string()).or_default() += 1;
    }
    t
}

enum AnyPlanner {
    Rrt(Rrt),
    BiRrt(BiRrt),
    Interactive(Box<InteractivePlanner>),
}

impl AnyPlanner {
    fn get(&mut self) -> &mut dyn Planner {
        match self {
            AnyPlanner::Rrt(p) => p,
            AnyPlanner::BiRrt(p) => p,
            AnyPlanner::Interactive(p) => p.as_mut(),
        }
    }
}

/// Route progress of `part`: advances `reached` while the part comes within
/// 2 cm of the next route pose.
fn track_route(scene: &Scene, part: &hrrtc_core::Config, reached: &mut usize) {
    while let Some(q) = scene.route.get(*reached) {
        if (q.translation.vector - part.translation.vector).norm() > 0.02 {
            break;
        }
        *reached += 1;
    }
}

fn route_fraction(scene: &Scene, reached: usize) -> f64 {
    reached as f64 / scene.route.len().max(1) as f64
}

/// The operator alone: the part's trajectory, each tick's motion checked as
/// the planner checks an edge, until it breaks, joins the goal (a valid
/// edge no longer than the planner's extension) or the cap.
fn run_trajectory(cfg: &RunConfig) -> anyhow::Result<RunResult> {
    let scene = cfg.scene.clone();
    let settings = PlannerSettings::for_scene(&scene);
    let validator = Validator::for_scene(&scene, settings.resolution);
    let reach = settings.range.unwrap_or(Real::INFINITY);
    let mut device = Device::new(cfg)?;
    let cpu = CpuClock::start();
    let ticks = (cfg.cap / TICK).round() as u64;
    let mut result = RunResult::default();
    let mut last = scene.start;
    let mut reached = 0;
    let mut passages = PassageProgress::new(scene.start.translation.vector.into());
    let mut t = 0;
    while t < ticks {
        device.tick();
        t += 1;
        let part = device.proxy;
        track_route(&scene, &part, &mut reached);
        passages.update(&scene.passages, part.translation.vector.into());
        if !result.trajectory_broken {
            if validator.edge_is_valid(&last, &part) {
                last = part;
                result.trajectory_valid_s = t as f64 * TICK;
            } else {
                result.trajectory_broken = true;
            }
        }
        // Joining the goal, checked every 10 ms.
        if !result.trajectory_broken && t % 10 == 0 {
            let d = scene.space.distance(&part, &scene.goal);
            if d <= reach && validator.edge_is_valid(&part, &scene.goal) {
                result.solved = true;
                break;
            }
        }
    }
    result.time_s = t as f64 * TICK;
    result.route_reached = route_fraction(&scene, reached);
    result.passages_passed = passages.passed();
    result.passages = scene.passages.len();
    result.contact_fraction = device.in_contact as f64 / t.max(1) as f64;
    result.route_done = device.operator.finished();
    result.collision_checks = validator.checks();
    result.cpu_s = cpu.seconds();
    Ok(result)
}

/// Runs one experiment to a solution or to the cap.
pub fn run(cfg: &RunConfig) -> anyhow::Result<RunResult> {
    if matches!(cfg.planner, PlannerKind::Trajectory) {
        return run_trajectory(cfg);
    }
    let scene = cfg.scene.clone();
    let settings = PlannerSettings {
        seed: cfg.seed,
        ..PlannerSettings::for_scene(&scene)
    };
    let mut planner = match &cfg.planner {
        PlannerKind::Rrt => AnyPlanner::Rrt(Rrt::new(Problem::of(&scene), &scene.world, settings)?),
        PlannerKind::BiRrt => {
            AnyPlanner::BiRrt(BiRrt::new(Problem::of(&scene), &scene.world, settings)?)
        }
        PlannerKind::Interactive(s) => AnyPlanner::Interactive(Box::new(InteractivePlanner::new(
            Problem::of(&scene),
            &scene.world,
            settings,
            s.clone(),
        )?)),
        PlannerKind::Trajectory => unreachable!("trajectory runs return above"),
    };
    let cpu = CpuClock::start();
    let ticks = (cfg.cap / TICK).round() as u64;
    let mut result = RunResult::default();
    let mut device = match cfg.operator {
        Operator::None => None,
        _ => Some(Device::new(cfg)?),
    };
    let mut t = 0;
    let mut reached = 0;
    let mut passages = PassageProgress::new(scene.start.translation.vector.into());
    let mut tallies = vec![PassageTally::default(); scene.passages.len()];
    while t < ticks && !planner.get().base().solved() {
        let mut inside = None;
        if let Some(d) = device.as_mut() {
            let state = d.tick();
            track_route(&scene, &d.proxy, &mut reached);
            let at: Point3<Real> = d.proxy.translation.vector.into();
            passages.update(&scene.passages, at);
            inside = scene.passages.iter().position(|p| p.contains(&at));
            if let AnyPlanner::Interactive(p) = &mut planner {
                p.set_operator_state(state);
            }
        }
        let before = contact_counts(&planner);
        let p = planner.get();
        for _ in 0..cfg.iterations_per_tick {
            p.step();
        }
        if let Some(k) = inside {
            let after = contact_counts(&planner);
            tallies[k].contact_drawn += after.0 - before.0;
            tallies[k].contact_accepted += after.1 - before.1;
        }
        t += 1;
    }
    for node in planner.get().base().roadmap.nodes() {
        if node.source == NodeSource::Operator {
            let at: Point3<Real> = node.config.translation.vector.into();
            if let Some(k) = scene.passages.iter().position(|p| p.contains(&at)) {
                tallies[k].operator_nodes += 1;
            }
        }
    }
    result.passage_tallies = tallies;
    result.route_reached = route_fraction(&scene, reached);
    result.passages_passed = passages.passed();
    // Without a device there is no part moving through the scene.
    result.passages = if device.is_some() {
        scene.passages.len()
    } else {
        0
    };
    result.solved = planner.get().base().solved();
    result.path_sources = tally(&planner.get().base().path_sources().unwrap_or_default());
    result.time_s = t as f64 * TICK;
    if let Some(d) = &device {
        result.contact_fraction = d.in_contact as f64 / t.max(1) as f64;
        result.route_done = d.operator.finished();
    }
    if let AnyPlanner::Interactive(p) = &planner {
        result.counters = *p.counters();
    }
    let stats = planner.get().base().stats();
    result.iterations = stats.iterations;
    result.nodes = stats.nodes;
    result.edges = stats.edges;
    result.collision_checks = stats.collision_checks;
    result.cpu_s = cpu.seconds();
    Ok(result)
}

/// The interactive planner's contact samples so far: drawn, added.
fn contact_counts(planner: &AnyPlanner) -> (u64, u64) {
    match planner {
        AnyPlanner::Interactive(p) => (p.counters().contact.drawn, p.counters().contact.accepted),
        _ => (0, 0),
    }
}

/// The arm, its operator and the operator state, stepped together.
struct Device {
    arm: VirtualArm,
    operator: Box<dyn hrrtc_arm::operator::Operator>,
    detector: ContactDetector,
    /// HapticSampling's parameters, for the ellipse the operator state carries.
    sampling: EllipseParams,
    state: Option<OperatorState>,
    in_contact: u64,
    /// The part's pose after the last tick.
    proxy: hrrtc_core::Config,
}

impl Device {
    fn new(cfg: &RunConfig) -> anyhow::Result<Device> {
        let scene = &cfg.scene;
        let world = match &cfg.world {
            Some(w) => w.clone(),
            None => Arc::new(ArmWorld::build(scene)?),
        };
        let mut params = ArmParams::for_scene(scene);
        params.feedback = cfg.operator.feedback();
        params.proxy.report_out_of_surface = !cfg.sunk_proxy;
        Ok(Device {
            arm: VirtualArm::new(world, params, scene.start)?,
            operator: cfg
                .operator
                .make(scene, cfg.seed)
                .ok_or_else(|| anyhow::anyhow!("a device run needs an operator"))?,
            detector: {
                let d = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
                if cfg.keep_first_plane {
                    d.keeping_first_plane()
                } else {
                    d
                }
            },
            sampling: match &cfg.planner {
                PlannerKind::Interactive(s) => s.ellipse,
                _ => EllipseParams::default(),
            },
            state: None,
            in_contact: 0,
            proxy: scene.start,
        })
    }

    /// One servo tick; returns the operator state the planner sees.
    fn tick(&mut self) -> Option<OperatorState> {
        let d = self.arm.step(self.operator.as_mut());
        self.in_contact += d.in_contact() as u64;
        self.proxy = d.proxy;
        let reading = DeviceReading {
            pose: d.proxy,
            force: d.force,
        };
        // A reading the operator state refuses keeps the previous state.
        if let Ok(s) = OperatorState::update(
            self.state.as_ref(),
            &reading,
            &self.detector,
            &self.sampling,
        ) {
            self.state = Some(s);
        }
        self.state
    }
}

/// CPU time of the calling thread, from /proc on Linux (10 ms resolution);
/// wall-clock time elsewhere.
struct CpuClock {
    start: Option<f64>,
    wall: Instant,
}

impl CpuClock {
    fn start() -> CpuClock {
        CpuClock {
            start: thread_cpu(),
            wall: Instant::now(),
        }
    }

    fn seconds(&self) -> f64 {
        match (self.start, thread_cpu()) {
            (Some(a), Some(b)) => b - a,
            _ => self.wall.elapsed().as_secs_f64(),
        }
    }
}

fn thread_cpu() -> Option<f64> {
    cpu_seconds("/proc/thread-self/stat")
}

/// User plus system CPU time (s) from a Linux `stat` file of /proc: the
/// 14th and 15th fields of its line, in clock ticks (100 per second).
pub fn cpu_seconds(stat_file: &str) -> Option<f64> {
    let text = std::fs::read_to_string(stat_file).ok()?;
    // Fields after the parenthesised command name.
    let rest = text.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, s): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + s) / 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trajectory(scene: &str, operator: Operator, seed: u64, cap: f64) -> RunResult {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(format!("{scene}.toml"));
        let scene = Arc::new(Scene::load(file).unwrap());
        run(&RunConfig {
            scene,
            world: None,
            planner: PlannerKind::Trajectory,
            operator,
            seed,
            cap,
            keep_first_plane: false,
            sunk_proxy: false,
            iterations_per_tick: ITERATIONS_PER_TICK,
        })
        .unwrap()
    }

    #[test]
    fn a_person_alone_carries_the_part_across_an_empty_scene() {
        let r = trajectory("free", Operator::Person, 3, 60.0);
        assert!(r.solved && !r.trajectory_broken, "{r:?}");
        assert!(r.time_s < 60.0);
    }

    #[test]
    fn the_oracle_alone_is_counted_through_the_openings_it_goes_through() {
        let r = trajectory("wall_hole", Operator::Haptic, 1, 30.0);
        assert_eq!((r.passages_passed, r.passages), (1, 1), "{r:?}");
        // At the start nothing is passed: the count follows the part.
        let r = trajectory("wall_hole", Operator::Haptic, 1, 0.5);
        assert_eq!((r.passages_passed, r.passages), (0, 1), "{r:?}");
    }

    #[test]
    fn a_part_taken_through_a_wall_breaks_its_trajectory() {
        // The 6D mouse's part goes through obstacles; the planner's own
        // edge check refuses the first motion into one.
        let r = trajectory("crossing_planes", Operator::PersonMouse, 1, 60.0);
        assert!(r.trajectory_broken && !r.solved, "{r:?}");
        assert!(r.trajectory_valid_s < r.time_s);
    }
}
