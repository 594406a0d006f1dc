//! The hrrtc wire protocol: the messages that the planner daemon `hrrtcd`
//! exchanges with a haptic device or VR front end (the simulated arm
//! `hrrtc-arm`, a Unity scene, a Python script), their MessagePack encoding and
//! their validation. No sockets live here: the daemon and the clients own
//! those, and all of them share this one definition of what goes over them.
//!
//! The protocol is specified for implementers in any language in
//! `proto/PROTOCOL.md`; `proto/fixtures/` holds a golden MessagePack file and a
//! JSON twin for every message, which this crate's tests check byte for byte.
//!
//! Reading order:
//! - [`geometry`]: vectors, quaternions and poses in the scene frame;
//!   [`unity`]: the conversion to a left-handed, Y-up engine frame.
//! - [`stream`]: the PUB/SUB messages (device state, feedback, status,
//!   roadmap deltas, solution path) and their topics; [`scene`]: the scene
//!   as `get_scene` and `get_mesh` send it.
//! - [`control`]: the requests and replies of the control socket, and the
//!   structured error reply owed to any request, however malformed.
//! - [`codec`]: [`encode`] and [`decode`], with the frame size and protocol
//!   version checks, and the errors that the daemon counts.
//! - [`validate`]: what makes a decoded message acceptable (finite numbers,
//!   unit quaternions, sane magnitudes), and the limits it enforces.
//! - [`schema`]: the JSON Schema of every message, `proto/schema.json`,
//!   derived from these types.
//!
//! Every message is a MessagePack map with string keys that starts with the
//! protocol version `v`; [`encode`] writes it and [`decode`] checks it, so the
//! Rust types do not carry it. Units are SI (m, N, N·m, s, rad), all reals are
//! `f64`, and poses are written `{position: [x, y, z], orientation: [x, y, z, w]}`.

pub mod codec;
pub mod control;
pub mod geometry;
pub mod scene;
pub mod schema;
pub mod stream;
pub mod topic;
pub mod unity;
pub mod validate;

pub use codec::{
    decode, decode_stream, encode, encode_stream, peek_seq, DecodeError, EncodeError, Message,
    StreamMessage,
};
pub use control::{
    decode_request, Command, ContactRule, ErrorCode, HelloInfo, ParamValues, Params, Rejection,
    Reply, ReplyError, Request, Response, Shooter,
};
pub use geometry::{Pose, Quat, Vec3};
pub use scene::{Bounds, MeshChunk, SceneInfo, SceneObstacle, Shape, MESH_CHUNK_TRIANGLES};
pub use stream::{
    decode_event, seq_gap, Adaptive, Connections, Contact, ContactPlane, DeviceState, Dropped,
    Ellipse, Event, Feedback, Link, Mode, Path, PlannerState, Projection, RoadmapDelta,
    RoadmapPage, SourceCounts, Sources, Status, WaypointSource, Web, MAX_SEQ_GAP,
};
pub use topic::Topic;
pub use validate::{Invalid, Problem};

/// The protocol version written into every message as `v`. A receiver refuses
/// any other value ([`DecodeError::BadVersion`]).
pub const PROTOCOL_VERSION: u16 = 2;

/// The largest payload frame either side accepts, in bytes, checked before
/// any decoding. Every message hrrtc sends fits (see the per-message limits in
/// [`validate`]); a device state is about 400 bytes.
pub const MAX_FRAME_BYTES: usize = 64 * 1024;

/// Device states: the daemon binds a SUB socket here, the device connects a
/// PUB socket and publishes on topic `device`.
pub const DEVICE_ENDPOINT: &str = "tcp://127.0.0.1:5560";

/// Daemon output: the daemon binds a PUB socket here (topics `feedback`,
/// `status`, `roadmap`, `path`), clients connect SUB sockets.
pub const PUBLISH_ENDPOINT: &str = "tcp://127.0.0.1:5561";

/// Control: the daemon binds a REP socket here, clients connect REQ sockets.
pub const CONTROL_ENDPOINT: &str = "tcp://127.0.0.1:5562";

/// The default rate at which a device publishes its state (Hz); the daemon
/// answers each state with one feedback message.
pub const DEVICE_RATE_HZ: f64 = 250.0;

/// The range of device rates the daemon is built for (Hz): a VR frame loop at
/// the low end, a haptic servo loop at the high end.
pub const DEVICE_RATE_RANGE_HZ: (f64, f64) = (100.0, 1000.0);

/// The rate at which the daemon publishes status (Hz).
pub const STATUS_RATE_HZ: f64 = 20.0;

/// After this long without a valid device state (s) the daemon declares the
/// link stale: operator and contact sampling pause, random sampling goes on,
/// and status reports `link: "stale"` until states arrive again.
pub const LINK_STALE_AFTER_S: f64 = 0.5;

/// The only frame of the protocol: the scene's right-handed frame with
/// Z up, in which every position, vector and orientation is expressed.
pub const SCENE_FRAME: &str = "scene";
