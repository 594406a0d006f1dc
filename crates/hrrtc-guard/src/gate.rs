//! Admission to one guarded socket: a pool of handshakes, from which a
//! connection takes a connection slot only once its handshake is complete,
//! the caps per socket and per peer address, and counting and logging how
//! each connection ended.

use std::collections::{HashMap, HashSet, VecDeque};
use std::net::IpAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use tokio::task::AbortHandle;

use crate::droplog::DropLog;
use crate::relay::Ending;
use crate::{Counters, Limits};

/// Connections one socket lets do their handshake at once: a handshake
/// holds no connection slot (the device socket has one), so a peer that
/// opens connections and never finishes their handshake (a keyless peer
/// under CURVE) cannot keep a real one out. When the pool is full a
/// newcomer evicts one ([`Gate::admit`]); to evict a real peer's, which
/// takes a millisecond or two and gets further than a stalled one, a flood
/// from its address would have to open this many connections in that time.
pub(crate) const HANDSHAKES: usize = 256;

/// Who holds which connection slot of one guarded socket.
#[derive(Default)]
pub(crate) struct Slots {
    /// Connections past their handshake, in all and per address.
    open: usize,
    per_peer: HashMap<IpAddr, usize>,
    /// Connections in their handshake, oldest first.
    handshaking: VecDeque<Handshaking>,
    /// Evicted connections whose task has not yet been dropped.
    evicted: HashSet<u64>,
    next: u64,
}

/// A connection in its handshake.
struct Handshaking {
    id: u64,
    peer: Option<IpAddr>,
    task: AbortHandle,
    /// How far its handshake got (each step the peer's bytes passed): a
    /// flood that stalls after half a greeting is evicted before a real
    /// peer that has sent its greeting and its HELLO.
    stage: u8,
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

/// One connection's place: in the handshake pool until its handshake is
/// complete, then a connection slot. Dropping it (the connection ended or
/// was aborted) gives back what it held.
pub(crate) struct Slot {
    gate: Arc<Gate>,
    id: u64,
    peer: Option<IpAddr>,
    established: AtomicBool,
}

impl Slot {
    /// The peer's handshake got one step further.
    pub(crate) fn advanced(&self) {
        let mut s = lock(&self.gate.slots);
        if let Some(h) = s.handshaking.iter_mut().find(|h| h.id == self.id) {
            h.stage = h.stage.saturating_add(1);
        }
    }

    /// What a relay reports of the handshake: a step ([`Self::advanced`]),
    /// or its end ([`Self::handshaken`], whose answer it returns).
    pub(crate) fn report(&self, event: crate::relay::Handshake) -> bool {
        match event {
            crate::relay::Handshake::Advanced => {
                self.advanced();
                true
            }
            crate::relay::Handshake::Complete => self.handshaken(),
        }
    }

    /// The handshake is complete: takes a connection slot, or says the
    /// connection must close because the socket has all its connections
    /// (the first device owns the link) or its peer address has its share.
    pub(crate) fn handshaken(&self) -> bool {
        let g = &self.gate;
        let mut s = lock(&g.slots);
        s.handshaking.retain(|h| h.id != self.id);
        let from_peer = |p: &IpAddr| s.per_peer.get(p).copied().unwrap_or(0);
        if s.open >= g.limits.max_connections
            || self
                .peer
                .is_some_and(|p| from_peer(&p) >= g.limits.max_per_peer)
        {
            return false;
        }
        s.open += 1;
        if let Some(p) = self.peer {
            *s.per_peer.entry(p).or_default() += 1;
        }
        self.established.store(true, Ordering::Relaxed);
        true
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut s = lock(&self.gate.slots);
        if s.evicted.remove(&self.id) {
            return;
        }
        if self.established.load(Ordering::Relaxed) {
            s.release(self.peer);
        } else {
            s.handshaking.retain(|h| h.id != self.id);
        }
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
    /// A place in the handshake pool for a connection from `peer`. When the
    /// pool is full, a handshake of the address that holds the most is
    /// evicted, the one that got least far and, of those, the oldest: a
    /// flood from one address evicts its own, and a real peer elsewhere,
    /// or one further in its handshake, keeps its place.
    pub(crate) fn admit(self: &Arc<Self>, peer: Option<IpAddr>) -> (Slot, u64) {
        let mut s = lock(&self.slots);
        if s.handshaking.len() >= HANDSHAKES {
            let mut held: HashMap<Option<IpAddr>, usize> = HashMap::new();
            for h in &s.handshaking {
                *held.entry(h.peer).or_default() += 1;
            }
            let heaviest = held.into_iter().max_by_key(|&(_, n)| n).map(|(p, _)| p);
            let victim = s
                .handshaking
                .iter()
                .enumerate()
                .filter(|(_, h)| Some(h.peer) == heaviest)
                .min_by_key(|(i, h)| (h.stage, *i))
                .map(|(i, _)| i);
            if let Some(h) = victim.and_then(|i| s.handshaking.remove(i)) {
                h.task.abort();
                s.evicted.insert(h.id);
                self.counters.evicted.fetch_add(1, Ordering::Relaxed);
            }
        }
        let id = s.next;
        s.next += 1;
        self.counters.accepted.fetch_add(1, Ordering::Relaxed);
        (
            Slot {
                gate: self.clone(),
                id,
                peer,
                established: AtomicBool::new(false),
            },
            id,
        )
    }

    /// The connection's task, to abort should it be evicted in its
    /// handshake; not kept once the task is done (or the handshake was).
    pub(crate) fn register(&self, id: u64, peer: Option<IpAddr>, task: AbortHandle) {
        if !task.is_finished() {
            lock(&self.slots).handshaking.push_back(Handshaking {
                id,
                peer,
                task,
                stage: 0,
            });
        }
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
            Ending::Full => {
                self.counters.refused.fetch_add(1, Ordering::Relaxed);
                self.log(&format_args!(
                    "a connection refused after its handshake: the socket has its {} \
                     connections, or its address its {}",
                    self.limits.max_connections, self.limits.max_per_peer
                ));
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
