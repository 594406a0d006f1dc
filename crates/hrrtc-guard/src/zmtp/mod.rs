//! ZMTP 3 as the guard reads it: the greeting and frame layout, the
//! [`Rules`] one direction of a connection must keep, the [`Breach`] of a
//! rule, and the [`Reader`] that follows a connection byte by byte and says
//! when the peer breaks a rule, without holding any of its data.
//!
//! It knows only the framing (ZMTP 3.0, RFC 23, and 3.1, RFC 37): the
//! 64-byte greeting, then frames of a flags byte (MORE, LONG, COMMAND), a 1-
//! or 8-byte size and a body. That is enough to bound what libzmq would
//! queue for an unfinished message (which its high-water mark and maximum
//! message size do not), and to count subscriptions, which libzmq keeps in
//! a trie for as long as the connection lives.

mod reader;

pub use reader::Reader;

use std::fmt;

/// The greeting's size: signature, version, mechanism, as-server, filler.
pub const GREETING: usize = 64;
pub const FLAG_MORE: u8 = 0x01;
pub const FLAG_LONG: u8 = 0x02;
pub const FLAG_COMMAND: u8 = 0x04;
/// The longest command name a reader keeps (`SUBSCRIBE`, 9 bytes, is the
/// longest ZMTP defines).
pub(crate) const NAME_MAX: usize = 16;

/// A ZMTP 3 greeting for `mechanism`, claiming minor version `minor`.
pub fn greeting(mechanism: &[u8], as_server: bool, minor: u8) -> [u8; 64] {
    let mut g = [0u8; 64];
    g[0] = 0xff;
    g[9] = 0x7f;
    g[10] = 3;
    g[11] = minor;
    g[12..12 + mechanism.len()].copy_from_slice(mechanism);
    g[32] = u8::from(as_server);
    g
}

/// A frame's bytes: header and body.
pub fn frame(flags: u8, body: &[u8]) -> Vec<u8> {
    let mut f = Vec::with_capacity(9 + body.len());
    if body.len() > 255 {
        f.push(flags | FLAG_LONG);
        f.extend_from_slice(&(body.len() as u64).to_be_bytes());
    } else {
        f.push(flags);
        f.push(body.len() as u8);
    }
    f.extend_from_slice(body);
    f
}

/// What the peer may send in one direction of one connection.
#[derive(Clone, Copy, Debug)]
pub struct Rules {
    /// The security mechanism the greeting must name (`NULL`).
    pub mechanism: &'static [u8],
    /// The largest frame, and the largest whole message (bytes).
    pub max_message: usize,
    /// The most frames in one message.
    pub max_parts: usize,
    /// The largest command (READY with its metadata, PING, ...).
    pub max_command: usize,
    /// Whether the peer's messages are subscriptions (the local socket is a
    /// PUB, the peer a SUB): then each is small and they are counted.
    pub subscriber: bool,
    /// The largest subscription (topic and its leading byte).
    pub max_subscription: usize,
    /// The most subscribe or cancel requests over the connection's life.
    pub max_subscriptions: u32,
}

/// A limit the peer broke; the connection is closed for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Breach {
    /// Not a ZMTP 3 greeting, or another mechanism than the one expected.
    Greeting,
    /// A frame with unknown flag bits, or a command marked MORE.
    Flags,
    /// A frame, or a message, larger than `max_message`.
    MessageBytes,
    /// More than `max_parts` frames in one message.
    MessageParts,
    /// A command larger than `max_command`, or a first command that is not
    /// the mechanism's handshake.
    Command,
    /// Too many subscriptions, or one too large.
    Subscriptions,
    /// A CURVE peer without an allowed key, or whose boxes do not open.
    Authentication,
}

impl Breach {
    pub fn as_str(self) -> &'static str {
        match self {
            Breach::Greeting => "greeting",
            Breach::Flags => "flags",
            Breach::MessageBytes => "message_bytes",
            Breach::MessageParts => "message_parts",
            Breach::Command => "command",
            Breach::Subscriptions => "subscriptions",
            Breach::Authentication => "authentication",
        }
    }
}

impl fmt::Display for Breach {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
