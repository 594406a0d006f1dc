//! What a run did, put together when the daemon stops and written as JSON
//! beside the path: the final status, the path's facts and sources, and the
//! feedback and publishing counters.

use std::collections::BTreeMap;
use std::path::{Path as FsPath, PathBuf};
use std::sync::atomic::Ordering;

use hrrtc_proto::{Path, Status};
use serde::Serialize;

use crate::error::DaemonError;
use crate::operator::LinkReport;
use crate::planner::Solution;
use crate::prepared::Outputs;
use crate::publisher::PublishCounters;

/// What a run did, written as JSON when the daemon stops.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub server: String,
    /// The final status (counters, roadmap size, link, drops).
    pub status: Status,
    pub path_waypoints: Option<usize>,
    pub path_length: Option<f64>,
    /// Planning time until the solution (s).
    pub solution_time_s: Option<f64>,
    /// How many waypoints of the path came from each source, and of the
    /// path before shortcutting (the roadmap's own start–goal path).
    pub path_sources: Option<BTreeMap<&'static str, usize>>,
    pub raw_path_sources: Option<BTreeMap<&'static str, usize>>,
    /// Feedback messages handed to the publisher, and those it had no room for.
    pub feedback_sent: u64,
    pub feedback_dropped: u64,
    /// Messages published, and those the PUB socket refused.
    pub published: u64,
    pub publish_failed: u64,
    /// Where the path was written.
    pub path_file: Option<PathBuf>,
}

impl Summary {
    /// The summary of a run that has stopped.
    pub fn of(
        status: Status,
        solution: Option<&Solution>,
        link: &LinkReport,
        published: &PublishCounters,
    ) -> Summary {
        let path = solution.map(|s| &s.path);
        let (feedback_sent, feedback_dropped) = link.feedback();
        Summary {
            server: crate::control::SERVER.into(),
            status,
            path_waypoints: path.map(|p| p.waypoints.len()),
            path_length: path.map(|p| p.length),
            solution_time_s: path.map(|p| p.time_s),
            path_sources: solution.map(|s| tally(&s.sources)),
            raw_path_sources: solution.map(|s| tally(&s.raw_sources)),
            feedback_sent,
            feedback_dropped,
            published: published.sent.load(Ordering::Relaxed),
            publish_failed: published.failed.load(Ordering::Relaxed),
            path_file: None,
        }
    }

    /// Writes the path (if solved) and the summary where `outputs` says.
    pub fn write(mut self, outputs: &Outputs, path: Option<&Path>) -> Result<Summary, DaemonError> {
        match (&outputs.path, path) {
            (Some(out), Some(path)) => {
                write_json(out, path)?;
                tracing::info!(file = %out.display(), "path written");
                self.path_file = Some(out.clone());
            }
            // An earlier run's path beside this run's summary would be taken
            // for this run's.
            (Some(out), None) if std::fs::symlink_metadata(out).is_ok_and(|m| m.is_file()) => {
                match std::fs::remove_file(out) {
                    Ok(()) => {
                        tracing::info!(file = %out.display(), "no path: an earlier path file removed")
                    }
                    Err(e) => {
                        tracing::warn!(file = %out.display(), error = %e, "cannot remove an earlier path file")
                    }
                }
            }
            _ => {}
        }
        if let Some(out) = &outputs.summary {
            write_json(out, &self)?;
            tracing::info!(file = %out.display(), "summary written");
        }
        Ok(self)
    }
}

/// How many of `sources` are of each kind.
pub fn tally(sources: &[hrrtc_core::roadmap::NodeSource]) -> BTreeMap<&'static str, usize> {
    let mut t = BTreeMap::new();
    for s in sources {
        *t.entry(s.as_str()).or_default() += 1;
    }
    t
}

fn write_json<T: Serialize>(file: &FsPath, value: &T) -> Result<(), DaemonError> {
    let err = |source| DaemonError::Write {
        path: file.to_path_buf(),
        source,
    };
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| err(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
    hrrtc_core::files::write_atomic(file, (text + "\n").as_bytes()).map_err(err)
}
