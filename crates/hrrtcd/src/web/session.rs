//! One WebSocket client. What it sends is checked before it goes on:
//! device states must decode as the protocol's DeviceState and come from the
//! tab that holds the device; control requests go to the daemon, whose reply
//! comes back on topic `reply` (an error reply when the gateway cannot pass
//! a request on). What it receives waits in its mailbox, and is flushed at
//! most every [`FLUSH_EVERY`]; a client that takes nothing for [`SEND_TIMEOUT`]
//! is closed, and so is one that sends nothing for [`IDLE_TIMEOUT`], or that
//! a newcomer finds silent longest when every place is taken ([`places`]).
//!
//! [`places`]: super::places

use std::sync::Arc;
use std::time::Instant;

use futures_util::{SinkExt, StreamExt};
use hrrtc_proto::ErrorCode;
use tokio::sync::OwnedSemaphorePermit;
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;
use tokio_tungstenite::tungstenite::{Error, Message};
use tokio_tungstenite::WebSocketStream;

use super::bridge::ControlRequest;
use super::envelope::unwrap;
use super::mailbox::Mailbox;
use super::places::{Reservation, IDLE_TIMEOUT};
use super::replay::Replay;
use super::{Counters, Hub, FLUSH_EVERY, MAX_INBOUND, SEND_TIMEOUT};

/// A tab that sent no device state for this long no longer holds the
/// device, and another may take it.
const DRIVER_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(1);

/// A client's place in the gateway, given back however the session ends
/// (closed, failed, or dropped with the runtime).
struct Place {
    hub: Arc<Hub>,
    id: u64,
    _permit: OwnedSemaphorePermit,
    _reservation: Reservation,
}

impl Drop for Place {
    fn drop(&mut self) {
        crate::latest::lock(&self.hub.mailboxes).retain(|m| m.id != self.id);
        self.hub
            .counters
            .clients
            .fetch_sub(1, std::sync::atomic::Ordering::Relaxed);
        let mut driver = crate::latest::lock(&self.hub.driver);
        if driver.is_some_and(|(d, _)| d == self.id) {
            *driver = None;
        }
        tracing::debug!(client = self.id, "web client gone");
    }
}

/// A client's WebSocket: messages of at most [`MAX_INBOUND`] bytes in, and
/// at most four protocol frames waiting to be written out.
pub fn config() -> WebSocketConfig {
    WebSocketConfig::default()
        .max_message_size(Some(MAX_INBOUND))
        .max_frame_size(Some(MAX_INBOUND))
        .read_buffer_size(16 * 1024)
        .write_buffer_size(0)
        .max_write_buffer_size(4 * hrrtc_proto::MAX_FRAME_BYTES)
}

pub async fn run(
    ws: WebSocketStream<Replay>,
    hub: Arc<Hub>,
    id: u64,
    streams: bool,
    permit: OwnedSemaphorePermit,
    reservation: Reservation,
) {
    let mailbox = Arc::new(Mailbox::new(id, hub.counters.clone()));
    Counters::add(&hub.counters.accepted);
    Counters::add(&hub.counters.clients);
    if streams {
        crate::latest::lock(&hub.mailboxes).push(mailbox.clone());
    }
    let holder = reservation.holder.clone();
    let _place = Place {
        hub: hub.clone(),
        id,
        _permit: permit,
        _reservation: reservation,
    };
    tracing::debug!(client = id, streams, "web client connected");

    let (mut sink, mut source) = ws.split();
    let writer = async {
        loop {
            mailbox.notify.notified().await;
            let started = Instant::now();
            for message in mailbox.take() {
                let sent =
                    tokio::time::timeout(SEND_TIMEOUT, sink.send(Message::Binary(message.into())));
                match sent.await {
                    Ok(Ok(())) => {}
                    Ok(Err(_)) => return,
                    Err(_) => {
                        tracing::info!(client = id, "web client takes nothing: closed");
                        Counters::add(&hub.counters.closed);
                        return;
                    }
                }
            }
            tokio::time::sleep_until((started + FLUSH_EVERY).into()).await;
        }
    };
    let reader = async {
        while let Some(message) = source.next().await {
            if matches!(message, Ok(Message::Binary(_))) {
                holder.heard();
            }
            match message {
                Ok(Message::Binary(bytes)) => inbound(&hub, &mailbox, &bytes),
                Ok(Message::Close(_)) => return,
                Ok(Message::Ping(_) | Message::Pong(_) | Message::Frame(_)) => {}
                Ok(Message::Text(_)) => {
                    tracing::info!(client = id, "web client sent text: closed");
                    Counters::add(&hub.counters.closed);
                    return;
                }
                // Broken or oversized frames break the rules; a tab that
                // went away without a close does not.
                Err(
                    e @ (Error::Capacity(_)
                    | Error::Protocol(_)
                    | Error::Utf8(_)
                    | Error::AttackAttempt),
                ) => {
                    tracing::info!(client = id, "web client closed: {e}");
                    Counters::add(&hub.counters.closed);
                    return;
                }
                Err(_) => return,
            }
        }
    };
    // Silent too long: closed, as when a newcomer needs the place.
    let silent = async {
        loop {
            let deadline = holder.last_heard() + IDLE_TIMEOUT;
            if Instant::now() >= deadline {
                tracing::info!(client = id, "web client silent {IDLE_TIMEOUT:?}: closed");
                return;
            }
            tokio::time::sleep_until(deadline.into()).await;
        }
    };
    tokio::select! {
        () = writer => {}
        () = reader => {}
        () = silent => Counters::add(&hub.counters.closed),
        () = holder.evicted.notified() => Counters::add(&hub.counters.closed),
    }
}

/// Whether client `id` may drive: it holds the device, or nobody has for
/// [`DRIVER_TIMEOUT`].
fn take_the_device(hub: &Hub, id: u64) -> bool {
    let mut driver = crate::latest::lock(&hub.driver);
    let now = Instant::now();
    match *driver {
        Some((d, last)) if d != id && now.duration_since(last) < DRIVER_TIMEOUT => false,
        _ => {
            *driver = Some((id, now));
            true
        }
    }
}

fn inbound(hub: &Hub, mailbox: &Arc<Mailbox>, message: &[u8]) {
    let drop = || Counters::add(&hub.counters.dropped_in);
    let Ok((topic, payload)) = unwrap(message) else {
        return drop();
    };
    match topic {
        "device" => {
            let valid = hrrtc_proto::decode::<hrrtc_proto::DeviceState>(payload).is_ok();
            if !(valid && take_the_device(hub, mailbox.id)) {
                return drop();
            }
            if hub.devices.try_send(payload.to_vec()).is_err() {
                drop();
            }
        }
        "control" if payload.len() > hrrtc_proto::MAX_FRAME_BYTES => {
            drop();
            mailbox.refuse(&[], ErrorCode::BadRequest, "a request is at most 64 KiB");
        }
        "control" => {
            let request = ControlRequest {
                payload: payload.to_vec(),
                reply_to: mailbox.clone(),
            };
            if let Err(e) = hub.requests.try_send(request) {
                drop();
                let r = e.into_inner();
                mailbox.refuse(
                    &r.payload,
                    ErrorCode::Internal,
                    "the gateway is busy: ask again",
                );
            }
        }
        _ => drop(),
    }
}
