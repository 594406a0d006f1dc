//! A control client: a REQ socket on the daemon's control endpoint, one
//! request at a time, replies matched to their request's `id`. A reply that
//! does not come within the timeout costs only the socket, which is replaced
//! (ZeroMQ's lazy pirate pattern, PROTOCOL.md section 10); whether to send
//! again is the caller's choice, since not every command is idempotent.

use std::time::Duration;

use hrrtc_proto::{
    decode, encode, Command, ErrorCode, HelloInfo, Reply, Request, Response, PROTOCOL_VERSION,
};

use crate::guard::Security;
use crate::socket::{self, Guarded, SocketOptions};
use crate::{socket_error, LinkError};

pub struct ControlClient {
    ctx: zmq::Context,
    endpoint: String,
    security: Security,
    socket: Guarded,
    timeout: Duration,
    next_id: u64,
}

impl ControlClient {
    pub fn connect(
        ctx: &zmq::Context,
        endpoint: &str,
        timeout: Duration,
    ) -> Result<ControlClient, LinkError> {
        Self::connect_with(ctx, endpoint, timeout, Security::Null)
    }

    /// A client that authenticates with `security` (CURVE keys).
    pub fn connect_with(
        ctx: &zmq::Context,
        endpoint: &str,
        timeout: Duration,
        security: Security,
    ) -> Result<ControlClient, LinkError> {
        Ok(ControlClient {
            ctx: ctx.clone(),
            endpoint: endpoint.to_string(),
            socket: Self::open(ctx, endpoint, &security)?,
            security,
            timeout,
            next_id: 1,
        })
    }

    fn open(ctx: &zmq::Context, endpoint: &str, security: &Security) -> Result<Guarded, LinkError> {
        let options = SocketOptions {
            security: security.clone(),
            ..SocketOptions::client()
        };
        socket::connect(ctx, zmq::REQ, endpoint, &options)
    }

    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// A fresh socket, for one left mid-exchange: a REQ socket that sent
    /// and got no reply cannot send again. Should opening fail, the next
    /// request reports it.
    fn reopen(&mut self) {
        if let Ok(s) = Self::open(&self.ctx, &self.endpoint, &self.security) {
            self.socket = s;
        }
    }

    /// Sends `frames` as one message and waits for one reply frame, decoded
    /// as a reply; for requests built by hand.
    pub fn raw(&mut self, frames: &[&[u8]]) -> Result<Reply, LinkError> {
        let endpoint = self.endpoint.clone();
        let exchanged = self
            .socket
            .send_multipart(frames.iter(), 0)
            .map_err(socket_error("cannot send to", &endpoint))
            .and_then(|()| {
                if socket::readable(&self.socket, self.timeout) {
                    self.socket
                        .recv_bytes(zmq::DONTWAIT)
                        .map_err(socket_error("cannot receive from", &endpoint))
                } else {
                    Err(LinkError::NoReply {
                        endpoint: endpoint.clone(),
                        timeout: self.timeout,
                    })
                }
            });
        let bytes = exchanged.inspect_err(|_| self.reopen())?;
        decode(&bytes).map_err(|e| LinkError::BadReply {
            endpoint,
            reason: e.to_string(),
        })
    }

    /// The daemon's reply to `command`, success or error.
    pub fn reply(&mut self, command: Command) -> Result<Reply, LinkError> {
        let id = self.next_id;
        self.next_id += 1;
        let bytes = encode(&Request { id, command })?;
        let reply = self.raw(&[&bytes])?;
        if reply.id != Some(id) && reply.id.is_some() {
            return Err(LinkError::BadReply {
                endpoint: self.endpoint.clone(),
                reason: format!("reply to id {:?}, expected {id}", reply.id),
            });
        }
        Ok(reply)
    }

    /// The result of `command`; an error reply is an error.
    pub fn request(&mut self, command: Command) -> Result<Response, LinkError> {
        let cmd = command.name();
        match self.reply(command)?.outcome {
            Ok(r) => Ok(r),
            Err(e) if e.code == ErrorCode::BadVersion => Err(LinkError::Version {
                theirs: "another version".into(),
                message: e.message,
            }),
            Err(e) => Err(LinkError::Refused {
                cmd,
                code: e.code,
                message: e.message,
            }),
        }
    }

    /// Says `hello`: checks that the daemon speaks this protocol version and
    /// returns its name and loaded scene.
    pub fn hello(&mut self, client: &str) -> Result<HelloInfo, LinkError> {
        let hello = Command::Hello {
            client: client.into(),
        };
        match self.request(hello)? {
            Response::Hello(info) if info.protocol == PROTOCOL_VERSION => Ok(info),
            Response::Hello(info) => Err(LinkError::Version {
                theirs: info.protocol.to_string(),
                message: format!("{} answered hello", info.server),
            }),
            other => Err(LinkError::BadReply {
                endpoint: self.endpoint.clone(),
                reason: format!("hello answered as {}", other.command()),
            }),
        }
    }
}

/// One request on a client of its own, for a program that sends a few.
pub fn request(endpoint: &str, command: Command, timeout: Duration) -> Result<Response, LinkError> {
    request_with(endpoint, command, timeout, Security::Null)
}

/// One request on a client of its own that authenticates with `security`.
pub fn request_with(
    endpoint: &str,
    command: Command,
    timeout: Duration,
    security: Security,
) -> Result<Response, LinkError> {
    ControlClient::connect_with(&zmq::Context::new(), endpoint, timeout, security)?.request(command)
}

/// `hello` on a client of its own.
pub fn hello(endpoint: &str, client: &str, timeout: Duration) -> Result<HelloInfo, LinkError> {
    hello_with(endpoint, client, timeout, Security::Null)
}

/// `hello` on a client of its own that authenticates with `security`.
pub fn hello_with(
    endpoint: &str,
    client: &str,
    timeout: Duration,
    security: Security,
) -> Result<HelloInfo, LinkError> {
    ControlClient::connect_with(&zmq::Context::new(), endpoint, timeout, security)?.hello(client)
}
