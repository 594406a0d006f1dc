//! RRT with goal bias (LaValle 1998): one tree grown from the start.

use super::{Planner, PlannerBase, PlannerError, PlannerSettings, Problem};
use crate::geometry::collision::CollisionWorld;

pub struct Rrt {
    base: PlannerBase,
}

impl Rrt {
    pub fn new(
        problem: Problem,
        world: &CollisionWorld,
        settings: PlannerSettings,
    ) -> Result<Self, PlannerError> {
        Ok(Rrt {
            base: PlannerBase::new(problem, world, settings)?,
        })
    }
}

impl Planner for Rrt {
    fn base(&self) -> &PlannerBase {
        &self.base
    }

    fn base_mut(&mut self) -> &mut PlannerBase {
        &mut self.base
    }

    fn step(&mut self) {
        let b = &mut self.base;
        if b.solved() {
            return;
        }
        b.iterations += 1;
        let towards_goal = b.rng.uniform() < b.settings.goal_bias;
        let (target, target_node) = if towards_goal {
            (b.problem.goal, Some(b.goal))
        } else {
            (b.problem.space.sample_uniform(&mut b.rng), None)
        };
        let tree = b.roadmap.component_of(b.start);
        if let Some((near, _)) = b.roadmap.nearest_in(tree, &target) {
            b.extend(near, &target, target_node);
        }
    }
}
