//! Turning messages into frames and frames back into messages, with the checks
//! every frame passes in this order: size ([`crate::MAX_FRAME_BYTES`]), one
//! well-formed MessagePack map and nothing after it, protocol version `v`,
//! the message's fields, then the rules of [`crate::validate`].
//!
//! Each way a frame can be refused is one [`DecodeError`] variant, and each
//! variant is one of the daemon's dropped-message counters
//! ([`crate::Dropped`]). Nothing here panics on any input.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::topic::Topic;
use crate::validate::Invalid;
use crate::{MAX_FRAME_BYTES, PROTOCOL_VERSION};

pub(crate) mod wire;

pub(crate) use wire::{read_head, Head, Loose};

/// A message of the protocol: one MessagePack map in one payload frame.
///
/// Implemented by the stream messages ([`crate::DeviceState`],
/// [`crate::Feedback`], [`crate::Status`], [`crate::RoadmapDelta`],
/// [`crate::Path`]) and the control messages ([`crate::Request`],
/// [`crate::Reply`]); sealed, because the encoding of each is part of the
/// protocol.
pub trait Message: Sized + wire::Wire {
    /// What the message is called in errors and logs, e.g. `"device state"`.
    const KIND: &'static str;

    /// Checks the rules of [`crate::validate`]; [`encode`] and [`decode`]
    /// call it, so a caller only needs it to test a value it built.
    fn validate(&self) -> Result<(), Invalid>;
}

/// A message that travels on a PUB/SUB stream, behind its topic frame.
pub trait StreamMessage: Message {
    const TOPIC: Topic;
}

/// Why a frame was refused. Each variant is counted under the
/// [`crate::Dropped`] field of the same name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// The frame is longer than [`MAX_FRAME_BYTES`]; it was not looked at.
    #[error("frame of {len} bytes is over the {max}-byte limit")]
    Oversized { len: usize, max: usize },
    /// Not one MessagePack map with string keys and the fields of `kind`, or
    /// a multipart message without exactly a topic frame and a payload frame.
    #[error("undecodable {kind}: {reason}")]
    Undecodable { kind: &'static str, reason: String },
    /// A topic frame that names no topic this receiver takes.
    #[error("unknown topic {topic:?}")]
    UnknownTopic { topic: String },
    /// A map whose `v` is missing, not an integer (`found: None`) or not
    /// [`PROTOCOL_VERSION`].
    #[error("{}", version_mismatch(.found))]
    BadVersion { found: Option<u64> },
    /// Decoded, but breaks a rule of [`crate::validate`].
    #[error("invalid {kind}: {source}")]
    Invalid { kind: &'static str, source: Invalid },
}

fn version_mismatch(found: &Option<u64>) -> String {
    match found {
        Some(v) => {
            format!("protocol version {v} is not supported (this side speaks {PROTOCOL_VERSION})")
        }
        None => format!("no integer protocol version `v` (this side speaks {PROTOCOL_VERSION})"),
    }
}

impl DecodeError {
    /// The name of the [`crate::Dropped`] counter (and of the `dropped` field
    /// in status) that this error is counted under.
    pub fn counter(&self) -> &'static str {
        match self {
            DecodeError::Oversized { .. } => "oversized",
            DecodeError::Undecodable { .. } => "undecodable",
            DecodeError::UnknownTopic { .. } => "unknown_topic",
            DecodeError::BadVersion { .. } => "bad_version",
            DecodeError::Invalid { .. } => "invalid",
        }
    }

    pub(crate) fn undecodable(kind: &'static str, reason: impl std::fmt::Display) -> Self {
        DecodeError::Undecodable {
            kind,
            reason: clip(&reason.to_string(), MAX_REASON_CHARS),
        }
    }
}

/// Why a message could not be sent. Each is a bug in the sender, never in the
/// peer: the message is not sent.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EncodeError {
    #[error("refusing to send an invalid {kind}: {source}")]
    Invalid { kind: &'static str, source: Invalid },
    #[error("{kind} encodes to {len} bytes, over the {max}-byte frame limit")]
    Oversized {
        kind: &'static str,
        len: usize,
        max: usize,
    },
    #[error("cannot encode {kind}: {reason}")]
    Serialize { kind: &'static str, reason: String },
}

/// Encodes a message as one payload frame: a MessagePack map with named keys,
/// `v` first. Refuses a message that breaks the rules of [`crate::validate`]
/// or that would exceed [`MAX_FRAME_BYTES`].
pub fn encode<M: Message>(msg: &M) -> Result<Vec<u8>, EncodeError> {
    msg.validate().map_err(|source| EncodeError::Invalid {
        kind: M::KIND,
        source,
    })?;
    let bytes = msg.to_body().map_err(|e| EncodeError::Serialize {
        kind: M::KIND,
        reason: e.to_string(),
    })?;
    if bytes.len() > MAX_FRAME_BYTES {
        return Err(EncodeError::Oversized {
            kind: M::KIND,
            len: bytes.len(),
            max: MAX_FRAME_BYTES,
        });
    }
    Ok(bytes)
}

/// Decodes and validates one payload frame.
///
/// For the control socket's requests prefer [`crate::decode_request`], which
/// also says what to reply.
pub fn decode<M: Message>(payload: &[u8]) -> Result<M, DecodeError> {
    let head = read_head(M::KIND, payload)?;
    head.check_version()?;
    let msg = M::from_body(payload, &head)?;
    msg.validate().map_err(|source| DecodeError::Invalid {
        kind: M::KIND,
        source,
    })?;
    Ok(msg)
}

/// Encodes a stream message as its two frames: `[topic, payload]`.
pub fn encode_stream<M: StreamMessage>(msg: &M) -> Result<[Vec<u8>; 2], EncodeError> {
    Ok([M::TOPIC.as_bytes().to_vec(), encode(msg)?])
}

/// Decodes a multipart stream message that must be on `M`'s topic, as the
/// daemon does with the device stream. Any other topic, known or not, is an
/// [`DecodeError::UnknownTopic`].
pub fn decode_stream<M: StreamMessage, F: AsRef<[u8]>>(frames: &[F]) -> Result<M, DecodeError> {
    let (topic, payload) = split_frames(frames)?;
    if topic != M::TOPIC {
        return Err(unknown_topic(M::TOPIC.as_bytes()));
    }
    decode(payload)
}

/// The integer `seq` of a payload that has one, whatever else is wrong with
/// it: a device state refused as invalid still arrived, and the daemon does
/// not count it as missing from the sequence.
pub fn peek_seq(payload: &[u8]) -> Option<u64> {
    read_head("message", payload)
        .ok()
        .and_then(|h| Loose::int(&h.seq))
}

/// The topic and payload of a two-frame stream message.
pub(crate) fn split_frames<F: AsRef<[u8]>>(frames: &[F]) -> Result<(Topic, &[u8]), DecodeError> {
    match frames {
        [topic, payload] => {
            let topic = topic.as_ref();
            let known = Topic::from_frame(topic).ok_or_else(|| unknown_topic(topic))?;
            Ok((known, payload.as_ref()))
        }
        _ => Err(DecodeError::undecodable(
            "multipart message",
            format!("{} frames, expected 2 (topic, payload)", frames.len()),
        )),
    }
}

pub(crate) fn unknown_topic(frame: &[u8]) -> DecodeError {
    DecodeError::UnknownTopic {
        topic: clip(&String::from_utf8_lossy(frame), MAX_REASON_CHARS),
    }
}

/// How much of a peer's text an error message repeats.
const MAX_REASON_CHARS: usize = 200;

/// The deepest nesting accepted in a frame, counting the message's own map
/// as level 1. The deepest message (a reply carrying a path) nests five
/// levels; the limit keeps recursion in the decoder shallow whatever arrives.
pub const MAX_NESTING: usize = 16;

/// rmp-serde's depth counter fails on entering the container that brings
/// it to zero, so it is set one above the deepest level accepted.
const DECODER_DEPTH: usize = MAX_NESTING + 1;

/// `s`, cut to at most `max` characters.
pub(crate) fn clip(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// Deserializes the frame's map as `T` (keys `T` does not know are skipped).
pub(crate) fn from_body<T: DeserializeOwned>(
    kind: &'static str,
    payload: &[u8],
) -> Result<T, DecodeError> {
    // The head has already walked the whole frame within the nesting limit;
    // the slice reader borrows strings instead of copying them.
    let mut de = rmp_serde::Deserializer::from_read_ref(payload);
    de.set_max_depth(DECODER_DEPTH);
    T::deserialize(&mut de).map_err(|e| DecodeError::undecodable(kind, e))
}

/// Serializes `body` as a map with `v` first, then `body`'s own fields.
pub(crate) fn to_body<T: Serialize + ?Sized>(
    body: &T,
) -> Result<Vec<u8>, rmp_serde::encode::Error> {
    #[derive(Serialize)]
    struct Versioned<'a, T: ?Sized> {
        v: u16,
        #[serde(flatten)]
        body: &'a T,
    }
    rmp_serde::to_vec_named(&Versioned {
        v: PROTOCOL_VERSION,
        body,
    })
}

/// Implements [`Message`] and its layout for a type that derives serde's
/// traits and is laid out as its own fields after `v`.
macro_rules! plain_message {
    ($ty:ty, $kind:literal, $validate:path) => {
        impl $crate::codec::wire::Wire for $ty {
            fn to_body(&self) -> Result<Vec<u8>, rmp_serde::encode::Error> {
                $crate::codec::to_body(self)
            }
            fn from_body(
                payload: &[u8],
                _: &$crate::codec::Head,
            ) -> Result<Self, $crate::DecodeError> {
                $crate::codec::from_body($kind, payload)
            }
        }
        impl $crate::Message for $ty {
            const KIND: &'static str = $kind;
            fn validate(&self) -> Result<(), $crate::Invalid> {
                $validate(self)
            }
        }
    };
}
pub(crate) use plain_message;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_cuts_at_a_character_boundary() {
        assert_eq!(clip("abc", 5), "abc");
        assert_eq!(clip("héllo", 2), "hé…");
    }
}
