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
use hrrtc_core::operator::OperatorState;
use hrrtc_core::planner::{InteractivePlanner, Planner, PlannerBase, Problem, SourceCounters};
use hrrtc_link::convert::{pose_from_config, wide};
use hrrtc_proto::validate::{MAX_DELTA_EDGES, MAX_DELTA_NODES};
use hrrtc_proto::{ErrorCode, Path, PlannerState, SourceCounts, Sources, Status};

use crate::config::PlannerParams;
use crate::latest::{lock, Latest};
use crate::publisher::Outgoing;
use crate::shared::{SceneCtx, Shared, Solution};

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
}

impl PlannerThread {
    pub fn run(self, scene: Option<Arc<SceneCtx>>, params: PlannerParams, start: bool) {
        let mut s = State {
            scene,
            params,
            run: None,
            state: PlannerState::Idle,
            operator_seen: 0,
            operator: None,
            rate_mark: (Instant::now(), 0),
        };
        if start {
            if let Err((_, why)) = self.start(&mut s) {
                tracing::error!("cannot start planning: {why}");
            }
        }
        let mut next_report = Instant::now();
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
        }
        self.snapshot(&mut s);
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
                    run.planner
                        .set_alpha(p.alpha)
                        .map_err(|e| (ErrorCode::InvalidParam, e.to_string()))?;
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
        });
        s.rate_mark = (Instant::now(), 0);
        tracing::info!(
            seed = s.params.seed,
            alpha = s.params.alpha,
            "planning started"
        );
        self.set_state(s, PlannerState::Running);
        Ok(())
    }

    fn reset(&self, s: &mut State) {
        s.run = None;
        self.shared.set_solution(None);
        self.set_state(s, PlannerState::Idle);
        *lock(&self.shared.snapshot) = Status::default();
        // A new roadmap, with no nodes yet.
        self.offer(Outgoing::Roadmap {
            first_node: 0,
            nodes: Vec::new(),
            edges: Vec::new(),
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
        let path = base.optimized_path();
        let solution = path.and_then(|p| {
            let length = wide(p.length(&base.validator));
            let wire = Path {
                waypoints: p.waypoints.iter().map(pose_from_config).collect(),
                length,
                time_s,
            };
            // Encoded once: the publisher sends these frames as they are.
            match hrrtc_proto::encode_stream(&wire) {
                Ok(frames) => Some((
                    Solution {
                        path: wire,
                        waypoints: p.waypoints,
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
    let one = |s: &hrrtc_core::planner::SourceCounter| SourceCounts {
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
