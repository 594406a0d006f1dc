//! Rate-limited warnings for refused input: every refused frame is counted
//! where the caller counts it, but a peer spraying garbage must not flood
//! the log, so each socket logs at most one line a second, with how many it
//! left out.

use std::fmt::Display;
use std::time::{Duration, Instant};

const EVERY: Duration = Duration::from_secs(1);

pub struct DropLog {
    socket: &'static str,
    last: Option<Instant>,
    suppressed: u64,
}

impl DropLog {
    pub fn new(socket: &'static str) -> Self {
        DropLog {
            socket,
            last: None,
            suppressed: 0,
        }
    }

    /// Logs `reason` unless this socket logged less than a second ago.
    pub fn refused(&mut self, reason: &dyn Display) {
        let now = Instant::now();
        if self.last.is_some_and(|l| now.duration_since(l) < EVERY) {
            self.suppressed += 1;
            return;
        }
        tracing::warn!(
            socket = self.socket,
            suppressed_since_last = self.suppressed,
            "dropped: {reason}"
        );
        self.last = Some(now);
        self.suppressed = 0;
    }
}
