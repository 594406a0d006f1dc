//! Who holds the gateway's [`MAX_CLIENTS`](super::MAX_CLIENTS) WebSocket
//! places, and who gives one up: a client is *silent* while it sends no
//! message. One silent for [`IDLE_TIMEOUT`] is closed; when every place is
//! taken, a newcomer closes the client silent longest, if silent for at
//! least [`EVICTABLE_AFTER`] and not the one that drives the device; and
//! one address holds at most [`PER_ADDRESS`] places. So connections that
//! open a WebSocket and say nothing cannot keep a page out, one host cannot
//! take every place, and the page that drives keeps its place. The page says something
//! every [`HEARTBEAT`](super::HEARTBEAT) (PROTOCOL.md section 15).

use std::net::IpAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::Notify;

use crate::latest::lock;

/// A client silent this long is closed.
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(60);
/// When the places are full, a client silent this long may be closed for a
/// newcomer.
pub const EVICTABLE_AFTER: Duration = Duration::from_secs(5);
/// The most places one address holds: half of them (four viewer tabs).
pub const PER_ADDRESS: usize = super::MAX_CLIENTS / 2;

/// One client as the places see it.
pub struct Holder {
    pub id: u64,
    pub peer: IpAddr,
    heard: Mutex<Instant>,
    /// Fired to close the client for a newcomer.
    pub evicted: Notify,
    /// Chosen to go: no second newcomer picks it.
    going: AtomicBool,
}

impl Holder {
    pub fn new(id: u64, peer: IpAddr) -> Holder {
        Holder {
            id,
            peer,
            heard: Mutex::new(Instant::now()),
            evicted: Notify::new(),
            going: AtomicBool::new(false),
        }
    }

    /// The client sent a message.
    pub fn heard(&self) {
        *lock(&self.heard) = Instant::now();
    }

    pub fn last_heard(&self) -> Instant {
        *lock(&self.heard)
    }
}

/// Every client holding a place, or in its handshake for one.
#[derive(Default)]
pub struct Places(Mutex<Vec<Arc<Holder>>>);

impl Places {
    /// Counts `holder` against its address, unless that address already
    /// holds [`PER_ADDRESS`] places: checked and counted under one lock, so
    /// upgrades that arrive together cannot pass the cap.
    pub fn join(&self, holder: Arc<Holder>) -> bool {
        let mut holders = lock(&self.0);
        if holders.iter().filter(|h| h.peer == holder.peer).count() >= PER_ADDRESS {
            return false;
        }
        holders.push(holder);
        true
    }

    pub fn leave(&self, id: u64) {
        lock(&self.0).retain(|h| h.id != id);
    }

    /// Closes the client silent longest, if one has been silent at least
    /// [`EVICTABLE_AFTER`] and is not `driver`; whether one was.
    pub fn evict_for_newcomer(&self, driver: Option<u64>, now: Instant) -> bool {
        let holders = lock(&self.0);
        let silent = holders
            .iter()
            .filter(|h| Some(h.id) != driver && !h.going.load(Ordering::Relaxed))
            .filter(|h| now.saturating_duration_since(h.last_heard()) >= EVICTABLE_AFTER)
            .min_by_key(|h| h.last_heard());
        match silent {
            Some(h) => {
                h.going.store(true, Ordering::Relaxed);
                tracing::info!(
                    client = h.id,
                    "web client silent longest: closed for a newcomer"
                );
                // A permit, so the close is not lost if the session is not
                // waiting on it yet.
                h.evicted.notify_one();
                true
            }
            None => false,
        }
    }
}

/// A client's count against the places, from before its handshake until
/// its session ends, however either ends.
pub struct Reservation {
    places: Arc<super::Hub>,
    pub holder: Arc<Holder>,
}

impl Reservation {
    /// Counts client `id` from `peer`, if its address has room.
    pub fn take(hub: &Arc<super::Hub>, id: u64, peer: IpAddr) -> Option<Reservation> {
        let holder = Arc::new(Holder::new(id, peer));
        hub.holders.join(holder.clone()).then(|| Reservation {
            places: hub.clone(),
            holder,
        })
    }
}

impl Drop for Reservation {
    fn drop(&mut self) {
        self.places.holders.leave(self.holder.id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_client_silent_longest_goes_never_the_driver_nor_a_recent_one() {
        let places = Places::default();
        let here = IpAddr::from([127, 0, 0, 1]);
        let (a, b, c) = (
            Arc::new(Holder::new(1, here)),
            Arc::new(Holder::new(2, here)),
            Arc::new(Holder::new(3, here)),
        );
        for h in [&a, &b, &c] {
            assert!(places.join(h.clone()));
        }
        let now = Instant::now();
        // Nobody silent long enough.
        assert!(!places.evict_for_newcomer(None, now));
        let later = now + EVICTABLE_AFTER + Duration::from_secs(1);
        b.heard();
        // 1 and 3 were silent longer than 2; 1 drives, so 3 goes.
        *lock(&c.heard) = now - Duration::from_millis(1);
        *lock(&a.heard) = now - Duration::from_millis(2);
        assert!(places.evict_for_newcomer(Some(1), later));
        let fired = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .unwrap()
            .block_on(async {
                tokio::time::timeout(Duration::from_millis(100), c.evicted.notified())
                    .await
                    .is_ok()
            });
        assert!(fired, "3 was not told to go");
        // A second newcomer does not pick 3 again: it picks 2, silent next
        // longest, and then nobody is left to pick.
        assert!(places.evict_for_newcomer(Some(1), later));
        assert!(b.going.load(Ordering::Relaxed));
        assert!(!places.evict_for_newcomer(Some(1), later));
        places.leave(3);
        places.leave(2);
        // Only the driver is left: nobody goes.
        assert!(!places.evict_for_newcomer(Some(1), later));
    }

    #[test]
    fn one_address_holds_at_most_half_the_places() {
        let places = Places::default();
        let (one, two) = (IpAddr::from([127, 0, 0, 2]), IpAddr::from([127, 0, 0, 3]));
        for id in 0..PER_ADDRESS as u64 {
            assert!(places.join(Arc::new(Holder::new(id, one))));
        }
        assert!(!places.join(Arc::new(Holder::new(99, one))));
        assert!(places.join(Arc::new(Holder::new(100, two))));
        places.leave(0);
        assert!(places.join(Arc::new(Holder::new(101, one))));
    }
}
