//! What each guarded socket has let in and refused: live atomic counters,
//! and plain copies of them to report and add up.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::zmtp::Breach;

/// What the guard of one socket has let in and refused.
#[derive(Debug, Default)]
pub struct Counters {
    pub accepted: AtomicU64,
    /// Connections turned away at the socket's or the address's cap.
    pub refused: AtomicU64,
    /// Connections still in their handshake, closed to make room.
    pub evicted: AtomicU64,
    pub handshake_timeouts: AtomicU64,
    pub greeting: AtomicU64,
    pub flags: AtomicU64,
    pub message_bytes: AtomicU64,
    pub message_parts: AtomicU64,
    pub command: AtomicU64,
    pub subscriptions: AtomicU64,
    pub authentication: AtomicU64,
}

impl Counters {
    pub(crate) fn breach(&self, b: Breach) -> &AtomicU64 {
        match b {
            Breach::Greeting => &self.greeting,
            Breach::Flags => &self.flags,
            Breach::MessageBytes => &self.message_bytes,
            Breach::MessageParts => &self.message_parts,
            Breach::Command => &self.command,
            Breach::Subscriptions => &self.subscriptions,
            Breach::Authentication => &self.authentication,
        }
    }

    /// The counts now.
    pub fn snapshot(&self) -> Counts {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        Counts {
            accepted: get(&self.accepted),
            refused: get(&self.refused),
            evicted: get(&self.evicted),
            handshake_timeouts: get(&self.handshake_timeouts),
            greeting: get(&self.greeting),
            flags: get(&self.flags),
            message_bytes: get(&self.message_bytes),
            message_parts: get(&self.message_parts),
            command: get(&self.command),
            subscriptions: get(&self.subscriptions),
            authentication: get(&self.authentication),
        }
    }
}

/// A copy of a [`Counters`] at one moment, or the sum of several; the
/// fields mean what the same fields of [`Counters`] mean.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub accepted: u64,
    pub refused: u64,
    pub evicted: u64,
    pub handshake_timeouts: u64,
    pub greeting: u64,
    pub flags: u64,
    pub message_bytes: u64,
    pub message_parts: u64,
    pub command: u64,
    pub subscriptions: u64,
    pub authentication: u64,
}

impl std::ops::Add for Counts {
    type Output = Counts;

    fn add(self, b: Counts) -> Counts {
        Counts {
            accepted: self.accepted + b.accepted,
            refused: self.refused + b.refused,
            evicted: self.evicted + b.evicted,
            handshake_timeouts: self.handshake_timeouts + b.handshake_timeouts,
            greeting: self.greeting + b.greeting,
            flags: self.flags + b.flags,
            message_bytes: self.message_bytes + b.message_bytes,
            message_parts: self.message_parts + b.message_parts,
            command: self.command + b.command,
            subscriptions: self.subscriptions + b.subscriptions,
            authentication: self.authentication + b.authentication,
        }
    }
}

/// The sum of several sockets' counts.
pub fn total<'a>(counters: impl IntoIterator<Item = &'a Counters>) -> Counts {
    counters
        .into_iter()
        .map(Counters::snapshot)
        .fold(Counts::default(), |a, b| a + b)
}
