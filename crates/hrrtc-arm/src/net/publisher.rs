//! Device states on their way out: the servo loop's sink that numbers each
//! state and queues it without waiting, the publisher thread that encodes
//! and sends it, and the record of what was sent that feedback is matched
//! against.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use hrrtc_core::na::Vector3;
use hrrtc_core::Real;
use hrrtc_link::socket::{send_frames, Guarded};
use hrrtc_link::DropLog;
use hrrtc_proto::{encode_stream, Feedback};

use super::{Counters, TICK};
use crate::servo::StateSink;
use crate::state::DeviceState;
use crate::wire;

/// One sampled arm state on its way to the publisher.
pub(super) struct Sample {
    state: DeviceState,
    pub(super) seq: u64,
    t: f64,
}

/// The servo loop's [`StateSink`]: numbers each state and offers it to the
/// publisher's queue without ever waiting.
pub struct NetSink {
    tx: SyncSender<Sample>,
    seq: u64,
    origin: Instant,
    counters: Arc<Counters>,
}

impl NetSink {
    /// A sink numbering from 0, its times counted from `origin`.
    pub(super) fn new(tx: SyncSender<Sample>, origin: Instant, counters: Arc<Counters>) -> Self {
        NetSink {
            tx,
            seq: 0,
            origin,
            counters,
        }
    }
}

impl StateSink for NetSink {
    fn publish(&mut self, state: &DeviceState) {
        let sample = Sample {
            state: *state,
            seq: self.seq,
            t: self.origin.elapsed().as_secs_f64(),
        };
        // The number is used even when the state is dropped here, so the
        // daemon sees the loss as a sequence gap.
        self.seq += 1;
        let counter = match self.tx.try_send(sample) {
            Ok(()) => &self.counters.queued,
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                &self.counters.dropped_queue
            }
        };
        counter.fetch_add(1, Ordering::Relaxed);
    }
}

/// The (seq, t) of the states this arm sent lately, for matching feedback
/// to them: a daemon that also hears another device answers that device's
/// states too, and its guidance is for a pose this hand is not at.
#[derive(Default)]
pub(super) struct SentStates(Mutex<VecDeque<(u64, u64)>>);

/// States remembered: four seconds at 1 kHz, longer than any feedback stays
/// fresh (`LINK_STALE_AFTER_S`).
const SENT_REMEMBERED: usize = 4096;

impl SentStates {
    fn push(&self, seq: u64, t: f64) {
        let mut q = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if q.len() == SENT_REMEMBERED {
            q.pop_front();
        }
        q.push_back((seq, t.to_bits()));
    }

    /// Whether `fb` answers one of the remembered states (its seq and its
    /// echoed time, bit for bit).
    pub(super) fn answered_by(&self, fb: &Feedback) -> bool {
        let q = self.0.lock().unwrap_or_else(|e| e.into_inner());
        q.iter()
            .rev()
            .any(|&(seq, t)| seq == fb.device_seq && t == fb.device_t.to_bits())
    }
}

/// The publisher thread: converts, validates, encodes and sends each queued
/// state without blocking, until the sink is gone or `stop` is set.
pub(super) fn run_publisher(
    socket: Guarded,
    rx: Receiver<Sample>,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
    sent: Arc<SentStates>,
) {
    let mut log = DropLog::new("device");
    let mut previous: Option<Vector3<Real>> = None;
    loop {
        let sample = match rx.recv_timeout(TICK) {
            Ok(s) => s,
            Err(RecvTimeoutError::Timeout) if stop.load(Ordering::Relaxed) => return,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => return,
        };
        let state = wire::device_state(&sample.state, sample.seq, sample.t, previous.as_ref());
        previous = Some(sample.state.proxy.translation.vector);
        let frames = match encode_stream(&state) {
            Ok(f) => f,
            Err(e) => {
                counters.invalid.fetch_add(1, Ordering::Relaxed);
                log.refused(&e);
                continue;
            }
        };
        // Remembered before it goes out: over loopback the daemon's answer
        // can reach the feedback thread before `send` returns here, and was
        // then refused as an answer to a state this arm did not send (a
        // dozen warnings a second in every demo). A state that then fails
        // to go out is never answered, so remembering it costs nothing.
        sent.push(state.seq, state.t);
        match send_frames(&socket, &frames) {
            Ok(()) => counters.sent.fetch_add(1, Ordering::Relaxed),
            Err(e) => {
                log.refused(&format_args!("send failed: {e}"));
                counters.dropped_send.fetch_add(1, Ordering::Relaxed)
            }
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::Config;

    #[test]
    fn a_full_queue_drops_and_counts_without_waiting_and_the_number_is_used() {
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        let counters = Arc::new(Counters::default());
        let mut sink = NetSink::new(tx, Instant::now(), counters.clone());
        let state = crate::arm::blank_state(Config::identity(), Config::identity());
        for _ in 0..3 {
            sink.publish(&state);
        }
        assert_eq!(counters.queued.load(Ordering::Relaxed), 1);
        assert_eq!(counters.dropped_queue.load(Ordering::Relaxed), 2);
        let first = rx.try_recv().unwrap();
        assert_eq!(first.seq, 0);
        // The next state sent carries seq 3: the daemon counts 2 missing.
        sink.publish(&state);
        assert_eq!(rx.try_recv().unwrap().seq, 3);
    }
}
