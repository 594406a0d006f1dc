//! What the planner thread publishes for the others, and alone writes: the
//! scene in effect, the parameters, its state and counters, and the
//! solution. The values that are swapped whole (scene, parameters,
//! solution) go through `watch` channels, so a reader gets an `Arc` of the
//! current one, or notices cheaply that it changed; the state is one atomic
//! and the counters one small lock, read by the status. The roadmap as its
//! deltas carried it ([`Published`]) is here too, for `get_roadmap`.

use std::sync::atomic::{AtomicU32, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::Config;
use hrrtc_proto::{Path, PlannerState, Status};
use tokio::sync::watch;

use super::published::Published;
use crate::latest::lock;
use crate::params::PlannerParams;
use crate::scene::{SceneCtx, SceneSlot};

/// The solution, as the wire carries it and as guidance follows it.
pub struct Solution {
    pub path: Path,
    pub waypoints: Vec<Config>,
    /// The source of each waypoint, and of each waypoint of the path before
    /// shortcutting (the roadmap's own start–goal path).
    pub sources: Vec<NodeSource>,
    pub raw_sources: Vec<NodeSource>,
}

/// The planner's state and its counters as it last reported them.
#[derive(Default)]
pub struct Progress {
    state: AtomicU8,
    /// The contact spread's scale the planner draws with now (the bits of
    /// an f32; 0 before the first report, read as 1): the operator thread
    /// scales the feedback's ellipse by it without taking a lock.
    spread_scale: AtomicU32,
    /// A status with only the planner's fields set (the others at their
    /// defaults): the status is put together from it.
    counters: Mutex<Status>,
}

impl Progress {
    pub fn state(&self) -> PlannerState {
        match self.state.load(Ordering::Acquire) {
            1 => PlannerState::Running,
            2 => PlannerState::Paused,
            3 => PlannerState::Solved,
            _ => PlannerState::Idle,
        }
    }

    pub fn counters(&self) -> Status {
        lock(&self.counters).clone()
    }

    /// The scale of the paper's ellipse the planner samples in now, in
    /// (0, 1].
    pub fn spread_scale(&self) -> f32 {
        match self.spread_scale.load(Ordering::Relaxed) {
            0 => 1.0,
            bits => f32::from_bits(bits),
        }
    }

    fn set_state(&self, s: PlannerState) {
        let v = match s {
            PlannerState::Idle => 0,
            PlannerState::Running => 1,
            PlannerState::Paused => 2,
            PlannerState::Solved => 3,
        };
        self.state.store(v, Ordering::Release);
    }
}

/// The planner thread's end: the only writer of all of it.
pub struct Board {
    scene: watch::Sender<Option<Arc<SceneCtx>>>,
    params: watch::Sender<Arc<PlannerParams>>,
    progress: Arc<Progress>,
    solution: watch::Sender<Option<Arc<Solution>>>,
    pub(super) published: Arc<Published>,
}

/// The other threads' end; each takes the parts it reads.
#[derive(Clone)]
pub struct View {
    pub scene: SceneSlot,
    pub params: watch::Receiver<Arc<PlannerParams>>,
    pub progress: Arc<Progress>,
    pub solution: watch::Receiver<Option<Arc<Solution>>>,
    pub published: Arc<Published>,
}

/// A board that starts with `scene` and `params`, idle, without a solution.
pub fn board(scene: Option<Arc<SceneCtx>>, params: PlannerParams) -> (Board, View) {
    let (scene, scene_rx) = watch::channel(scene);
    let (params, params_rx) = watch::channel(Arc::new(params));
    let (solution, solution_rx) = watch::channel(None);
    let progress = Arc::new(Progress::default());
    let published = Arc::new(Published::default());
    let view = View {
        scene: scene_rx,
        params: params_rx,
        progress: progress.clone(),
        solution: solution_rx,
        published: published.clone(),
    };
    let board = Board {
        scene,
        params,
        progress,
        solution,
        published,
    };
    (board, view)
}

impl Board {
    pub(super) fn set_scene(&self, ctx: Arc<SceneCtx>) {
        self.scene.send_replace(Some(ctx));
    }

    pub(super) fn set_params(&self, p: PlannerParams) {
        self.params.send_replace(Arc::new(p));
    }

    pub(super) fn set_state(&self, s: PlannerState) {
        self.progress.set_state(s);
    }

    pub(super) fn set_counters(&self, status: Status) {
        let scale = status.adaptive.spread_scale as f32;
        self.progress
            .spread_scale
            .store(scale.to_bits(), Ordering::Relaxed);
        *lock(&self.progress.counters) = status;
    }

    pub(super) fn solution(&self) -> Option<Arc<Solution>> {
        self.solution.borrow().clone()
    }

    pub(super) fn set_solution(&self, s: Option<Arc<Solution>>) {
        self.solution.send_replace(s);
    }
}

/// A reader's copy of a value swapped whole: taken again only when the
/// writer has swapped it since (one atomic load otherwise).
pub struct Cached<T> {
    rx: watch::Receiver<T>,
    value: T,
}

impl<T: Clone> Cached<T> {
    pub fn new(mut rx: watch::Receiver<T>) -> Self {
        let value = rx.borrow_and_update().clone();
        Cached { rx, value }
    }

    /// The current value, and whether it changed since the last call.
    pub fn get(&mut self) -> (&T, bool) {
        // An error is the writer gone (the daemon stopping): what it last
        // wrote stands.
        let changed = self.rx.has_changed().unwrap_or(false);
        if changed {
            self.value = self.rx.borrow_and_update().clone();
        }
        (&self.value, changed)
    }
}
