//! Admission to one guarded socket: who holds which connection slot, the
//! caps per socket and per peer address, evicting a handshake that has
//! had its chance, and counting and logging how each connection ended.

use std::collections::{HashMap, HashSet, VecDeque};
use std::net::IpAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::task::AbortHandle;

use crate::droplog::DropLog;
use crate::relay::Ending;
use crate::{Counters, Limits};

/// How long a connection may take to complete its handshake before a
/// newcomer may take its slot: a real peer's takes milliseconds (a few
/// round trips), a half-open one never ends.
const EVICT_AFTER: Duration = Duration::from_millis(500);

/// Who holds which connection slot of one guarded socket.
#[derive(Default)]
pub(crate) struct Slots {
    open: usize,
    per_peer: HashMap<IpAddr, usize>,
    /// Connections in their handshake, oldest first.
    handshaking: VecDeque<(u64, Option<IpAddr>, AbortHandle, Instant)>,
    /// Evicted connections whose slot was given back when they were
    /// evicted, and whose task has not yet been dropped.
    evicted: HashSet<u64>,
    next: u64,
}

impl Slots {
    fn release(&mut self, peer: Option<IpAddr>) {
        self.open -= 1;
        if let Some(peer) = peer {
            if let Some(n) = self.per_peer.get_mut(&peer) {
                *n -= 1;
                if *n == 0 {
                    self.per_peer.remove(&peer);
                }
            }
        }
    }
}

/// A slot held by one connection; dropping it (the connection ended or was
/// aborted) gives the slot back.
pub(crate) struct Slot {
    slots: Arc<Mutex<Slots>>,
    id: u64,
    peer: Option<IpAddr>,
}

impl Slot {
    pub(crate) fn handshaken(&self) {
        let mut s = lock(&self.slots);
        s.handshaking.retain(|(id, _, _, _)| *id != self.id);
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut s = lock(&self.slots);
        if s.evicted.remove(&self.id) {
            return;
        }
        s.handshaking.retain(|(id, _, _, _)| *id != self.id);
        s.release(self.peer);
    }
}

fn lock(m: &Mutex<Slots>) -> std::sync::MutexGuard<'_, Slots> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The state one guarded socket's accept loop shares with its relays.
pub(crate) struct Gate {
    pub(crate) limits: Limits,
    pub(crate) counters: Arc<Counters>,
    pub(crate) slots: Arc<Mutex<Slots>>,
    /// The socket's endpoint, for the log.
    pub(crate) what: String,
    pub(crate) log: Mutex<DropLog>,
}

impl Gate {
    /// Takes a slot for a connection from `peer`, evicting the oldest
    /// connection still in its handshake when the socket is full; `None`
    /// when the connection must be turned away.
    pub(crate) fn admit(&self, peer: Option<IpAddr>) -> Option<(Slot, u64)> {
        let mut s = lock(&self.slots);
        if let Some(p) = peer {
            if s.per_peer.get(&p).copied().unwrap_or(0) >= self.limits.max_per_peer {
                self.counters.refused.fetch_add(1, Ordering::Relaxed);
                self.log(&format_args!(
                    "{p} already has {} connections",
                    self.limits.max_per_peer
                ));
                return None;
            }
        }
        if s.open >= self.limits.max_connections {
            // Only a handshake that has had its chance is cut short: else a
            // stream of connections would evict a real peer mid-handshake
            // (the device socket holds one).
            let ripe = s
                .handshaking
                .front()
                .is_some_and(|(_, _, _, since)| since.elapsed() >= EVICT_AFTER);
            match ripe.then(|| s.handshaking.pop_front()).flatten() {
                // The slot is given back now, so this newcomer fits; the
                // evicted task's own `Slot` then leaves it alone.
                Some((id, old_peer, task, _)) => {
                    task.abort();
                    s.release(old_peer);
                    s.evicted.insert(id);
                    self.counters.evicted.fetch_add(1, Ordering::Relaxed);
                }
                None => {
                    self.counters.refused.fetch_add(1, Ordering::Relaxed);
                    self.log(&format_args!(
                        "a connection{} refused: the socket has its {} connections",
                        peer.map(|p| format!(" from {p}")).unwrap_or_default(),
                        self.limits.max_connections
                    ));
                    return None;
                }
            }
        }
        s.open += 1;
        if let Some(p) = peer {
            *s.per_peer.entry(p).or_default() += 1;
        }
        let id = s.next;
        s.next += 1;
        self.counters.accepted.fetch_add(1, Ordering::Relaxed);
        Some((
            Slot {
                slots: self.slots.clone(),
                id,
                peer,
            },
            id,
        ))
    }

    pub(crate) fn register(&self, id: u64, peer: Option<IpAddr>, task: AbortHandle) {
        lock(&self.slots)
            .handshaking
            .push_back((id, peer, task, Instant::now()));
    }

    pub(crate) fn ended(&self, ending: Ending) {
        match ending {
            Ending::Closed => {}
            Ending::HandshakeTimeout => {
                self.counters
                    .handshake_timeouts
                    .fetch_add(1, Ordering::Relaxed);
                self.log(&"a peer did not finish the handshake in time: connection closed");
            }
            Ending::Breach(b) => {
                self.counters.breach(b).fetch_add(1, Ordering::Relaxed);
                self.log(&format_args!(
                    "a peer broke the {b} limit: connection closed"
                ));
            }
        }
    }

    /// At most one line a second per socket (a flood must not flood the log).
    fn log(&self, reason: &dyn std::fmt::Display) {
        self.log
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .refused(&format_args!("{}: {reason}", self.what));
    }
}
