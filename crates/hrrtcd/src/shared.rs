//! The state the daemon's threads share: the stop flag, the loaded scene,
//! the parameters, the planner's counters (a partial status), the device
//! counters and the solution. Each is written by one thread and read by the others, so
//! that a [`Status`] can be put together at any moment without asking the
//! planner (which never waits for the network).

use std::path::{Path as FsPath, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Condvar, Mutex, RwLock};
use std::time::Instant;

use hrrtc_core::contact::{ContactDetector, DEFAULT_CONTACT_THRESHOLD};
use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::scene::Scene;
use hrrtc_core::Config;
use hrrtc_proto::{Dropped, Link, Path, PlannerState, Status};

use crate::config::PlannerParams;
use crate::latest::lock;

/// A loaded scene with what the device side needs of it.
pub struct SceneCtx {
    pub scene: Arc<Scene>,
    pub detector: ContactDetector,
    /// The file the scene was read from, and the digest of its bytes, which
    /// a checkpoint records so that it is resumed on the same scene.
    pub path: PathBuf,
    pub digest: u64,
}

impl SceneCtx {
    pub fn new(scene: Scene, path: &FsPath) -> Self {
        let detector = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
        SceneCtx {
            scene: Arc::new(scene),
            detector,
            path: path.to_owned(),
            // Unreadable now (moved since it was read): no checkpoint can
            // match it, which is what a resume should see.
            digest: crate::checkpoint::scene_digest(path).unwrap_or(0),
        }
    }

    /// Whether a device position is so far outside the scene that it cannot
    /// be the part: more than the bounds' diagonal away from the bounds box.
    pub fn far_outside(&self, p: &[f64; 3]) -> bool {
        let space = &self.scene.space;
        let margin = space.extent() as f64;
        (0..3).any(|i| p[i] < space.min[i] as f64 - margin || p[i] > space.max[i] as f64 + margin)
    }
}

/// The device side's counters.
#[derive(Clone, Copy, Debug, Default)]
pub struct DeviceCounters {
    pub dropped: Dropped,
    /// Valid device states received.
    pub device_states: u64,
}

/// The solution, as the wire carries it and as guidance follows it.
pub struct Solution {
    pub path: Path,
    pub waypoints: Vec<Config>,
    /// The source of each waypoint, and of each waypoint of the path before
    /// shortcutting (the roadmap's own start–goal path).
    pub sources: Vec<NodeSource>,
    pub raw_sources: Vec<NodeSource>,
}

pub struct Shared {
    /// The origin of the daemon's monotonic clock (`t` in its messages).
    pub epoch: Instant,
    stop: Mutex<bool>,
    stop_signal: Condvar,
    stopping: AtomicBool,
    pub scene: RwLock<Option<Arc<SceneCtx>>>,
    /// Bumped on every scene load, so readers notice a change cheaply.
    pub scene_generation: AtomicU64,
    pub params: Mutex<PlannerParams>,
    state: AtomicU8,
    /// The planner's counters as it last reported them, in a status whose
    /// other fields are left at their defaults.
    pub snapshot: Mutex<Status>,
    pub device: Mutex<DeviceCounters>,
    link: AtomicU8,
    pub solution: RwLock<Option<Arc<Solution>>>,
    /// Feedback messages handed to the publisher, and those it had no room
    /// for (a publisher that fell behind).
    pub feedback_sent: AtomicU64,
    pub feedback_dropped: AtomicU64,
    /// The guards' counters of the three sockets (none for `ipc://` or
    /// `inproc://` endpoints), set once the sockets are bound.
    pub guards: Mutex<Vec<Arc<hrrtc_link::guard::Counters>>>,
    /// The web gateway's counters (zeros without a gateway).
    pub web: Arc<crate::web::Counters>,
}

impl Shared {
    pub fn new(params: PlannerParams) -> Self {
        Shared {
            epoch: Instant::now(),
            stop: Mutex::new(false),
            stop_signal: Condvar::new(),
            stopping: AtomicBool::new(false),
            scene: RwLock::new(None),
            scene_generation: AtomicU64::new(0),
            params: Mutex::new(params),
            state: AtomicU8::new(0),
            snapshot: Mutex::new(Status::default()),
            device: Mutex::new(DeviceCounters::default()),
            link: AtomicU8::new(0),
            solution: RwLock::new(None),
            feedback_sent: AtomicU64::new(0),
            feedback_dropped: AtomicU64::new(0),
            guards: Mutex::default(),
            web: Arc::default(),
        }
    }

    /// Seconds on the daemon's monotonic clock.
    pub fn now(&self) -> f64 {
        self.epoch.elapsed().as_secs_f64()
    }

    pub fn request_stop(&self) {
        self.stopping.store(true, Ordering::Release);
        *lock(&self.stop) = true;
        self.stop_signal.notify_all();
    }

    pub fn stopping(&self) -> bool {
        self.stopping.load(Ordering::Acquire)
    }

    /// Blocks until a stop is requested, or `timeout` passes; whether it was.
    pub fn wait_stop(&self, timeout: std::time::Duration) -> bool {
        let g = lock(&self.stop);
        let (g, _) = self
            .stop_signal
            .wait_timeout_while(g, timeout, |s| !*s)
            .unwrap_or_else(|e| e.into_inner());
        *g
    }

    pub fn scene(&self) -> Option<Arc<SceneCtx>> {
        self.scene.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    pub fn set_scene(&self, ctx: Arc<SceneCtx>) {
        *self.scene.write().unwrap_or_else(|e| e.into_inner()) = Some(ctx);
        self.scene_generation.fetch_add(1, Ordering::AcqRel);
    }

    pub fn solution(&self) -> Option<Arc<Solution>> {
        self.solution
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    pub fn set_solution(&self, s: Option<Arc<Solution>>) {
        *self.solution.write().unwrap_or_else(|e| e.into_inner()) = s;
    }

    pub fn state(&self) -> PlannerState {
        match self.state.load(Ordering::Acquire) {
            1 => PlannerState::Running,
            2 => PlannerState::Paused,
            3 => PlannerState::Solved,
            _ => PlannerState::Idle,
        }
    }

    pub fn set_state(&self, s: PlannerState) {
        let v = match s {
            PlannerState::Idle => 0,
            PlannerState::Running => 1,
            PlannerState::Paused => 2,
            PlannerState::Solved => 3,
        };
        self.state.store(v, Ordering::Release);
    }

    pub fn link(&self) -> Link {
        match self.link.load(Ordering::Acquire) {
            1 => Link::Up,
            2 => Link::Stale,
            _ => Link::Never,
        }
    }

    pub fn set_link(&self, l: Link) {
        let v = match l {
            Link::Never => 0,
            Link::Up => 1,
            Link::Stale => 2,
        };
        self.link.store(v, Ordering::Release);
    }

    /// The status now, as published and as `get_status` returns it.
    pub fn status(&self) -> Status {
        let snap = lock(&self.snapshot).clone();
        let device = *lock(&self.device);
        let alpha = lock(&self.params).alpha;
        let state = self.state();
        Status {
            t: self.now(),
            state,
            alpha: alpha.get(),
            solved: state == PlannerState::Solved,
            link: self.link(),
            device_states: device.device_states,
            dropped: device.dropped,
            scene: self.scene().map(|c| c.scene.name.clone()),
            connections: hrrtc_link::guard::total(lock(&self.guards).iter().map(|c| &**c)),
            web: self.web.snapshot(),
            ..snap
        }
    }
}
