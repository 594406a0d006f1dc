//! The web gateway (`hrrtcd --web`): a browser front end served by the
//! daemon itself, and a WebSocket that carries the protocol's messages
//! (PROTOCOL.md section 15).
//!
//! The gateway is a protocol client like any other: a [`bridge`] thread
//! connects SUB, REQ and PUB sockets to the daemon's own endpoints and
//! relays between them and the browsers. The HTTP side runs as tokio tasks
//! on one runtime thread (`hrrtcd-web`):
//! - [`http`]: reads a request head, within limits, and answers it: the
//!   page's files ([`assets`]) or the upgrade to a WebSocket (the bytes
//!   already read handed on by [`replay`]);
//! - [`session`]: one WebSocket client; what arrives is checked and passed
//!   on, what leaves waits in a [`mailbox::Mailbox`] that keeps only the
//!   newest of each kind, so a slow tab loses messages, never the daemon's
//!   memory;
//! - [`envelope`]: the topic-then-message layout of a WebSocket message;
//! - [`places`]: who holds the WebSocket places, and who gives one up to a
//!   newcomer when they are full.

mod assets;
mod bridge;
mod envelope;
mod http;
mod mailbox;
mod places;
mod replay;
mod session;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use hrrtc_link::guard::Security;

use crate::endpoints::Endpoints;
use crate::shutdown::Shutdown;
use mailbox::Mailbox;

/// WebSocket clients at once; past them a newcomer closes the client
/// silent longest ([`places`]), or is answered 503.
pub const MAX_CLIENTS: usize = 16;
/// TCP connections at once, WebSocket or not (a page loads a few files in
/// parallel); more are closed at once.
pub const MAX_CONNECTIONS: usize = 64;
/// The longest WebSocket message a browser may send: a topic and one
/// protocol frame.
pub const MAX_INBOUND: usize = hrrtc_proto::MAX_FRAME_BYTES + 64;
/// How long a client may leave a message unsent (its receive window
/// closed) before it is closed.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(10);
/// How often at most a client is written to: every 16 ms (62.5 Hz), about
/// a display's rate; each flush sends every message waiting.
pub const FLUSH_EVERY: Duration = Duration::from_millis(16);

/// Where the gateway listens and where it finds three.js.
#[derive(Clone, Debug)]
pub struct WebConfig {
    pub listen: SocketAddr,
    /// A directory laid out as the npm package `three` (`build/`,
    /// `examples/jsm/`): Debian's `/usr/share/javascript/three`, or a
    /// `node_modules/three`.
    pub three: PathBuf,
}

/// Debian's `libjs-three`.
pub const DEFAULT_THREE: &str = "/usr/share/javascript/three";

/// How often the page says something on each of its WebSockets (a
/// `get_status`), so that it is never the silent client a newcomer closes.
pub const HEARTBEAT: Duration = Duration::from_secs(2);
pub use places::{EVICTABLE_AFTER, IDLE_TIMEOUT};

/// What the gateway counted, as the status's `web` key.
#[derive(Default)]
pub struct Counters {
    pub clients: AtomicU64,
    pub accepted: AtomicU64,
    pub refused: AtomicU64,
    pub closed: AtomicU64,
    pub dropped_in: AtomicU64,
    pub dropped_out: AtomicU64,
    pub device_states: AtomicU64,
}

impl Counters {
    pub fn snapshot(&self) -> hrrtc_proto::Web {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        hrrtc_proto::Web {
            clients: get(&self.clients),
            accepted: get(&self.accepted),
            refused: get(&self.refused),
            closed: get(&self.closed),
            dropped_in: get(&self.dropped_in),
            dropped_out: get(&self.dropped_out),
            device_states: get(&self.device_states),
        }
    }

    fn add(c: &AtomicU64) {
        c.fetch_add(1, Ordering::Relaxed);
    }
}

/// What the tasks and the bridge share.
pub(crate) struct Hub {
    pub counters: Arc<Counters>,
    pub mailboxes: Mutex<Vec<Arc<Mailbox>>>,
    /// Device states and control requests on their way to the bridge.
    pub devices: crossbeam_channel::Sender<Vec<u8>>,
    pub requests: crossbeam_channel::Sender<bridge::ControlRequest>,
    /// The client whose device states are passed on, and until when it
    /// holds the device without sending.
    pub driver: Mutex<Option<(u64, std::time::Instant)>>,
    pub three: PathBuf,
    /// Where the gateway listens: the only host its pages may name.
    pub listen: SocketAddr,
    /// One permit per WebSocket client, [`MAX_CLIENTS`] in all.
    pub places: Arc<tokio::sync::Semaphore>,
    /// The clients holding them.
    pub holders: places::Places,
}

/// Why the gateway cannot start.
#[derive(Debug, thiserror::Error)]
pub(crate) enum GatewayError {
    #[error("--web {listen}: cannot listen: {why}")]
    Listen {
        listen: SocketAddr,
        why: std::io::Error,
    },
    #[error(transparent)]
    Io(std::io::Error),
    #[error(transparent)]
    Link(#[from] hrrtc_link::LinkError),
}

/// A gateway bound and connected to the daemon's sockets, its threads not
/// started yet: whatever can fail but starting a thread has been done.
pub(crate) struct Gateway {
    pub address: SocketAddr,
    listener: std::net::TcpListener,
    hub: Arc<Hub>,
    bridge: bridge::Bridge,
}

impl Gateway {
    /// Binds `config.listen` and connects the bridge to `endpoints`.
    pub fn bind(
        config: &WebConfig,
        endpoints: &Endpoints,
        security: Security,
        counters: Arc<Counters>,
    ) -> Result<Gateway, GatewayError> {
        let listener =
            std::net::TcpListener::bind(config.listen).map_err(|why| GatewayError::Listen {
                listen: config.listen,
                why,
            })?;
        listener.set_nonblocking(true).map_err(GatewayError::Io)?;
        let address = listener.local_addr().map_err(GatewayError::Io)?;
        if !config.three.join(assets::THREE_MODULE).is_file() {
            tracing::warn!(
                dir = %config.three.display(),
                "three.js not found: the page will not draw; install it (apt install libjs-three, or npm install three) and pass --web-three"
            );
        }
        let (devices, device_states) = crossbeam_channel::bounded(bridge::DEVICE_QUEUE);
        let (requests, control_requests) = crossbeam_channel::bounded(bridge::CONTROL_QUEUE);
        let hub = Arc::new(Hub {
            counters,
            mailboxes: Mutex::default(),
            devices,
            requests,
            driver: Mutex::default(),
            three: config.three.clone(),
            listen: address,
            places: Arc::new(tokio::sync::Semaphore::new(MAX_CLIENTS)),
            holders: places::Places::default(),
        });
        let bridge = bridge::Bridge::connect(
            endpoints,
            security,
            hub.clone(),
            device_states,
            control_requests,
        )?;
        Ok(Gateway {
            address,
            listener,
            hub,
            bridge,
        })
    }

    /// Starts the gateway's two threads, the bridge and the tokio runtime
    /// of the HTTP side; they end when `shutdown` fires.
    pub fn spawn(self, shutdown: &Shutdown) -> std::io::Result<Vec<JoinHandle<()>>> {
        let Gateway {
            address,
            listener,
            hub,
            bridge,
        } = self;
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?;
        let mut threads = Vec::new();
        let stop = shutdown.clone();
        threads.push(
            std::thread::Builder::new()
                .name("hrrtcd-web-bridge".into())
                .spawn(move || bridge.run(&stop))?,
        );
        let stop = shutdown.clone();
        threads.push(
            std::thread::Builder::new()
                .name("hrrtcd-web".into())
                .spawn(move || runtime.block_on(http::serve(listener, hub, stop)))?,
        );
        tracing::info!(url = %format!("http://{address}/"), "web gateway listening");
        Ok(threads)
    }
}
