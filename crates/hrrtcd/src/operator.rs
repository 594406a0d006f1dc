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

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Sender, TrySendError};
use hrrtc_core::contact::ShooterKind;
use hrrtc_core::contact::{self, mode_for};
use hrrtc_core::contact::{DeviceReading, OperatorState};
use hrrtc_link::convert::{config_from_pose, unit3, vec3, vector, wide};
use hrrtc_proto::{ContactPlane, Ellipse, Feedback, Link, Message, Mode, PlannerState};

use crate::config::GuidanceParams;
use crate::device::Arrival;
use crate::guidance::guidance;
use crate::latest::{lock, Latest};
use crate::publisher::Outgoing;
use crate::shared::{SceneCtx, Shared};

const TICK: Duration = Duration::from_millis(10);

pub struct OperatorThread {
    pub shared: Arc<Shared>,
    pub input: Arc<Latest<Arrival>>,
    pub planner: Arc<Latest<Option<OperatorState>>>,
    pub out: Sender<Outgoing>,
    pub guidance: GuidanceParams,
    pub stale_after: Duration,
}

impl OperatorThread {
    pub fn run(self) {
        let shared = &self.shared;
        let mut seen = 0;
        let mut previous: Option<OperatorState> = None;
        let mut last_arrival: Option<Instant> = None;
        let mut generation = u64::MAX;
        let mut scene: Option<Arc<SceneCtx>> = None;
        let mut feedback_seq = 0u64;
        while !shared.stopping() {
            let Some(arrival) = self.input.wait(&mut seen, TICK) else {
                let stale = last_arrival.is_some_and(|t| t.elapsed() >= self.stale_after);
                if stale && shared.link() == Link::Up {
                    tracing::info!("device link stale: planning on without the operator");
                    shared.set_link(Link::Stale);
                    previous = None;
                    self.planner.publish(None);
                }
                continue;
            };
            if shared.link() != Link::Up {
                tracing::info!("device link up");
                shared.set_link(Link::Up);
            }
            last_arrival = Some(arrival.at);
            let g = shared.scene_generation.load(Ordering::Acquire);
            if g != generation {
                generation = g;
                scene = shared.scene();
                previous = None;
            }
            let state = &arrival.state;
            let reading = DeviceReading {
                pose: config_from_pose(&state.pose),
                force: vector(&state.force),
            };
            let params = lock(&shared.params).clone();
            if let Some(ctx) = &scene {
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
            let mut fb = self.feedback(previous.as_ref(), &reading, &params);
            fb.seq = feedback_seq;
            fb.device_seq = state.seq;
            fb.device_t = state.t;
            fb.pose = Some(state.pose);
            fb.handle = Some(state.handle);
            feedback_seq += 1;
            match self.out.try_send(Outgoing::Feedback(Box::new(fb))) {
                Ok(()) => shared.feedback_sent.fetch_add(1, Ordering::Relaxed),
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                    shared.feedback_dropped.fetch_add(1, Ordering::Relaxed)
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
        params: &crate::config::PlannerParams,
    ) -> Feedback {
        let shared = &self.shared;
        let kind = params.shooter_kind();
        let mode = match shared.state() {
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
        let ellipse = in_contact
            .and_then(|o| o.ellipse)
            .filter(|_| kind == ShooterKind::Hrrtc)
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
        let (force, torque) = match (mode, shared.solution()) {
            (Mode::Guiding, Some(sol)) => guidance(&sol.waypoints, &reading.pose, &self.guidance),
            _ => ([0.0; 3], [0.0; 3]),
        };
        let mut fb = Feedback {
            seq: 0,
            t: shared.now(),
            device_seq: 0,
            device_t: 0.0,
            force,
            torque,
            mode,
            plane,
            ellipse,
            pose: None,
            handle: None,
        };
        // An ellipse rounded out of the protocol's tolerances in f32 is left
        // out rather than the whole feedback lost.
        if fb.ellipse.is_some() && fb.validate().is_err() {
            fb.ellipse = None;
        }
        fb
    }
}
