//! A run put back from a checkpoint: rebuilt before the daemon binds
//! anything (so a checkpoint that cannot be resumed is an error of
//! `Daemon::start`), then continued by the planner thread.

use hrrtc_core::planner::Planner as _;
use std::sync::Arc;
use std::time::{Duration, Instant};

use hrrtc_core::contact::InteractivePlanner;
use hrrtc_core::planner::{PlannerError, Problem, RestoreError};
use hrrtc_link::convert::{pose_from_config, waypoint_source};
use hrrtc_proto::{Path, PlannerState};

use super::{PlannerThread, Run, Solution, State};
use crate::checkpoint::Checkpoint;
use crate::outgoing::Outgoing;
use crate::params::ParamsError;
use crate::scene::SceneCtx;

/// Why a checkpoint cannot be continued. No `source`: each message says
/// all, once.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    #[error(
        "it was written on scene {name} ({}), and {} is not that file as it was then; \
         resume on that scene, or remove the checkpoint",
        written.display(),
        given.display()
    )]
    OtherScene {
        name: String,
        written: std::path::PathBuf,
        given: std::path::PathBuf,
    },
    #[error("{0}")]
    Params(ParamsError),
    #[error("{0}")]
    Planner(PlannerError),
    #[error("{0}")]
    Roadmap(RestoreError),
}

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
    /// The checkpoint's run on `scene`, which must be the file it was
    /// written on.
    pub fn new(scene: &SceneCtx, checkpoint: &Checkpoint) -> Result<Resumed, ResumeError> {
        if scene.digest != checkpoint.run.scene_digest {
            return Err(ResumeError::OtherScene {
                name: checkpoint.run.scene_name.clone(),
                written: checkpoint.run.scene_path.clone(),
                given: scene.path.clone(),
            });
        }
        let params = &checkpoint.run.params;
        params.check().map_err(ResumeError::Params)?;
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
        .map_err(ResumeError::Planner)?;
        let checking = Instant::now();
        planner
            .base_mut()
            .restore(&checkpoint.roadmap, &scene.world)
            .map_err(ResumeError::Roadmap)?;
        // The path a solved checkpoint publishes is re-checked too: it is
        // what `get_path` returns and `--path-out` writes.
        if let Some(solution) = &checkpoint.solution {
            planner
                .base()
                .check_saved_path(&solution.waypoints, &scene.world)
                .map_err(ResumeError::Roadmap)?;
        }
        tracing::info!(
            nodes = checkpoint.roadmap.nodes.len(),
            edges = checkpoint.roadmap.edges.len(),
            seconds = checking.elapsed().as_secs_f64(),
            "checkpoint re-checked: every node free, every edge and the path free motions"
        );
        Ok(Resumed {
            planner,
            checkpoint: checkpoint.clone_without_roadmap(),
            nodes: checkpoint.roadmap.nodes.len(),
            edges: checkpoint.roadmap.edges.len(),
        })
    }
}

impl PlannerThread {
    /// Continues a run put back from a checkpoint.
    pub(super) fn resume(&self, s: &mut State, resumed: Resumed) {
        let Resumed {
            planner,
            checkpoint: c,
            nodes,
            edges,
        } = resumed;
        s.params = c.run.params.clone();
        self.board.set_params(c.run.params.clone());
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
            self.board.set_solution(Some(Arc::new(Solution {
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
}
