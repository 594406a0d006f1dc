//! The replay operator: puts the handle where a recorded trajectory had it,
//! tick by tick (interpolating when the recording's clock differs from the
//! servo's), and holds the last pose after the end.

use hrrtc_core::Config;

use super::{Observation, Operator};
use crate::handle::HandCommand;
use crate::record::{HeaderError, RecordError, SampleError, Trajectory};

pub struct ReplayOperator {
    times: Vec<f64>,
    poses: Vec<Config>,
    next: usize,
    done: bool,
}

/// Two clocks agree on a tick when they are this close (s).
const SAME_TICK: f64 = 1.0e-7;

impl ReplayOperator {
    /// From a validated trajectory (see [`Trajectory::load`]); a pose that
    /// fails validation is an error, never a panic.
    pub fn new(t: &Trajectory) -> Result<ReplayOperator, RecordError> {
        let mut times = Vec::with_capacity(t.samples.len());
        let mut poses = Vec::with_capacity(t.samples.len());
        for (index, s) in t.samples.iter().enumerate() {
            let pose = s.handle_pose().map_err(|e| RecordError::Invalid {
                path: "replay".into(),
                index,
                problem: SampleError::Pose(e),
            })?;
            times.push(s.t);
            poses.push(pose);
        }
        if poses.is_empty() {
            return Err(RecordError::Header {
                path: "replay".into(),
                problem: HeaderError::NoSamples,
            });
        }
        Ok(ReplayOperator {
            times,
            poses,
            next: 0,
            done: false,
        })
    }

    /// The recorded handle pose at time `t`.
    pub fn pose_at(&mut self, t: f64) -> Config {
        while self.next + 1 < self.times.len() && self.times[self.next + 1] <= t + SAME_TICK {
            self.next += 1;
        }
        let i = self.next;
        if (self.times[i] - t).abs() <= SAME_TICK || i + 1 == self.times.len() || t < self.times[i]
        {
            if i + 1 == self.times.len() && t >= self.times[i] - SAME_TICK {
                self.done = true;
            }
            return self.poses[i];
        }
        let u = ((t - self.times[i]) / (self.times[i + 1] - self.times[i])) as hrrtc_core::Real;
        let (a, b) = (&self.poses[i], &self.poses[i + 1]);
        let p = a.translation.vector.lerp(&b.translation.vector, u);
        let q = a
            .rotation
            .try_slerp(&b.rotation, u, 1.0e-6)
            .unwrap_or(b.rotation);
        Config::from_parts(p.into(), q)
    }

    /// The first recorded handle pose (where a replaying arm starts).
    pub fn first(&self) -> Config {
        self.poses[0]
    }
}

impl Operator for ReplayOperator {
    fn act(&mut self, seen: &Observation) -> HandCommand {
        // The command is for the tick about to run, which ends at time + dt.
        HandCommand::Place(self.pose_at(seen.time + seen.dt as f64))
    }

    fn finished(&self) -> bool {
        self.done
    }
}
