//! `status`: the planner's progress, published at 20 Hz and returned by
//! `get_status` (PROTOCOL.md section 8), with the counters it carries: the
//! samples of each source, the inbound messages refused ([`Dropped`]), and
//! what the guard in front of the sockets ([`Connections`]) and the web
//! gateway ([`Web`]) let in and turned away.

use serde::{Deserialize, Serialize};

use crate::codec::{plain_message, DecodeError, StreamMessage};
use crate::topic::Topic;
use crate::validate::{self as check, Invalid};

/// The planner's progress, published at [`crate::STATUS_RATE_HZ`] and
/// returned by `get_status`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Status {
    /// When the status was taken (s, the daemon's monotonic clock).
    pub t: f64,
    pub state: PlannerState,
    /// Planner iterations since the last start from scratch: the samples
    /// drawn from the three sources plus the idle iterations
    /// ([`Sources::unchanged`]).
    pub iterations: u64,
    /// Iterations per second over the last status period.
    pub iterations_per_s: f64,
    /// Roadmap nodes.
    pub nodes: u64,
    /// Roadmap edges, undirected (as the roadmap deltas carry them; the
    /// paper's tables count each twice).
    pub edges: u64,
    /// Connected components of the roadmap.
    pub components: u64,
    /// Collision checks, configurations and edge steps together.
    pub collision_checks: u64,
    /// α, in [0, 1]: the share of machine (random) iterations, in contact
    /// too (PROTOCOL.md section 7, α in practice).
    pub alpha: f64,
    /// Whether start and goal are connected.
    pub solved: bool,
    pub link: Link,
    /// Valid device states received since the daemon started.
    pub device_states: u64,
    pub sources: Sources,
    pub dropped: Dropped,
    /// Planning time since the last start from scratch, pauses excluded (s).
    pub elapsed_s: f64,
    /// The loaded scene's name (the scene file's `name`), `None` before
    /// any scene is loaded.
    pub scene: Option<String>,
    /// The roadmap generation: one more at every `load_scene` and every
    /// `reset`, each of which starts the roadmap again from node 0, so a
    /// viewer that sees it change discards what it drew. Also in
    /// `get_scene` and the roadmap's deltas and pages. 0 for the scene the
    /// daemon starts with. Absent from older daemons' statuses (then 0).
    #[serde(default)]
    pub generation: u64,
    /// The roadmap reached the daemon's node cap (`hrrtcd --max-nodes`):
    /// planning is paused until a `reset` or a new scene. Absent from
    /// older daemons' statuses, which is false.
    #[serde(default)]
    pub roadmap_full: bool,
    /// TCP connections to the daemon's three sockets since it started: let
    /// in, turned away and closed by the guard (PROTOCOL.md section 11).
    /// Absent from older daemons' statuses.
    #[serde(default)]
    pub connections: Connections,
    /// The web gateway (`hrrtcd --web`): browsers connected, and what it
    /// refused. Absent from older daemons' statuses; zeros without a
    /// gateway.
    #[serde(default)]
    pub web: Web,
    /// How far the projections counted in `sources.projected` moved the
    /// part. Absent from older daemons' statuses; zeros without one.
    #[serde(default)]
    pub projection: Projection,
    /// The adaptive contact sampling now: the spread's scale and the α the
    /// planner draws with. Absent from older daemons' statuses, which is the
    /// paper's fixed spread (scale 1).
    #[serde(default)]
    pub adaptive: Adaptive,
}

/// The adaptive rules of the contact sampling as the planner applies them
/// now (PROTOCOL.md section 8): the ellipse and the orientation spread are
/// the paper's times `spread_scale`, and `alpha` is the share of machine
/// samples it draws with (the set α, or more while the operator is stuck).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default)]
pub struct Adaptive {
    /// In (0, 1]: 1 is the paper's spread.
    pub spread_scale: f64,
    /// In [0, 1]: the set α, or 0.5 while the operator is stuck and the
    /// set α is below 0.5 (α = 0 stays 0).
    pub alpha: f64,
    /// The operator's device stayed within 2 cm over the last window.
    pub operator_stuck: bool,
}

impl Default for Adaptive {
    fn default() -> Self {
        Adaptive {
            spread_scale: 1.0,
            alpha: 0.0,
            operator_stuck: false,
        }
    }
}

/// How far the accepted projections of device configurations onto the
/// free space moved the part: mean and largest, of the reference point
/// (millimetres) and of the orientation (degrees).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default)]
pub struct Projection {
    pub mean_mm: f64,
    pub max_mm: f64,
    pub mean_deg: f64,
    pub max_deg: f64,
}

/// What the daemon's web gateway let in, refused and dropped since the
/// daemon started (PROTOCOL.md section 15).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(default)]
pub struct Web {
    /// WebSocket clients connected now.
    pub clients: u64,
    /// WebSocket connections accepted.
    pub accepted: u64,
    /// Connections turned away: over the cap, an HTTP request that is not
    /// one, or too slow, or a WebSocket from a page of another origin.
    pub refused: u64,
    /// WebSocket connections closed for breaking the rules: a broken or
    /// oversized frame, a text frame, or a client that takes nothing.
    pub closed: u64,
    /// Inbound messages dropped: undecodable, invalid, an unknown topic, or
    /// device states from a tab that does not hold the device.
    pub dropped_in: u64,
    /// Outbound messages a slow client never got: replaced by newer ones,
    /// or roadmap deltas past its queue.
    pub dropped_out: u64,
    /// Device states passed on from browsers to the device socket.
    pub device_states: u64,
}

/// What the guard in front of the daemon's sockets let in and refused,
/// summed over the sockets.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(default)]
pub struct Connections {
    /// Connections let in.
    pub accepted: u64,
    /// Turned away: a socket or one address at its connection cap.
    pub refused: u64,
    /// Closed while still in the handshake, to make room for a newcomer.
    pub evicted: u64,
    /// Closed for not finishing the handshake in time.
    pub handshake_timeouts: u64,
    /// Closed for a greeting that is not ZMTP 3 with the daemon's
    /// mechanism (NULL, or CURVE when it has keys).
    pub greeting: u64,
    /// Closed for a frame with unknown flags, or a command inside a message.
    pub flags: u64,
    /// Closed for a frame or a message over the maximum message size.
    pub message_bytes: u64,
    /// Closed for a message of more than 16 frames.
    pub message_parts: u64,
    /// Closed for a command over 16 KiB, or a handshake out of order.
    pub command: u64,
    /// Closed for a subscription over 256 bytes, or more than 256 of them.
    pub subscriptions: u64,
    /// Closed for failing CURVE authentication: a key not on the daemon's
    /// list, or boxes that do not open.
    pub authentication: u64,
}

impl Connections {
    /// Connections closed for breaking a limit.
    pub fn cut(&self) -> u64 {
        self.handshake_timeouts
            + self.greeting
            + self.flags
            + self.message_bytes
            + self.message_parts
            + self.command
            + self.subscriptions
            + self.authentication
    }
}

/// The planner's state.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum PlannerState {
    /// No scene, or a scene loaded and not started (or reset).
    #[default]
    Idle,
    Running,
    Paused,
    /// A solution was found; planning stopped.
    Solved,
}

/// The state of the device link.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Link {
    /// No valid device state ever received.
    #[default]
    Never,
    /// A valid device state within the last [`crate::LINK_STALE_AFTER_S`].
    Up,
    /// None for longer than that: operator and contact sampling pause.
    Stale,
}

/// Samples drawn per source of configurations (paper, algorithm 2).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub struct Sources {
    /// The random shooter (`a ≤ α`).
    pub random: SourceCounts,
    /// The operator's configuration `q_device` (`a > α`).
    pub operator: SourceCounts,
    /// The contact shooter (HapticSampling, in contact).
    pub contact: SourceCounts,
    /// Device configurations that were not free and were projected onto
    /// the free space: drawn, freed and added as operator nodes (also
    /// counted in `operator`), or not. Absent from daemons before it.
    #[serde(default)]
    pub projected: SourceCounts,
    /// Insertion probes, contact iterations that square the part to the
    /// wall the operator presses on and push it in (also counted in
    /// `contact`): drawn, pushed in by more than δ and added, or not.
    /// Absent from daemons before them.
    #[serde(default)]
    pub inserted: SourceCounts,
    /// Human-mode iterations that drew nothing, because `q_device` had not
    /// moved by the edge-validation step since the last one inserted: only at
    /// α = 0 (otherwise such an iteration draws a random sample).
    pub unchanged: u64,
}

/// What became of one source's samples.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub struct SourceCounts {
    /// Samples drawn.
    pub drawn: u64,
    /// Iterations whose sample added at least one node (one random
    /// iteration can add up to three `random` nodes).
    pub accepted: u64,
    /// Samples refused (in collision, out of bounds, not connectable, or
    /// for contact samples not settled on the surface).
    pub rejected: u64,
}

/// Inbound stream messages the daemon refused, one counter per
/// [`DecodeError`] variant, and the device states lost in transit.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
pub struct Dropped {
    pub undecodable: u64,
    pub unknown_topic: u64,
    pub bad_version: u64,
    pub invalid: u64,
    pub oversized: u64,
    /// Device states missing from the `seq` sequence (see [`seq_gap`](super::seq_gap)).
    pub seq_gaps: u64,
}

impl Dropped {
    /// Counts one refused message under its error's counter.
    pub fn count(&mut self, error: &DecodeError) {
        let counter = match error {
            DecodeError::Oversized { .. } => &mut self.oversized,
            DecodeError::Undecodable { .. } => &mut self.undecodable,
            DecodeError::UnknownTopic { .. } => &mut self.unknown_topic,
            DecodeError::BadVersion { .. } => &mut self.bad_version,
            DecodeError::Invalid { .. } => &mut self.invalid,
        };
        *counter = counter.saturating_add(1);
    }

    /// All refused messages (sequence gaps are not messages and not counted).
    pub fn refused(&self) -> u64 {
        [
            self.undecodable,
            self.unknown_topic,
            self.bad_version,
            self.invalid,
            self.oversized,
        ]
        .iter()
        .fold(0u64, |a, &b| a.saturating_add(b))
    }
}

pub(crate) fn validate_status(s: &Status) -> Result<(), Invalid> {
    check::non_negative("t", s.t)?;
    check::non_negative("iterations_per_s", s.iterations_per_s)?;
    check::param(hrrtc_params::Alpha::NAME, s.alpha, hrrtc_params::Alpha::new)?;
    check::non_negative("elapsed_s", s.elapsed_s)?;
    let p = &s.projection;
    check::non_negative("projection.mean_mm", p.mean_mm)?;
    check::non_negative("projection.max_mm", p.max_mm)?;
    check::non_negative("projection.mean_deg", p.mean_deg)?;
    check::non_negative("projection.max_deg", p.max_deg)?;
    let a = &s.adaptive;
    check::in_range("adaptive.spread_scale", a.spread_scale, 0.0, 1.0)?;
    if a.spread_scale == 0.0 {
        return Err(check::invalid(
            "adaptive.spread_scale",
            check::Problem::OutOfRange {
                value: 0.0,
                min: 0.0,
                max: 1.0,
            },
        ));
    }
    check::param("adaptive.alpha", a.alpha, hrrtc_params::Alpha::new)?;
    if let Some(scene) = &s.scene {
        check::text("scene", scene, false)?;
    }
    Ok(())
}

plain_message!(Status, "status", validate_status);

impl StreamMessage for Status {
    const TOPIC: Topic = Topic::Status;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validate::{invalid, Problem};

    #[test]
    fn each_error_is_counted_under_the_counter_it_names() {
        let errors = [
            DecodeError::Oversized { len: 1, max: 0 },
            DecodeError::undecodable("x", "y"),
            DecodeError::UnknownTopic { topic: "x".into() },
            DecodeError::BadVersion { found: None },
            DecodeError::Invalid {
                kind: "x",
                source: invalid("f", Problem::NotFinite),
            },
        ];
        let mut dropped = Dropped::default();
        for (i, e) in errors.iter().enumerate() {
            for _ in 0..=i {
                dropped.count(e);
            }
        }
        let as_json = serde_json::to_value(dropped).unwrap();
        for (i, e) in errors.iter().enumerate() {
            assert_eq!(as_json[e.counter()], i as u64 + 1, "{}", e.counter());
        }
        assert_eq!(dropped.refused(), 15);
        assert_eq!(dropped.seq_gaps, 0);
    }

    #[test]
    fn the_adaptive_fields_are_checked_and_default_to_the_papers_spread() {
        let with = |spread_scale, alpha| Status {
            adaptive: Adaptive {
                spread_scale,
                alpha,
                operator_stuck: false,
            },
            ..Status::default()
        };
        assert!(validate_status(&with(1.0, 0.1)).is_ok());
        assert!(validate_status(&with(0.1, 0.5)).is_ok());
        for (scale, alpha) in [
            (0.0, 0.1),
            (1.5, 0.1),
            (f64::NAN, 0.1),
            (0.5, 1.5),
            (0.5, -0.1),
        ] {
            assert!(
                validate_status(&with(scale, alpha)).is_err(),
                "{scale}, {alpha}"
            );
        }
        // A status without the field (an older daemon's) has scale 1.
        let mut old = serde_json::to_value(Status::default()).unwrap();
        old.as_object_mut().unwrap().remove("adaptive");
        let back: Status = serde_json::from_value(old).unwrap();
        assert_eq!(back.adaptive.spread_scale, 1.0);
    }
}
