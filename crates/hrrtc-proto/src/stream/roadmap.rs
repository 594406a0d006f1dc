//! `roadmap`: the [`RoadmapDelta`]s, new nodes and edges from which a front
//! end draws the planner's tree as it grows (PROTOCOL.md section 9).

use serde::{Deserialize, Serialize};

use super::path::WaypointSource;
use crate::codec::{plain_message, StreamMessage};
use crate::geometry::Pose;
use crate::topic::Topic;
use crate::validate::{self as check, invalid, Invalid, Problem};

/// New roadmap nodes and edges, for a front end to draw the tree.
///
/// Nodes are numbered in the order the daemon added them, from 0; a delta
/// with `first_node` 0 begins a new roadmap (after `reset` or `load_scene`),
/// and whatever was drawn before is to be discarded.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoadmapDelta {
    /// The number of the first node in `nodes`.
    pub first_node: u64,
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
    check::count("nodes", d.nodes.len(), check::MAX_DELTA_NODES)?;
    check::count("edges", d.edges.len(), check::MAX_DELTA_EDGES)?;
    if !d.sources.is_empty() && d.sources.len() != d.nodes.len() {
        return Err(invalid(
            "sources",
            Problem::Inconsistent("one source per node, or none"),
        ));
    }
    for (i, n) in d.nodes.iter().enumerate() {
        check::pose("", n).map_err(|e| invalid(format!("nodes[{i}]{}", e.field), e.problem))?;
    }
    let limit = d.first_node.saturating_add(d.nodes.len() as u64);
    for (i, &[a, b]) in d.edges.iter().enumerate() {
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

impl StreamMessage for RoadmapDelta {
    const TOPIC: Topic = Topic::Roadmap;
}
