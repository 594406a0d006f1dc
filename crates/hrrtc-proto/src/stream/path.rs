//! `path`: the solution, published when one is found and returned by
//! `get_path` (PROTOCOL.md section 9), and the [`WaypointSource`] that says
//! where each waypoint, or each roadmap node, came from.

use serde::{Deserialize, Serialize};

use crate::codec::{plain_message, StreamMessage};
use crate::geometry::Pose;
use crate::topic::Topic;
use crate::validate::{self as check, invalid, Invalid, Problem};

/// A solution path, published on `path` when found and returned by `get_path`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Path {
    /// The configurations from start to goal, joined by straight
    /// translations and shortest-arc rotations.
    pub waypoints: Vec<Pose>,
    /// Length in the configuration metric (m): translation plus the part's
    /// radius times the rotation angle, summed over the segments.
    pub length: f64,
    /// Planning time until the solution was found (s).
    pub time_s: f64,
    /// Where each waypoint came from, one per waypoint; absent from older
    /// daemons' paths (then empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<WaypointSource>,
}

/// Where a path waypoint came from: the start or the goal, one of the
/// planner's three sources (a random sample, the operator's device
/// configuration, a contact configuration), or a point the shortcutting
/// made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WaypointSource {
    Start,
    Goal,
    Random,
    Operator,
    Contact,
    Shortcut,
}

pub(crate) fn validate_path(p: &Path) -> Result<(), Invalid> {
    if p.waypoints.is_empty() {
        return Err(invalid("waypoints", Problem::Empty));
    }
    check::count("waypoints", p.waypoints.len(), check::MAX_PATH_WAYPOINTS)?;
    if !p.sources.is_empty() && p.sources.len() != p.waypoints.len() {
        return Err(invalid(
            "sources",
            Problem::Inconsistent("one source per waypoint, or none"),
        ));
    }
    for (i, w) in p.waypoints.iter().enumerate() {
        check::pose("", w).map_err(|e| invalid(format!("waypoints[{i}]{}", e.field), e.problem))?;
    }
    check::non_negative("length", p.length)?;
    check::non_negative("time_s", p.time_s)
}

plain_message!(Path, "path", validate_path);

impl StreamMessage for Path {
    const TOPIC: Topic = Topic::Path;
}
