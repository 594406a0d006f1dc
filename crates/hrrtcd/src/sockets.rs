//! The daemon's three sockets, bound before any thread starts, so that a
//! busy port is an error of `Daemon::start` there and then.

use std::sync::Arc;

use hrrtc_link::guard::{self, Security};
use hrrtc_link::socket::{self, Guarded, SocketOptions};

use crate::endpoints::Endpoints;
use crate::error::DaemonError;
use crate::prepared::Transport;

/// Receive queue of the device socket (messages): the DeviceThread drains it
/// to the newest, so this only bounds memory under a flood.
const DEVICE_QUEUE: i32 = 1000;
/// Send queue per subscriber (messages): a subscriber further behind than
/// this loses messages.
const PUBLISH_QUEUE: i32 = 1000;
const CONTROL_QUEUE: i32 = 100;

pub struct Sockets {
    pub device: Guarded,
    pub publish: Guarded,
    pub control: Guarded,
    /// Where they are bound, any `*` port resolved.
    pub endpoints: Endpoints,
}

impl Sockets {
    pub fn bind(
        ctx: &zmq::Context,
        e: &Endpoints,
        transport: &Transport,
    ) -> Result<Sockets, DaemonError> {
        let security = |device| {
            transport
                .curve
                .as_ref()
                .map_or(Security::Null, |c| c.security(device))
        };
        let options = |queue| SocketOptions {
            max_message: transport.max_frame,
            queue,
            immediate: false,
            max_connections: socket::MAX_CONNECTIONS,
            security: security(false),
        };
        // One device owns the link: while it is connected, others are
        // refused (and counted), so no intruder's pose is ever guided.
        let device_options = SocketOptions {
            max_connections: transport.max_devices,
            security: security(true),
            ..options(DEVICE_QUEUE)
        };
        let (device, device_at) = socket::bind(ctx, zmq::SUB, &e.device, &device_options)?;
        device
            .set_subscribe(hrrtc_proto::Topic::Device.as_bytes())
            .map_err(hrrtc_link::socket_error("cannot subscribe on", &e.device))
            .map_err(DaemonError::Link)?;
        let (publish, publish_at) =
            socket::bind(ctx, zmq::PUB, &e.publish, &options(PUBLISH_QUEUE))?;
        let (control, control_at) =
            socket::bind(ctx, zmq::ROUTER, &e.control, &options(CONTROL_QUEUE))?;
        let endpoints = Endpoints {
            device: device_at,
            publish: publish_at,
            control: control_at,
        };
        tracing::info!(
            device = %endpoints.device,
            publish = %endpoints.publish,
            control = %endpoints.control,
            "hrrtcd listening"
        );
        Ok(Sockets {
            device,
            publish,
            control,
            endpoints,
        })
    }

    /// The guards' counters (every endpoint is `tcp://`, behind a guard).
    pub fn guards(&self) -> Vec<Arc<guard::Counters>> {
        [&self.device, &self.publish, &self.control]
            .iter()
            .map(|s| s.guard_counters().clone())
            .collect()
    }
}
