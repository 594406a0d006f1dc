//! Sampling-based planners on one roadmap type.
//!
//! A planner is given a [`Problem`] (the configuration space, the start and
//! the goal, as OMPL's problem definition) and the state validity checker
//! (the part and obstacles of a `CollisionWorld`), not a whole scene: a
//! caller can plan in a world of its own making. `PlannerBase` plays the part
//! of HPP's PathPlanner: it owns the problem, the motion validator it builds
//! on the checker, the start and goal nodes and the roadmap being grown, and offers the two ways a configuration enters the roadmap:
//! `extend` (RRT's steering towards a sample, keeping the valid part) and
//! `add_configuration` (the paper's Add_Tree). `Rrt` and `BiRrt` are the
//! automatic planners; the paper's `InteractivePlanner` (Algorithm 2, in
//! [`crate::contact`]) builds on BiRRT and the same base.

mod birrt;
mod connect;
mod rrt;
mod saved;

use std::time::{Duration, Instant};

pub use birrt::BiRrt;
pub use connect::LOCAL_PLAN_REACH;
pub use rrt::Rrt;
pub use saved::{config_of_saved, saved_config, RestoreError, SavedRoadmap, StoredConfig};

use crate::geometry::collision::CollisionWorld;
use crate::path::{self, Path};
use crate::rng::Rng;
use crate::roadmap::{NodeId, NodeSource, Roadmap};
use crate::scene::Scene;
use crate::space::ConfigSpace;
use crate::validation::{EdgeCheck, Validator, DEFAULT_RESOLUTION};
use crate::{Config, Real};

/// The most configuration checks one edge across the whole workspace may
/// need (diagonal / δ); finer settings are refused rather than left to run
/// for hours per edge.
pub const MAX_STEPS_PER_EDGE: Real = 1.0e6;

/// Knobs shared by the planners. `for_scene` gives the documented defaults,
/// with the scene file's `resolution` and `range` taking precedence.
#[derive(Clone, Debug)]
pub struct PlannerSettings {
    /// Edge-validation step δ (metres).
    pub resolution: Real,
    /// Maximum extension length (metres); `None` extends all the way to the
    /// sample, up to the first collision, as HPP's BiRRT does.
    pub range: Option<Real>,
    /// RRT only: probability of sampling the goal.
    pub goal_bias: f64,
    pub seed: u64,
    /// Random-shortcut attempts on the solution path.
    pub shortcut_iterations: usize,
    /// `add_configuration` tries this many nearest nodes of each component,
    /// nearest first, and keeps the first valid edge. The default, 1, is the
    /// paper's Add_Tree; more (as a PRM connects to k neighbours) costs edge
    /// checks and gave no better solve rate in the Table III lockstep runs.
    pub connect_neighbors: usize,
}

impl PlannerSettings {
    pub fn for_scene(scene: &Scene) -> Self {
        PlannerSettings {
            resolution: scene.resolution.unwrap_or(DEFAULT_RESOLUTION),
            range: scene.range,
            goal_bias: 0.05,
            seed: 1,
            shortcut_iterations: 200,
            connect_neighbors: 1,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    #[error(
        "the {which} configuration is within δ/2 = {margin} m of obstacle '{obstacle}' \
         (edge validation keeps that margin); lower the resolution or move the {which} pose"
    )]
    EndpointInvalid {
        which: &'static str,
        obstacle: String,
        margin: Real,
    },
    #[error("invalid planner setting: {0}")]
    Setting(String),
}

/// What to plan: in which space, from where, to where.
#[derive(Clone, Debug)]
pub struct Problem {
    pub space: ConfigSpace,
    pub start: Config,
    pub goal: Config,
}

impl Problem {
    /// A scene's space, start and goal.
    pub fn of(scene: &Scene) -> Problem {
        Problem {
            space: scene.space.clone(),
            start: scene.start,
            goal: scene.goal,
        }
    }
}

/// The problem and the roadmap being grown.
pub struct PlannerBase {
    pub problem: Problem,
    pub settings: PlannerSettings,
    pub validator: Validator,
    pub roadmap: Roadmap,
    pub rng: Rng,
    pub start: NodeId,
    pub goal: NodeId,
    pub iterations: u64,
}

/// What `add_configuration` did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Added {
    /// The new node, or `None` when the configuration was in collision.
    pub node: Option<NodeId>,
    /// Edges made to other components.
    pub connections: usize,
}

impl PlannerBase {
    /// The base for `problem` with the states that `world` says are free
    /// (edges validated at the settings' δ).
    pub fn new(
        problem: Problem,
        world: &CollisionWorld,
        settings: PlannerSettings,
    ) -> Result<Self, PlannerError> {
        let ok = |v: Real| v.is_finite() && v > 0.0;
        if !ok(settings.resolution) {
            return Err(PlannerError::Setting(format!(
                "resolution must be a positive length, got {}",
                settings.resolution
            )));
        }
        // One edge across the workspace must stay a bounded number of checks.
        let space = &problem.space;
        let diagonal = space.extent() + std::f32::consts::PI * space.radius;
        if diagonal / settings.resolution > MAX_STEPS_PER_EDGE {
            return Err(PlannerError::Setting(format!(
                "resolution {} m is too fine for a workspace {diagonal:.1} m across (more than {MAX_STEPS_PER_EDGE:e} checks per edge)",
                settings.resolution
            )));
        }
        if let Some(r) = settings.range.filter(|r| !ok(*r)) {
            return Err(PlannerError::Setting(format!(
                "range must be a positive length, got {r}"
            )));
        }
        if settings.connect_neighbors == 0 {
            return Err(PlannerError::Setting(
                "connect_neighbors must be at least 1".into(),
            ));
        }
        if !(0.0..=1.0).contains(&settings.goal_bias) {
            return Err(PlannerError::Setting("goal bias must lie in [0, 1]".into()));
        }
        let validator = Validator::new(world, space.clone(), settings.resolution);
        for (which, q) in [("start", &problem.start), ("goal", &problem.goal)] {
            if let Some(obstacle) = validator.blocking_obstacle(q) {
                return Err(PlannerError::EndpointInvalid {
                    which,
                    obstacle: obstacle.to_owned(),
                    margin: settings.resolution / 2.0,
                });
            }
        }
        let mut roadmap = Roadmap::new(space.clone());
        let start = roadmap.add_node(problem.start, NodeSource::Start);
        let goal = roadmap.add_node(problem.goal, NodeSource::Goal);
        Ok(PlannerBase {
            rng: Rng::new(settings.seed),
            problem,
            settings,
            validator,
            roadmap,
            start,
            goal,
            iterations: 0,
        })
    }

    pub fn solved(&self) -> bool {
        self.roadmap.same_component(self.start, self.goal)
    }

    /// The paper's Add_Tree: inserts `q` if it lies in the workspace bounds
    /// and is free, and tries to connect it to every other component: to the
    /// nearest of its nodes whose edge is valid, among the `connect_neighbors`
    /// nearest. A configuration outside the bounds (an operator who carried
    /// the part around the scene) is refused like one in collision, so that
    /// every node is a configuration of the problem.
    /// `source` is where `q` came from (the operator, the contact shooter).
    pub fn add_configuration(&mut self, q: &Config, source: NodeSource) -> Added {
        let k = self.settings.connect_neighbors;
        self.add_configuration_greedy(q, source, k, None)
    }

    /// RRT's extension: steers from node `from` towards `target` (no farther
    /// than the range) and keeps the valid part of the motion up to the first
    /// collision. When the whole motion to `target` is valid and `target` is
    /// already the node `target_node`, the two are connected instead of adding
    /// a duplicate. Returns the node reached, `None` when no progress was made.
    pub fn extend(
        &mut self,
        from: NodeId,
        target: &Config,
        target_node: Option<NodeId>,
    ) -> Option<NodeId> {
        let a = *self.roadmap.config(from);
        let space = &self.problem.space;
        let d = space.distance(&a, target);
        let (goal, truncated) = match self.settings.range {
            Some(r) if d > r => (space.interpolate(&a, target, r / d), true),
            _ => (*target, false),
        };
        let reached = match self.validator.check_edge(&a, &goal) {
            EdgeCheck::Valid => {
                if let (false, Some(n)) = (truncated, target_node) {
                    self.roadmap.connect(from, n);
                    return Some(n);
                }
                goal
            }
            EdgeCheck::Blocked { t } if t > 0.0 => space.interpolate(&a, &goal, t),
            EdgeCheck::Blocked { .. } => return None,
        };
        let node = self.roadmap.add_node(reached, NodeSource::Random);
        self.roadmap.connect(from, node);
        Some(node)
    }

    /// The roadmap's shortest start–goal path, when solved.
    pub fn path(&self) -> Option<Path> {
        let ids = self.roadmap.shortest_path(self.start, self.goal)?;
        Some(Path::new(
            ids.iter().map(|&n| *self.roadmap.config(n)).collect(),
        ))
    }

    /// The source of each waypoint of the roadmap's shortest start–goal
    /// path (as [`PlannerBase::path`] gives it), when solved.
    pub fn path_sources(&self) -> Option<Vec<NodeSource>> {
        let ids = self.roadmap.shortest_path(self.start, self.goal)?;
        Some(ids.iter().map(|&n| self.roadmap.node(n).source).collect())
    }

    /// The solution path after random shortcutting, with the source of
    /// each waypoint: a waypoint that is a roadmap node keeps the node's,
    /// a point the shortcutting made is [`NodeSource::Shortcut`].
    pub fn optimized_path_with_sources(&mut self) -> Option<(Path, Vec<NodeSource>)> {
        let raw = self.path()?;
        let raw_sources = self.path_sources()?;
        let path = self.optimized_path()?;
        let sources = path
            .waypoints
            .iter()
            .map(|w| {
                raw.waypoints
                    .iter()
                    .position(|r| r == w)
                    .map_or(NodeSource::Shortcut, |i| raw_sources[i])
            })
            .collect();
        Some((path, sources))
    }

    /// The solution path after random shortcutting.
    pub fn optimized_path(&mut self) -> Option<Path> {
        let raw = self.path()?;
        let n = self.settings.shortcut_iterations;
        Some(path::random_shortcut(
            &raw,
            &self.validator,
            &mut self.rng,
            n,
        ))
    }

    pub fn stats(&self) -> Stats {
        Stats {
            iterations: self.iterations,
            nodes: self.roadmap.node_count(),
            edges: self.roadmap.edge_count(),
            components: self.roadmap.component_count(),
            collision_checks: self.validator.checks(),
        }
    }
}

/// Counters in the units of the paper's tables (edges are directed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    pub iterations: u64,
    pub nodes: usize,
    pub edges: usize,
    pub components: usize,
    pub collision_checks: u64,
}

/// A planner grows its base's roadmap one iteration at a time.
pub trait Planner {
    fn base(&self) -> &PlannerBase;
    fn base_mut(&mut self) -> &mut PlannerBase;
    /// One iteration; does nothing once solved.
    fn step(&mut self);
}

/// When to stop a run that has not solved the problem.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub time: Option<Duration>,
    pub iterations: Option<u64>,
}

/// Steps `planner` until solved or out of limits, calling `progress` about
/// every `every` of wall-clock time. Returns whether it solved.
pub fn run(
    planner: &mut dyn Planner,
    limits: Limits,
    every: Duration,
    mut progress: impl FnMut(&PlannerBase, Duration),
) -> bool {
    let started = Instant::now();
    let mut next_report = every;
    loop {
        if planner.base().solved() {
            return true;
        }
        let elapsed = started.elapsed();
        if limits.time.is_some_and(|t| elapsed >= t)
            || limits
                .iterations
                .is_some_and(|n| planner.base().iterations >= n)
        {
            return false;
        }
        planner.step();
        if elapsed >= next_report {
            progress(planner.base(), elapsed);
            next_report = elapsed + every;
        }
    }
}
