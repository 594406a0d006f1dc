//! MESSAGE, once the handshake is done: each frame boxed between the two
//! transient keys, its MORE and COMMAND flags inside the box, numbered on
//! from the handshake's short nonces. Each direction has its own nonce
//! prefix, so a box reflected back to its sender does not open.

use crypto_box::SalsaBox;

use super::command::{command, strip};
use super::keys::{open, seal};
use super::{CurveError, KeyPair, Nonces, KEY, MAC};

/// Flags inside a MESSAGE's box (RFC 26 with ZMTP 3.1, as libzmq sets them).
pub const MORE: u8 = 0x01;
pub const COMMAND: u8 = 0x02;

/// One direction of an established connection: MESSAGE commands boxed
/// between the transient keys, numbered on from the handshake's nonces.
pub struct Sealer {
    shared: SalsaBox,
    prefix: &'static [u8; 16],
    sent: u64,
}

/// The other direction: opens the peer's MESSAGE commands, and refuses a
/// nonce that does not increase.
pub struct Opener {
    shared: SalsaBox,
    prefix: &'static [u8; 16],
    received: u64,
}

/// The two directions for the side holding `mine`, talking to `theirs`.
pub fn channel(
    mine: &KeyPair,
    theirs: &[u8; KEY],
    server: bool,
    nonces: Nonces,
) -> (Sealer, Opener) {
    let (send, receive) = if server {
        (b"CurveZMQMESSAGES", b"CurveZMQMESSAGEC")
    } else {
        (b"CurveZMQMESSAGEC", b"CurveZMQMESSAGES")
    };
    (
        Sealer {
            shared: mine.with(theirs),
            prefix: send,
            sent: nonces.sent,
        },
        Opener {
            shared: mine.with(theirs),
            prefix: receive,
            received: nonces.received,
        },
    )
}

impl Sealer {
    /// A MESSAGE command carrying one frame.
    pub fn message(&mut self, flags: u8, data: &[u8]) -> Vec<u8> {
        self.sent += 1;
        let n = self.sent.to_be_bytes();
        let mut plain = Vec::with_capacity(1 + data.len());
        plain.push(flags);
        plain.extend_from_slice(data);
        let boxed = seal(&self.shared, self.prefix, &n, &plain);
        command(b"MESSAGE", &[&n, &boxed])
    }
}

impl Opener {
    /// The frame a MESSAGE command carries: its flags and data. The nonce
    /// counts only once the box has opened, so a forged MESSAGE cannot
    /// move it on.
    pub fn read_message(&mut self, body: &[u8]) -> Result<(u8, Vec<u8>), CurveError> {
        let b = strip(body, b"MESSAGE").ok_or(CurveError::Malformed)?;
        if b.len() < 8 + MAC + 1 {
            return Err(CurveError::Malformed);
        }
        let mut plain = open(&self.shared, self.prefix, &b[..8], &b[8..])?;
        let n = u64::from_be_bytes(b[..8].try_into().map_err(|_| CurveError::Malformed)?);
        if n <= self.received {
            return Err(CurveError::Nonce);
        }
        self.received = n;
        if plain.is_empty() || plain[0] & !(MORE | COMMAND) != 0 {
            return Err(CurveError::Malformed);
        }
        let flags = plain.remove(0);
        Ok((flags, plain))
    }
}
