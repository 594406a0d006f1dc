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
//!
//! - [`config`]: where the daemon is ([`NetConfig`]);
//! - [`publisher`]: the states' way out ([`NetSink`], the publisher thread);
//! - [`feedback`]: the feedback's way in (the feedback thread).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use hrrtc_link::socket::{self, Guarded, SocketOptions};
use hrrtc_link::LinkError;
use hrrtc_proto::{Mode, Topic};

use crate::arm::VirtualArm;
use crate::operator::Operator;
use crate::servo::{ServoConfig, ServoLoop, ServoReport};
use crate::wire;
use hrrtc_core::stats::Summary;

pub mod config;
mod feedback;
pub mod publisher;

pub use config::{default_ports, tcp_endpoint, NetConfig};
use feedback::{FeedbackReader, FeedbackView};
pub use publisher::NetSink;
use publisher::{run_publisher, SentStates};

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

/// The link's counters, shared by the sink, the two threads and the owner.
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

/// How long a blocking wait lasts before a thread checks its stop flag.
const TICK: Duration = Duration::from_millis(20);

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
        servo.publish_every = publish_every(net.rate_hz, period)?;
        let rate_hz = 1.0 / (servo.publish_every as f64 * period);
        let (publish, feedback) = connect(&net)?;
        let guards = [&publish, &feedback]
            .iter()
            .map(|s| s.guard_counters().clone())
            .collect();
        let stop = Arc::new(AtomicBool::new(false));
        let counters = Arc::new(Counters::default());
        let view = Arc::new(Mutex::new(FeedbackView::default()));
        let (tx, rx) = std::sync::mpsc::sync_channel(net.queue.max(1));

        let sent = Arc::new(SentStates::default());
        let publisher = {
            let (counters, stop, sent) = (counters.clone(), stop.clone(), sent.clone());
            spawn_publisher(move || run_publisher(publish, rx, counters, stop, sent))?
        };
        let origin = Instant::now();
        let sink = NetSink::new(tx, origin, counters.clone());
        let mut link = NetArm {
            servo: None,
            publisher: Some(publisher),
            feedback: None,
            stop,
            counters,
            view,
            config: net,
            rate_hz,
            guards,
        };
        // From here on an error drops `link`, which stops and joins what
        // has started.
        let servo_loop = ServoLoop::spawn(arm, operator, Box::new(sink), servo)?;
        let reader = FeedbackReader {
            socket: feedback,
            sent,
            guidance: servo_loop.guidance(),
            counters: link.counters.clone(),
            view: link.view.clone(),
            stop: link.stop.clone(),
            timeout: link.config.feedback_timeout,
            origin,
        };
        link.servo = Some(servo_loop);
        link.feedback = Some(reader.spawn()?);
        tracing::info!(
            device = %link.config.device,
            feedback = %link.config.feedback,
            rate_hz,
            "arm publishing to the daemon"
        );
        Ok(link)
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

fn spawn_publisher(run: impl FnOnce() + Send + 'static) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name("hrrtc-arm-publish".into())
        .spawn(run)
}

/// Servo ticks per published state for `rate_hz` (at most the servo rate
/// 1 / `period`).
fn publish_every(rate_hz: f64, period: f64) -> Result<u32, NetError> {
    let max = 1.0 / period;
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= max * (1.0 + 1e-9)) {
        return Err(NetError::Rate { rate: rate_hz, max });
    }
    Ok(ServoConfig::every_for_rate(rate_hz, period))
}

/// The PUB socket to the daemon's device endpoint and the SUB socket on its
/// publish endpoint (subscribed to feedback), both connecting.
fn connect(net: &NetConfig) -> Result<(Guarded, Guarded), NetError> {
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
    Ok((publish, feedback))
}

/// Says `hello` on the daemon's control endpoint: checks that it speaks this
/// protocol version, and returns its name and loaded scene.
pub use hrrtc_link::control::{hello, hello_with, request};
