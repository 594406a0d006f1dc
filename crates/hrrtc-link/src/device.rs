//! A device publisher: the PUB socket a device connects to the daemon's
//! device endpoint. Sends never block (PUB drops for a peer that is not
//! keeping up), and the socket is `IMMEDIATE`, so a restarted daemon gets
//! fresh states rather than what piled up while it was away.

use hrrtc_proto::{encode_stream, DeviceState, Pose};

use crate::socket::{self, Guarded, SocketOptions};
use crate::LinkError;

pub struct DevicePublisher {
    socket: Guarded,
    next_seq: u64,
}

impl DevicePublisher {
    pub fn connect(ctx: &zmq::Context, endpoint: &str) -> Result<DevicePublisher, LinkError> {
        let options = SocketOptions {
            immediate: true,
            ..SocketOptions::client()
        };
        Self::connect_with(ctx, endpoint, &options)
    }

    /// A publisher with socket options of the caller's (CURVE keys, say).
    pub fn connect_with(
        ctx: &zmq::Context,
        endpoint: &str,
        options: &SocketOptions,
    ) -> Result<DevicePublisher, LinkError> {
        Ok(DevicePublisher {
            socket: socket::connect(ctx, zmq::PUB, endpoint, options)?,
            next_seq: 0,
        })
    }

    pub fn socket(&self) -> &zmq::Socket {
        &self.socket
    }

    /// Sends `state` as it is (its own `seq`); an invalid state is refused
    /// before it is sent.
    pub fn send(&self, state: &DeviceState) -> Result<(), LinkError> {
        let frames = encode_stream(state)?;
        socket::send_frames(&self.socket, &frames).map_err(|source| LinkError::Socket {
            what: "cannot publish on",
            endpoint: "the device socket".into(),
            source,
        })
    }

    /// Sends the part at rest at `pose`, numbered by this publisher; returns
    /// the `seq` used.
    pub fn send_resting(&mut self, t: f64, pose: Pose) -> Result<u64, LinkError> {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.send(&DeviceState::resting(seq, t, pose))?;
        Ok(seq)
    }
}
