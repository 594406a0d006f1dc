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
}

impl Holder {
    pub fn new(id: u64, peer: IpAddr) -> Holder {
        Holder {
            id,
            peer,
            heard: Mutex::new(Instant::now()),
            evicted: Notify::new(),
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

/// Every client holding a place.
#[derive(Default)]
pub struct Places(Mutex<Vec<Arc<Holder>>>);

impl Places {
    pub fn join(&self, holder: Arc<Holder>) {
        lock(&self.0).push(holder);
    }

    pub fn leave(&self, id: u64) {
        lock(&self.0).retain(|h| h.id != id);
    }

    /// Whether `peer` already holds [`PER_ADDRESS`] places.
    pub fn address_full(&self, peer: IpAddr) -> bool {
        lock(&self.0).iter().filter(|h| h.peer == peer).count() >= PER_ADDRESS
    }

    /// Closes the client silent longest, if one has been silent at least
    /// [`EVICTABLE_AFTER`] and is not `driver`; whether one was.
    pub fn evict_for_newcomer(&self, driver: Option<u64>, now: Instant) -> bool {
        let holders = lock(&self.0);
        let silent = holders
            .iter()
            .filter(|h| Some(h.id) != driver)
            .filter(|h| now.saturating_duration_since(h.last_heard()) >= EVICTABLE_AFTER)
            .min_by_key(|h| h.last_heard());
        match silent {
            Some(h) => {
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
            places.join(h.clone());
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
            assert!(!places.address_full(one));
            places.join(Arc::new(Holder::new(id, one)));
        }
        assert!(places.address_full(one));
        assert!(!places.address_full(two));
        places.leave(0);
        assert!(!places.address_full(one));
    }
}
