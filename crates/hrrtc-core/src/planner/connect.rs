//! Greedy connection: what joins the pieces of roadmap an operator leaves.
//!
//! The paper's Add_Tree joins a new node to the one nearest node of each
//! other component. With a person at the device that leaves pieces that
//! overlap at a passage's mouth and never join (issue 22: on narrow_tunnels
//! seed 5 the start tree, a 0.32–0.67 m island and the goal tree), because
//! the one nearest node is the part turned across the mouth and the node
//! that would connect is the next one, lined up with the passage. So here:
//!
//! - a new node tries the `k` nearest nodes of every component, nearest
//!   first ([`PlannerBase::add_configuration_greedy`]);
//! - where every straight edge to a close component is blocked, a local
//!   plan of two edges is tried ([`PlannerBase::local_plan`]): turn in place
//!   then move, move then turn (a part turned across a mouth must line up
//!   before it enters, which a straight edge, turning while it moves, does
//!   not do), or through the edge's midpoint projected onto the free space;
//! - islands grow too: a random sample also extends the nearest island that
//!   is more than one node, which then tries the start and goal trees
//!   ([`PlannerBase::grow_island`]).

use super::{Added, PlannerBase};
use crate::projection::Projector;
use crate::roadmap::{ComponentId, NodeId, NodeSource};
use crate::{Config, Real};

/// A local plan is tried only towards components whose nearest node is
/// this close (metres, in the configuration metric, where a turn of θ
/// counts θ × the part's radius): a part's length and a turn of a few tens
/// of degrees (narrow_tunnels' bar is 0.16 m long), the scale of lining up
/// at a mouth, not a plan across the scene.
pub const LOCAL_PLAN_REACH: Real = 0.2;

impl PlannerBase {
    /// Add_Tree with greedy connection: inserts `q` if it is free and in
    /// bounds, and joins it to each other component through the first of
    /// its `k` nearest nodes whose edge is valid, or, with `local` and a
    /// close component, through a local plan (see [`Self::local_plan`]).
    /// With `k` the planner's `connect_neighbors` and no `local`, this is
    /// [`PlannerBase::add_configuration`], the paper's Add_Tree.
    pub fn add_configuration_greedy(
        &mut self,
        q: &Config,
        source: NodeSource,
        k: usize,
        local: Option<&Projector>,
    ) -> Added {
        if !self.problem.space.contains(q) || !self.validator.is_free(q) {
            return Added {
                node: None,
                connections: 0,
            };
        }
        let node = self.roadmap.add_node(*q, source);
        let mut connections = 0;
        for c in self.roadmap.component_ids() {
            if self.joined(c, node) {
                continue;
            }
            let near = self.roadmap.nearest_k_in(c, q, k);
            if self.join_straight(&near, node) {
                connections += 1;
                continue;
            }
            if let (Some(p), Some(&(n, d))) = (local, near.first()) {
                if d <= LOCAL_PLAN_REACH && self.join_through_midpoint(n, node, source, p) {
                    connections += 1;
                }
            }
        }
        Added {
            node: Some(node),
            connections,
        }
    }

    /// Whether component `c` need not be tried: it is `node`'s own, or it
    /// has merged into another since the list of components was taken.
    fn joined(&self, c: ComponentId, node: NodeId) -> bool {
        self.roadmap.component_size(c) == 0 || self.roadmap.component_of(node) == c
    }

    /// Joins `node` to the first of `near` with a valid straight edge.
    fn join_straight(&mut self, near: &[(NodeId, Real)], node: NodeId) -> bool {
        let q = *self.roadmap.config(node);
        for &(n, _) in near {
            if self.validator.edge_is_valid(self.roadmap.config(n), &q) {
                self.roadmap.connect(n, node);
                return true;
            }
        }
        false
    }

    /// The local plan from `a` to `b`: the first of three two-edge motions
    /// whose halves are both valid, its middle configuration added as a
    /// node from `source`. The middles: `a`'s position with `b`'s
    /// orientation (turn, then move), `b`'s position with `a`'s (move, then
    /// turn), and the straight edge's midpoint projected onto the free space.
    fn join_through_midpoint(
        &mut self,
        a: NodeId,
        b: NodeId,
        source: NodeSource,
        projector: &Projector,
    ) -> bool {
        let (qa, qb) = (*self.roadmap.config(a), *self.roadmap.config(b));
        let Some(m) = self.local_plan(&qa, &qb, projector) else {
            return false;
        };
        let mid = self.roadmap.add_node(m, source);
        self.roadmap.connect(a, mid);
        self.roadmap.connect(mid, b);
        true
    }

    /// The middle configuration of a valid two-edge motion from `qa` to
    /// `qb` (see [`Self::join_through_midpoint`]), if one is found.
    pub fn local_plan(&self, qa: &Config, qb: &Config, projector: &Projector) -> Option<Config> {
        let turn_first = Config::from_parts(qa.translation, qb.rotation);
        let move_first = Config::from_parts(qb.translation, qa.rotation);
        let projected = || {
            let middle = self.problem.space.interpolate(qa, qb, 0.5);
            projector
                .project(&middle, &self.validator)
                .ok()
                .map(|p| p.config)
        };
        [turn_first, move_first]
            .into_iter()
            .chain(std::iter::once_with(projected).flatten())
            .find(|m| {
                self.problem.space.contains(m)
                    && self.validator.is_free(m)
                    && self.validator.edge_is_valid(qa, m)
                    && self.validator.edge_is_valid(m, qb)
            })
    }

    /// Islands grow: the island (a component that is neither the start's nor
    /// the goal's, with more than one node) nearest to `q_rand` extends
    /// towards it, and the node it reaches tries the nearest node of the
    /// start and of the goal tree. Returns whether it joined one.
    pub fn grow_island(&mut self, q_rand: &Config) -> bool {
        let trees = [
            self.roadmap.component_of(self.start),
            self.roadmap.component_of(self.goal),
        ];
        let nearest = self
            .roadmap
            .component_ids()
            .into_iter()
            .filter(|c| !trees.contains(c) && self.roadmap.component_size(*c) > 1)
            .filter_map(|c| self.roadmap.nearest_in(c, q_rand))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((from, _)) = nearest else {
            return false;
        };
        let Some(reached) = self.extend(from, q_rand, None) else {
            return false;
        };
        let q = *self.roadmap.config(reached);
        let mut joined = false;
        for end in [self.start, self.goal] {
            let tree = self.roadmap.component_of(end);
            if self.roadmap.component_of(reached) == tree {
                continue;
            }
            if let Some((n, _)) = self.roadmap.nearest_in(tree, &q) {
                if self.validator.edge_is_valid(self.roadmap.config(n), &q) {
                    self.roadmap.connect(n, reached);
                    joined = true;
                }
            }
        }
        joined
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::collision::boxes;
    use crate::na::{Isometry3, Point3};
    use crate::planner::{PlannerSettings, Problem};
    use crate::projection::ProjectionMode;
    use crate::space::ConfigSpace;

    /// A wall at x = 0 with a 0.12 m-wide window (1 cm a side around the
    /// 0.1 m cube): start on one side, goal on the other.
    fn window() -> (crate::geometry::collision::CollisionWorld, Problem) {
        let world = boxes(&[
            ([0.02, 1.0, 0.44], [0.0, 0.0, 0.28]),
            ([0.02, 1.0, 0.44], [0.0, 0.0, -0.28]),
            ([0.02, 0.44, 0.12], [0.0, 0.28, 0.0]),
            ([0.02, 0.44, 0.12], [0.0, -0.28, 0.0]),
        ]);
        let space = ConfigSpace::new(
            Point3::new(-0.5, -0.5, -0.5),
            Point3::new(0.5, 0.5, 0.5),
            0.0866,
        );
        let problem = Problem {
            space,
            start: Isometry3::translation(-0.3, 0.0, 0.0),
            goal: Isometry3::translation(0.3, 0.0, 0.0),
        };
        (world, problem)
    }

    fn base() -> (PlannerBase, Projector) {
        let (world, problem) = window();
        let settings = PlannerSettings {
            resolution: 0.003,
            range: Some(0.2),
            goal_bias: 0.0,
            seed: 1,
            shortcut_iterations: 0,
            connect_neighbors: 1,
        };
        let b = PlannerBase::new(problem, &world, settings).unwrap();
        let p = Projector::new(&world, 0.0015, 0.0866, ProjectionMode::Full);
        (b, p)
    }

    fn add(b: &mut PlannerBase, q: Config, k: usize, p: Option<&Projector>) -> Added {
        b.add_configuration_greedy(&q, NodeSource::Operator, k, p)
    }

    #[test]
    fn a_node_found_in_the_passage_joins_both_trees() {
        // The start tree reaches in front of the wall, off the window: that
        // node is the start tree's nearest to the window, and its edge to
        // the window is blocked.
        let setup = || {
            let (mut b, _) = base();
            let side = add(&mut b, Isometry3::translation(-0.1, 0.15, 0.0), 1, None);
            assert!(b.roadmap.same_component(side.node.unwrap(), b.start));
            b
        };
        let inside = Isometry3::translation(0.0, 0.0, 0.0);
        // The paper's Add_Tree (one nearest node) joins the goal tree only.
        let mut paper = setup();
        assert_eq!(add(&mut paper, inside, 1, None).connections, 1);
        assert!(!paper.solved());
        // Three nearest: the start itself comes next, and joins.
        let mut greedy = setup();
        let added = add(&mut greedy, inside, 3, None);
        assert_eq!(added.connections, 2, "{added:?}");
        assert!(greedy.solved());
    }

    #[test]
    fn a_pose_turned_across_the_mouth_joins_through_a_local_plan() {
        // A node in the window, joined to nothing yet.
        let setup = || {
            let (mut b, _) = base();
            let inside = b
                .roadmap
                .add_node(Isometry3::translation(0.0, 0.0, 0.0), NodeSource::Operator);
            (b, inside)
        };
        // Before the mouth, turned 45° about z: the straight edge into the
        // window turns while it moves and hits the window's side.
        let turned = Isometry3::from_parts(
            crate::na::Translation3::new(-0.09, 0.0, 0.0),
            crate::na::UnitQuaternion::from_euler_angles(0.0, 0.0, 0.785),
        );
        let (mut straight, inside) = setup();
        assert!(straight.validator.is_free(&turned));
        assert!(!straight
            .validator
            .edge_is_valid(&turned, straight.roadmap.config(inside)));
        let s = add(&mut straight, turned, 3, None).node.unwrap();
        assert!(!straight.roadmap.same_component(s, inside));
        let (mut local, inside) = setup();
        let p = base().1;
        let n = add(&mut local, turned, 3, Some(&p)).node.unwrap();
        assert!(local.roadmap.same_component(n, inside));
    }

    #[test]
    fn an_island_grows_and_joins_a_tree() {
        let (mut b, _) = base();
        // An island of two nodes past the wall, as a stretch of the
        // operator's passage that joined nothing.
        let x = b
            .roadmap
            .add_node(Isometry3::translation(0.05, 0.0, 0.0), NodeSource::Operator);
        let y = b
            .roadmap
            .add_node(Isometry3::translation(0.07, 0.0, 0.0), NodeSource::Operator);
        b.roadmap.connect(x, y);
        assert!(!b.roadmap.same_component(x, b.start));
        // A sample beside the start: the island extends towards it (0.2 m,
        // the range), through the window, and meets the start tree.
        assert!(b.grow_island(&Isometry3::translation(-0.25, 0.0, 0.0)));
        assert!(b.roadmap.same_component(x, b.start));
    }
}
