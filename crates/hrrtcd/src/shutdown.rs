//! The daemon's stop signal, a broadcast: [`Trigger::fire`] (a `shutdown`
//! request, a signal, the handle) or the last trigger dropped reaches every
//! [`Shutdown`] at once, as mini-redis stops its tasks.
//!
//! Nothing is ever sent on the channel: dropping its only sender
//! disconnects it, which every receiver sees at once, whether it is blocked
//! in a `select!` or asks between two socket polls. The tokio gateway holds
//! the same signal as a `watch`, which a task awaits.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TryRecvError};
use tokio::sync::watch;

/// The message that never comes: the channel only ever disconnects.
pub enum Never {}

/// Fires the stop signal, from any thread, once (again is harmless).
#[derive(Clone)]
pub struct Trigger(Arc<Sources>);

struct Sources {
    /// Taken and dropped by the first `fire`.
    sender: Mutex<Option<Sender<Never>>>,
    watch: watch::Sender<bool>,
}

/// A thread's or task's end of the stop signal.
#[derive(Clone)]
pub struct Shutdown {
    receiver: Receiver<Never>,
    watch: watch::Receiver<bool>,
}

/// A signal not fired yet, and a receiver to hand out copies of.
pub fn signal() -> (Trigger, Shutdown) {
    // The array flavour (capacity 1) answers `try_recv` without a lock:
    // the planner asks once an iteration.
    let (sender, receiver) = crossbeam_channel::bounded(1);
    let (watch, watched) = watch::channel(false);
    let trigger = Trigger(Arc::new(Sources {
        sender: Mutex::new(Some(sender)),
        watch,
    }));
    let shutdown = Shutdown {
        receiver,
        watch: watched,
    };
    (trigger, shutdown)
}

impl Trigger {
    pub fn fire(&self) {
        drop(crate::latest::lock(&self.0.sender).take());
        self.0.watch.send_replace(true);
    }
}

impl Shutdown {
    /// Whether the signal has been fired.
    pub fn fired(&self) -> bool {
        matches!(self.receiver.try_recv(), Err(TryRecvError::Disconnected))
    }

    /// Blocks until the signal is fired or `timeout` passes; whether it was.
    pub fn wait(&self, timeout: Duration) -> bool {
        matches!(
            self.receiver.recv_timeout(timeout),
            Err(RecvTimeoutError::Disconnected)
        )
    }

    /// The channel itself, for a `select!` beside another channel: it
    /// becomes ready (disconnected) when the signal is fired.
    pub fn channel(&self) -> &Receiver<Never> {
        &self.receiver
    }

    /// Resolves when the signal is fired (or every trigger is gone).
    pub async fn recv(&mut self) {
        // An error is a dropped sender: a stop all the same.
        let _ = self.watch.wait_for(|&fired| fired).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_fire_reaches_every_receiver_at_once() {
        let (trigger, shutdown) = signal();
        let waiters: Vec<_> = (0..3)
            .map(|_| {
                let s = shutdown.clone();
                std::thread::spawn(move || s.wait(Duration::from_secs(30)))
            })
            .collect();
        assert!(!shutdown.fired());
        let started = std::time::Instant::now();
        trigger.clone().fire();
        for w in waiters {
            assert!(w.join().unwrap());
        }
        assert!(started.elapsed() < Duration::from_secs(5));
        assert!(shutdown.fired());
        trigger.fire();
    }

    #[test]
    fn dropping_every_trigger_is_a_stop() {
        let (trigger, mut shutdown) = signal();
        drop(trigger);
        assert!(shutdown.fired());
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        rt.block_on(shutdown.recv());
    }
}
