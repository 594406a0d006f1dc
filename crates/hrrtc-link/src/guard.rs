//! The guard in front of every TCP socket, which bounds what one peer can
//! make libzmq hold: the `hrrtc-guard` crate, re-exported so that
//! `hrrtc_link::guard::...` names what it always named.
//!
//! What ties the guard to this crate's neighbours lives here rather than in
//! the guard, which depends on no hrrtc crate: its counts as the protocol's
//! status carries them, and Z85 for keys (the text form is the key files'
//! business; the guard takes raw 32-byte keys).

pub use crate::z85;
pub use hrrtc_guard::*;

/// The sum of several sockets' counts, as the protocol's status carries
/// them.
pub fn total<'a>(counters: impl IntoIterator<Item = &'a Counters>) -> hrrtc_proto::Connections {
    connections(hrrtc_guard::total(counters))
}

/// The guard's counts as the protocol's status carries them.
pub fn connections(c: Counts) -> hrrtc_proto::Connections {
    hrrtc_proto::Connections {
        accepted: c.accepted,
        refused: c.refused,
        evicted: c.evicted,
        handshake_timeouts: c.handshake_timeouts,
        greeting: c.greeting,
        flags: c.flags,
        message_bytes: c.message_bytes,
        message_parts: c.message_parts,
        command: c.command,
        subscriptions: c.subscriptions,
        authentication: c.authentication,
    }
}
