//! What the other threads hand the publisher thread, over one bounded
//! channel that they offer to without ever waiting.

use hrrtc_core::Config;
use hrrtc_proto::{Feedback, WaypointSource};

pub enum Outgoing {
    /// Boxed: feedback is the largest message and the most frequent.
    Feedback(Box<Feedback>),
    /// One delta within the protocol's limits, its nodes still the core's
    /// configurations: they are converted by the publisher, off the
    /// planner's thread.
    Roadmap {
        seq: u64,
        generation: u64,
        first_node: u64,
        first_edge: Option<u64>,
        nodes: Vec<Config>,
        edges: Vec<[u64; 2]>,
        sources: Vec<WaypointSource>,
    },
    /// A message already encoded as its two frames (the path).
    Encoded([Vec<u8>; 2]),
}
