//! Bidirectional RRT, as HPP's BiRRTPlanner does it: first a direct
//! start–goal attempt; then each iteration draws one sample, extends the
//! start tree and the goal tree towards it (each keeping the valid part up to
//! the first collision) and tries to join the two new nodes.

use super::{Planner, PlannerBase, PlannerError, PlannerSettings, Problem};
use crate::geometry::collision::CollisionWorld;
use crate::Config;

pub struct BiRrt {
    base: PlannerBase,
    tried_direct: bool,
}

impl BiRrt {
    pub fn new(
        problem: Problem,
        world: &CollisionWorld,
        settings: PlannerSettings,
    ) -> Result<Self, PlannerError> {
        Ok(BiRrt {
            base: PlannerBase::new(problem, world, settings)?,
            tried_direct: false,
        })
    }

    /// Wraps an existing base (the interactive planner shares its roadmap).
    pub fn from_base(base: PlannerBase) -> Self {
        BiRrt {
            base,
            tried_direct: false,
        }
    }

    pub fn into_base(self) -> PlannerBase {
        self.base
    }

    /// One BiRRT iteration towards `q_rand`; the interactive planner calls it
    /// with the samples of its own sources.
    pub fn step_towards(&mut self, q_rand: &Config) {
        let b = &mut self.base;
        if !self.tried_direct {
            self.tried_direct = true;
            let (s, g) = (b.problem.start, b.problem.goal);
            if b.validator.edge_is_valid(&s, &g) {
                b.roadmap.connect(b.start, b.goal);
                return;
            }
        }
        let (start_tree, goal_tree) = (
            b.roadmap.component_of(b.start),
            b.roadmap.component_of(b.goal),
        );
        if start_tree == goal_tree {
            return;
        }
        let from_start = b
            .roadmap
            .nearest_in(start_tree, q_rand)
            .and_then(|(near, _)| b.extend(near, q_rand, None));
        // When the start tree reached the sample itself, the goal tree aims at
        // that very node, so a full extension joins the trees.
        let reached_sample = from_start.filter(|&n| b.roadmap.config(n) == q_rand);
        let from_goal = b
            .roadmap
            .nearest_in(goal_tree, q_rand)
            .and_then(|(near, _)| b.extend(near, q_rand, reached_sample));
        if let (Some(s), Some(g)) = (from_start, from_goal) {
            if !b.roadmap.same_component(s, g) {
                let (qs, qg) = (*b.roadmap.config(s), *b.roadmap.config(g));
                if b.validator.edge_is_valid(&qs, &qg) {
                    b.roadmap.connect(s, g);
                }
            }
        }
    }
}

impl Planner for BiRrt {
    fn base(&self) -> &PlannerBase {
        &self.base
    }

    fn base_mut(&mut self) -> &mut PlannerBase {
        &mut self.base
    }

    fn step(&mut self) {
        if self.base.solved() {
            return;
        }
        self.base.iterations += 1;
        let q_rand = self.base.problem.space.sample_uniform(&mut self.base.rng);
        self.step_towards(&q_rand);
    }
}
