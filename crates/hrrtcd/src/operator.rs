//! OperatorThread (paper, section IV.B): turns each device state the
//! DeviceThread hands on into the core's [`OperatorState`] (q_device, and
//! in contact the plane, normal, f_u and Δp) at device rate, keeping the
//! previous state as the contact episode needs, and offers it to the planner
//! through a latest-value slot. The operator state carries HapticSampling's
//! ellipse, computed once here: the planner samples it, and the feedback
//! shows that same ellipse. It answers every state with one feedback message
//! (mode, contact plane, ellipse, guidance force), the mode being the
//! planner's own decision ([`hrrtc_core::contact::mode_for`]), and declares
//! the link stale when states stop coming, which puts the planner in machine
//! mode.
//! mode. It alone writes the link's state and the feedback counters.

use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Sender, TrySendError};
use hrrtc_core::contact::ShooterKind;
use hrrtc_core::contact::{self, mode_for};
use hrrtc_core::contact::{DeviceReading, OperatorState};
use hrrtc_link::convert::{config_from_pose, unit3, vec3, vector, wide};
use hrrtc_proto::{ContactPlane, Ellipse, Feedback, Link, Message, Mode, PlannerState};
use tokio::sync::watch;

use crate::clock::Clock;
use crate::device::Arrival;
use crate::guidance::{guidance, GuidanceParams};
use crate::latest::Latest;
use crate::outgoing::Outgoing;
use crate::params::PlannerParams;
use crate::planner::{Cached, Progress, Solution};
use crate::scene::{SceneCtx, SceneSlot};
use crate::shutdown::Shutdown;

/// How long a wait for a device state lasts before the link's staleness
/// and the stop signal are looked at.
const TICK: Duration = Duration::from_millis(10);

/// The link's state and the feedback counters, for the status and the
/// summary.
#[derive(Default)]
pub struct LinkReport {
    link: AtomicU8,
    /// Feedback messages handed to the publisher, and those it had no room
    /// for (a publisher that fell behind).
    feedback_sent: AtomicU64,
    feedback_dropped: AtomicU64,
}

impl LinkReport {
    pub fn link(&self) -> Link {
        match self.link.load(Ordering::Acquire) {
            1 => Link::Up,
            2 => Link::Stale,
            _ => Link::Never,
        }
    }

    /// Feedback messages handed to the publisher, and those dropped.
    pub fn feedback(&self) -> (u64, u64) {
        (
            self.feedback_sent.load(Ordering::Relaxed),
            self.feedback_dropped.load(Ordering::Relaxed),
        )
    }

    fn set_link(&self, l: Link) {
        let v = match l {
            Link::Never => 0,
            Link::Up => 1,
            Link::Stale => 2,
        };
        self.link.store(v, Ordering::Release);
    }
}

pub struct OperatorThread {
    pub clock: Clock,
    pub report: Arc<LinkReport>,
    pub input: Arc<Latest<Arrival>>,
    pub planner: Arc<Latest<Option<OperatorState>>>,
    pub out: Sender<Outgoing>,
    /// What it reads of the planner's board.
    pub scene: SceneSlot,
    pub params: watch::Receiver<Arc<PlannerParams>>,
    pub progress: Arc<Progress>,
    pub solution: watch::Receiver<Option<Arc<Solution>>>,
    pub guidance: GuidanceParams,
    pub stale_after: Duration,
    pub shutdown: Shutdown,
}

impl OperatorThread {
    pub fn run(self) {
        let report = &self.report;
        let mut seen = 0;
        let mut previous: Option<OperatorState> = None;
        let mut last_arrival: Option<Instant> = None;
        let mut scenes: Cached<Option<Arc<SceneCtx>>> = Cached::new(self.scene.clone());
        let mut param_sets = Cached::new(self.params.clone());
        let mut feedback_seq = 0u64;
        while !self.shutdown.fired() {
            let Some(arrival) = self.input.wait(&mut seen, TICK) else {
                let stale = last_arrival.is_some_and(|t| t.elapsed() >= self.stale_after);
                if stale && report.link() == Link::Up {
                    tracing::info!("device link stale: planning on without the operator");
                    report.set_link(Link::Stale);
                    previous = None;
                    self.planner.publish(None);
                }
                continue;
            };
            if report.link() != Link::Up {
                tracing::info!("device link up");
                report.set_link(Link::Up);
            }
            last_arrival = Some(arrival.at);
            let (scene, new_scene) = scenes.get();
            if new_scene {
                previous = None;
            }
            let state = &arrival.state;
            let reading = DeviceReading {
                pose: config_from_pose(&state.pose),
                force: vector(&state.force),
            };
            let (params, _) = param_sets.get();
            if let Some(ctx) = scene {
                // The pose was validated on arrival, so the update cannot
                // refuse it; if it did, the previous state stands.
                let sampling = params.ellipse();
                if let Ok(op) =
                    OperatorState::update(previous.as_ref(), &reading, &ctx.detector, &sampling)
                {
                    previous = Some(op);
                    self.planner.publish(Some(op));
                }
            }
            let mut fb = self.feedback(previous.as_ref(), &reading, params);
            fb.seq = feedback_seq;
            fb.device_seq = state.seq;
            fb.device_t = state.t;
            fb.pose = Some(state.pose);
            fb.handle = Some(state.handle);
            fb.received_t = Some(self.clock.at(arrival.at));
            feedback_seq += 1;
            match self.out.try_send(Outgoing::Feedback(Box::new(fb))) {
                Ok(()) => report.feedback_sent.fetch_add(1, Ordering::Relaxed),
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                    report.feedback_dropped.fetch_add(1, Ordering::Relaxed)
                }
            };
        }
    }

    /// The feedback for the operator state just computed (without the
    /// sequence numbers).
    fn feedback(
        &self,
        op: Option<&OperatorState>,
        reading: &DeviceReading,
        params: &PlannerParams,
    ) -> Feedback {
        let kind = params.shooter_kind();
        let mode = match self.progress.state() {
            PlannerState::Idle => Mode::Idle,
            PlannerState::Paused => Mode::Paused,
            PlannerState::Solved => Mode::Guiding,
            PlannerState::Running => match mode_for(op, kind, params.alpha) {
                contact::Mode::Contact => Mode::Contact,
                contact::Mode::Operator => Mode::Operator,
                contact::Mode::Random => Mode::Random,
            },
        };
        let in_contact = op.filter(|_| mode == Mode::Contact);
        let plane = in_contact.and_then(|o| o.contact).map(|c| ContactPlane {
            point: vec3(&c.point.coords),
            normal: unit3(&c.normal),
            tangent: unit3(&c.tangent),
        });
        // The ellipse the planner draws in: the state's, times the adaptive
        // spread's scale.
        let scale = self.progress.spread_scale();
        let ellipse = in_contact
            .and_then(|o| o.ellipse)
            .filter(|_| kind == ShooterKind::Hrrtc)
            .map(|e| e.scaled(scale))
            .map(|e| Ellipse {
                center: vec3(&e.center.coords),
                normal: unit3(&e.normal),
                tangent: unit3(&e.tangent),
                major_axis: unit3(&e.major_axis),
                semi_major: wide(e.semi_major),
                semi_minor: wide(e.semi_minor),
                // atan2 in f32 can return π rounded up, past the range.
                theta: wide(e.theta).clamp(-std::f64::consts::PI, std::f64::consts::PI),
                phi: wide(e.phi),
                area: wide(e.area()),
            });
        let solution = self.solution.borrow().clone();
        let (force, torque) = match (mode, solution) {
            (Mode::Guiding, Some(sol)) => guidance(&sol.waypoints, &reading.pose, &self.guidance),
            _ => ([0.0; 3], [0.0; 3]),
        };
        let mut fb = Feedback {
            seq: 0,
            t: self.clock.now(),
            device_seq: 0,
            device_t: 0.0,
            force,
            torque,
            mode,
            plane,
            ellipse,
            pose: None,
            handle: None,
            received_t: None,
        };
        // An ellipse rounded out of the protocol's tolerances in f32 is left
        // out rather than the whole feedback lost.
        if fb.ellipse.is_some() && fb.validate().is_err() {
            fb.ellipse = None;
        }
        fb
    }
}
