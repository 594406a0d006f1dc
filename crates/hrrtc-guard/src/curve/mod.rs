//! CurveZMQ (RFC 26), ZMTP's CURVE mechanism: the handshake commands and
//! the encrypted MESSAGE command, as pure functions on command bodies (the
//! bytes after a ZMTP command frame's header). The guard runs them on the
//! network side of each connection; libzmq behind it speaks NULL.
//!
//! Keys: each side has a long-term key pair (C for the client, S for the
//! server) and makes a transient one per connection (C', S'). The client
//! must know S beforehand; the server learns C in INITIATE, vouched for by
//! a box from C, and checks it against its allow-list. Boxes are NaCl's
//! crypto_box (X25519, XSalsa20-Poly1305), MAC first, as libsodium writes
//! them.
//!
//! - `keys`: [`KeyPair`], and the boxes between two keys.
//! - `command`: a command's name and parts, and ERROR.
//! - `handshake`: HELLO, WELCOME, INITIATE and READY, and the short nonces.
//! - `message`: MESSAGE, each direction of an established connection.

mod command;
mod handshake;
#[cfg(test)]
mod kat;
mod keys;
mod message;

pub use command::{error, error_reason};
pub use handshake::{
    cookie, hello, initiate, read_hello, read_initiate, read_ready, read_welcome, ready, welcome,
    Nonces,
};
pub(crate) use handshake::{initiate_with_vouch, vouch, welcome_with_nonce};
pub use keys::KeyPair;
pub use message::{channel, Opener, Sealer, COMMAND, MORE};

/// The size of a key, public or secret.
pub const KEY: usize = 32;
/// The size of a box's MAC (Poly1305), which comes first in the box.
const MAC: usize = 16;
/// The size of the cookie the server hands out in WELCOME and must get
/// back in INITIATE (RFC 26: a 16-byte nonce and an 80-byte box). The guard
/// keeps each connection's state, so its cookie is 96 random bytes it
/// compares, rather than a box it opens.
pub const COOKIE: usize = 96;

/// Why a handshake or message was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CurveError {
    /// Not the command expected, or not its size.
    #[error("not the CURVE command expected, or not its size")]
    Malformed,
    /// A box that does not open: the wrong key, or tampered with.
    #[error("a box that does not open (the wrong key, or tampered with)")]
    Box,
    /// A short nonce that did not increase (a replay).
    #[error("a nonce that did not increase (a replay)")]
    Nonce,
    /// INITIATE with another cookie than the one handed out.
    #[error("INITIATE with another cookie than WELCOME's")]
    Cookie,
    /// A vouch that does not bind the client's keys to this server.
    #[error("a vouch that does not bind the client's keys to this server")]
    Vouch,
    /// A peer's key of low order, whose shared secret is all zero.
    #[error("a key of low order (its shared secret is all zero), as libsodium refuses")]
    WeakKey,
}
