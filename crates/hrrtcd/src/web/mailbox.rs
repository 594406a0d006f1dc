//! What waits for one WebSocket client: the newest status, feedback and
//! path (each replaces the one before), and queues of roadmap deltas and
//! control replies that drop their oldest when full. A client that reads
//! slowly, or not at all, costs at most this much memory.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use tokio::sync::Notify;

use hrrtc_proto::{decode_request, encode, ErrorCode, Reply};

use super::envelope::wrap;
use super::Counters;

/// Roadmap deltas kept for one client (about 25 KiB each at most).
pub const ROADMAP_QUEUE: usize = 64;
/// Control replies kept for one client.
pub const REPLY_QUEUE: usize = 16;

#[derive(Default)]
struct Pending {
    status: Option<Vec<u8>>,
    feedback: Option<Vec<u8>>,
    path: Option<Vec<u8>>,
    roadmap: VecDeque<Vec<u8>>,
    replies: VecDeque<Vec<u8>>,
}

/// Which slot an outbound message goes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Status,
    Feedback,
    Path,
    Roadmap,
    Reply,
}

pub struct Mailbox {
    pub id: u64,
    pending: Mutex<Pending>,
    pub notify: Notify,
    counters: Arc<Counters>,
}

impl Mailbox {
    pub fn new(id: u64, counters: Arc<Counters>) -> Mailbox {
        Mailbox {
            id,
            pending: Mutex::default(),
            notify: Notify::new(),
            counters,
        }
    }

    /// Leaves `message` for the client; what it displaces is counted as
    /// dropped.
    pub fn put(&self, kind: Kind, message: Vec<u8>) {
        let displaced = {
            let mut p = crate::latest::lock(&self.pending);
            let (queue, cap) = match kind {
                Kind::Status => return self.replace(&mut p.status, message),
                Kind::Feedback => return self.replace(&mut p.feedback, message),
                Kind::Path => return self.replace(&mut p.path, message),
                Kind::Roadmap => (&mut p.roadmap, ROADMAP_QUEUE),
                Kind::Reply => (&mut p.replies, REPLY_QUEUE),
            };
            queue.push_back(message);
            queue.len() > cap && queue.pop_front().is_some()
        };
        if displaced {
            Counters::add(&self.counters.dropped_out);
        }
        self.notify.notify_one();
    }

    fn replace(&self, slot: &mut Option<Vec<u8>>, message: Vec<u8>) {
        if slot.replace(message).is_some() {
            Counters::add(&self.counters.dropped_out);
        }
        self.notify.notify_one();
    }

    /// Everything waiting, the small and newest first: replies, status,
    /// path and feedback, then the roadmap in order, so that a client
    /// behind on the roadmap still sees the status of now.
    pub fn take(&self) -> Vec<Vec<u8>> {
        let mut p = crate::latest::lock(&self.pending);
        let mut out: Vec<Vec<u8>> = p.replies.drain(..).collect();
        out.extend(p.status.take());
        out.extend(p.path.take());
        out.extend(p.feedback.take());
        out.extend(p.roadmap.drain(..));
        out
    }
}

impl Mailbox {
    /// An error reply to `request` (its id, when it has one), in this
    /// client's mailbox: every control request gets exactly one reply, from
    /// the daemon or from the gateway.
    pub fn refuse(&self, request: &[u8], code: ErrorCode, why: &str) {
        let id = decode_request(request).ok().map(|r| r.id);
        if let Ok(bytes) = encode(&Reply::error(id, code, why)) {
            self.put(Kind::Reply, wrap(b"reply", &bytes));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_client_that_never_reads_keeps_the_newest_and_a_bounded_queue() {
        let counters = Arc::new(Counters::default());
        let m = Mailbox::new(1, counters.clone());
        for i in 0..1000u32 {
            m.put(Kind::Status, i.to_le_bytes().to_vec());
            m.put(Kind::Roadmap, i.to_le_bytes().to_vec());
        }
        let out = m.take();
        assert_eq!(out.len(), ROADMAP_QUEUE + 1);
        // The newest status first, then the newest deltas in order.
        assert_eq!(out[0], 999u32.to_le_bytes());
        assert_eq!(out[1], (1000 - ROADMAP_QUEUE as u32).to_le_bytes());
        assert_eq!(out.last().unwrap(), &999u32.to_le_bytes());
        let dropped = counters.snapshot().dropped_out;
        assert_eq!(dropped, 999 + (1000 - ROADMAP_QUEUE as u64));
        assert!(m.take().is_empty());
    }
}
