//! The InteractivePlanner thread: the core's interactive planner (paper,
//! Algorithm 2) on an OS thread of its own, never on a thread that serves a
//! socket. Each iteration it picks up the newest operator state if there is
//! one, without waiting; it takes commands from the control thread between
//! iterations; and about every status period it publishes a snapshot of its
//! counters and the roadmap's nodes and edges not yet sent, offered to the
//! publisher without blocking: at most four deltas per period, each within
//! the protocol's per-message limits, so the stream stays under 80 messages
//! a second whatever the planner's speed, and a roadmap that grows faster
//! than that carries (20,480 nodes a second) is sent over the following
//! periods, in order.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};
use hrrtc_core::contact::OperatorState;
use hrrtc_core::contact::{InteractivePlanner, SourceCounters};
use hrrtc_core::planner::{Planner, PlannerBase, Problem};
use hrrtc_link::convert::{pose_from_config, waypoint_source, wide};
use hrrtc_proto::validate::{MAX_DELTA_EDGES, MAX_DELTA_NODES};
use hrrtc_proto::{ErrorCode, Path, PlannerState, SourceCounts, Sources, Status};

use crate::checkpoint::{Checkpoint, Checkpointer, Growth, RunHeader, SavedSolution, Update};
use crate::config::PlannerParams;
use crate::latest::{lock, Latest};
use crate::publisher::Outgoing;
use crate::shared::{SceneCtx, Shared, Solution};

/// A run put back from a checkpoint: its planner, roadmap restored, and
/// the rest of the checkpoint (its roadmap left out: the checkpoint thread
/// keeps that copy).
pub struct Resumed {
    pub planner: InteractivePlanner,
    pub checkpoint: Checkpoint,
    nodes: usize,
    edges: usize,
}

impl Resumed {
    /// The checkpoint's run on `scene` (which must be the checkpoint's).
    pub fn new(scene: &SceneCtx, checkpoint: &Checkpoint) -> Result<Resumed, String> {
        let params = &checkpoint.run.params;
        params.check()?;
        let scene = &scene.scene;
        // The random streams go on from a seed of their own, not from the
        // run's start: replaying the samples the run began with would
        // redo them. Still deterministic for a given checkpoint.
        let mut settings = params.planner(scene);
        settings.seed ^= checkpoint
            .roadmap
            .iterations
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut planner = InteractivePlanner::new(
            Problem::of(scene),
            &scene.world,
            settings,
            params.interactive(),
        )
        .map_err(|e| e.to_string())?;
        planner
            .base_mut()
            .restore(&checkpoint.roadmap)
            .map_err(|e| e.to_string())?;
        Ok(Resumed {
            planner,
            checkpoint: checkpoint.clone_without_roadmap(),
            nodes: checkpoint.roadmap.nodes.len(),
            edges: checkpoint.roadmap.edges.len(),
        })
    }
}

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
/// The most roadmap deltas sent in one period.
const DELTAS_PER_REPORT: usize = 4;

pub struct PlannerThread {
    pub shared: Arc<Shared>,
    pub orders: Receiver<Order>,
    pub operator: Arc<Latest<Option<OperatorState>>>,
    pub out: Sender<Outgoing>,
    /// Planning pauses when the roadmap has this many nodes.
    pub max_nodes: usize,
    /// Where the run is handed for checkpoints, if anywhere.
    pub checkpoint: Option<Checkpointer>,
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
}

impl PlannerThread {
    /// Runs until the daemon stops. `resume` is a run on `scene` put back
    /// from a checkpoint, to continue (the checkpoint thread has it as run 0).
    pub fn run(
        self,
        scene: Option<Arc<SceneCtx>>,
        params: PlannerParams,
        start: bool,
        resume: Option<Resumed>,
    ) {
        let mut s = State {
            scene,
            params,
            run: None,
            state: PlannerState::Idle,
            operator_seen: 0,
            operator: None,
            rate_mark: (Instant::now(), 0),
            runs: 0,
            clear_pending: false,
        };
        if let Some(resumed) = resume {
            self.resume(&mut s, resumed);
        } else if start {
            if let Err((_, why)) = self.start(&mut s) {
                tracing::error!("cannot start planning: {why}");
            }
        }
        let mut next_report = Instant::now();
        let mut next_checkpoint = Instant::now();
        while !self.shared.stopping() {
            let order = if s.state == PlannerState::Running {
                self.orders.try_recv().ok()
            } else {
                self.orders.recv_timeout(REPORT_EVERY).ok()
            };
            if let Some(order) = order {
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
            if s.state == PlannerState::Running {
                if let Some(run) = &mut s.run {
                    if run.planner.waiting_for_operator() {
                        // α = 0 and no operator: nothing to sample until a
                        // device state arrives; wait without spinning.
                        std::thread::sleep(Duration::from_millis(1));
                    }
                    run.planner.step();
                    if run.planner.base().solved() {
                        // It reports the final counters and deltas itself.
                        self.solved(&mut s);
                        next_report = Instant::now() + REPORT_EVERY;
                    }
                }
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
        self.snapshot(&mut s);
        // The last checkpoint of a clean stop: the thread is told, and the
        // daemon waits for it to write before exiting.
        if self.checkpoint.is_some() {
            if let Some(run) = &mut s.run {
                if let Some(t) = run.resumed.take() {
                    run.elapsed += t.elapsed();
                }
            }
            for _ in 0..100 {
                if self.checkpoint(&mut s) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    }

    /// Hands the checkpoint thread what the run gained since the last
    /// hand-over, or tells it the run is gone; whether it took it (if not,
    /// the next call hands over all of it).
    fn checkpoint(&self, s: &mut State) -> bool {
        let Some(ck) = &self.checkpoint else {
            return true;
        };
        let Some(run) = &mut s.run else {
            if s.clear_pending && ck.offer(Update::Clear) {
                s.clear_pending = false;
            }
            return !s.clear_pending;
        };
        if ck.take_resend() {
            run.checkpointed_nodes = 0;
            run.checkpointed_edges = 0;
        }
        let base = run.planner.base();
        let roadmap = &base.roadmap;
        let (nodes, edges) = (roadmap.nodes(), roadmap.edges());
        let elapsed = run.elapsed + run.resumed.map_or(Duration::ZERO, |t| t.elapsed());
        let mut counters = run.carried;
        counters += *run.planner.counters();
        let solution = self.shared.solution().map(|sol| SavedSolution {
            waypoints: sol
                .waypoints
                .iter()
                .map(hrrtc_core::planner::saved_config)
                .collect(),
            length: sol.path.length,
            time_s: sol.path.time_s,
            sources: sol.sources.clone(),
            raw_sources: sol.raw_sources.clone(),
        });
        let update = Update::Grow(Box::new(Growth {
            run_id: run.id,
            header: run.header.clone(),
            first_node: run.checkpointed_nodes,
            nodes: nodes[run.checkpointed_nodes..]
                .iter()
                .map(|n| hrrtc_core::planner::saved_config(&n.config))
                .collect(),
            first_edge: run.checkpointed_edges,
            edges: edges[run.checkpointed_edges..]
                .iter()
                .map(|&(a, b)| (a as u32, b as u32))
                .collect(),
            sources: nodes[run.checkpointed_nodes..]
                .iter()
                .map(|n| n.source)
                .collect(),
            iterations: base.iterations,
            collision_checks: base.validator.checks(),
            state: s.state,
            elapsed_s: elapsed.as_secs_f64(),
            counters,
            solution,
        }));
        let (n, e) = (nodes.len(), edges.len());
        let taken = ck.offer(update);
        if taken {
            run.checkpointed_nodes = n;
            run.checkpointed_edges = e;
            s.clear_pending = false;
        }
        taken
    }

    /// Continues a run put back from a checkpoint.
    fn resume(&self, s: &mut State, resumed: Resumed) {
        let Resumed {
            planner,
            checkpoint: c,
            nodes,
            edges,
        } = resumed;
        s.params = c.run.params.clone();
        *lock(&self.shared.params) = c.run.params.clone();
        let state = match c.state {
            PlannerState::Solved if !planner.base().solved() => PlannerState::Running,
            PlannerState::Solved | PlannerState::Paused => c.state,
            _ => PlannerState::Running,
        };
        s.run = Some(Run {
            planner,
            carried: c.counters,
            elapsed: Duration::from_secs_f64(c.elapsed_s),
            resumed: (state == PlannerState::Running).then(Instant::now),
            nodes_sent: 0,
            edges_sent: 0,
            id: 0,
            header: c.run.clone(),
            checkpointed_nodes: nodes,
            checkpointed_edges: edges,
        });
        s.runs = 1;
        if let (PlannerState::Solved, Some(saved)) = (state, &c.solution) {
            let waypoints: Vec<hrrtc_core::Config> = saved
                .waypoints
                .iter()
                .filter_map(hrrtc_core::planner::config_of_saved)
                .collect();
            let wire = Path {
                waypoints: waypoints.iter().map(pose_from_config).collect(),
                length: saved.length,
                time_s: saved.time_s,
                sources: saved.sources.iter().map(|&s| waypoint_source(s)).collect(),
            };
            if let Ok(frames) = hrrtc_proto::encode_stream(&wire) {
                self.offer(Outgoing::Encoded(frames));
            }
            self.shared.set_solution(Some(Arc::new(Solution {
                path: wire,
                waypoints,
                sources: saved.sources.clone(),
                raw_sources: saved.raw_sources.clone(),
            })));
        }
        s.rate_mark = (Instant::now(), c.roadmap.iterations);
        tracing::info!(
            nodes,
            edges,
            state = ?state,
            elapsed_s = c.elapsed_s,
            "resumed from the checkpoint"
        );
        self.set_state(s, state);
        self.snapshot(s);
    }

    fn obey(&self, s: &mut State, command: Command) -> Ack {
        match command {
            Command::LoadScene(ctx) => {
                // The planner's own checks of the start and goal, before the
                // scene replaces the current one.
                let scene = ctx.scene.clone();
                PlannerBase::new(Problem::of(&scene), &scene.world, s.params.planner(&scene))
                    .map_err(|e| (ErrorCode::SceneError, e.to_string()))?;
                tracing::info!(scene = %scene.name, "scene loaded");
                self.shared.set_scene(ctx.clone());
                s.scene = Some(ctx);
                self.reset(s);
                Ok(())
            }
            Command::SetParams(p) => {
                // The ellipse's parameters act in the operator thread, where
                // the ellipse is computed: only a new shooter needs a new
                // planner (whose random streams then start afresh).
                let rebuild = p.interactive().shooter != s.params.interactive().shooter;
                if let (true, Some(run), Some(ctx)) = (rebuild, s.run.as_mut(), &s.scene) {
                    // The shooter is built with the planner: build a new one
                    // and move the roadmap (the base) into it.
                    let scene = ctx.scene.clone();
                    let settings = s.params.planner(&scene);
                    let mut fresh = InteractivePlanner::new(
                        Problem::of(&scene),
                        &scene.world,
                        settings,
                        p.interactive(),
                    )
                    .map_err(|e| (ErrorCode::InvalidParam, e.to_string()))?;
                    std::mem::swap(fresh.base_mut(), run.planner.base_mut());
                    run.carried += *run.planner.counters();
                    fresh.set_operator_state(s.operator);
                    run.planner = fresh;
                }
                if let Some(run) = &mut s.run {
                    run.planner.set_alpha(p.alpha);
                }
                if let Some(run) = &mut s.run {
                    run.header.params = p.clone();
                }
                s.params = p.clone();
                *lock(&self.shared.params) = p;
                Ok(())
            }
            Command::Start => self.start(s),
            Command::Pause => {
                self.pause(s);
                Ok(())
            }
            Command::Reset => {
                self.reset(s);
                Ok(())
            }
        }
    }

    fn start(&self, s: &mut State) -> Ack {
        let Some(ctx) = &s.scene else {
            return Err((
                ErrorCode::NoScene,
                "no scene loaded: send load_scene".into(),
            ));
        };
        match s.state {
            PlannerState::Running | PlannerState::Solved => return Ok(()),
            PlannerState::Paused if s.run.is_some() => {
                if let Some(run) = &mut s.run {
                    run.resumed = Some(Instant::now());
                }
                self.set_state(s, PlannerState::Running);
                return Ok(());
            }
            _ => {}
        }
        let scene = ctx.scene.clone();
        let settings = s.params.planner(&scene);
        let mut planner = InteractivePlanner::new(
            Problem::of(&scene),
            &scene.world,
            settings,
            s.params.interactive(),
        )
        .map_err(|e| (ErrorCode::Internal, e.to_string()))?;
        planner.set_operator_state(s.operator);
        s.run = Some(Run {
            planner,
            carried: SourceCounters::default(),
            elapsed: Duration::ZERO,
            resumed: Some(Instant::now()),
            nodes_sent: 0,
            edges_sent: 0,
            id: s.runs,
            header: RunHeader {
                scene_name: scene.name.clone(),
                scene_path: ctx.path.clone(),
                scene_digest: ctx.digest,
                params: s.params.clone(),
            },
            checkpointed_nodes: 0,
            checkpointed_edges: 0,
        });
        s.runs += 1;
        s.rate_mark = (Instant::now(), 0);
        tracing::info!(
            seed = s.params.seed,
            alpha = s.params.alpha.get(),
            "planning started"
        );
        self.set_state(s, PlannerState::Running);
        Ok(())
    }

    fn reset(&self, s: &mut State) {
        s.run = None;
        s.clear_pending = true;
        self.shared.set_solution(None);
        self.set_state(s, PlannerState::Idle);
        *lock(&self.shared.snapshot) = Status::default();
        // A new roadmap, with no nodes yet.
        self.offer(Outgoing::Roadmap {
            first_node: 0,
            nodes: Vec::new(),
            edges: Vec::new(),
            sources: Vec::new(),
        });
    }

    fn pause(&self, s: &mut State) {
        if s.state == PlannerState::Running {
            if let Some(run) = &mut s.run {
                if let Some(t) = run.resumed.take() {
                    run.elapsed += t.elapsed();
                }
            }
            self.set_state(s, PlannerState::Paused);
        }
    }

    fn set_state(&self, s: &mut State, state: PlannerState) {
        s.state = state;
        self.shared.set_state(state);
    }

    fn solved(&self, s: &mut State) {
        let Some(run) = &mut s.run else { return };
        if let Some(t) = run.resumed.take() {
            run.elapsed += t.elapsed();
        }
        let time_s = run.elapsed.as_secs_f64();
        let base = run.planner.base_mut();
        let raw_sources = base.path_sources().unwrap_or_default();
        let path = base.optimized_path_with_sources();
        let solution = path.and_then(|(p, sources)| {
            let length = wide(p.length(&base.validator));
            let wire = Path {
                waypoints: p.waypoints.iter().map(pose_from_config).collect(),
                length,
                time_s,
                sources: sources.iter().map(|&s| waypoint_source(s)).collect(),
            };
            // Encoded once: the publisher sends these frames as they are.
            match hrrtc_proto::encode_stream(&wire) {
                Ok(frames) => Some((
                    Solution {
                        path: wire,
                        waypoints: p.waypoints,
                        sources,
                        raw_sources,
                    },
                    frames,
                )),
                Err(e) => {
                    tracing::error!("the solution cannot be sent: {e}");
                    None
                }
            }
        });
        tracing::info!(
            time_s,
            iterations = base.iterations,
            nodes = base.roadmap.node_count(),
            "solved"
        );
        if let Some((sol, frames)) = solution {
            self.offer(Outgoing::Encoded(frames));
            self.shared.set_solution(Some(Arc::new(sol)));
        }
        // The final counters before the state says solved, so that a status
        // saying solved always carries them.
        self.snapshot(s);
        self.send_deltas(s);
        self.set_state(s, PlannerState::Solved);
        // The solution is worth a checkpoint at once.
        self.checkpoint(s);
    }

    /// Publishes the counters for the status.
    /// Whether the roadmap has reached the node cap.
    fn full(&self, s: &State) -> bool {
        s.run
            .as_ref()
            .is_some_and(|r| r.planner.base().stats().nodes >= self.max_nodes)
    }

    fn snapshot(&self, s: &mut State) {
        let full = self.full(s);
        let Some(run) = &mut s.run else { return };
        let base = run.planner.base();
        let stats = base.stats();
        let mut counters = run.carried;
        counters += *run.planner.counters();
        let now = Instant::now();
        let (mark, mark_iterations) = s.rate_mark;
        let dt = now.duration_since(mark).as_secs_f64();
        let rate = if dt > 0.0 {
            stats.iterations.saturating_sub(mark_iterations) as f64 / dt
        } else {
            0.0
        };
        s.rate_mark = (now, stats.iterations);
        let elapsed = run.elapsed + run.resumed.map_or(Duration::ZERO, |t| t.elapsed());
        // The planner's fields of the status; `Shared::status` adds the rest.
        *lock(&self.shared.snapshot) = Status {
            iterations: stats.iterations,
            iterations_per_s: rate,
            nodes: stats.nodes as u64,
            // Undirected, as the deltas carry them.
            edges: base.roadmap.edges().len() as u64,
            components: stats.components as u64,
            collision_checks: stats.collision_checks,
            sources: sources(&counters),
            elapsed_s: elapsed.as_secs_f64(),
            roadmap_full: full,
            ..Status::default()
        };
    }

    /// Offers up to [`DELTAS_PER_REPORT`] deltas of what the roadmap gained
    /// since the last one sent, each at most a message's worth of nodes and
    /// the edges, in the order they were made, whose ends have been sent.
    fn send_deltas(&self, s: &mut State) {
        for _ in 0..DELTAS_PER_REPORT {
            if !self.send_delta(s) {
                return;
            }
        }
    }

    /// Offers the next delta; whether one went out.
    fn send_delta(&self, s: &mut State) -> bool {
        let Some(run) = &mut s.run else { return false };
        let roadmap = &run.planner.base().roadmap;
        let (nodes, edges) = (roadmap.nodes(), roadmap.edges());
        let (nodes_end, edges_end) = delta_ends(nodes.len(), edges, run.nodes_sent, run.edges_sent);
        if run.nodes_sent == nodes_end && run.edges_sent == edges_end {
            return false;
        }
        let delta = Outgoing::Roadmap {
            first_node: run.nodes_sent as u64,
            nodes: nodes[run.nodes_sent..nodes_end]
                .iter()
                .map(|n| n.config)
                .collect(),
            sources: nodes[run.nodes_sent..nodes_end]
                .iter()
                .map(|n| waypoint_source(n.source))
                .collect(),
            edges: edges[run.edges_sent..edges_end]
                .iter()
                .map(|&(a, b)| [a as u64, b as u64])
                .collect(),
        };
        let sent = self.offer(delta);
        if sent {
            run.nodes_sent = nodes_end;
            run.edges_sent = edges_end;
        }
        sent
    }

    /// Hands a message to the publisher if it has room; never waits.
    fn offer(&self, m: Outgoing) -> bool {
        self.out.try_send(m).is_ok()
    }
}

/// Where the next delta ends, given what was sent: at most a message's
/// worth of the nodes not yet sent, and the edges not yet sent, in the order
/// they were made, up to the first that reaches past those nodes.
fn delta_ends(
    nodes: usize,
    edges: &[(usize, usize)],
    nodes_sent: usize,
    edges_sent: usize,
) -> (usize, usize) {
    let nodes_end = nodes.min(nodes_sent + MAX_DELTA_NODES);
    let edges_end = edges_sent
        + edges[edges_sent..]
            .iter()
            .take(MAX_DELTA_EDGES)
            .take_while(|&&(a, b)| a < nodes_end && b < nodes_end)
            .count();
    (nodes_end, edges_end)
}

fn sources(c: &SourceCounters) -> Sources {
    let one = |s: &hrrtc_core::contact::SourceCounter| SourceCounts {
        drawn: s.drawn,
        accepted: s.accepted,
        rejected: s.rejected,
    };
    Sources {
        random: one(&c.random),
        operator: one(&c.operator),
        contact: one(&c.contact),
        unchanged: c.operator_unchanged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deltas_cover_a_fast_roadmap_in_order_within_the_limits() {
        // 3000 nodes, each joined to an earlier one as the planner joins
        // them, and a few more edges between old nodes.
        let nodes = 3000;
        let mut edges: Vec<(usize, usize)> = (1..nodes).map(|n| (n, n / 2)).collect();
        edges.extend((0..500).map(|k| (k, k + 1)));
        let (mut nodes_sent, mut edges_sent, mut deltas) = (0, 0, 0);
        while (nodes_sent, edges_sent) != (nodes, edges.len()) {
            let (n, e) = delta_ends(nodes, &edges, nodes_sent, edges_sent);
            assert!(n - nodes_sent <= MAX_DELTA_NODES && e - edges_sent <= MAX_DELTA_EDGES);
            assert!((n, e) != (nodes_sent, edges_sent), "no progress");
            assert!(edges[edges_sent..e].iter().all(|&(a, b)| a < n && b < n));
            (nodes_sent, edges_sent, deltas) = (n, e, deltas + 1);
        }
        // 3000 nodes need 12 deltas of 256; 3499 edges fit alongside.
        assert_eq!(deltas, 12);
    }
}
