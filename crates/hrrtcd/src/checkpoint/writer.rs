//! The checkpoint thread: it keeps its own copy of the run, grown from
//! what the planner hands over, and rewrites the file from it atomically.
//! The planner never waits for it: a hand-over it has no room for is
//! offered again, with what was added since.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TrySendError};
use hrrtc_core::contact::SourceCounters;
use hrrtc_core::planner::{SavedRoadmap, StoredConfig};
use hrrtc_proto::PlannerState;

use super::{Checkpoint, CheckpointError, RunHeader, SavedSolution};

/// What a run gained since the last hand-over, and its state now.
pub struct Growth {
    pub run_id: u64,
    pub header: RunHeader,
    /// Nodes from `first_node` on and edges from `first_edge` on (both 0 for
    /// a run the thread has not seen).
    pub first_node: usize,
    pub nodes: Vec<StoredConfig>,
    pub first_edge: usize,
    pub edges: Vec<(u32, u32)>,
    /// The sources of `nodes`.
    pub sources: Vec<hrrtc_core::roadmap::NodeSource>,
    pub iterations: u64,
    pub collision_checks: u64,
    pub state: PlannerState,
    pub elapsed_s: f64,
    pub counters: SourceCounters,
    pub solution: Option<SavedSolution>,
}

/// What the planner hands to the checkpoint thread.
pub enum Update {
    Grow(Box<Growth>),
    /// No run any more (reset, or a new scene not started): the checkpoint
    /// is removed.
    Clear,
}

/// The planner's side: hands updates over without ever waiting.
#[derive(Clone)]
pub struct Checkpointer {
    tx: Sender<Update>,
    pub every: Duration,
    /// Set by the thread when its copy is lost (an update that did not
    /// continue it): the planner then hands the whole run over again.
    resend: Arc<AtomicBool>,
}

impl Checkpointer {
    /// Whether the thread needs the whole run again; asking clears it.
    pub fn take_resend(&self) -> bool {
        self.resend.swap(false, Ordering::AcqRel)
    }

    /// Whether the update was taken; when not, the caller offers it again
    /// later, with whatever has been added since.
    pub fn offer(&self, u: Update) -> bool {
        match self.tx.try_send(u) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => false,
            // The thread has stopped: nothing will take updates any more.
            Err(TrySendError::Disconnected(_)) => true,
        }
    }
}

/// The checkpoint thread's state: a copy of the run.
struct Copy {
    run_id: u64,
    checkpoint: Checkpoint,
}

/// Starts the checkpoint thread writing to `path`; it ends when every
/// [`Checkpointer`] is dropped, after writing what it was last given.
pub fn spawn(
    path: PathBuf,
    every: Duration,
    resumed: Option<(u64, Checkpoint)>,
) -> std::io::Result<(Checkpointer, std::thread::JoinHandle<()>)> {
    // Room for one update being written and one waiting.
    let (tx, rx) = crossbeam_channel::bounded(1);
    let resend = Arc::new(AtomicBool::new(false));
    let flag = resend.clone();
    let thread = std::thread::Builder::new()
        .name("hrrtcd-checkpoint".into())
        .spawn(move || run(path, rx, resumed, flag))?;
    Ok((Checkpointer { tx, every, resend }, thread))
}

/// Removes the temporary files that writes cut short by a crash left
/// beside `path` (`.NAME.PID.tmp`, see `hrrtc_core::files::write_atomic`).
fn remove_stray_temporaries(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
        return;
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let prefix = format!(".{}.", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let n = e.file_name();
        let n = n.to_string_lossy();
        let stray = n.starts_with(&prefix)
            && n.ends_with(".tmp")
            && e.file_type().is_ok_and(|t| t.is_file());
        if stray && std::fs::remove_file(e.path()).is_ok() {
            tracing::info!(file = %e.path().display(), "removed a checkpoint a crash left unfinished");
        }
    }
}

fn run(
    path: PathBuf,
    rx: Receiver<Update>,
    resumed: Option<(u64, Checkpoint)>,
    resend: Arc<AtomicBool>,
) {
    remove_stray_temporaries(&path);
    let mut copy = resumed.map(|(run_id, checkpoint)| Copy { run_id, checkpoint });
    while let Ok(update) = rx.recv() {
        match update {
            Update::Clear => {
                copy = None;
                remove(&path);
            }
            Update::Grow(growth) => match grow(&mut copy, *growth) {
                Some(checkpoint) => write(&path, checkpoint),
                None => {
                    copy = None;
                    resend.store(true, Ordering::Release);
                }
            },
        }
    }
}

/// No run any more: no checkpoint either.
fn remove(path: &Path) {
    match std::fs::remove_file(path) {
        Ok(()) => tracing::info!(path = %path.display(), "checkpoint removed (no run)"),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => {
            tracing::warn!(path = %path.display(), "cannot remove checkpoint: {e}")
        }
    }
}

/// The copy grown by `growth`, or `None` when `growth` does not continue it
/// (the planner is then asked for the whole run).
fn grow(copy: &mut Option<Copy>, growth: Growth) -> Option<&Checkpoint> {
    let Growth {
        run_id,
        header,
        first_node,
        nodes,
        first_edge,
        edges,
        sources,
        iterations,
        collision_checks,
        state,
        elapsed_s,
        counters,
        solution,
    } = growth;
    if !matches!(copy, Some(c) if c.run_id == run_id) {
        if first_node != 0 || first_edge != 0 {
            tracing::error!(
                "checkpoint: an update continues a run this thread has not seen; asking for all of it"
            );
            return None;
        }
        *copy = Some(Copy {
            run_id,
            checkpoint: Checkpoint {
                run: header.clone(),
                state,
                elapsed_s,
                counters,
                roadmap: SavedRoadmap::default(),
                solution: None,
            },
        });
    }
    let c = copy.as_mut()?;
    let r = &mut c.checkpoint.roadmap;
    if first_node != r.nodes.len() || first_edge != r.edges.len() {
        tracing::error!(
            first_node,
            have = r.nodes.len(),
            "checkpoint: an update does not continue the copy; asking for all of it"
        );
        return None;
    }
    r.nodes.extend(nodes);
    r.edges.extend(edges);
    r.sources.extend(sources);
    r.iterations = iterations;
    r.collision_checks = collision_checks;
    let k = &mut c.checkpoint;
    k.run = header;
    k.state = state;
    k.elapsed_s = elapsed_s;
    k.counters = counters;
    k.solution = solution;
    Some(k)
}

/// Rewrites the file from the copy (a temporary file, fsync, rename).
fn write(path: &Path, k: &Checkpoint) {
    let started = std::time::Instant::now();
    let bytes = k.to_bytes();
    match hrrtc_core::files::write_atomic(path, &bytes) {
        Ok(()) => tracing::debug!(
            nodes = k.roadmap.nodes.len(),
            bytes = bytes.len(),
            ms = started.elapsed().as_secs_f64() * 1e3,
            "checkpoint written"
        ),
        Err(source) => tracing::warn!(
            "{}",
            CheckpointError::Write {
                path: path.to_owned(),
                source
            }
        ),
    }
}
