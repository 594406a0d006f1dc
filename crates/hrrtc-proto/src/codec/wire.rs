//! How each message is laid out in its frame, and what is read of every
//! frame before the message itself: its [`Head`], the map's keys and the
//! few values that decide how to read the rest, each read as a [`Loose`]
//! value whatever its type, so that a frame of the wrong shape still gets
//! the right error (a `bad_version` before a type error, say). Private to
//! the crate: the layout is the protocol.

use std::collections::BTreeSet;
use std::io::Cursor;

use serde::de::{self, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserializer as _;

use super::{clip, DecodeError, DECODER_DEPTH, MAX_REASON_CHARS};
use crate::{MAX_FRAME_BYTES, PROTOCOL_VERSION};

/// What is read of every frame before the message itself: the map's keys and
/// the values of the keys that decide how to read the rest.
pub struct Head {
    /// Every key of the map, each once.
    pub keys: BTreeSet<String>,
    pub v: Option<Loose>,
    pub id: Option<Loose>,
    pub cmd: Option<Loose>,
    /// A stream message's sequence number, readable even when the rest of
    /// the message is refused.
    pub seq: Option<Loose>,
    /// `set_params`'s shooter, checked against the names before decoding.
    pub shooter: Option<Loose>,
}

/// A value read without insisting on its type.
#[derive(Clone, Debug, PartialEq)]
pub enum Loose {
    Int(u64),
    Text(String),
    Other,
}

impl Loose {
    pub fn int(this: &Option<Loose>) -> Option<u64> {
        match this {
            Some(Loose::Int(n)) => Some(*n),
            _ => None,
        }
    }

    pub fn text(this: &Option<Loose>) -> Option<&str> {
        match this {
            Some(Loose::Text(s)) => Some(s),
            _ => None,
        }
    }
}

impl Head {
    pub fn check_version(&self) -> Result<(), DecodeError> {
        match Loose::int(&self.v) {
            Some(v) if v == u64::from(PROTOCOL_VERSION) => Ok(()),
            found => Err(DecodeError::BadVersion { found }),
        }
    }
}

/// How a message writes and reads its own frame: the sealed supertrait of
/// [`Message`](super::Message), public in name only, as this module is not.
pub trait Wire: Sized {
    /// The whole frame: a map with `v` first.
    fn to_body(&self) -> Result<Vec<u8>, rmp_serde::encode::Error>;
    /// The message from a frame whose head has been read and whose
    /// version has been checked.
    fn from_body(payload: &[u8], head: &Head) -> Result<Self, DecodeError>;
}

/// A MessagePack deserializer over a whole frame, with the nesting limit.
fn deserializer(
    payload: &[u8],
) -> rmp_serde::Deserializer<rmp_serde::decode::ReadReader<Cursor<&[u8]>>> {
    let mut de = rmp_serde::Deserializer::new(Cursor::new(payload));
    de.set_max_depth(DECODER_DEPTH);
    de
}

/// Checks the size, reads the head, and checks that the frame is exactly one
/// map: no duplicate keys, nothing after it.
pub(crate) fn read_head(kind: &'static str, payload: &[u8]) -> Result<Head, DecodeError> {
    if payload.len() > MAX_FRAME_BYTES {
        return Err(DecodeError::Oversized {
            len: payload.len(),
            max: MAX_FRAME_BYTES,
        });
    }
    let mut de = deserializer(payload);
    let head = (&mut de)
        .deserialize_map(HeadVisitor)
        .map_err(|e| DecodeError::undecodable(kind, e))?;
    let used = de.position();
    if used != payload.len() as u64 {
        return Err(DecodeError::undecodable(
            kind,
            format!(
                "{} bytes after the end of the map",
                payload.len() as u64 - used
            ),
        ));
    }
    Ok(head)
}

struct HeadVisitor;

impl<'de> Visitor<'de> for HeadVisitor {
    type Value = Head;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a MessagePack map with string keys")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Head, A::Error> {
        let mut head = Head {
            keys: BTreeSet::new(),
            v: None,
            id: None,
            cmd: None,
            seq: None,
            shooter: None,
        };
        while let Some(key) = map.next_key::<String>()? {
            if head.keys.contains(key.as_str()) {
                return Err(de::Error::custom(format_args!(
                    "duplicate key {:?}",
                    clip(&key, MAX_REASON_CHARS)
                )));
            }
            let slot = match key.as_str() {
                "v" => Some(&mut head.v),
                "id" => Some(&mut head.id),
                "cmd" => Some(&mut head.cmd),
                "seq" => Some(&mut head.seq),
                "shooter" => Some(&mut head.shooter),
                _ => None,
            };
            match slot {
                Some(slot) => *slot = Some(map.next_value::<Loose>()?),
                None => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
            head.keys.insert(key);
        }
        Ok(head)
    }
}

impl<'de> de::Deserialize<'de> for Loose {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(LooseVisitor)
    }
}

struct LooseVisitor;

impl<'de> Visitor<'de> for LooseVisitor {
    type Value = Loose;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any MessagePack value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<Loose, E> {
        Ok(Loose::Other)
    }

    fn visit_i64<E>(self, n: i64) -> Result<Loose, E> {
        Ok(u64::try_from(n).map_or(Loose::Other, Loose::Int))
    }

    fn visit_u64<E>(self, n: u64) -> Result<Loose, E> {
        Ok(Loose::Int(n))
    }

    fn visit_f64<E>(self, _: f64) -> Result<Loose, E> {
        Ok(Loose::Other)
    }

    fn visit_str<E>(self, s: &str) -> Result<Loose, E> {
        Ok(Loose::Text(s.to_string()))
    }

    fn visit_bytes<E>(self, _: &[u8]) -> Result<Loose, E> {
        Ok(Loose::Other)
    }

    fn visit_none<E>(self) -> Result<Loose, E> {
        Ok(Loose::Other)
    }

    fn visit_unit<E>(self) -> Result<Loose, E> {
        Ok(Loose::Other)
    }

    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<Loose, D::Error> {
        d.deserialize_any(LooseVisitor)
    }

    fn visit_newtype_struct<D: de::Deserializer<'de>>(self, d: D) -> Result<Loose, D::Error> {
        de::Deserialize::deserialize(d).map(|IgnoredAny| Loose::Other)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Loose, A::Error> {
        IgnoredAny.visit_seq(seq).map(|_| Loose::Other)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Loose, A::Error> {
        IgnoredAny.visit_map(map).map(|_| Loose::Other)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_head_reads_v_id_and_cmd_whatever_their_types() {
        let bytes = rmp_serde::to_vec_named(&serde_json::json!({
            "v": 1, "id": "seven", "cmd": [1, 2], "other": {"a": [1, 2, 3]}
        }))
        .unwrap();
        let head = read_head("test", &bytes).unwrap();
        assert_eq!(head.v, Some(Loose::Int(1)));
        assert_eq!(head.id, Some(Loose::Text("seven".into())));
        assert_eq!(head.cmd, Some(Loose::Other));
        assert!(head.keys.iter().eq(["cmd", "id", "other", "v"]));
    }

    #[test]
    fn the_head_refuses_what_is_not_one_map() {
        for bytes in [
            &[0x93, 1, 2, 3][..],             // an array
            &[0x01][..],                      // an integer
            &[0x81, 0xa1, b'v', 1, 0xc0][..], // a map, then nil
            &[0x81, 0x01, 0x01][..],          // an integer key
            &[][..],
        ] {
            assert!(
                matches!(
                    read_head("test", bytes),
                    Err(DecodeError::Undecodable { .. })
                ),
                "{bytes:02x?}"
            );
        }
    }
}
