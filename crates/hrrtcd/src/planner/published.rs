//! The roadmap as its deltas have carried it, for `get_roadmap`: the
//! planner thread appends each delta it hands the publisher, and the control
//! thread cuts pages from it, so a client that missed deltas (a slow
//! viewer's mailbox dropped them, or it joined late) rebuilds the roadmap
//! and then follows the stream (PROTOCOL.md section 9). It holds exactly
//! what the deltas carried, numbered as they number it, and the generation
//! and `seq` of the last one, so a page and a delta never disagree.
//!
//! It costs about 45 bytes a node (a configuration, its source, and about
//! one edge), against the roadmap's 340. The planner holds the lock only to
//! append a delta and the control thread only to copy one page out.

use std::sync::Mutex;

use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::Config;
use hrrtc_link::convert::{pose_from_config, waypoint_source};
use hrrtc_proto::validate::{MAX_DELTA_EDGES, MAX_DELTA_NODES};
use hrrtc_proto::RoadmapPage;

use crate::latest::lock;

/// One delta's worth of roadmap, as the planner sends it.
pub struct Piece<'a> {
    pub seq: u64,
    pub first_node: usize,
    pub first_edge: usize,
    pub nodes: &'a [Config],
    pub sources: &'a [NodeSource],
    pub edges: &'a [[u64; 2]],
}

#[derive(Default)]
struct Carried {
    generation: u64,
    delta_seq: Option<u64>,
    nodes: Vec<Config>,
    sources: Vec<NodeSource>,
    edges: Vec<[u64; 2]>,
}

/// The carried roadmap, shared by the planner thread (the only writer) and
/// the control thread.
#[derive(Default)]
pub struct Published(Mutex<Carried>);

impl Published {
    /// The roadmap generation now.
    pub fn generation(&self) -> u64 {
        lock(&self.0).generation
    }

    /// A new roadmap begins (`reset`, `load_scene`): the next generation,
    /// with nothing carried yet.
    pub(super) fn begin_generation(&self) -> u64 {
        let mut c = lock(&self.0);
        let generation = c.generation + 1;
        *c = Carried {
            generation,
            ..Carried::default()
        };
        generation
    }

    /// Records a delta the publisher took. A delta that does not continue
    /// what is carried (it cannot happen: the planner sends in order) is
    /// logged and not recorded, so pages never hold a hole.
    pub(super) fn append(&self, piece: Piece<'_>) {
        let mut c = lock(&self.0);
        if piece.first_node != c.nodes.len() || piece.first_edge != c.edges.len() {
            tracing::error!(
                first_node = piece.first_node,
                first_edge = piece.first_edge,
                "a roadmap delta out of order was not recorded for get_roadmap"
            );
            return;
        }
        c.delta_seq = Some(piece.seq);
        c.nodes.extend_from_slice(piece.nodes);
        c.sources.extend_from_slice(piece.sources);
        c.edges.extend_from_slice(piece.edges);
    }

    /// The page from node `first_node` and edge `first_edge` on: at most a
    /// delta's worth of nodes, and of the edges up to the first that reaches
    /// past those nodes, as a delta cuts them. A number at or past the total
    /// gives an empty page of the current generation: a client of another
    /// generation (a reset came in between) sees it from the generation.
    pub fn page(&self, first_node: u64, first_edge: u64) -> RoadmapPage {
        let c = lock(&self.0);
        let clamp = |n: u64, total: usize| usize::try_from(n).map_or(total, |n| n.min(total));
        let (node, edge) = (
            clamp(first_node, c.nodes.len()),
            clamp(first_edge, c.edges.len()),
        );
        // Past the nodes held, no edge either: a page never holds an edge
        // whose ends the client may lack.
        let beyond = node < usize::try_from(first_node).unwrap_or(usize::MAX)
            || edge < usize::try_from(first_edge).unwrap_or(usize::MAX);
        let node_end = c.nodes.len().min(node + MAX_DELTA_NODES);
        let edge_end = if beyond {
            edge
        } else {
            edge + c.edges[edge..]
                .iter()
                .take(MAX_DELTA_EDGES)
                .take_while(|[a, b]| (*a.max(b) as usize) < node_end)
                .count()
        };
        let node_end = if beyond { node } else { node_end };
        RoadmapPage {
            generation: c.generation,
            delta_seq: c.delta_seq,
            nodes_total: c.nodes.len() as u64,
            edges_total: c.edges.len() as u64,
            first_node,
            first_edge,
            nodes: c.nodes[node..node_end]
                .iter()
                .map(pose_from_config)
                .collect(),
            sources: c.sources[node..node_end]
                .iter()
                .map(|&s| waypoint_source(s))
                .collect(),
            edges: c.edges[edge..edge_end].to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of `n` nodes, each joined to the one before.
    fn chain(published: &Published, n: usize) {
        let nodes = vec![Config::identity(); n];
        let sources = vec![NodeSource::Random; n];
        let edges: Vec<[u64; 2]> = (1..n as u64).map(|k| [k, k - 1]).collect();
        // Two deltas, the second holding the edges that reach its nodes.
        let half = n / 2;
        published.append(Piece {
            seq: 0,
            first_node: 0,
            first_edge: 0,
            nodes: &nodes[..half],
            sources: &sources[..half],
            edges: &edges[..half - 1],
        });
        published.append(Piece {
            seq: 1,
            first_node: half,
            first_edge: half - 1,
            nodes: &nodes[half..],
            sources: &sources[half..],
            edges: &edges[half - 1..],
        });
    }

    #[test]
    fn pages_from_zero_rebuild_what_the_deltas_carried() {
        let published = Published::default();
        chain(&published, 1000);
        let (mut nodes, mut edges, mut pages) = (0u64, 0u64, 0);
        loop {
            let p = published.page(nodes, edges);
            assert_eq!((p.nodes_total, p.edges_total), (1000, 999));
            assert_eq!(p.delta_seq, Some(1));
            assert!(p.nodes.len() <= MAX_DELTA_NODES && p.edges.len() <= MAX_DELTA_EDGES);
            let limit = nodes + p.nodes.len() as u64;
            assert!(p.edges.iter().all(|e| e[0] < limit && e[1] < limit));
            if p.nodes.is_empty() && p.edges.is_empty() {
                break;
            }
            nodes += p.nodes.len() as u64;
            edges += p.edges.len() as u64;
            pages += 1;
        }
        assert_eq!((nodes, edges, pages), (1000, 999, 4));
    }

    #[test]
    fn a_page_past_what_was_carried_is_empty_and_a_new_generation_too() {
        let published = Published::default();
        chain(&published, 10);
        for (n, e) in [(11, 0), (0, 10), (10, 9), (u64::MAX, u64::MAX)] {
            let p = published.page(n, e);
            assert!(p.nodes.is_empty() && p.edges.is_empty(), "{n} {e}: {p:?}");
            assert_eq!((p.nodes_total, p.edges_total, p.generation), (10, 9, 0));
        }
        assert_eq!(published.begin_generation(), 1);
        // A client of generation 0 holding 10 nodes asks on: the page says
        // generation 1.
        let p = published.page(10, 9);
        assert_eq!((p.generation, p.nodes_total, p.delta_seq), (1, 0, None));
    }

    #[test]
    fn a_delta_out_of_order_is_not_recorded() {
        let published = Published::default();
        chain(&published, 10);
        published.append(Piece {
            seq: 2,
            first_node: 12,
            first_edge: 9,
            nodes: &[Config::identity()],
            sources: &[NodeSource::Random],
            edges: &[],
        });
        let p = published.page(0, 0);
        assert_eq!((p.nodes_total, p.delta_seq), (10, Some(1)));
    }
}
