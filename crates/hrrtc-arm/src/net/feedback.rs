//! Feedback on its way in: the thread that drains the daemon's feedback to
//! the newest that answers a state this arm sent, puts its guidance into
//! the servo loop, and takes the guidance away when feedback stops.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use hrrtc_link::socket::{self, Guarded};
use hrrtc_link::DropLog;
use hrrtc_proto::{Feedback, Mode};

use super::publisher::SentStates;
use super::{Counters, TICK};
use crate::proxy::Wrench;
use crate::servo::GuidanceCell;
use crate::wire;

/// The newest feedback as the arm's owner sees it.
#[derive(Default)]
pub(super) struct FeedbackView {
    pub(super) mode: Option<Mode>,
    pub(super) at: Option<Instant>,
    pub(super) guidance: Wrench,
    /// Round trips (µs), capped so a long run cannot grow without bound.
    pub(super) round_trips: Vec<f64>,
}

const MAX_ROUND_TRIPS: usize = 1 << 20;
/// The most feedback messages read in one drain before the newest is used.
const MAX_DRAIN: usize = 1024;

pub(super) struct FeedbackReader {
    pub(super) socket: Guarded,
    pub(super) sent: Arc<SentStates>,
    pub(super) guidance: Arc<GuidanceCell>,
    pub(super) counters: Arc<Counters>,
    pub(super) view: Arc<Mutex<FeedbackView>>,
    pub(super) stop: Arc<AtomicBool>,
    pub(super) timeout: Duration,
    /// The clock of the states' `t`, for the round trip.
    pub(super) origin: Instant,
}

impl FeedbackReader {
    /// Starts the feedback thread.
    pub(super) fn spawn(self) -> std::io::Result<JoinHandle<()>> {
        std::thread::Builder::new()
            .name("hrrtc-arm-feedback".into())
            .spawn(move || self.run())
    }

    fn run(self) {
        let mut log = DropLog::new("feedback");
        let mut guiding = false;
        let mut last: Option<Instant> = None;
        while !self.stop.load(Ordering::Relaxed) {
            let readable = socket::readable(&self.socket, TICK);
            let newest = if readable { self.drain(&mut log) } else { None };
            let now = Instant::now();
            let mut view = self.view.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(fb) = newest {
                let g = wire::guidance(&fb);
                self.guidance.set(g);
                guiding = g != Wrench::default();
                last = Some(now);
                view.mode = Some(fb.mode);
                view.at = Some(now);
                view.guidance = g;
                let rtt = self.origin.elapsed().as_secs_f64() - fb.device_t;
                if rtt.is_finite() && rtt >= 0.0 && view.round_trips.len() < MAX_ROUND_TRIPS {
                    view.round_trips.push(rtt * 1e6);
                }
            } else if guiding && last.is_none_or(|t| now.duration_since(t) >= self.timeout) {
                // The daemon went quiet: never leave a stale pull in the hand.
                tracing::info!("no feedback for {:?}: guidance off", self.timeout);
                self.guidance.set(Wrench::default());
                view.guidance = Wrench::default();
                guiding = false;
            }
        }
    }

    /// Reads every waiting message; the newest valid feedback.
    fn drain(&self, log: &mut DropLog) -> Option<Feedback> {
        let mut newest = None;
        for _ in 0..MAX_DRAIN {
            let received = match socket::recv(&self.socket, 2) {
                Ok(Some(r)) => r,
                Ok(None) => break,
                Err(e) => {
                    log.refused(&format_args!("receive failed: {e}"));
                    break;
                }
            };
            match received.stream::<Feedback>() {
                Ok(fb) if !self.sent.answered_by(&fb) => {
                    self.counters
                        .feedback_foreign
                        .fetch_add(1, Ordering::Relaxed);
                    log.refused(&format_args!(
                        "feedback for device state {} that this arm did not send",
                        fb.device_seq
                    ));
                }
                Ok(fb) => {
                    self.counters.feedback.fetch_add(1, Ordering::Relaxed);
                    newest = Some(fb);
                }
                Err(e) => {
                    self.counters
                        .feedback_refused
                        .fetch_add(1, Ordering::Relaxed);
                    log.refused(&e);
                }
            }
        }
        newest
    }
}
