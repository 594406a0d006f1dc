//! The publisher: owns the PUB socket. It sends what the other threads hand
//! it (feedback, roadmap deltas, the path's frames) and the status at its
//! own rate.
//! Every send is non-blocking: libzmq drops messages for a subscriber whose
//! queue is full, so a slow subscriber costs that subscriber messages and
//! never stalls the daemon.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{select, Receiver};
use hrrtc_link::convert::pose_from_config;
use hrrtc_link::socket::send_frames;
use hrrtc_proto::{encode_stream, RoadmapDelta, StreamMessage};

use crate::outgoing::Outgoing;
use crate::shutdown::Shutdown;
use crate::status::StatusView;

/// The longest wait for a message before the status is looked at again.
const MAX_WAIT: Duration = Duration::from_millis(50);

/// Messages the PUB socket could not take (an error other than a full queue,
/// which libzmq handles by dropping per subscriber).
#[derive(Default)]
pub struct PublishCounters {
    pub sent: AtomicU64,
    pub failed: AtomicU64,
}

pub struct Publisher {
    pub socket: hrrtc_link::socket::Guarded,
    pub status: Arc<StatusView>,
    pub input: Receiver<Outgoing>,
    pub shutdown: Shutdown,
    pub status_every: Duration,
    pub counters: Arc<PublishCounters>,
}

impl Publisher {
    pub fn run(self) {
        let mut next_status = Instant::now();
        loop {
            let now = Instant::now();
            if now >= next_status {
                let status = self.status.status();
                self.send(&status);
                next_status = now + self.status_every;
            }
            if self.shutdown.fired() {
                break;
            }
            let wait = next_status.saturating_duration_since(Instant::now());
            select! {
                recv(self.input) -> m => match m {
                    Ok(m) => self.publish(m),
                    Err(_) => break,
                },
                // Disconnected when the daemon stops: the loop ends above.
                recv(self.shutdown.channel()) -> _ => {}
                default(wait.min(MAX_WAIT)) => {}
            }
        }
        // The final status, so that a watcher sees the end state.
        let status = self.status.status();
        self.send(&status);
    }

    fn publish(&self, m: Outgoing) {
        match m {
            Outgoing::Feedback(f) => self.send(f.as_ref()),
            Outgoing::Roadmap {
                seq,
                generation,
                first_node,
                first_edge,
                nodes,
                edges,
                sources,
            } => self.send(&RoadmapDelta {
                seq,
                generation,
                first_node,
                first_edge,
                nodes: nodes.iter().map(pose_from_config).collect(),
                edges,
                sources,
            }),
            Outgoing::Encoded(frames) => self.send_encoded(&frames),
        }
    }

    fn send<M: StreamMessage>(&self, m: &M) {
        match encode_stream(m) {
            Ok(frames) => self.send_encoded(&frames),
            Err(e) => {
                tracing::error!("not sent: {e}");
                self.counters.failed.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    fn send_encoded(&self, frames: &[Vec<u8>; 2]) {
        match send_frames(&self.socket, frames) {
            Ok(()) => self.counters.sent.fetch_add(1, Ordering::Relaxed),
            Err(e) => {
                tracing::debug!("publish failed: {e}");
                self.counters.failed.fetch_add(1, Ordering::Relaxed)
            }
        };
    }
}
