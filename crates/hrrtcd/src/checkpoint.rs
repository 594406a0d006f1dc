//! Checkpoints: the roadmap, the run's counters and the found path, written
//! to one file periodically and atomically, so that `hrrtcd --resume`
//! continues a run after a crash (kill -9 included, at any moment).
//!
//! The planner thread never writes: every `--checkpoint-every` it hands the
//! nodes and edges made since its last hand-over (both only grow within a
//! run) to the checkpoint thread, without waiting. When the thread is busy
//! the hand-over is simply retried next period, so nothing is skipped. The
//! checkpoint thread keeps its own copy of the run (about a tenth of the
//! roadmap's memory: 28 bytes a node, 8 an edge) and rewrites the file from
//! it: a temporary file, fsync, rename. A crash therefore leaves the last
//! whole checkpoint in place, and at worst a stray temporary file.
//!
//! The file: `HRRTC-CK`, a format number (u32, big-endian), the payload's
//! length and FNV-1a 64 hash (u64 each), then the payload in MessagePack.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TrySendError};
use hrrtc_core::contact::SourceCounters;
use hrrtc_core::planner::{SavedRoadmap, StoredConfig};
use hrrtc_proto::PlannerState;
use serde::{Deserialize, Serialize};

use crate::config::PlannerParams;

const MAGIC: &[u8; 8] = b"HRRTC-CK";
// 2: node sources.
const FORMAT: u32 = 2;
const HEADER: usize = 8 + 4 + 8 + 8;
/// The largest checkpoint read back: 10⁸ nodes (the node cap's maximum)
/// with their edges are about 3.6 GB.
pub const MAX_CHECKPOINT_BYTES: u64 = 4 << 30;

/// What a run is, as the checkpoint records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunHeader {
    pub scene_name: String,
    /// The scene file, as the daemon opened it.
    pub scene_path: PathBuf,
    /// FNV-1a 64 of the scene file's bytes (mesh files not included).
    pub scene_digest: u64,
    pub params: PlannerParams,
}

/// The solution as the daemon found it (after shortcutting).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SavedSolution {
    pub waypoints: Vec<StoredConfig>,
    pub length: f64,
    pub time_s: f64,
    /// Each waypoint's source, and those of the path before shortcutting.
    pub sources: Vec<hrrtc_core::roadmap::NodeSource>,
    pub raw_sources: Vec<hrrtc_core::roadmap::NodeSource>,
}

/// One checkpoint file's content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub run: RunHeader,
    /// Running, paused or solved when it was written.
    pub state: PlannerState,
    /// Planning time, pauses excluded (s).
    pub elapsed_s: f64,
    /// Every source's counters over the run.
    pub counters: SourceCounters,
    pub roadmap: SavedRoadmap,
    pub solution: Option<SavedSolution>,
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read checkpoint {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("checkpoint {path} is not a checkpoint of this hrrtcd: {why}")]
    Format { path: PathBuf, why: String },
    #[error("cannot write checkpoint {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// FNV-1a, 64 bits: a cheap check that the payload is the one written, not
/// a defence against someone who can write the file.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The digest of the scene file at `path`, as [`RunHeader::scene_digest`].
pub fn scene_digest(path: &Path) -> std::io::Result<u64> {
    hrrtc_core::files::read_regular(path, hrrtc_core::files::MAX_SCENE_BYTES).map(|b| fnv1a(&b))
}

impl Checkpoint {
    /// Everything but the roadmap's nodes and edges.
    pub fn clone_without_roadmap(&self) -> Checkpoint {
        Checkpoint {
            run: self.run.clone(),
            state: self.state,
            elapsed_s: self.elapsed_s,
            counters: self.counters,
            roadmap: SavedRoadmap {
                nodes: Vec::new(),
                edges: Vec::new(),
                sources: Vec::new(),
                ..self.roadmap
            },
            solution: self.solution.clone(),
        }
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let payload = rmp_serde::to_vec_named(self).expect("a checkpoint always encodes");
        let mut out = Vec::with_capacity(HEADER + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT.to_be_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_be_bytes());
        out.extend_from_slice(&fnv1a(&payload).to_be_bytes());
        out.extend_from_slice(&payload);
        out
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Checkpoint, String> {
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return Err("no checkpoint header".into());
        }
        let word = |at: usize, n: usize| {
            bytes[at..at + n]
                .iter()
                .fold(0u64, |a, &b| a << 8 | u64::from(b))
        };
        let format = word(8, 4);
        if format != u64::from(FORMAT) {
            return Err(format!("format {format}, this hrrtcd reads {FORMAT}"));
        }
        let (len, hash) = (word(12, 8), word(20, 8));
        let payload = &bytes[HEADER..];
        if payload.len() as u64 != len {
            return Err(format!(
                "{} payload bytes, the header says {len}",
                payload.len()
            ));
        }
        if fnv1a(payload) != hash {
            return Err("the payload does not match its hash".into());
        }
        let c: Checkpoint =
            rmp_serde::from_slice(payload).map_err(|e| format!("undecodable payload: {e}"))?;
        c.check()?;
        Ok(c)
    }

    /// What the hash cannot vouch for (it is no defence against whoever can
    /// write the file): numbers and lengths a resume relies on. The roadmap
    /// itself is checked when it is put back.
    fn check(&self) -> Result<(), String> {
        if !(self.elapsed_s.is_finite() && (0.0..=1.0e9).contains(&self.elapsed_s)) {
            return Err(format!(
                "elapsed_s {} is not a planning time",
                self.elapsed_s
            ));
        }
        if self.roadmap.sources.len() != self.roadmap.nodes.len() {
            return Err("one node source per node expected".into());
        }
        if let Some(s) = &self.solution {
            let valid = s
                .waypoints
                .iter()
                .all(|w| hrrtc_core::planner::config_of_saved(w).is_some());
            let finite = |x: f64| x.is_finite() && x >= 0.0;
            if s.waypoints.is_empty()
                || !valid
                || s.sources.len() != s.waypoints.len()
                || !finite(s.length)
                || !finite(s.time_s)
            {
                return Err("the saved solution is not a path".into());
            }
        }
        Ok(())
    }

    /// The checkpoint at `path`; `Ok(None)` when there is none.
    pub fn load(path: &Path) -> Result<Option<Checkpoint>, CheckpointError> {
        match std::fs::symlink_metadata(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            _ => {}
        }
        let bytes =
            hrrtc_core::files::read_regular(path, MAX_CHECKPOINT_BYTES).map_err(|source| {
                CheckpointError::Read {
                    path: path.to_owned(),
                    source,
                }
            })?;
        Checkpoint::from_bytes(&bytes)
            .map(Some)
            .map_err(|why| CheckpointError::Format {
                path: path.to_owned(),
                why,
            })
    }
}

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
                match std::fs::remove_file(&path) {
                    Ok(()) => tracing::info!(path = %path.display(), "checkpoint removed (no run)"),
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => {
                        tracing::warn!(path = %path.display(), "cannot remove checkpoint: {e}")
                    }
                }
            }
            Update::Grow(growth) => {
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
                } = *growth;
                let c = match &mut copy {
                    Some(c) if c.run_id == run_id => c,
                    _ => {
                        if first_node != 0 || first_edge != 0 {
                            tracing::error!(
                                "checkpoint: an update continues a run this thread has not seen; asking for all of it"
                            );
                            copy = None;
                            resend.store(true, Ordering::Release);
                            continue;
                        }
                        copy.insert(Copy {
                            run_id,
                            checkpoint: Checkpoint {
                                run: header.clone(),
                                state,
                                elapsed_s,
                                counters,
                                roadmap: SavedRoadmap::default(),
                                solution: None,
                            },
                        })
                    }
                };
                let r = &mut c.checkpoint.roadmap;
                if first_node != r.nodes.len() || first_edge != r.edges.len() {
                    tracing::error!(
                        first_node,
                        have = r.nodes.len(),
                        "checkpoint: an update does not continue the copy; asking for all of it"
                    );
                    copy = None;
                    resend.store(true, Ordering::Release);
                    continue;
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
                let started = std::time::Instant::now();
                let bytes = k.to_bytes();
                match hrrtc_core::files::write_atomic(&path, &bytes) {
                    Ok(()) => tracing::debug!(
                        nodes = k.roadmap.nodes.len(),
                        bytes = bytes.len(),
                        ms = started.elapsed().as_secs_f64() * 1e3,
                        "checkpoint written"
                    ),
                    Err(source) => tracing::warn!(
                        "{}",
                        CheckpointError::Write {
                            path: path.clone(),
                            source
                        }
                    ),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checkpoint() -> Checkpoint {
        Checkpoint {
            run: RunHeader {
                scene_name: "wall_hole".into(),
                scene_path: "scenes/wall_hole.toml".into(),
                scene_digest: 42,
                params: PlannerParams::default(),
            },
            state: PlannerState::Running,
            elapsed_s: 3.5,
            counters: SourceCounters::default(),
            roadmap: SavedRoadmap {
                nodes: vec![[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]; 3],
                edges: vec![(0, 2)],
                sources: vec![hrrtc_core::roadmap::NodeSource::Random; 3],
                iterations: 10,
                collision_checks: 99,
            },
            solution: None,
        }
    }

    #[test]
    fn a_checkpoint_reads_back_as_written_and_damage_is_refused() {
        let c = checkpoint();
        let bytes = c.to_bytes();
        assert_eq!(Checkpoint::from_bytes(&bytes).unwrap(), c);
        for cut in [0, 7, HEADER, bytes.len() - 1] {
            assert!(
                Checkpoint::from_bytes(&bytes[..cut]).is_err(),
                "cut at {cut}"
            );
        }
        let mut flipped = bytes.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        assert!(Checkpoint::from_bytes(&flipped)
            .unwrap_err()
            .contains("hash"));
        let mut later = bytes;
        later[11] = 9;
        assert!(Checkpoint::from_bytes(&later)
            .unwrap_err()
            .contains("format"));
        // The hash is easy to forge: what a resume relies on is checked.
        for broken in [
            Checkpoint {
                elapsed_s: f64::NAN,
                ..checkpoint()
            },
            Checkpoint {
                elapsed_s: -1.0,
                ..checkpoint()
            },
            Checkpoint {
                roadmap: SavedRoadmap {
                    sources: vec![],
                    ..checkpoint().roadmap
                },
                ..checkpoint()
            },
            Checkpoint {
                solution: Some(SavedSolution {
                    waypoints: vec![[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]; 2],
                    length: 1.0,
                    time_s: 1.0,
                    sources: vec![],
                    raw_sources: vec![],
                }),
                ..checkpoint()
            },
        ] {
            assert!(
                Checkpoint::from_bytes(&broken.to_bytes()).is_err(),
                "{broken:?}"
            );
        }
    }
}
