//! What the planner reports about every status period: its counters for
//! the status (on its board), and the roadmap's nodes and edges not yet
//! sent, offered to the publisher without blocking: at most four deltas per
//! period, each within the protocol's per-message limits, so the stream
//! stays under 80 messages a second whatever the planner's speed, and a
//! roadmap that grows faster than that carries (20,480 nodes a second) is
//! sent over the following periods, in order.

use hrrtc_core::planner::Planner as _;
use std::time::Instant;

use hrrtc_core::contact::SourceCounters;
use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::Config;
use hrrtc_link::convert::waypoint_source;
use hrrtc_proto::validate::{MAX_DELTA_EDGES, MAX_DELTA_NODES};
use hrrtc_proto::{Adaptive, Projection, SourceCounts, Sources, Status};

use super::published::Piece;
use super::{PlannerThread, State};
use crate::outgoing::Outgoing;

/// The most roadmap deltas sent in one period.
const DELTAS_PER_REPORT: usize = 4;

impl PlannerThread {
    /// Whether the roadmap has reached the node cap.
    pub(super) fn full(&self, s: &State) -> bool {
        s.run
            .as_ref()
            .is_some_and(|r| r.planner.base().stats().nodes >= self.max_nodes)
    }

    /// Publishes the counters for the status.
    pub(super) fn snapshot(&self, s: &mut State) {
        let full = self.full(s);
        let Some(run) = &mut s.run else { return };
        let base = run.planner.base();
        let stats = base.stats();
        let mut counters = run.carried;
        counters += *run.planner.counters();
        let now = Instant::now();
        let (mark, mark_iterations) = s.rate_mark;
        let dt = now.duration_since(mark).as_secs_f64();
        let rate = if dt > 0.0 {
            stats.iterations.saturating_sub(mark_iterations) as f64 / dt
        } else {
            0.0
        };
        s.rate_mark = (now, stats.iterations);
        // The planner's fields of the status; the status view adds the rest.
        self.board.set_counters(Status {
            iterations: stats.iterations,
            iterations_per_s: rate,
            nodes: stats.nodes as u64,
            // Undirected, as the deltas carry them.
            edges: base.roadmap.edges().len() as u64,
            components: stats.components as u64,
            collision_checks: stats.collision_checks,
            sources: sources(&counters),
            projection: projection(&counters),
            adaptive: Adaptive {
                spread_scale: run.planner.spread_scale() as f64,
                alpha: run.planner.effective_alpha().get(),
                operator_stuck: run.planner.operator_stuck(),
            },
            elapsed_s: run.elapsed().as_secs_f64(),
            roadmap_full: full,
            ..Status::default()
        });
    }

    /// Offers up to [`DELTAS_PER_REPORT`] deltas of what the roadmap gained
    /// since the last one sent, each at most a message's worth of nodes and
    /// the edges, in the order they were made, whose ends have been sent.
    pub(super) fn send_deltas(&self, s: &mut State) {
        for _ in 0..DELTAS_PER_REPORT {
            if !self.send_delta(s) {
                return;
            }
        }
    }

    /// Offers the next delta; whether one went out.
    fn send_delta(&self, s: &mut State) -> bool {
        let Some(run) = &s.run else { return false };
        let roadmap = &run.planner.base().roadmap;
        let (nodes, edges) = (roadmap.nodes(), roadmap.edges());
        let (from_node, from_edge) = (run.nodes_sent, run.edges_sent);
        let (nodes_end, edges_end) = delta_ends(nodes.len(), edges, from_node, from_edge);
        if from_node == nodes_end && from_edge == edges_end {
            return false;
        }
        let configs: Vec<_> = nodes[from_node..nodes_end]
            .iter()
            .map(|n| n.config)
            .collect();
        let sources: Vec<_> = nodes[from_node..nodes_end]
            .iter()
            .map(|n| n.source)
            .collect();
        let edges: Vec<_> = edges[from_edge..edges_end]
            .iter()
            .map(|&(a, b)| [a as u64, b as u64])
            .collect();
        let sent = self.publish_delta(s, from_node, from_edge, &configs, &sources, &edges);
        if let (true, Some(run)) = (sent, &mut s.run) {
            run.nodes_sent = nodes_end;
            run.edges_sent = edges_end;
        }
        sent
    }

    /// Offers one delta to the publisher with the next `seq`, and records
    /// it for `get_roadmap` once the publisher has taken it; whether it did.
    pub(super) fn publish_delta(
        &self,
        s: &mut State,
        first_node: usize,
        first_edge: usize,
        nodes: &[Config],
        sources: &[NodeSource],
        edges: &[[u64; 2]],
    ) -> bool {
        let published = &self.board.published;
        let seq = s.delta_seq;
        let delta = Outgoing::Roadmap {
            seq,
            generation: published.generation(),
            first_node: first_node as u64,
            first_edge: Some(first_edge as u64),
            nodes: nodes.to_vec(),
            sources: sources.iter().map(|&n| waypoint_source(n)).collect(),
            edges: edges.to_vec(),
        };
        if !self.offer(delta) {
            return false;
        }
        s.delta_seq += 1;
        published.append(Piece {
            seq,
            first_node,
            first_edge,
            nodes,
            sources,
            edges,
        });
        true
    }
}

/// Where the next delta ends, given what was sent: at most a message's
/// worth of the nodes not yet sent, and the edges not yet sent, in the order
/// they were made, up to the first that reaches past those nodes.
fn delta_ends(
    nodes: usize,
    edges: &[(usize, usize)],
    nodes_sent: usize,
    edges_sent: usize,
) -> (usize, usize) {
    let nodes_end = nodes.min(nodes_sent + MAX_DELTA_NODES);
    let edges_end = edges_sent
        + edges[edges_sent..]
            .iter()
            .take(MAX_DELTA_EDGES)
            .take_while(|&&(a, b)| a < nodes_end && b < nodes_end)
            .count();
    (nodes_end, edges_end)
}

/// The mean and largest motion of the accepted projections.
fn projection(c: &SourceCounters) -> Projection {
    let n = c.projected.accepted.max(1) as f64;
    Projection {
        mean_mm: c.projected_um_sum as f64 / n / 1.0e3,
        max_mm: c.projected_um_max as f64 / 1.0e3,
        mean_deg: c.projected_mdeg_sum as f64 / n / 1.0e3,
        max_deg: c.projected_mdeg_max as f64 / 1.0e3,
    }
}

fn sources(c: &SourceCounters) -> Sources {
    let one = |s: &hrrtc_core::contact::SourceCounter| SourceCounts {
        drawn: s.drawn,
        accepted: s.accepted,
        rejected: s.rejected,
    };
    Sources {
        random: one(&c.random),
        operator: one(&c.operator),
        contact: one(&c.contact),
        projected: one(&c.projected),
        inserted: one(&c.inserted),
        unchanged: c.operator_unchanged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deltas_cover_a_fast_roadmap_in_order_within_the_limits() {
        // 3000 nodes, each joined to an earlier one as the planner joins
        // them, and a few more edges between old nodes.
        let nodes = 3000;
        let mut edges: Vec<(usize, usize)> = (1..nodes).map(|n| (n, n / 2)).collect();
        edges.extend((0..500).map(|k| (k, k + 1)));
        let (mut nodes_sent, mut edges_sent, mut deltas) = (0, 0, 0);
        while (nodes_sent, edges_sent) != (nodes, edges.len()) {
            let (n, e) = delta_ends(nodes, &edges, nodes_sent, edges_sent);
            assert!(n - nodes_sent <= MAX_DELTA_NODES && e - edges_sent <= MAX_DELTA_EDGES);
            assert!((n, e) != (nodes_sent, edges_sent), "no progress");
            assert!(edges[edges_sent..e].iter().all(|&(a, b)| a < n && b < n));
            (nodes_sent, edges_sent, deltas) = (n, e, deltas + 1);
        }
        // 3000 nodes need 12 deltas of 256; 3499 edges fit alongside.
        assert_eq!(deltas, 12);
    }
}
