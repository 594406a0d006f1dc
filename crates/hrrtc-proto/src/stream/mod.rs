//! The PUB/SUB streams' messages, one file per message (being split out of
//! one file; see issue 21).

mod device;
mod feedback;
mod path;
mod roadmap;
mod status;

pub use device::{seq_gap, Contact, DeviceState};
pub use feedback::{ContactPlane, Ellipse, Feedback, Mode};
pub(crate) use path::validate_path;
pub use path::{Path, WaypointSource};
pub use roadmap::RoadmapDelta;
pub use status::*;
