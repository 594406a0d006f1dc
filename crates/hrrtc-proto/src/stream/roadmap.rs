//! `roadmap`: the [`RoadmapDelta`]s, new nodes and edges from which a front
//! end draws the planner's tree as it grows, and the [`RoadmapPage`]s of
//! `get_roadmap`, from which a client that missed deltas rebuilds it
//! (PROTOCOL.md section 9). Both carry the same numbering: nodes and edges
//! are numbered from 0 in the order the roadmap grew, so a client holding
//! nodes `[0, n)` and edges `[0, e)` takes from any delta or page exactly
//! what lies past `n` and `e`, and knows it missed something when a delta
//! starts beyond them.

use serde::{Deserialize, Serialize};

use super::path::WaypointSource;
use crate::codec::{plain_message, StreamMessage};
use crate::geometry::Pose;
use crate::topic::Topic;
use crate::validate::{self as check, invalid, Invalid, Problem};

/// New roadmap nodes and edges, for a front end to draw the tree.
///
/// Nodes and edges are numbered in the order the daemon added them, from
/// 0; a delta of a new `generation` begins a new roadmap (after `reset` or
/// `load_scene`), and whatever was drawn before is to be discarded.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RoadmapDelta {
    /// One more than the previous delta's (the first delta the daemon
    /// sends is 0). Absent from older daemons' deltas.
    #[serde(default)]
    pub seq: u64,
    /// The roadmap generation ([`crate::Status::generation`]) the delta
    /// belongs to. Absent from older daemons' deltas.
    #[serde(default)]
    pub generation: u64,
    /// The number of the first node in `nodes`.
    pub first_node: u64,
    /// The number of the first edge in `edges`, in the order the roadmap
    /// made them. Absent (`None`) from older daemons' deltas: take their
    /// edges whole.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_edge: Option<u64>,
    /// The new nodes' configurations, numbered from `first_node` on.
    pub nodes: Vec<Pose>,
    /// New undirected edges, as pairs of node numbers; either end may be a
    /// node of an earlier delta.
    pub edges: Vec<[u64; 2]>,
    /// Where each new node came from (`start`, `goal`, `random`,
    /// `operator`, `contact`), one per node; absent from older daemons'
    /// deltas (then empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<WaypointSource>,
}

fn validate_roadmap_delta(d: &RoadmapDelta) -> Result<(), Invalid> {
    validate_piece(d.first_node, &d.nodes, &d.edges)?;
    if !d.sources.is_empty() && d.sources.len() != d.nodes.len() {
        return Err(invalid(
            "sources",
            Problem::Inconsistent("one source per node, or none"),
        ));
    }
    Ok(())
}

/// The rules a delta and a page share: within the per-message limits, valid
/// poses, and edges between two distinct nodes numbered below the last node
/// the message carries.
fn validate_piece(first_node: u64, nodes: &[Pose], edges: &[[u64; 2]]) -> Result<(), Invalid> {
    check::count("nodes", nodes.len(), check::MAX_DELTA_NODES)?;
    check::count("edges", edges.len(), check::MAX_DELTA_EDGES)?;
    for (i, n) in nodes.iter().enumerate() {
        check::pose("", n).map_err(|e| invalid(format!("nodes[{i}]{}", e.field), e.problem))?;
    }
    let limit = first_node.saturating_add(nodes.len() as u64);
    for (i, &[a, b]) in edges.iter().enumerate() {
        if a == b {
            return Err(invalid(format!("edges[{i}]"), Problem::SelfLoop));
        }
        if let Some(index) = [a, b].into_iter().find(|&n| n >= limit) {
            return Err(invalid(
                format!("edges[{i}]"),
                Problem::NoSuchNode { index, limit },
            ));
        }
    }
    Ok(())
}

plain_message!(RoadmapDelta, "roadmap delta", validate_roadmap_delta);

/// One page of the roadmap as the deltas have carried it so far: the result
/// of `get_roadmap`. A client that missed deltas (one starts past the nodes
/// or edges it holds) asks for pages from where it stands until a page
/// comes back empty (it then holds `nodes_total` and `edges_total`), then
/// follows the deltas (PROTOCOL.md section 9).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RoadmapPage {
    /// The roadmap generation the page belongs to; a page of another
    /// generation than the client's roadmap means a `reset` or
    /// `load_scene` came in between: start again from 0.
    pub generation: u64,
    /// The `seq` of the last delta whose nodes and edges the totals
    /// include; `None` before the generation's first delta.
    pub delta_seq: Option<u64>,
    /// The nodes the deltas have carried so far.
    pub nodes_total: u64,
    /// The edges the deltas have carried so far.
    pub edges_total: u64,
    /// The number of `nodes[0]`: the request's `first_node`.
    pub first_node: u64,
    /// The number of `edges[0]`: the request's `first_edge`.
    pub first_edge: u64,
    /// Nodes from `first_node` on, at most 256.
    pub nodes: Vec<Pose>,
    /// Their sources, one per node.
    pub sources: Vec<WaypointSource>,
    /// Edges from `first_edge` on, at most 1024, up to the first whose ends
    /// are not among the nodes up to this page's last.
    pub edges: Vec<[u64; 2]>,
}

pub(crate) fn validate_roadmap_page(p: &RoadmapPage) -> Result<(), Invalid> {
    validate_piece(p.first_node, &p.nodes, &p.edges)?;
    if p.sources.len() != p.nodes.len() {
        return Err(invalid(
            "sources",
            Problem::Inconsistent("one source per node"),
        ));
    }
    // An empty page may start anywhere: it answers a number past the totals.
    let past =
        |first: u64, len: usize, total: u64| len > 0 && first.saturating_add(len as u64) > total;
    if past(p.first_node, p.nodes.len(), p.nodes_total) {
        return Err(invalid(
            "nodes",
            Problem::Inconsistent("past `nodes_total`"),
        ));
    }
    if past(p.first_edge, p.edges.len(), p.edges_total) {
        return Err(invalid(
            "edges",
            Problem::Inconsistent("past `edges_total`"),
        ));
    }
    Ok(())
}

impl StreamMessage for RoadmapDelta {
    const TOPIC: Topic = Topic::Roadmap;
}
