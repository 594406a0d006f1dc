//! The InteractivePlanner thread: the core's interactive planner (paper,
//! Algorithm 2) on an OS thread of its own, never on a thread that serves a
//! socket. Each iteration it picks up the newest operator state if there is
//! one, without waiting; it takes commands from the control thread between
//! iterations; and about every status period it reports its counters and
//! the roadmap's new nodes and edges ([`report`]). What it publishes for the
//! other threads is on its [`board`]; [`commands`] are what the control
//! thread asks of it, [`resume`] a run put back from a checkpoint,
//! [`handover`] what it gives the checkpoint thread and [`published`] the
//! roadmap as its deltas carried it, for `get_roadmap`.

mod board;
mod commands;
mod handover;
mod published;
mod report;
mod resume;

use hrrtc_core::planner::Planner as _;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{select, Receiver, Sender};
use hrrtc_core::contact::{InteractivePlanner, OperatorState, SourceCounters};
use hrrtc_proto::{ErrorCode, PlannerState};

use crate::checkpoint::{Checkpointer, RunHeader};
use crate::latest::Latest;
use crate::outgoing::Outgoing;
use crate::params::PlannerParams;
use crate::scene::SceneCtx;
use crate::shutdown::Shutdown;

pub use board::{board, Board, Cached, Progress, Solution, View};
pub use resume::{ResumeError, Resumed};

/// What the control thread asks of the planner.
pub enum Command {
    LoadScene(Arc<SceneCtx>),
    SetParams(PlannerParams),
    Start,
    Pause,
    Reset,
}

/// The planner's answer: done, or the error to reply with.
pub type Ack = Result<(), (ErrorCode, String)>;

pub struct Order {
    pub command: Command,
    pub ack: Sender<Ack>,
}

/// How often counters and roadmap deltas go out.
const REPORT_EVERY: Duration = Duration::from_millis(50);

pub struct PlannerThread {
    pub board: Board,
    pub shutdown: Shutdown,
    pub orders: Receiver<Order>,
    pub operator: Arc<Latest<Option<OperatorState>>>,
    pub out: Sender<Outgoing>,
    /// Planning pauses when the roadmap has this many nodes.
    pub max_nodes: usize,
    /// Where the run is handed for checkpoints, if anywhere.
    pub checkpoint: Option<Checkpointer>,
}

/// How the planner thread begins.
pub struct Beginning {
    pub scene: Option<Arc<SceneCtx>>,
    pub params: PlannerParams,
    /// Start planning at once (when there is a scene and nothing resumed).
    pub start: bool,
    /// A run on `scene` put back from a checkpoint, to continue (the
    /// checkpoint thread has it as run 0).
    pub resumed: Option<Resumed>,
}

/// The planner and its bookkeeping since the last start from scratch.
struct Run {
    planner: InteractivePlanner,
    /// Counters of the planners this run replaced when parameters changed.
    carried: SourceCounters,
    elapsed: Duration,
    resumed: Option<Instant>,
    nodes_sent: usize,
    edges_sent: usize,
    /// Which run the checkpoint thread is told of, and what it has of it.
    id: u64,
    header: RunHeader,
    checkpointed_nodes: usize,
    checkpointed_edges: usize,
}

impl Run {
    /// Planning time so far, pauses excluded.
    fn elapsed(&self) -> Duration {
        self.elapsed + self.resumed.map_or(Duration::ZERO, |t| t.elapsed())
    }

    /// Stops the planning clock (a pause, the solution, a stop).
    fn stop_clock(&mut self) {
        if let Some(t) = self.resumed.take() {
            self.elapsed += t.elapsed();
        }
    }
}

struct State {
    scene: Option<Arc<SceneCtx>>,
    params: PlannerParams,
    run: Option<Run>,
    state: PlannerState,
    operator_seen: u64,
    /// The last operator state, for a planner created after it arrived.
    operator: Option<OperatorState>,
    /// For iterations per second.
    rate_mark: (Instant, u64),
    /// Runs started so far (the next run's id).
    runs: u64,
    /// A reset the checkpoint thread has not yet been told of.
    clear_pending: bool,
    /// The next roadmap delta's `seq`.
    delta_seq: u64,
}

impl PlannerThread {
    /// Runs until the daemon stops.
    pub fn run(self, beginning: Beginning) {
        let mut s = State {
            scene: beginning.scene,
            params: beginning.params,
            run: None,
            state: PlannerState::Idle,
            operator_seen: 0,
            operator: None,
            rate_mark: (Instant::now(), 0),
            runs: 0,
            clear_pending: false,
            delta_seq: 0,
        };
        if let Some(resumed) = beginning.resumed {
            self.resume(&mut s, resumed);
        } else if beginning.start {
            if let Err((_, why)) = self.start(&mut s) {
                tracing::error!("cannot start planning: {why}");
            }
        }
        let mut next_report = Instant::now();
        let mut next_checkpoint = Instant::now();
        while !self.shutdown.fired() {
            if let Some(order) = self.next_order(&s) {
                let ack = self.obey(&mut s, order.command);
                // The control thread may have given up waiting; nothing to do.
                let _ = order.ack.send(ack);
                // Counters at once, so that a status read next sees the
                // command's effect; the roadmap waits for its period.
                self.snapshot(&mut s);
            }
            if let Some(op) = self.operator.take(&mut s.operator_seen) {
                s.operator = op;
                if let Some(run) = &mut s.run {
                    run.planner.set_operator_state(op);
                }
            }
            if s.state == PlannerState::Running && self.full(&s) {
                tracing::warn!(
                    nodes = self.max_nodes,
                    "the roadmap reached its node cap (--max-nodes): planning paused"
                );
                self.pause(&mut s);
                self.snapshot(&mut s);
            }
            if self.step(&mut s) {
                next_report = Instant::now() + REPORT_EVERY;
            }
            if Instant::now() >= next_report {
                self.snapshot(&mut s);
                self.send_deltas(&mut s);
                next_report = Instant::now() + REPORT_EVERY;
            }
            if let Some(every) = self.checkpoint.as_ref().map(|c| c.every) {
                if Instant::now() >= next_checkpoint {
                    self.checkpoint(&mut s);
                    next_checkpoint = Instant::now() + every;
                }
            }
        }
        self.finish(&mut s);
    }

    /// The next command: taken without waiting while planning runs;
    /// otherwise waited for until the report is due or the daemon stops.
    fn next_order(&self, s: &State) -> Option<Order> {
        if s.state == PlannerState::Running {
            return self.orders.try_recv().ok();
        }
        select! {
            recv(self.orders) -> order => order.ok(),
            recv(self.shutdown.channel()) -> _ => None,
            default(REPORT_EVERY) => None,
        }
    }

    /// One iteration, when running; whether it solved (it then reports the
    /// final counters and deltas itself).
    fn step(&self, s: &mut State) -> bool {
        if s.state != PlannerState::Running {
            return false;
        }
        let Some(run) = &mut s.run else { return false };
        if run.planner.waiting_for_operator() {
            // α = 0 and no operator: nothing to sample until a device
            // state arrives; wait without spinning.
            std::thread::sleep(Duration::from_millis(1));
        }
        run.planner.step();
        if run.planner.base().solved() {
            self.solved(s);
            return true;
        }
        false
    }

    /// After the stop: the last counters, and the last checkpoint of a
    /// clean stop (the daemon waits for the checkpoint thread to write it).
    fn finish(&self, s: &mut State) {
        self.snapshot(s);
        if self.checkpoint.is_none() {
            return;
        }
        if let Some(run) = &mut s.run {
            run.stop_clock();
        }
        for _ in 0..100 {
            if self.checkpoint(s) {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Hands a message to the publisher if it has room; never waits.
    fn offer(&self, m: Outgoing) -> bool {
        self.out.try_send(m).is_ok()
    }
}
