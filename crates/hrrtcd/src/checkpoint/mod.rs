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
//! This module is the file; [`writer`] is the thread that writes it.

mod writer;

use std::path::{Path, PathBuf};

use hrrtc_core::contact::SourceCounters;
use hrrtc_core::planner::{SavedRoadmap, StoredConfig};
use hrrtc_proto::PlannerState;
use serde::{Deserialize, Serialize};

use crate::params::PlannerParams;
pub use writer::{spawn, Checkpointer, Growth, Update};

const MAGIC: &[u8; 8] = b"HRRTC-CK";
// 2: node sources. 3: the scene digest covers the scene's mesh files, so a
// checkpoint of format 2 would be refused as another scene.
const FORMAT: u32 = 3;
const HEADER: usize = 8 + 4 + 8 + 8;
/// The largest checkpoint read back: 10⁸ nodes (the node cap's maximum)
/// with their edges are about 3.6 GB.
pub const MAX_CHECKPOINT_BYTES: u64 = 4 << 30;
/// What a node takes in a checkpoint at most, with its share of edges: 36
/// bytes for its configuration, one for its source, and 11 an edge (the
/// shipped scenes' roadmaps have 2 edges a node; room is left for 8).
const BYTES_PER_NODE: u64 = 36 + 1 + 8 * 11;

/// The largest checkpoint a run capped at `max_nodes` nodes can write: a
/// larger file is refused before it is read.
pub fn max_bytes(max_nodes: usize) -> u64 {
    (HEADER as u64 + (1 << 20) + BYTES_PER_NODE * max_nodes as u64).min(MAX_CHECKPOINT_BYTES)
}

/// What a run is, as the checkpoint records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunHeader {
    pub scene_name: String,
    /// The scene file, as the daemon opened it.
    pub scene_path: PathBuf,
    /// FNV-1a 64 of the scene file's bytes, then of each mesh file's it
    /// loads (`scene::scene_digest`).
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
    Format { path: PathBuf, why: FormatError },
    #[error("cannot write checkpoint {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Why bytes are not a checkpoint this hrrtcd reads.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    #[error("no checkpoint header")]
    NoHeader,
    #[error("format {found}, this hrrtcd reads {FORMAT}")]
    Format { found: u64 },
    #[error("{payload} payload bytes, the header says {header}")]
    Length { payload: usize, header: u64 },
    #[error("the payload does not match its hash")]
    Hash,
    #[error("undecodable payload: {0}")]
    Undecodable(rmp_serde::decode::Error),
    #[error("elapsed_s {0} is not a planning time")]
    Elapsed(f64),
    #[error("one node source per node expected")]
    Sources,
    #[error("the saved solution is not a path")]
    Solution,
    #[error("it holds {nodes} nodes, more than the {max} nodes --max-nodes allows; resume with a larger --max-nodes")]
    TooManyNodes { nodes: usize, max: usize },
}

/// FNV-1a, 64 bits: a cheap check that the payload is the one written, not
/// a defence against someone who can write the file.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_from(0xcbf2_9ce4_8422_2325, bytes)
}

/// FNV-1a 64 of `bytes` following bytes whose hash is `h`.
pub fn fnv1a_from(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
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

    pub fn from_bytes(bytes: &[u8]) -> Result<Checkpoint, FormatError> {
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return Err(FormatError::NoHeader);
        }
        let word = |at: usize, n: usize| {
            bytes[at..at + n]
                .iter()
                .fold(0u64, |a, &b| a << 8 | u64::from(b))
        };
        let format = word(8, 4);
        if format != u64::from(FORMAT) {
            return Err(FormatError::Format { found: format });
        }
        let (len, hash) = (word(12, 8), word(20, 8));
        let payload = &bytes[HEADER..];
        if payload.len() as u64 != len {
            return Err(FormatError::Length {
                payload: payload.len(),
                header: len,
            });
        }
        if fnv1a(payload) != hash {
            return Err(FormatError::Hash);
        }
        let c: Checkpoint = rmp_serde::from_slice(payload).map_err(FormatError::Undecodable)?;
        c.check()?;
        Ok(c)
    }

    /// What the hash cannot vouch for (it is no defence against whoever can
    /// write the file): numbers and lengths a resume relies on. The roadmap
    /// itself is checked when it is put back.
    fn check(&self) -> Result<(), FormatError> {
        if !(self.elapsed_s.is_finite() && (0.0..=1.0e9).contains(&self.elapsed_s)) {
            return Err(FormatError::Elapsed(self.elapsed_s));
        }
        if self.roadmap.sources.len() != self.roadmap.nodes.len() {
            return Err(FormatError::Sources);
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
                return Err(FormatError::Solution);
            }
        }
        Ok(())
    }

    /// The checkpoint at `path` of a run capped at `max_nodes` nodes;
    /// `Ok(None)` when there is none. A file larger than such a run can
    /// write ([`max_bytes`]) is refused before it is read, and one that
    /// holds more nodes after it is decoded.
    pub fn load(path: &Path, max_nodes: usize) -> Result<Option<Checkpoint>, CheckpointError> {
        match std::fs::symlink_metadata(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            _ => {}
        }
        let bytes =
            hrrtc_core::files::read_regular(path, max_bytes(max_nodes)).map_err(|source| {
                CheckpointError::Read {
                    path: path.to_owned(),
                    source,
                }
            })?;
        let format = |why| CheckpointError::Format {
            path: path.to_owned(),
            why,
        };
        let c = Checkpoint::from_bytes(&bytes).map_err(format)?;
        let nodes = c.roadmap.nodes.len();
        if nodes > max_nodes {
            return Err(format(FormatError::TooManyNodes {
                nodes,
                max: max_nodes,
            }));
        }
        Ok(Some(c))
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
            .to_string()
            .contains("hash"));
        let mut later = bytes;
        later[11] = 9;
        assert!(Checkpoint::from_bytes(&later)
            .unwrap_err()
            .to_string()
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
