//! DeviceThread (paper, section IV.B): owns the SUB socket on which the
//! device publishes its state. Each time the socket is readable it drains
//! every waiting message, refuses and counts the bad ones, counts sequence
//! gaps, and hands only the newest valid state to the OperatorThread
//! through a latest-value slot, so a burst never queues work downstream.

use std::sync::Arc;
use std::time::{Duration, Instant};

use hrrtc_link::socket::{self, Received};
use hrrtc_link::DropLog;
use hrrtc_proto::{decode_stream, peek_seq, seq_gap, DecodeError, DeviceState, Invalid, Problem};

use crate::latest::{lock, Latest};
use crate::shared::Shared;
use crate::MAX_PARTS;

/// A device state and when it was read.
pub struct Arrival {
    pub state: DeviceState,
    pub at: Instant,
}

/// How long a wait on the socket lasts before the stop flag is checked.
const TICK: Duration = Duration::from_millis(20);

/// The most messages read in one drain before the newest is handed on, so a
/// flood still lets states through.
const MAX_DRAIN: usize = 4096;

pub fn run(socket: zmq::Socket, shared: Arc<Shared>, out: Arc<Latest<Arrival>>) {
    let mut log = DropLog::new("device");
    let mut previous_seq = None;
    while !shared.stopping() {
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
            let (accepted, seq) = accept(&shared, &received);
            // A state that arrived, refused or not, is not missing from the
            // sequence: gaps count only states that never came.
            let gap = seq.map_or(0, |s| {
                let gap = seq_gap(previous_seq, s);
                previous_seq = Some(s);
                gap
            });
            let mut c = lock(&shared.device);
            c.dropped.seq_gaps = c.dropped.seq_gaps.saturating_add(gap);
            match accepted {
                Ok(state) => {
                    c.device_states += 1;
                    newest = Some(state);
                }
                Err(e) => {
                    c.dropped.count(&e);
                    log.refused(&e);
                }
            }
        }
        if let Some(state) = newest {
            out.publish(Arrival {
                state,
                at: Instant::now(),
            });
        }
    }
}

/// The checks of PROTOCOL.md section 11, then the scene's bounds; and the
/// message's `seq` when it can be read, refused or not.
fn accept(shared: &Shared, r: &Received) -> (Result<DeviceState, DecodeError>, Option<u64>) {
    if !r.complete() {
        let e = DecodeError::Undecodable {
            kind: "multipart message",
            reason: format!("{} frames, expected 2 (topic, payload)", r.parts),
        };
        return (Err(e), None);
    }
    match check(shared, r) {
        Ok(state) => {
            let seq = state.seq;
            (Ok(state), Some(seq))
        }
        Err((e, seq)) => (Err(e), seq),
    }
}

fn check(shared: &Shared, r: &Received) -> Result<DeviceState, (DecodeError, Option<u64>)> {
    let state: DeviceState = decode_stream(&r.frames).map_err(|e| {
        let seq = match (&e, &r.frames[..]) {
            (DecodeError::Invalid { .. }, [_, payload]) => peek_seq(payload),
            _ => None,
        };
        (e, seq)
    })?;
    if let Some(ctx) = shared.scene() {
        for (field, p) in [
            ("pose.position", &state.pose.position),
            ("handle.position", &state.handle.position),
        ] {
            if ctx.far_outside(p) {
                let e = DecodeError::Invalid {
                    kind: "device state",
                    source: Invalid {
                        field: field.into(),
                        problem: Problem::Inconsistent("far outside the scene's bounds"),
                    },
                };
                return Err((e, Some(state.seq)));
            }
        }
    }
    Ok(state)
}
