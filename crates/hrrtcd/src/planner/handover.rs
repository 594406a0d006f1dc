//! The planner's side of checkpoints: what the run gained since the last
//! hand-over, given to the checkpoint thread without waiting.

use hrrtc_core::planner::saved_config;
use hrrtc_core::planner::Planner as _;

use super::{PlannerThread, State};
use crate::checkpoint::{Growth, SavedSolution, Update};

impl PlannerThread {
    /// Hands the checkpoint thread what the run gained since the last
    /// hand-over, or tells it the run is gone; whether it took it (if not,
    /// the next call hands over all of it).
    pub(super) fn checkpoint(&self, s: &mut State) -> bool {
        let Some(ck) = &self.checkpoint else {
            return true;
        };
        let Some(run) = &mut s.run else {
            if s.clear_pending && ck.offer(Update::Clear) {
                s.clear_pending = false;
            }
            return !s.clear_pending;
        };
        if ck.take_resend() {
            run.checkpointed_nodes = 0;
            run.checkpointed_edges = 0;
        }
        let base = run.planner.base();
        let roadmap = &base.roadmap;
        let (nodes, edges) = (roadmap.nodes(), roadmap.edges());
        let mut counters = run.carried;
        counters += *run.planner.counters();
        let solution = self.board.solution().map(|sol| SavedSolution {
            waypoints: sol.waypoints.iter().map(saved_config).collect(),
            length: sol.path.length,
            time_s: sol.path.time_s,
            sources: sol.sources.clone(),
            raw_sources: sol.raw_sources.clone(),
        });
        let new_nodes = &nodes[run.checkpointed_nodes..];
        let update = Update::Grow(Box::new(Growth {
            run_id: run.id,
            header: run.header.clone(),
            first_node: run.checkpointed_nodes,
            nodes: new_nodes.iter().map(|n| saved_config(&n.config)).collect(),
            first_edge: run.checkpointed_edges,
            edges: edges[run.checkpointed_edges..]
                .iter()
                .map(|&(a, b)| (a as u32, b as u32))
                .collect(),
            sources: new_nodes.iter().map(|n| n.source).collect(),
            iterations: base.iterations,
            collision_checks: base.validator.checks(),
            state: s.state,
            elapsed_s: run.elapsed().as_secs_f64(),
            counters,
            solution,
        }));
        let (n, e) = (nodes.len(), edges.len());
        let taken = ck.offer(update);
        if taken {
            run.checkpointed_nodes = n;
            run.checkpointed_edges = e;
            s.clear_pending = false;
        }
        taken
    }
}
