//! The topics of the PUB/SUB streams: the first frame of every stream
//! message. No topic is a prefix of another, so ZeroMQ's prefix subscription
//! selects exactly one.

/// The topic frame in front of each stream message. No topic is a prefix of
/// another, so ZeroMQ's prefix subscription selects exactly one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topic {
    /// [`DeviceState`], device → daemon.
    Device,
    /// [`Feedback`], daemon → clients, one per device state.
    Feedback,
    /// [`Status`], daemon → clients, at [`crate::STATUS_RATE_HZ`].
    Status,
    /// [`RoadmapDelta`], daemon → clients, as the roadmap grows.
    Roadmap,
    /// [`Path`], daemon → clients, when a solution is found.
    Path,
}

impl Topic {
    pub const ALL: [Topic; 5] = [
        Topic::Device,
        Topic::Feedback,
        Topic::Status,
        Topic::Roadmap,
        Topic::Path,
    ];

    pub const fn as_str(self) -> &'static str {
        match self {
            Topic::Device => "device",
            Topic::Feedback => "feedback",
            Topic::Status => "status",
            Topic::Roadmap => "roadmap",
            Topic::Path => "path",
        }
    }

    pub const fn as_bytes(self) -> &'static [u8] {
        self.as_str().as_bytes()
    }

    /// The topic a frame names exactly (not by prefix), if any.
    pub fn from_frame(frame: &[u8]) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.as_bytes() == frame)
    }
}
