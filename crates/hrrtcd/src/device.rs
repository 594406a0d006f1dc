//! DeviceThread (paper, section IV.B): owns the SUB socket on which the
//! device publishes its state. Each time the socket is readable it drains
//! every waiting message, refuses and counts the bad ones, counts sequence
//! gaps, and hands only the newest valid state to the OperatorThread
//! through a latest-value slot, so a burst never queues work downstream.
//! It alone writes the device counters of the status.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use hrrtc_link::socket::{self, Received};
use hrrtc_link::DropLog;
use hrrtc_proto::{peek_seq, seq_gap, DecodeError, DeviceState, Dropped, Invalid, Problem};

use crate::latest::{lock, Latest};
use crate::scene::SceneSlot;
use crate::shutdown::Shutdown;
use crate::MAX_PARTS;

/// A device state and when it was read off the socket.
pub struct Arrival {
    pub state: DeviceState,
    pub at: Instant,
}

/// The device side's counters.
#[derive(Clone, Copy, Debug, Default)]
pub struct DeviceCounters {
    pub dropped: Dropped,
    /// Valid device states received.
    pub device_states: u64,
}

/// The counters as the DeviceThread keeps them, for the status to read.
#[derive(Default)]
pub struct DeviceCounts(Mutex<DeviceCounters>);

impl DeviceCounts {
    pub fn get(&self) -> DeviceCounters {
        *lock(&self.0)
    }

    fn write(&self) -> MutexGuard<'_, DeviceCounters> {
        lock(&self.0)
    }
}

/// What the DeviceThread is handed.
pub struct DeviceThread {
    pub socket: hrrtc_link::socket::Guarded,
    pub counts: Arc<DeviceCounts>,
    /// Positions are checked against its bounds.
    pub scene: SceneSlot,
    pub out: Arc<Latest<Arrival>>,
    pub shutdown: Shutdown,
}

/// How long a wait on the socket lasts before the stop signal is checked
/// (a ZeroMQ socket cannot wait on a channel too).
const TICK: Duration = Duration::from_millis(20);

/// The most messages read in one drain before the newest is handed on, so a
/// flood still lets states through.
const MAX_DRAIN: usize = 4096;

impl DeviceThread {
    pub fn run(self) {
        let DeviceThread {
            socket,
            counts,
            scene,
            out,
            shutdown,
        } = self;
        let mut log = DropLog::new("device");
        let mut previous_seq = None;
        while !shutdown.fired() {
            if !socket::readable(&socket, TICK) {
                continue;
            }
            let mut newest = None;
            for _ in 0..MAX_DRAIN {
                let received = match socket::recv(&socket, MAX_PARTS) {
                    Ok(Some(r)) => r,
                    Ok(None) => break,
                    Err(e) => {
                        log.refused(&format_args!("receive failed: {e}"));
                        break;
                    }
                };
                let accepted = accept(&scene, &received);
                // A state that arrived, refused or not, is not missing from the
                // sequence: gaps count only states that never came.
                let seq = match &accepted {
                    Ok(state) => Some(state.seq),
                    Err(refused) => refused.seq,
                };
                let gap = seq.map_or(0, |s| {
                    let gap = seq_gap(previous_seq, s);
                    previous_seq = Some(s);
                    gap
                });
                let mut c = counts.write();
                c.dropped.seq_gaps = c.dropped.seq_gaps.saturating_add(gap);
                match accepted {
                    Ok(state) => {
                        c.device_states += 1;
                        newest = Some(Arrival {
                            state,
                            at: Instant::now(),
                        });
                    }
                    Err(Refused { error, .. }) => {
                        c.dropped.count(&error);
                        log.refused(&error);
                    }
                }
            }
            if let Some(arrival) = newest {
                out.publish(arrival);
            }
        }
    }
}

/// A device state refused: why, and its `seq` when that could be read.
struct Refused {
    error: DecodeError,
    seq: Option<u64>,
}

/// The checks of PROTOCOL.md section 11, then the scene's bounds.
fn accept(scene: &SceneSlot, r: &Received) -> Result<DeviceState, Refused> {
    let state: DeviceState = r.stream().map_err(|error| {
        // A device message refused for its content still arrived; one on
        // another topic, or not in two frames, is not a device state.
        let seq = match (&error, &r.frames[..]) {
            (DecodeError::UnknownTopic { .. }, _) => None,
            (_, [_, payload]) if r.complete() => peek_seq(payload),
            _ => None,
        };
        Refused { error, seq }
    })?;
    let scene = scene.borrow().clone();
    if let Some(ctx) = scene {
        for (field, p) in [
            ("pose.position", &state.pose.position),
            ("handle.position", &state.handle.position),
        ] {
            if ctx.far_outside(p) {
                let error = DecodeError::Invalid {
                    kind: "device state",
                    source: Invalid {
                        field: field.into(),
                        problem: Problem::Inconsistent("far outside the scene's bounds"),
                    },
                };
                return Err(Refused {
                    error,
                    seq: Some(state.seq),
                });
            }
        }
    }
    Ok(state)
}
