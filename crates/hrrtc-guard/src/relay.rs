//! One guarded connection: bytes from the untrusted side go through a ZMTP
//! [`Reader`] before they reach libzmq, bytes from libzmq go out as they are.

use std::time::Duration;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::time::Instant;

use super::zmtp::{Breach, Reader};

/// How a connection ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Ending {
    /// Either side closed, or failed.
    Closed,
    /// The untrusted side broke a limit.
    Breach(Breach),
    /// The untrusted side did not finish the handshake in time.
    HandshakeTimeout,
    /// The handshake was complete, but the socket had all its connections.
    Full,
}

/// What a relay tells the socket's admission of the untrusted side's
/// handshake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handshake {
    /// A step further: the greeting complete, or (CURVE) a HELLO that opens.
    Advanced,
    /// Complete. The answer says whether the connection may go on.
    Complete,
}

/// A ZMTP greeting's length.
const GREETING: usize = 64;

/// Bytes read at once from the untrusted side: each read is inspected and
/// forwarded whole, so this bounds what the guard holds per connection.
const CHUNK: usize = 16 * 1024;

/// A peer that takes nothing for this long (a zero TCP window, say) is
/// closed: otherwise its relay, and its connection slot, would wait on the
/// write for ever, even after libzmq gave the connection up.
pub const WRITE_STALL: Duration = Duration::from_secs(10);

/// Copies `from` to `to` until either ends or a write stalls.
pub async fn copy_bounded<R, W>(from: &mut R, to: &mut W)
where
    R: AsyncRead + Unpin,
    W: AsyncWrite + Unpin,
{
    let mut buf = vec![0u8; CHUNK];
    loop {
        let n = match from.read(&mut buf).await {
            Ok(0) | Err(_) => return,
            Ok(n) => n,
        };
        match tokio::time::timeout(WRITE_STALL, to.write_all(&buf[..n])).await {
            Ok(Ok(())) => {}
            _ => return,
        }
    }
}

/// Relays until either side ends. `report` hears the untrusted side's
/// handshake: its greeting, then its end, before that reaches the trusted
/// side; false at the end (the socket has its connections) ends the relay.
pub async fn relay<U, T>(
    untrusted: U,
    trusted: T,
    mut reader: Reader,
    handshake: Duration,
    mut report: impl FnMut(Handshake) -> bool,
) -> Ending
where
    U: AsyncRead + AsyncWrite + Unpin,
    T: AsyncRead + AsyncWrite + Unpin,
{
    let (mut ur, mut uw) = tokio::io::split(untrusted);
    let (mut tr, mut tw) = tokio::io::split(trusted);
    let inward = async {
        let deadline = Instant::now() + handshake;
        let (mut greeted, mut done, mut received) = (false, false, 0usize);
        let mut buf = vec![0u8; CHUNK];
        loop {
            let read = if reader.handshaken() {
                ur.read(&mut buf).await
            } else {
                match tokio::time::timeout_at(deadline, ur.read(&mut buf)).await {
                    Ok(r) => r,
                    Err(_) => return Ending::HandshakeTimeout,
                }
            };
            let n = match read {
                Ok(0) | Err(_) => return Ending::Closed,
                Ok(n) => n,
            };
            if let Err(b) = reader.feed(&buf[..n]) {
                return Ending::Breach(b);
            }
            received = received.saturating_add(n);
            if !greeted && received >= GREETING {
                greeted = true;
                report(Handshake::Advanced);
            }
            if !done && reader.handshaken() {
                done = true;
                if !report(Handshake::Complete) {
                    return Ending::Full;
                }
            }
            if tw.write_all(&buf[..n]).await.is_err() {
                return Ending::Closed;
            }
        }
    };
    let outward = async {
        copy_bounded(&mut tr, &mut uw).await;
        Ending::Closed
    };
    tokio::select! {
        e = inward => e,
        e = outward => e,
    }
}
