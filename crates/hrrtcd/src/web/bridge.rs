//! The gateway's protocol client: one thread with a SUB socket on the
//! daemon's publish endpoint, a REQ socket on its control endpoint and, once
//! a browser drives, a PUB socket on its device endpoint. It never blocks
//! on one of them: a control request in flight is polled beside the stream.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;
use hrrtc_link::guard::Security;
use hrrtc_link::socket::{self, Guarded, SocketOptions};
use hrrtc_proto::{ErrorCode, Topic};

use super::envelope::wrap;
use super::mailbox::{Kind, Mailbox};
use super::{GatewayError, Hub};
use crate::endpoints::Endpoints;
use crate::shutdown::Shutdown;

/// Device states waiting for the bridge; beyond, the newest are dropped
/// and counted (the daemon would keep only the newest anyway).
pub const DEVICE_QUEUE: usize = 64;
/// Control requests waiting for the bridge, from all clients.
pub const CONTROL_QUEUE: usize = 32;
/// A control request unanswered for this long is answered `internal` and
/// its socket replaced (PROTOCOL.md section 10: lazy pirate).
const CONTROL_TIMEOUT: Duration = Duration::from_secs(3);
/// Stream messages read before the inbound queues are looked at again.
const MAX_DRAIN: usize = 1024;

/// A control request from a client, and where its reply goes.
pub struct ControlRequest {
    pub payload: Vec<u8>,
    pub reply_to: Arc<Mailbox>,
}

pub struct Bridge {
    ctx: zmq::Context,
    endpoints: Endpoints,
    security: Security,
    hub: Arc<Hub>,
    devices: Receiver<Vec<u8>>,
    requests: Receiver<ControlRequest>,
    sub: Guarded,
    control: Guarded,
    device: Option<Guarded>,
    in_flight: Option<(ControlRequest, Instant)>,
}

fn options(security: &Security) -> SocketOptions {
    SocketOptions {
        security: security.clone(),
        // A roadmap batch and a second of feedback at device rate.
        queue: 2000,
        ..SocketOptions::client()
    }
}

impl Bridge {
    pub fn connect(
        endpoints: &Endpoints,
        security: Security,
        hub: Arc<Hub>,
        devices: Receiver<Vec<u8>>,
        requests: Receiver<ControlRequest>,
    ) -> Result<Bridge, GatewayError> {
        let ctx = zmq::Context::new();
        let sub = socket::connect(&ctx, zmq::SUB, &endpoints.publish, &options(&security))?;
        for topic in [Topic::Feedback, Topic::Status, Topic::Roadmap, Topic::Path] {
            sub.set_subscribe(topic.as_bytes())
                .map_err(hrrtc_link::socket_error(
                    "cannot subscribe on",
                    &endpoints.publish,
                ))?;
        }
        let control = socket::connect(&ctx, zmq::REQ, &endpoints.control, &options(&security))?;
        Ok(Bridge {
            ctx,
            endpoints: endpoints.clone(),
            security,
            hub,
            devices,
            requests,
            sub,
            control,
            device: None,
            in_flight: None,
        })
    }

    pub fn run(mut self, shutdown: &Shutdown) {
        // The SUB socket's poll is the tick: ZeroMQ cannot wait on the
        // signal's channel as well.
        while !shutdown.fired() {
            if socket::readable(&self.sub, Duration::from_millis(2)) {
                self.relay_stream();
            }
            self.pass_device_states();
            self.pass_control();
        }
    }

    /// Hands what the daemon published to every client's mailbox.
    fn relay_stream(&mut self) {
        for _ in 0..MAX_DRAIN {
            let Ok(Some(m)) = socket::recv(&self.sub, 2) else {
                return;
            };
            if !(m.complete() && m.parts == 2) {
                continue;
            }
            let kind = match Topic::from_frame(&m.frames[0]) {
                Some(Topic::Status) => Kind::Status,
                Some(Topic::Feedback) => Kind::Feedback,
                Some(Topic::Roadmap) => Kind::Roadmap,
                Some(Topic::Path) => Kind::Path,
                _ => continue,
            };
            let message = wrap(&m.frames[0], &m.frames[1]);
            let boxes = crate::latest::lock(&self.hub.mailboxes).clone();
            for b in boxes {
                b.put(kind, message.clone());
            }
        }
    }

    fn pass_device_states(&mut self) {
        while let Ok(payload) = self.devices.try_recv() {
            if self.device.is_none() {
                let options = SocketOptions {
                    immediate: true,
                    ..options(&self.security)
                };
                match socket::connect(&self.ctx, zmq::PUB, &self.endpoints.device, &options) {
                    Ok(s) => self.device = Some(s),
                    Err(e) => {
                        tracing::warn!("web: cannot open the device socket: {e}");
                        return;
                    }
                }
            }
            let Some(device) = &self.device else { return };
            let frames = [Topic::Device.as_bytes().to_vec(), payload];
            // A full queue (no daemon connection yet) drops the state: the
            // next one is newer anyway.
            if socket::send_frames(device, &frames).is_ok() {
                super::Counters::add(&self.hub.counters.device_states);
            }
        }
    }

    fn pass_control(&mut self) {
        if let Some((request, since)) = &self.in_flight {
            if socket::readable(&self.control, Duration::ZERO) {
                match socket::recv(&self.control, 2) {
                    Ok(Some(m)) if m.complete() && m.parts == 1 => request
                        .reply_to
                        .put(Kind::Reply, wrap(b"reply", &m.frames[0])),
                    _ => request.reply_to.refuse(
                        &request.payload,
                        ErrorCode::Internal,
                        "the daemon's reply was not one frame",
                    ),
                }
                self.in_flight = None;
            } else if since.elapsed() >= CONTROL_TIMEOUT {
                request.reply_to.refuse(
                    &request.payload,
                    ErrorCode::Internal,
                    "the daemon did not answer in time",
                );
                self.in_flight = None;
                match socket::connect(
                    &self.ctx,
                    zmq::REQ,
                    &self.endpoints.control,
                    &options(&self.security),
                ) {
                    Ok(s) => self.control = s,
                    Err(e) => tracing::warn!("web: cannot reopen the control socket: {e}"),
                }
            }
            return;
        }
        if let Ok(request) = self.requests.try_recv() {
            match self.control.send(&request.payload[..], zmq::DONTWAIT) {
                Ok(()) => self.in_flight = Some((request, Instant::now())),
                Err(e) => {
                    tracing::debug!("web: control request not sent: {e}");
                    super::Counters::add(&self.hub.counters.dropped_in);
                    request.reply_to.refuse(
                        &request.payload,
                        ErrorCode::Internal,
                        "the gateway could not pass the request on",
                    );
                }
            }
        }
    }
}
