//! The guard: a ZMTP-reading relay between every TCP peer and libzmq, so no
//! peer can make a process grow without bound.
//!
//! libzmq queues the frames of an unfinished message without limit (its
//! high-water mark counts whole messages, its maximum message size one
//! frame), and keeps every subscription a SUB sends: one peer sending empty
//! frames marked MORE, or distinct large subscriptions, made libzmq abort
//! with "out of memory". libzmq has no option for either, so the guard
//! enforces them in front of it (docs/DECISIONS.md, "The guard").
//!
//! - A bound socket ([`Front`]): libzmq binds an `ipc://` endpoint in a
//!   private directory, the guard listens on the TCP endpoint and relays
//!   each accepted connection to it.
//! - A connecting socket ([`Dial`]): libzmq connects to the guard's `ipc://`
//!   endpoint, and the guard dials the TCP peer for each connection.
//!
//! Either way the peer's bytes go through a [`zmtp::Reader`] before libzmq
//! sees them, and a connection that breaks a limit is closed and counted.
//! Connections are capped per socket and per peer address; a connection
//! that has spent half a second in its handshake is the first to go when
//! the cap is reached, so a flood of half-open connections cannot lock out
//! a real peer, nor a stream of new ones evict a real peer mid-handshake.
//! A peer that takes nothing for 10 s is closed.
//!
//! The relays run as tasks on one tokio runtime thread per process
//! (`hrrtc-guard`), never on the threads that own the sockets.

pub mod curve;
pub mod droplog;
mod relay;
mod secure;
pub mod zmtp;

use std::collections::{HashMap, VecDeque};
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

use tokio::net::{TcpListener, TcpStream, UnixListener, UnixStream};
use tokio::task::{AbortHandle, JoinSet};

pub use relay::Ending;
pub use secure::{CurveClient, CurveServer};
pub use zmtp::{Breach, Rules};

/// How a guarded socket's peers are authenticated.
#[derive(Clone, Debug, Default)]
pub enum Security {
    /// ZMTP's NULL mechanism: no authentication, no encryption.
    #[default]
    Null,
    /// CURVE, this side the server (a bound socket).
    Server(Arc<CurveServer>),
    /// CURVE, this side the client (a connecting socket).
    Client(Arc<CurveClient>),
}

/// Why a guard could not start.
#[derive(Debug, thiserror::Error)]
pub enum GuardError {
    #[error("{endpoint}: {reason}")]
    Endpoint { endpoint: String, reason: String },
    #[error("{what} {at}: {source}")]
    Io {
        what: &'static str,
        at: String,
        source: std::io::Error,
    },
}

/// Connection limits of one guarded socket, and its security.
#[derive(Clone)]
pub struct Limits {
    pub rules: Rules,
    pub security: Security,
    /// Connections open at once.
    pub max_connections: usize,
    /// Connections open at once from one address.
    pub max_per_peer: usize,
    /// How long a peer has for its greeting and handshake command.
    pub handshake: Duration,
}

/// What the guard of one socket has let in and refused.
#[derive(Debug, Default)]
pub struct Counters {
    pub accepted: AtomicU64,
    /// Connections turned away at the socket's or the address's cap.
    pub refused: AtomicU64,
    /// Connections still in their handshake, closed to make room.
    pub evicted: AtomicU64,
    pub handshake_timeouts: AtomicU64,
    pub greeting: AtomicU64,
    pub flags: AtomicU64,
    pub message_bytes: AtomicU64,
    pub message_parts: AtomicU64,
    pub command: AtomicU64,
    pub subscriptions: AtomicU64,
    pub authentication: AtomicU64,
}

impl Counters {
    fn breach(&self, b: Breach) -> &AtomicU64 {
        match b {
            Breach::Greeting => &self.greeting,
            Breach::Flags => &self.flags,
            Breach::MessageBytes => &self.message_bytes,
            Breach::MessageParts => &self.message_parts,
            Breach::Command => &self.command,
            Breach::Subscriptions => &self.subscriptions,
            Breach::Authentication => &self.authentication,
        }
    }

    /// The counts now.
    pub fn snapshot(&self) -> Counts {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        Counts {
            accepted: get(&self.accepted),
            refused: get(&self.refused),
            evicted: get(&self.evicted),
            handshake_timeouts: get(&self.handshake_timeouts),
            greeting: get(&self.greeting),
            flags: get(&self.flags),
            message_bytes: get(&self.message_bytes),
            message_parts: get(&self.message_parts),
            command: get(&self.command),
            subscriptions: get(&self.subscriptions),
            authentication: get(&self.authentication),
        }
    }
}

/// A copy of a [`Counters`] at one moment, or the sum of several; the
/// fields mean what the same fields of [`Counters`] mean.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub accepted: u64,
    pub refused: u64,
    pub evicted: u64,
    pub handshake_timeouts: u64,
    pub greeting: u64,
    pub flags: u64,
    pub message_bytes: u64,
    pub message_parts: u64,
    pub command: u64,
    pub subscriptions: u64,
    pub authentication: u64,
}

impl std::ops::Add for Counts {
    type Output = Counts;

    fn add(self, b: Counts) -> Counts {
        Counts {
            accepted: self.accepted + b.accepted,
            refused: self.refused + b.refused,
            evicted: self.evicted + b.evicted,
            handshake_timeouts: self.handshake_timeouts + b.handshake_timeouts,
            greeting: self.greeting + b.greeting,
            flags: self.flags + b.flags,
            message_bytes: self.message_bytes + b.message_bytes,
            message_parts: self.message_parts + b.message_parts,
            command: self.command + b.command,
            subscriptions: self.subscriptions + b.subscriptions,
            authentication: self.authentication + b.authentication,
        }
    }
}

/// The sum of several sockets' counts.
pub fn total<'a>(counters: impl IntoIterator<Item = &'a Counters>) -> Counts {
    counters
        .into_iter()
        .map(Counters::snapshot)
        .fold(Counts::default(), |a, b| a + b)
}

fn runtime() -> &'static tokio::runtime::Runtime {
    static RUNTIME: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    RUNTIME.get_or_init(|| {
        tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .max_blocking_threads(2)
            .thread_name("hrrtc-guard")
            .enable_io()
            .enable_time()
            .build()
            .expect("the guard's runtime starts (a thread and an epoll instance)")
    })
}

/// A directory only this user can enter, for the `ipc://` endpoint libzmq
/// and the guard share (a peer on this host cannot go round the guard).
struct PrivateDir(PathBuf);

impl PrivateDir {
    fn new() -> Result<PrivateDir, GuardError> {
        use std::os::unix::fs::DirBuilderExt;
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let base = std::env::temp_dir();
        for _ in 0..100 {
            let n = NEXT.fetch_add(1, Ordering::Relaxed);
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.subsec_nanos())
                .unwrap_or(0);
            let dir = base.join(format!("hrrtc-{}-{n}-{nanos:08x}", std::process::id()));
            match std::fs::DirBuilder::new().mode(0o700).create(&dir) {
                Ok(()) => return Ok(PrivateDir(dir)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(source) => {
                    return Err(GuardError::Io {
                        what: "cannot create",
                        at: dir.display().to_string(),
                        source,
                    })
                }
            }
        }
        Err(GuardError::Endpoint {
            endpoint: base.display().to_string(),
            reason: "no free name for a private directory".into(),
        })
    }

    fn socket(&self) -> PathBuf {
        self.0.join("zmq")
    }
}

impl Drop for PrivateDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The host and port of a `tcp://host:port` endpoint; `*` stands for every
/// address as host and for any free port as port, as in libzmq.
fn tcp_host_port(endpoint: &str) -> Result<(String, u16), GuardError> {
    let bad = |reason: &str| GuardError::Endpoint {
        endpoint: endpoint.to_string(),
        reason: reason.to_string(),
    };
    let rest = endpoint
        .strip_prefix("tcp://")
        .ok_or_else(|| bad("not a tcp:// endpoint"))?;
    if rest.contains(';') {
        return Err(bad("a source address (`src;dst`) is not supported"));
    }
    let (host, port) = rest
        .rsplit_once(':')
        .ok_or_else(|| bad("expected tcp://host:port"))?;
    let port = match port {
        "*" | "0" => 0,
        p => p
            .parse::<u16>()
            .ok()
            .filter(|&p| p != 0)
            .ok_or_else(|| bad("the port is not a number from 1 to 65535"))?,
    };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        return Err(bad("no host"));
    }
    let host = if host == "*" { "0.0.0.0" } else { host };
    Ok((host.to_string(), port))
}

fn endpoint_of(addr: SocketAddr) -> String {
    format!("tcp://{addr}")
}

/// How long a connection may take to complete its handshake before a
/// newcomer may take its slot: a real peer's takes milliseconds (a few
/// round trips), a half-open one never ends.
const EVICT_AFTER: Duration = Duration::from_millis(500);

/// Who holds which connection slot of one guarded socket.
#[derive(Default)]
struct Slots {
    open: usize,
    per_peer: HashMap<IpAddr, usize>,
    /// Connections in their handshake, oldest first.
    handshaking: VecDeque<(u64, Option<IpAddr>, AbortHandle, std::time::Instant)>,
    /// Evicted connections whose slot was given back when they were
    /// evicted, and whose task has not yet been dropped.
    evicted: std::collections::HashSet<u64>,
    next: u64,
}

impl Slots {
    fn release(&mut self, peer: Option<IpAddr>) {
        self.open -= 1;
        if let Some(peer) = peer {
            if let Some(n) = self.per_peer.get_mut(&peer) {
                *n -= 1;
                if *n == 0 {
                    self.per_peer.remove(&peer);
                }
            }
        }
    }
}

/// A slot held by one connection; dropping it (the connection ended or was
/// aborted) gives the slot back.
struct Slot {
    slots: Arc<Mutex<Slots>>,
    id: u64,
    peer: Option<IpAddr>,
}

impl Slot {
    fn handshaken(&self) {
        let mut s = lock(&self.slots);
        s.handshaking.retain(|(id, _, _, _)| *id != self.id);
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut s = lock(&self.slots);
        if s.evicted.remove(&self.id) {
            return;
        }
        s.handshaking.retain(|(id, _, _, _)| *id != self.id);
        s.release(self.peer);
    }
}

fn lock(m: &Mutex<Slots>) -> std::sync::MutexGuard<'_, Slots> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The state one guarded socket's accept loop shares with its relays.
struct Gate {
    limits: Limits,
    counters: Arc<Counters>,
    slots: Arc<Mutex<Slots>>,
    /// The socket's endpoint, for the log.
    what: String,
    log: Mutex<droplog::DropLog>,
}

impl Gate {
    /// Takes a slot for a connection from `peer`, evicting the oldest
    /// connection still in its handshake when the socket is full; `None`
    /// when the connection must be turned away.
    fn admit(&self, peer: Option<IpAddr>) -> Option<(Slot, u64)> {
        let mut s = lock(&self.slots);
        if let Some(p) = peer {
            if s.per_peer.get(&p).copied().unwrap_or(0) >= self.limits.max_per_peer {
                self.counters.refused.fetch_add(1, Ordering::Relaxed);
                self.log(&format_args!(
                    "{p} already has {} connections",
                    self.limits.max_per_peer
                ));
                return None;
            }
        }
        if s.open >= self.limits.max_connections {
            // Only a handshake that has had its chance is cut short: else a
            // stream of connections would evict a real peer mid-handshake
            // (the device socket holds one).
            let ripe = s
                .handshaking
                .front()
                .is_some_and(|(_, _, _, since)| since.elapsed() >= EVICT_AFTER);
            match ripe.then(|| s.handshaking.pop_front()).flatten() {
                // The slot is given back now, so this newcomer fits; the
                // evicted task's own `Slot` then leaves it alone.
                Some((id, old_peer, task, _)) => {
                    task.abort();
                    s.release(old_peer);
                    s.evicted.insert(id);
                    self.counters.evicted.fetch_add(1, Ordering::Relaxed);
                }
                None => {
                    self.counters.refused.fetch_add(1, Ordering::Relaxed);
                    self.log(&format_args!(
                        "a connection{} refused: the socket has its {} connections",
                        peer.map(|p| format!(" from {p}")).unwrap_or_default(),
                        self.limits.max_connections
                    ));
                    return None;
                }
            }
        }
        s.open += 1;
        if let Some(p) = peer {
            *s.per_peer.entry(p).or_default() += 1;
        }
        let id = s.next;
        s.next += 1;
        self.counters.accepted.fetch_add(1, Ordering::Relaxed);
        Some((
            Slot {
                slots: self.slots.clone(),
                id,
                peer,
            },
            id,
        ))
    }

    fn register(&self, id: u64, peer: Option<IpAddr>, task: AbortHandle) {
        lock(&self.slots)
            .handshaking
            .push_back((id, peer, task, std::time::Instant::now()));
    }

    fn ended(&self, ending: Ending) {
        match ending {
            Ending::Closed => {}
            Ending::HandshakeTimeout => {
                self.counters
                    .handshake_timeouts
                    .fetch_add(1, Ordering::Relaxed);
                self.log(&"a peer did not finish the handshake in time: connection closed");
            }
            Ending::Breach(b) => {
                self.counters.breach(b).fetch_add(1, Ordering::Relaxed);
                self.log(&format_args!(
                    "a peer broke the {b} limit: connection closed"
                ));
            }
        }
    }

    /// At most one line a second per socket (a flood must not flood the log).
    fn log(&self, reason: &dyn std::fmt::Display) {
        self.log
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .refused(&format_args!("{}: {reason}", self.what));
    }
}

/// How long a closing guard waits for its relays to pass on what libzmq
/// still sends (the reply to `shutdown`, say) once libzmq's side closes.
const FLUSH: Duration = Duration::from_millis(500);

/// Waits for `relays` to end, at most [`FLUSH`], then aborts the rest and
/// says so on `done`.
async fn flush(mut relays: JoinSet<()>, done: std::sync::mpsc::SyncSender<()>) {
    let _ =
        tokio::time::timeout(FLUSH, async { while relays.join_next().await.is_some() {} }).await;
    relays.abort_all();
    let _ = done.send(());
}

/// Closes a guard's accept loop when dropped: no new connections, open ones
/// get [`FLUSH`] to finish, and the drop returns once they have.
struct Closer {
    close: Option<tokio::sync::oneshot::Sender<()>>,
    done: std::sync::mpsc::Receiver<()>,
    task: Option<AbortHandle>,
}

impl Closer {
    #[allow(clippy::type_complexity)]
    fn new() -> (
        Closer,
        tokio::sync::oneshot::Receiver<()>,
        std::sync::mpsc::SyncSender<()>,
    ) {
        let (close, close_rx) = tokio::sync::oneshot::channel();
        let (done_tx, done) = std::sync::mpsc::sync_channel(1);
        (
            Closer {
                close: Some(close),
                done,
                task: None,
            },
            close_rx,
            done_tx,
        )
    }

    fn with(mut self, task: AbortHandle) -> Closer {
        self.task = Some(task);
        self
    }
}

impl Drop for Closer {
    fn drop(&mut self) {
        if let Some(close) = self.close.take() {
            let _ = close.send(());
        }
        let _ = self.done.recv_timeout(FLUSH + Duration::from_millis(100));
        if let Some(task) = &self.task {
            task.abort();
        }
    }
}

/// A guard's listening socket: TCP for a bound socket's peers, Unix for
/// the libzmq behind a connecting socket.
enum Listener {
    Tcp(TcpListener),
    Unix(UnixListener),
}

/// An accepted connection, and the peer's address when it has one.
enum Conn {
    Tcp(TcpStream),
    Unix(UnixStream),
}

impl Listener {
    async fn accept(&self) -> std::io::Result<(Conn, Option<IpAddr>)> {
        match self {
            Listener::Tcp(l) => l.accept().await.map(|(s, a)| (Conn::Tcp(s), Some(a.ip()))),
            Listener::Unix(l) => l.accept().await.map(|(s, _)| (Conn::Unix(s), None)),
        }
    }
}

/// Accepts connections on `listener` until the returned [`Closer`] is
/// dropped, admits each through `gate`, and runs `relay` on it as a task of
/// its own; the ending is counted.
fn accept_loop<R, F>(listener: Listener, gate: Arc<Gate>, relay: R) -> Closer
where
    R: Fn(Conn, Arc<Gate>, Slot) -> F + Send + 'static,
    F: std::future::Future<Output = Ending> + Send + 'static,
{
    let (closer, mut close, done) = Closer::new();
    let task = runtime()
        .spawn(async move {
            let mut relays = JoinSet::new();
            loop {
                tokio::select! {
                    _ = &mut close => break,
                    accepted = listener.accept() => {
                        let Ok((conn, peer)) = accepted else {
                            // Out of descriptors, say: wait rather than spin.
                            tokio::time::sleep(Duration::from_millis(10)).await;
                            continue;
                        };
                        let Some((slot, id)) = gate.admit(peer) else {
                            continue;
                        };
                        let g = gate.clone();
                        let run = relay(conn, gate.clone(), slot);
                        let task = relays.spawn(async move {
                            let ending = run.await;
                            g.ended(ending);
                        });
                        gate.register(id, peer, task);
                    }
                    Some(_) = relays.join_next(), if !relays.is_empty() => {}
                }
            }
            drop(listener);
            flush(relays, done).await;
        })
        .abort_handle();
    closer.with(task)
}

/// The guard in front of a bound socket: a TCP listener whose connections
/// are relayed to libzmq's private `ipc://` endpoint. Dropping it closes the
/// listener and every relayed connection.
pub struct Front {
    public: String,
    counters: Arc<Counters>,
    _closer: Closer,
    _dir: PrivateDir,
}

impl Front {
    /// A private `ipc://` endpoint for libzmq to bind before [`Front::start`].
    pub fn inner() -> Result<(String, InnerDir), GuardError> {
        let dir = PrivateDir::new()?;
        Ok((format!("ipc://{}", dir.socket().display()), InnerDir(dir)))
    }

    /// Listens on `endpoint` (`tcp://host:port`) and relays to the socket
    /// libzmq bound in `inner`.
    pub fn start(endpoint: &str, inner: InnerDir, limits: Limits) -> Result<Front, GuardError> {
        let (host, port) = tcp_host_port(endpoint)?;
        let rt = runtime();
        let listener = rt
            .block_on(TcpListener::bind((host.as_str(), port)))
            .map_err(|source| GuardError::Io {
                what: "cannot bind",
                at: endpoint.to_string(),
                source,
            })?;
        let public = listener
            .local_addr()
            .map(endpoint_of)
            .unwrap_or_else(|_| endpoint.to_string());
        let counters = Arc::new(Counters::default());
        let gate = Arc::new(Gate {
            limits,
            counters: counters.clone(),
            slots: Arc::default(),
            what: public.clone(),
            log: Mutex::new(droplog::DropLog::new("guard")),
        });
        let path = inner.0.socket();
        let closer = accept_loop(Listener::Tcp(listener), gate, move |conn, gate, slot| {
            let path = path.clone();
            async move {
                let Conn::Tcp(stream) = conn else {
                    return Ending::Closed;
                };
                let _ = stream.set_nodelay(true);
                let l = &gate.limits;
                match &l.security {
                    Security::Server(server) => {
                        secure::serve(
                            stream,
                            UnixStream::connect(&path),
                            server,
                            l.rules,
                            l.handshake,
                            || slot.handshaken(),
                        )
                        .await
                    }
                    _ => {
                        let Ok(inside) = UnixStream::connect(&path).await else {
                            return Ending::Closed;
                        };
                        relay::relay(
                            stream,
                            inside,
                            zmtp::Reader::new(l.rules),
                            l.handshake,
                            || slot.handshaken(),
                        )
                        .await
                    }
                }
            }
        });
        Ok(Front {
            public,
            counters,
            _closer: closer,
            _dir: inner.0,
        })
    }

    /// The TCP endpoint peers connect to, its port resolved.
    pub fn endpoint(&self) -> &str {
        &self.public
    }

    pub fn counters(&self) -> &Arc<Counters> {
        &self.counters
    }
}

/// The private directory of a bound socket's `ipc://` endpoint, handed from
/// [`Front::inner`] to [`Front::start`].
pub struct InnerDir(PrivateDir);

/// The guard behind a connecting socket: libzmq connects to its private
/// `ipc://` endpoint, and each such connection is relayed to a fresh TCP
/// connection to the peer. When the peer cannot be reached the local
/// connection is closed, and libzmq tries again after its reconnect
/// interval.
pub struct Dial {
    inner: String,
    counters: Arc<Counters>,
    _closer: Closer,
    _dir: PrivateDir,
}

impl Dial {
    pub fn start(endpoint: &str, limits: Limits) -> Result<Dial, GuardError> {
        let (host, port) = tcp_host_port(endpoint)?;
        if port == 0 {
            return Err(GuardError::Endpoint {
                endpoint: endpoint.to_string(),
                reason: "a port is needed to connect".into(),
            });
        }
        let dir = PrivateDir::new()?;
        let path = dir.socket();
        let rt = runtime();
        let listener = {
            let _in_runtime = rt.enter();
            UnixListener::bind(&path).map_err(|source| GuardError::Io {
                what: "cannot bind",
                at: path.display().to_string(),
                source,
            })?
        };
        let counters = Arc::new(Counters::default());
        let gate = Arc::new(Gate {
            limits,
            counters: counters.clone(),
            slots: Arc::default(),
            what: endpoint.to_string(),
            log: Mutex::new(droplog::DropLog::new("guard")),
        });
        let closer = accept_loop(Listener::Unix(listener), gate, move |conn, gate, slot| {
            let host = host.clone();
            async move {
                let Conn::Unix(inside) = conn else {
                    return Ending::Closed;
                };
                let l = &gate.limits;
                let connect = TcpStream::connect((host.as_str(), port));
                let outside = match tokio::time::timeout(l.handshake, connect).await {
                    Ok(Ok(s)) => s,
                    _ => return Ending::Closed,
                };
                let _ = outside.set_nodelay(true);
                match &l.security {
                    Security::Client(client) => {
                        secure::dial(outside, inside, client, l.rules, l.handshake, || {
                            slot.handshaken()
                        })
                        .await
                    }
                    _ => {
                        relay::relay(
                            outside,
                            inside,
                            zmtp::Reader::new(l.rules),
                            l.handshake,
                            || slot.handshaken(),
                        )
                        .await
                    }
                }
            }
        });
        Ok(Dial {
            inner: format!("ipc://{}", path.display()),
            counters,
            _closer: closer,
            _dir: dir,
        })
    }

    /// The `ipc://` endpoint libzmq connects to.
    pub fn endpoint(&self) -> &str {
        &self.inner
    }

    pub fn counters(&self) -> &Arc<Counters> {
        &self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_read_as_libzmq_reads_them() {
        assert_eq!(
            tcp_host_port("tcp://127.0.0.1:5555").unwrap(),
            ("127.0.0.1".into(), 5555)
        );
        assert_eq!(tcp_host_port("tcp://*:*").unwrap(), ("0.0.0.0".into(), 0));
        assert_eq!(tcp_host_port("tcp://[::1]:7").unwrap(), ("::1".into(), 7));
        assert_eq!(
            tcp_host_port("tcp://hrrtcd:5556").unwrap(),
            ("hrrtcd".into(), 5556)
        );
        for bad in [
            "ipc:///tmp/x",
            "tcp://127.0.0.1",
            "tcp://:5",
            "tcp://a:70000",
            "tcp://a;b:5",
        ] {
            assert!(tcp_host_port(bad).is_err(), "{bad}");
        }
    }
}
