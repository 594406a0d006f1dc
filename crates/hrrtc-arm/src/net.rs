//! The arm on the wire: the virtual arm as a device of the planner daemon
//! `hrrtcd` (protocol: `proto/PROTOCOL.md`).
//!
//! As on a real haptic stack, the 1 kHz force loop stays local
//! ([`ServoLoop`]) and the network only samples it. Three threads:
//! - the servo thread hands every `publish_every`-th state to a bounded
//!   queue without waiting ([`NetSink`]); a full queue drops the state and
//!   counts it, so the network can never stall the force loop;
//! - the publisher thread owns the PUB socket (connected to the daemon's
//!   device endpoint): it numbers nothing (the sink did, so a dropped state
//!   is a visible `seq` gap at the daemon), converts, validates, encodes and
//!   sends without blocking;
//! - the feedback thread owns a SUB socket (connected to the daemon's
//!   publish endpoint, topic `feedback`): it drains to the newest valid
//!   feedback that answers a state this arm sent (its `device_seq` and
//!   `device_t`; feedback for another device's states is counted and
//!   dropped) and writes its guidance wrench into the servo loop's
//!   [`GuidanceCell`]. Feedback that stops coming for a while resets the
//!   guidance to zero: the hand then feels the arm's own forces only.
//!
//! Both sockets connect (the daemon binds), so libzmq reconnects them on its
//! own when the daemon restarts; the PUB socket is `IMMEDIATE`, so states
//! are not queued for a daemon that is not there and a new daemon gets fresh
//! states, not a backlog. ZMTP heartbeats drop a connection to a daemon that
//! vanished without closing it, which starts the reconnection.
//!
//! Nothing that arrives on a socket can panic these threads: every refused
//! frame is counted and logged at most once a second.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use hrrtc_core::na::Vector3;
use hrrtc_core::Real;
use hrrtc_link::socket::{self, send_frames, SocketOptions};
use hrrtc_link::{DropLog, LinkError};
use hrrtc_proto::{encode_stream, Feedback, Mode, Topic};

use crate::arm::VirtualArm;
use crate::operator::Operator;
use crate::proxy::Wrench;
use crate::servo::{GuidanceCell, ServoConfig, ServoLoop, ServoReport, StateSink};
use crate::state::DeviceState;
use crate::wire;
use hrrtc_core::stats::Summary;

/// Where the daemon is and how the arm talks to it.
#[derive(Clone, Debug)]
pub struct NetConfig {
    /// The daemon's device endpoint (its SUB socket): states go here.
    pub device: String,
    /// The daemon's publish endpoint (its PUB socket): feedback comes from here.
    pub feedback: String,
    /// Device states per second, at most the servo rate; rounded to a whole
    /// number of servo ticks per state.
    pub rate_hz: f64,
    /// States waiting between the servo thread and the publisher.
    pub queue: usize,
    /// No feedback for this long → no guidance is added.
    pub feedback_timeout: Duration,
    /// NULL, or CURVE with the arm's keys and the daemon's public key.
    pub security: hrrtc_link::guard::Security,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            device: hrrtc_proto::DEVICE_ENDPOINT.into(),
            feedback: hrrtc_proto::PUBLISH_ENDPOINT.into(),
            rate_hz: hrrtc_proto::DEVICE_RATE_HZ,
            // 64 states: a quarter of a second at 250 Hz. The publisher only
            // falls that far behind if it is starved of CPU, and then fresh
            // states matter more than complete ones.
            queue: 64,
            feedback_timeout: Duration::from_secs_f64(hrrtc_proto::LINK_STALE_AFTER_S),
            security: hrrtc_link::guard::Security::Null,
        }
    }
}

impl NetConfig {
    /// The daemon on `host` at the protocol's default ports.
    pub fn for_host(host: &str) -> NetConfig {
        let (device, feedback, _) = default_ports();
        NetConfig::for_ports(host, device, feedback)
    }

    /// The daemon's device and publish endpoints as it bound them (an
    /// embedded daemon on free ports).
    pub fn for_endpoints(device: &str, feedback: &str) -> NetConfig {
        NetConfig {
            device: device.into(),
            feedback: feedback.into(),
            ..NetConfig::default()
        }
    }

    /// The daemon on `host` with its device and publish sockets at these ports.
    pub fn for_ports(host: &str, device_port: u16, feedback_port: u16) -> NetConfig {
        NetConfig {
            device: tcp_endpoint(host, device_port),
            feedback: tcp_endpoint(host, feedback_port),
            ..NetConfig::default()
        }
    }
}

/// The ports of the protocol's default endpoints: device, publish, control.
pub fn default_ports() -> (u16, u16, u16) {
    let port = |e: &str| {
        e.rsplit(':')
            .next()
            .and_then(|p| p.parse().ok())
            .unwrap_or(0)
    };
    (
        port(hrrtc_proto::DEVICE_ENDPOINT),
        port(hrrtc_proto::PUBLISH_ENDPOINT),
        port(hrrtc_proto::CONTROL_ENDPOINT),
    )
}

/// `tcp://host:port`, with an IPv6 address put in brackets.
pub fn tcp_endpoint(host: &str, port: u16) -> String {
    if host.contains(':') && !host.starts_with('[') {
        format!("tcp://[{host}]:{port}")
    } else {
        format!("tcp://{host}:{port}")
    }
}

#[derive(Debug, thiserror::Error)]
pub enum NetError {
    #[error("device rate {rate} Hz: must lie in (0, {max}] Hz, the servo rate")]
    Rate { rate: f64, max: f64 },
    #[error(transparent)]
    Link(#[from] LinkError),
    #[error("cannot start a thread: {0}")]
    Thread(#[from] std::io::Error),
}

/// What the link has done so far.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NetStats {
    /// States the servo thread handed to the queue.
    pub queued: u64,
    /// States dropped because the queue was full (the publisher fell behind).
    pub dropped_queue: u64,
    /// States handed to libzmq. A PUB socket drops what it cannot deliver
    /// (no daemon, or its queue full) without telling: delivery is what the
    /// daemon counts (`device_states`, `dropped.seq_gaps`).
    pub sent: u64,
    /// States libzmq refused.
    pub dropped_send: u64,
    /// States that broke the protocol's rules and were not sent (a bug).
    pub invalid: u64,
    /// Valid feedback messages received, and frames refused.
    pub feedback: u64,
    pub feedback_refused: u64,
    /// Valid feedback that answered no state this arm sent (another device
    /// on the same daemon): never applied.
    pub feedback_foreign: u64,
    /// The planner's mode in the newest feedback.
    pub mode: Option<Mode>,
    /// Whether feedback arrived within the feedback timeout.
    pub feedback_fresh: bool,
    /// Guidance applied now (N, N·m), as the hand gets it before saturation.
    pub guidance_force: [f64; 3],
    pub guidance_torque: [f64; 3],
    /// The device rate actually used (Hz).
    pub rate_hz: f64,
    /// What the guards of the two sockets let through and cut off (a
    /// hostile daemon's endless messages or subscription floods).
    pub connections: hrrtc_proto::Connections,
}

/// A finished link: the servo loop's report, the counters, and the round
/// trip device state → feedback measured on the arm's clock (µs).
pub struct NetReport {
    pub servo: ServoReport,
    pub stats: NetStats,
    pub round_trip: Summary,
}

#[derive(Default)]
struct Counters {
    queued: AtomicU64,
    dropped_queue: AtomicU64,
    sent: AtomicU64,
    dropped_send: AtomicU64,
    invalid: AtomicU64,
    feedback: AtomicU64,
    feedback_refused: AtomicU64,
    feedback_foreign: AtomicU64,
}

/// The (seq, t) of the states this arm sent lately, for matching feedback
/// to them: a daemon that also hears another device answers that device's
/// states too, and its guidance is for a pose this hand is not at.
#[derive(Default)]
struct SentStates(Mutex<std::collections::VecDeque<(u64, u64)>>);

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
    fn answered_by(&self, fb: &Feedback) -> bool {
        let q = self.0.lock().unwrap_or_else(|e| e.into_inner());
        q.iter()
            .rev()
            .any(|&(seq, t)| seq == fb.device_seq && t == fb.device_t.to_bits())
    }
}

#[derive(Default)]
struct FeedbackView {
    mode: Option<Mode>,
    at: Option<Instant>,
    guidance: Wrench,
    /// Round trips (µs), capped so a long run cannot grow without bound.
    round_trips: Vec<f64>,
}

const MAX_ROUND_TRIPS: usize = 1 << 20;

/// One sampled arm state on its way to the publisher.
struct Sample {
    state: DeviceState,
    seq: u64,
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

/// A virtual arm running in real time as a device of a daemon.
pub struct NetArm {
    servo: Option<ServoLoop>,
    publisher: Option<JoinHandle<()>>,
    feedback: Option<JoinHandle<()>>,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    view: Arc<Mutex<FeedbackView>>,
    config: NetConfig,
    rate_hz: f64,
    guards: Vec<Arc<hrrtc_link::guard::Counters>>,
}

impl NetArm {
    /// Connects to the daemon (which need not be up yet: libzmq connects
    /// when it is) and starts the servo loop, the publisher and the
    /// feedback reader. `servo.publish_every` is set from `net.rate_hz`.
    pub fn spawn(
        arm: VirtualArm,
        operator: Box<dyn Operator>,
        mut servo: ServoConfig,
        net: NetConfig,
    ) -> Result<NetArm, NetError> {
        let period = arm.params().period;
        let max = 1.0 / period;
        if !(net.rate_hz.is_finite() && net.rate_hz > 0.0 && net.rate_hz <= max * (1.0 + 1e-9)) {
            return Err(NetError::Rate {
                rate: net.rate_hz,
                max,
            });
        }
        servo.publish_every = ServoConfig::every_for_rate(net.rate_hz, period);
        let rate_hz = 1.0 / (servo.publish_every as f64 * period);

        let ctx = zmq::Context::new();
        // Queue only on live connections: a restarted daemon gets fresh
        // states, not what piled up while it was away.
        let options = SocketOptions {
            security: net.security.clone(),
            ..SocketOptions::client()
        };
        let publish_options = SocketOptions {
            immediate: true,
            ..options.clone()
        };
        let publish = socket::connect(&ctx, zmq::PUB, &net.device, &publish_options)?;
        let feedback = socket::connect(&ctx, zmq::SUB, &net.feedback, &options)?;
        feedback
            .set_subscribe(Topic::Feedback.as_bytes())
            .map_err(hrrtc_link::socket_error(
                "cannot subscribe on",
                &net.feedback,
            ))?;

        let guards = [&publish, &feedback]
            .iter()
            .filter_map(|s| s.guard_counters().cloned())
            .collect();
        let stop = Arc::new(AtomicBool::new(false));
        let counters = Arc::new(Counters::default());
        let view = Arc::new(Mutex::new(FeedbackView::default()));
        let (tx, rx) = std::sync::mpsc::sync_channel(net.queue.max(1));

        let sent = Arc::new(SentStates::default());
        let publisher = {
            let (counters, stop, sent_states) = (counters.clone(), stop.clone(), sent.clone());
            std::thread::Builder::new()
                .name("hrrtc-arm-publish".into())
                .spawn(move || run_publisher(publish, rx, counters, stop, sent_states))?
        };
        let sink = NetSink {
            tx,
            seq: 0,
            origin: Instant::now(),
            counters: counters.clone(),
        };
        let origin = sink.origin;
        let servo_loop = match ServoLoop::spawn(arm, operator, Box::new(sink), servo) {
            Ok(s) => s,
            Err(e) => {
                stop.store(true, Ordering::Relaxed);
                let _ = publisher.join();
                return Err(e.into());
            }
        };
        let reader = FeedbackReader {
            socket: feedback,
            sent,
            guidance: servo_loop.guidance(),
            counters: counters.clone(),
            view: view.clone(),
            stop: stop.clone(),
            timeout: net.feedback_timeout,
            origin,
        };
        let feedback = match std::thread::Builder::new()
            .name("hrrtc-arm-feedback".into())
            .spawn(move || reader.run())
        {
            Ok(h) => h,
            Err(e) => {
                stop.store(true, Ordering::Relaxed);
                servo_loop.stop();
                let _ = publisher.join();
                return Err(e.into());
            }
        };
        tracing::info!(
            device = %net.device,
            feedback = %net.feedback,
            rate_hz,
            "arm publishing to the daemon"
        );
        Ok(NetArm {
            servo: Some(servo_loop),
            publisher: Some(publisher),
            feedback: Some(feedback),
            stop,
            counters,
            view,
            config: net,
            rate_hz,
            guards,
        })
    }

    pub fn config(&self) -> &NetConfig {
        &self.config
    }

    /// The counters and the newest feedback, now.
    pub fn stats(&self) -> NetStats {
        let c = &self.counters;
        let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
        let view = self.view.lock().unwrap_or_else(|e| e.into_inner());
        NetStats {
            queued: get(&c.queued),
            dropped_queue: get(&c.dropped_queue),
            sent: get(&c.sent),
            dropped_send: get(&c.dropped_send),
            invalid: get(&c.invalid),
            feedback: get(&c.feedback),
            feedback_refused: get(&c.feedback_refused),
            feedback_foreign: get(&c.feedback_foreign),
            mode: view.mode,
            feedback_fresh: view
                .at
                .is_some_and(|t| t.elapsed() < self.config.feedback_timeout),
            guidance_force: wire::vec3(&view.guidance.force),
            guidance_torque: wire::vec3(&view.guidance.torque),
            rate_hz: self.rate_hz,
            connections: hrrtc_link::guard::total(self.guards.iter().map(|c| &**c)),
        }
    }

    /// Whether the servo loop ended by itself (tick count or operator done).
    pub fn is_finished(&self) -> bool {
        self.servo.as_ref().is_none_or(|s| s.is_finished())
    }

    /// Stops the servo loop, then the network threads.
    pub fn stop(mut self) -> NetReport {
        let servo = self.servo.take().map(ServoLoop::stop);
        self.finish(servo)
    }

    /// Waits for the servo loop to end by itself, then stops the network.
    pub fn join(mut self) -> NetReport {
        let servo = self.servo.take().map(ServoLoop::join);
        self.finish(servo)
    }

    fn finish(&mut self, servo: Option<ServoReport>) -> NetReport {
        // The servo thread has dropped its sink: the publisher sends what is
        // queued and ends; the feedback reader ends on the flag.
        self.stop.store(true, Ordering::Relaxed);
        for t in [self.publisher.take(), self.feedback.take()]
            .into_iter()
            .flatten()
        {
            if t.join().is_err() {
                tracing::error!("an arm network thread panicked");
            }
        }
        let stats = self.stats();
        let round_trip = {
            let view = self.view.lock().unwrap_or_else(|e| e.into_inner());
            Summary::of(&view.round_trips)
        };
        NetReport {
            servo: servo.expect("the servo loop is taken only once, by stop or join"),
            stats,
            round_trip,
        }
    }
}

impl Drop for NetArm {
    fn drop(&mut self) {
        if let Some(s) = self.servo.take() {
            s.stop();
        }
        self.stop.store(true, Ordering::Relaxed);
        for t in [self.publisher.take(), self.feedback.take()]
            .into_iter()
            .flatten()
        {
            let _ = t.join();
        }
    }
}

/// How long a blocking wait lasts before a thread checks its stop flag.
const TICK: Duration = Duration::from_millis(20);
/// The most feedback messages read in one drain before the newest is used.
const MAX_DRAIN: usize = 1024;

fn run_publisher(
    socket: hrrtc_link::socket::Guarded,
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
        match send_frames(&socket, &frames) {
            Ok(()) => {
                sent.push(state.seq, state.t);
                counters.sent.fetch_add(1, Ordering::Relaxed)
            }
            Err(e) => {
                log.refused(&format_args!("send failed: {e}"));
                counters.dropped_send.fetch_add(1, Ordering::Relaxed)
            }
        };
    }
}

struct FeedbackReader {
    socket: hrrtc_link::socket::Guarded,
    sent: Arc<SentStates>,
    guidance: Arc<GuidanceCell>,
    counters: Arc<Counters>,
    view: Arc<Mutex<FeedbackView>>,
    stop: Arc<AtomicBool>,
    timeout: Duration,
    origin: Instant,
}

impl FeedbackReader {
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

/// Says `hello` on the daemon's control endpoint: checks that it speaks this
/// protocol version, and returns its name and loaded scene.
pub use hrrtc_link::control::{hello, hello_with, request};

#[cfg(test)]
mod tests {
    use super::*;
    use hrrtc_core::Config;

    #[test]
    fn a_full_queue_drops_and_counts_without_waiting_and_the_number_is_used() {
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        let counters = Arc::new(Counters::default());
        let mut sink = NetSink {
            tx,
            seq: 0,
            origin: Instant::now(),
            counters: counters.clone(),
        };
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

    #[test]
    fn endpoints_from_a_host_and_the_default_ports() {
        assert_eq!(default_ports(), (5560, 5561, 5562));
        let c = NetConfig::for_host("10.0.0.2");
        assert_eq!(c.device, "tcp://10.0.0.2:5560");
        assert_eq!(c.feedback, "tcp://10.0.0.2:5561");
        assert_eq!(tcp_endpoint("::1", 7), "tcp://[::1]:7");
        assert_eq!(tcp_endpoint("[::1]", 7), "tcp://[::1]:7");
    }
}
