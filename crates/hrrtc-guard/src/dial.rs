//! The guard behind a connecting socket: libzmq connects to a private
//! `ipc://` endpoint, and each of its connections is relayed to a fresh TCP
//! connection to the peer.

use std::sync::{Arc, Mutex};

use tokio::net::{TcpStream, UnixListener};

use crate::accept::{accept_loop, Closer, Conn, Listener};
use crate::droplog::DropLog;
use crate::endpoint::{tcp_host_port, PrivateDir};
use crate::gate::Gate;
use crate::relay::{self, Ending};
use crate::{runtime, secure, zmtp, Counters, GuardError, Limits, Security};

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
            log: Mutex::new(DropLog::new("guard")),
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
                        secure::dial(outside, inside, client, l.rules, l.handshake, |event| {
                            slot.report(event)
                        })
                        .await
                    }
                    _ => {
                        relay::relay(
                            outside,
                            inside,
                            zmtp::Reader::new(l.rules),
                            l.handshake,
                            |event| slot.report(event),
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
