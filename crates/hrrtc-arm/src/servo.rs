//! The real-time servo loop: the arm's step on its own OS thread, paced to
//! a fixed period by sleeping until shortly before each deadline and then
//! spinning to it (a 1 ms async timer alone misses its period by hundreds of
//! microseconds), with the lateness of every tick measured.
//!
//! Hooks for a networking layer: a [`GuidanceCell`] that another thread
//! fills with the guidance wrench to add to what the hand feels, and a
//! [`StateSink`] that receives the device state every `publish_every` ticks
//! on the servo thread (it must not block: hand the state to a channel).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::arm::VirtualArm;
use crate::operator::Operator;
use crate::proxy::Wrench;
use crate::state::DeviceState;
use hrrtc_core::stats::Summary;

/// Receives device states from the servo thread.
pub trait StateSink: Send {
    fn publish(&mut self, state: &DeviceState);
}

/// Sends every published state down an unbounded channel (never blocks);
/// the offline recorder drains it.
pub struct ChannelSink(pub std::sync::mpsc::Sender<DeviceState>);

impl StateSink for ChannelSink {
    fn publish(&mut self, state: &DeviceState) {
        // A receiver that went away just means nobody listens any more.
        let _ = self.0.send(*state);
    }
}

/// Drops every state (loops run for their timing only).
pub struct Discard;

impl StateSink for Discard {
    fn publish(&mut self, _: &DeviceState) {}
}

/// The latest guidance wrench, written by any thread, read by the servo
/// loop without ever waiting (a busy lock keeps last tick's value).
#[derive(Default)]
pub struct GuidanceCell(Mutex<Wrench>);

impl GuidanceCell {
    pub fn set(&self, w: Wrench) {
        if let Ok(mut g) = self.0.lock() {
            *g = w;
        }
    }

    fn try_get(&self) -> Option<Wrench> {
        self.0.try_lock().ok().map(|g| *g)
    }
}

#[derive(Clone, Debug)]
pub struct ServoConfig {
    /// Sleep until this long before a deadline, then spin.
    pub spin: Duration,
    /// Publish one state every this many ticks (1 = every tick).
    pub publish_every: u32,
    /// Stop after this many ticks (None: until stopped or the operator is done).
    pub ticks: Option<u64>,
    /// Stop when the operator says it has finished.
    pub stop_when_finished: bool,
}

impl Default for ServoConfig {
    fn default() -> Self {
        ServoConfig {
            spin: Duration::from_micros(300),
            publish_every: 1,
            ticks: None,
            stop_when_finished: false,
        }
    }
}

impl ServoConfig {
    /// `publish_every` for a publish rate (Hz) at a servo period (s).
    pub fn every_for_rate(rate_hz: f64, period: f64) -> u32 {
        ((1.0 / (rate_hz.max(1e-3) * period)).round() as u32).max(1)
    }
}

/// What a finished loop reports, with the arm and operator handed back.
pub struct ServoReport {
    pub arm: VirtualArm,
    pub operator: Box<dyn Operator>,
    pub ticks: u64,
    /// How late each tick started after its deadline (µs).
    pub lateness: Summary,
    /// Time spent in the arm's step (µs).
    pub tick_cost: Summary,
    /// Ticks that started more than one period late (deadlines skipped).
    pub overruns: u64,
    pub wall_time: Duration,
}

pub struct ServoLoop {
    stop: Arc<AtomicBool>,
    guidance: Arc<GuidanceCell>,
    thread: JoinHandle<ServoReport>,
}

impl ServoLoop {
    /// Starts the loop on a new thread named `hrrtc-servo`.
    pub fn spawn(
        mut arm: VirtualArm,
        mut operator: Box<dyn Operator>,
        mut sink: Box<dyn StateSink>,
        config: ServoConfig,
    ) -> std::io::Result<ServoLoop> {
        let stop = Arc::new(AtomicBool::new(false));
        let guidance = Arc::new(GuidanceCell::default());
        let (stop2, guidance2) = (stop.clone(), guidance.clone());
        let thread = std::thread::Builder::new()
            .name("hrrtc-servo".into())
            .spawn(move || {
                let period = Duration::from_secs_f64(arm.params().period);
                let capacity = config.ticks.unwrap_or(60_000).min(10_000_000) as usize;
                let mut lateness = Vec::with_capacity(capacity);
                let mut cost = Vec::with_capacity(capacity);
                let mut overruns = 0;
                let start = Instant::now();
                let mut deadline = start + period;
                let mut ticks = 0u64;
                let mut since_publish = 0u32;
                sink.publish(arm.state());
                while !stop2.load(Ordering::Relaxed) && config.ticks.is_none_or(|n| ticks < n) {
                    wait_until(deadline, config.spin);
                    let began = Instant::now();
                    lateness.push(began.duration_since(deadline).as_secs_f64() * 1e6);
                    if let Some(g) = guidance2.try_get() {
                        arm.set_guidance(g);
                    }
                    let state = arm.step(operator.as_mut());
                    ticks += 1;
                    since_publish += 1;
                    if since_publish >= config.publish_every {
                        since_publish = 0;
                        sink.publish(&state);
                    }
                    cost.push(began.elapsed().as_secs_f64() * 1e6);
                    if config.stop_when_finished && operator.finished() {
                        break;
                    }
                    deadline += period;
                    // Far behind (a stall): skip the lost deadlines rather than
                    // running a burst of ticks, and count it.
                    let now = Instant::now();
                    if now > deadline + period {
                        let behind = (now - deadline).as_nanos() / period.as_nanos().max(1);
                        deadline += period * behind as u32;
                        overruns += 1;
                    }
                }
                ServoReport {
                    arm,
                    operator,
                    ticks,
                    lateness: Summary::of(&lateness),
                    tick_cost: Summary::of(&cost),
                    overruns,
                    wall_time: start.elapsed(),
                }
            })?;
        Ok(ServoLoop {
            stop,
            guidance,
            thread,
        })
    }

    /// Where to write the external guidance wrench.
    pub fn guidance(&self) -> Arc<GuidanceCell> {
        self.guidance.clone()
    }

    pub fn is_finished(&self) -> bool {
        self.thread.is_finished()
    }

    /// Asks the loop to stop and waits for its report.
    pub fn stop(self) -> ServoReport {
        self.stop.store(true, Ordering::Relaxed);
        self.join()
    }

    /// Waits for the loop to end by itself (tick count or operator done).
    pub fn join(self) -> ServoReport {
        match self.thread.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}

/// Sleep until `spin` before `deadline`, then spin to it.
fn wait_until(deadline: Instant, spin: Duration) {
    let now = Instant::now();
    if deadline > now + spin {
        std::thread::sleep(deadline - now - spin);
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
}
