//! The PUB/SUB streams: the device state that a device or VR front end
//! publishes on topic `device`, and what the daemon publishes for every client
//! on `feedback`, `status`, `roadmap` and `path`. Each is a two-frame ZeroMQ
//! message, `[topic, payload]`.
//!
//! Times are seconds on the sender's monotonic clock; vectors and poses are in
//! the scene frame (right-handed, Z up); see `proto/PROTOCOL.md` for rates and
//! semantics.
//!
//! One file per message, each with its rules and its topic:
//! - `device`: [`DeviceState`] (section 6), and [`seq_gap`];
//! - `feedback`: [`Feedback`], with its mode, contact plane and ellipse
//!   (section 7);
//! - `status`: [`Status`] and its counters (section 8);
//! - `roadmap`: [`RoadmapDelta`] and [`RoadmapPage`] (section 9);
//! - `path`: [`Path`] and [`WaypointSource`] (section 9).
//!
//! This file holds what spans the topics: [`Event`] and [`decode_event`],
//! for a client that subscribes to all of them.

use crate::codec::{decode, split_frames, DecodeError};
use crate::topic::Topic;

mod device;
mod feedback;
mod path;
mod roadmap;
mod status;

pub use device::{seq_gap, Contact, DeviceState, MAX_SEQ_GAP};
pub use feedback::{ContactPlane, Ellipse, Feedback, Mode};
pub(crate) use path::validate_path;
pub use path::{Path, WaypointSource};
pub(crate) use roadmap::validate_roadmap_page;
pub use roadmap::{RoadmapDelta, RoadmapPage};
pub(crate) use status::validate_status;
pub use status::{
    Adaptive, Connections, Dropped, Link, PlannerState, Projection, SourceCounts, Sources, Status,
    Web,
};

/// Any stream message, as [`decode_event`] returns it.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    Device(DeviceState),
    Feedback(Feedback),
    Status(Status),
    Roadmap(RoadmapDelta),
    Path(Path),
}

/// Decodes a multipart stream message on any topic, as a client that
/// subscribes to everything the daemon publishes does.
pub fn decode_event<F: AsRef<[u8]>>(frames: &[F]) -> Result<Event, DecodeError> {
    let (topic, payload) = split_frames(frames)?;
    Ok(match topic {
        Topic::Device => Event::Device(decode(payload)?),
        Topic::Feedback => Event::Feedback(decode(payload)?),
        Topic::Status => Event::Status(decode(payload)?),
        Topic::Roadmap => Event::Roadmap(decode(payload)?),
        Topic::Path => Event::Path(decode(payload)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_parse_exactly_and_none_is_a_prefix_of_another() {
        let parse = |frame: &[u8]| split_frames(&[frame, b""]).map(|(t, _)| t);
        for t in Topic::ALL {
            assert_eq!(parse(t.as_bytes()), Ok(t));
            for u in Topic::ALL {
                assert!(
                    t == u || !u.as_bytes().starts_with(t.as_bytes()),
                    "{t:?} {u:?}"
                );
            }
        }
        assert!(matches!(
            parse(b"devices"),
            Err(DecodeError::UnknownTopic { topic }) if topic == "devices"
        ));
        assert!(matches!(
            parse(&[0xff, 0xfe]),
            Err(DecodeError::UnknownTopic { .. })
        ));
    }
}
