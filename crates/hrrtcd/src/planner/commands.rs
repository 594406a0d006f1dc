//! What the control thread asks of the planner (load a scene, set the
//! parameters, start, pause, reset), and the run's own turns: the solution.

use std::sync::Arc;
use std::time::{Duration, Instant};

use hrrtc_core::contact::{InteractivePlanner, SourceCounters};
use hrrtc_core::planner::{Planner, Problem};
use hrrtc_link::convert::{pose_from_config, waypoint_source, wide};
use hrrtc_proto::{ErrorCode, Path, PlannerState, Status};

use super::{Ack, Command, PlannerThread, Run, Solution, State};
use crate::checkpoint::RunHeader;
use crate::outgoing::Outgoing;
use crate::params::PlannerParams;
use crate::scene::{planner_check, SceneCtx};

impl PlannerThread {
    pub(super) fn obey(&self, s: &mut State, command: Command) -> Ack {
        match command {
            Command::LoadScene(ctx) => self.load_scene(s, ctx),
            Command::SetParams(p) => self.set_params(s, p),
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

    fn load_scene(&self, s: &mut State, ctx: Arc<SceneCtx>) -> Ack {
        // The planner's own checks of the start and goal, before the scene
        // replaces the current one.
        planner_check(&ctx.scene, &s.params).map_err(|e| (ErrorCode::SceneError, e.to_string()))?;
        tracing::info!(scene = %ctx.scene.name, "scene loaded");
        self.board.set_scene(ctx.clone());
        s.scene = Some(ctx);
        self.reset(s);
        Ok(())
    }

    fn set_params(&self, s: &mut State, p: PlannerParams) -> Ack {
        // The ellipse's parameters act in the operator thread, where the
        // ellipse is computed: only a new shooter needs a new planner (whose
        // random streams then start afresh).
        let rebuild = p.interactive().shooter != s.params.interactive().shooter;
        if let (true, Some(run), Some(ctx)) = (rebuild, s.run.as_mut(), &s.scene) {
            // The shooter is built with the planner: build a new one and
            // move the roadmap (the base) into it.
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
            run.header.params = p.clone();
        }
        s.params = p.clone();
        self.board.set_params(p);
        Ok(())
    }

    pub(super) fn start(&self, s: &mut State) -> Ack {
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
        self.board.set_solution(None);
        self.set_state(s, PlannerState::Idle);
        self.board.set_counters(Status::default());
        // A new roadmap, with no nodes yet: a new generation, and its first
        // delta, empty.
        self.board.published.begin_generation();
        self.publish_delta(s, 0, 0, &[], &[], &[]);
    }

    pub(super) fn pause(&self, s: &mut State) {
        if s.state == PlannerState::Running {
            if let Some(run) = &mut s.run {
                run.stop_clock();
            }
            self.set_state(s, PlannerState::Paused);
        }
    }

    pub(super) fn set_state(&self, s: &mut State, state: PlannerState) {
        s.state = state;
        self.board.set_state(state);
    }

    pub(super) fn solved(&self, s: &mut State) {
        let Some(run) = &mut s.run else { return };
        run.stop_clock();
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
            self.board.set_solution(Some(Arc::new(sol)));
        }
        // The final counters before the state says solved, so that a status
        // saying solved always carries them.
        self.snapshot(s);
        self.send_deltas(s);
        self.set_state(s, PlannerState::Solved);
        // The solution is worth a checkpoint at once.
        self.checkpoint(s);
    }
}
