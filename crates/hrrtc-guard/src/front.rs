//! The guard in front of a bound socket: a TCP listener whose connections
//! are relayed to the private `ipc://` endpoint that libzmq bound.

use std::sync::{Arc, Mutex};

use tokio::net::{TcpListener, UnixStream};

use crate::accept::{accept_loop, Closer, Conn, Listener};
use crate::droplog::DropLog;
use crate::endpoint::{endpoint_of, tcp_host_port, PrivateDir};
use crate::gate::Gate;
use crate::relay::{self, Ending};
use crate::{runtime, secure, zmtp, Counters, GuardError, Limits, Security};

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
            log: Mutex::new(DropLog::new("guard")),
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
                            |event| slot.report(event),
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
                            |event| slot.report(event),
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
