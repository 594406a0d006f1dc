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
}

/// Bytes read at once from the untrusted side: each read is inspected and
/// forwarded whole, so this bounds what the guard holds per connection.
const CHUNK: usize = 16 * 1024;

/// Relays until either side ends. `handshaken` is called once, when the
/// untrusted side's handshake is complete (a connection then stops being
/// one that a newcomer may evict).
pub async fn relay<U, T>(
    untrusted: U,
    trusted: T,
    mut reader: Reader,
    handshake: Duration,
    handshaken: impl FnOnce(),
) -> Ending
where
    U: AsyncRead + AsyncWrite + Unpin,
    T: AsyncRead + AsyncWrite + Unpin,
{
    let (mut ur, mut uw) = tokio::io::split(untrusted);
    let (mut tr, mut tw) = tokio::io::split(trusted);
    let inward = async {
        let deadline = Instant::now() + handshake;
        let mut handshaken = Some(handshaken);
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
            if reader.handshaken() {
                if let Some(f) = handshaken.take() {
                    f();
                }
            }
            if tw.write_all(&buf[..n]).await.is_err() {
                return Ending::Closed;
            }
        }
    };
    let outward = async {
        let _ = tokio::io::copy(&mut tr, &mut uw).await;
        Ending::Closed
    };
    tokio::select! {
        e = inward => e,
        e = outward => e,
    }
}
