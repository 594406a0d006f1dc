//! Frames on a byte stream during a CURVE connection: the peer's greeting,
//! one frame at a time with its size bounded before its body is read, the
//! NULL handshake with libzmq behind the guard, and why a connection ended.

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};

use crate::curve::{self, CurveError};
use crate::relay::Ending;
use crate::zmtp::{greeting, Breach, Reader, Rules, FLAG_COMMAND, FLAG_LONG, FLAG_MORE};

/// Why a CURVE connection ends early.
pub(crate) enum Fail {
    /// Either side closed, or failed: nothing to count.
    Closed,
    /// The network peer broke a rule.
    Breach(Breach),
}

impl From<std::io::Error> for Fail {
    fn from(_: std::io::Error) -> Fail {
        Fail::Closed
    }
}

impl From<CurveError> for Fail {
    fn from(_: CurveError) -> Fail {
        Fail::Breach(Breach::Authentication)
    }
}

impl From<Fail> for Ending {
    fn from(f: Fail) -> Ending {
        match f {
            Fail::Closed => Ending::Closed,
            Fail::Breach(b) => Ending::Breach(b),
        }
    }
}

/// The minor version of a peer's greeting for `mechanism`.
pub(crate) fn read_greeting(g: &[u8; 64], mechanism: &[u8]) -> Result<u8, Fail> {
    let field = &g[12..32];
    let ok = g[0] == 0xff
        && g[9] & 1 == 1
        && g[10] >= 3
        && field.starts_with(mechanism)
        && field[mechanism.len()..].iter().all(|&b| b == 0);
    if ok {
        Ok(if g[10] > 3 { 1 } else { g[11].min(1) })
    } else {
        Err(Fail::Breach(Breach::Greeting))
    }
}

/// Reads one frame of at most `max` bytes: its flags and body. A larger
/// size is refused from the header, before any of the body is read.
pub(super) async fn read_frame<R: AsyncRead + Unpin>(
    r: &mut R,
    max: usize,
) -> Result<(u8, Vec<u8>), Fail> {
    let flags = r.read_u8().await?;
    if flags & !(FLAG_MORE | FLAG_LONG | FLAG_COMMAND) != 0 {
        return Err(Fail::Breach(Breach::Flags));
    }
    let size = if flags & FLAG_LONG != 0 {
        r.read_u64().await?
    } else {
        u64::from(r.read_u8().await?)
    };
    if size > max as u64 {
        return Err(Fail::Breach(if flags & FLAG_COMMAND != 0 {
            Breach::Command
        } else {
            Breach::MessageBytes
        }));
    }
    let mut body = vec![0u8; size as usize];
    r.read_exact(&mut body).await?;
    Ok((flags, body))
}

/// A command frame from the network peer during the handshake; an ERROR
/// (a refused key) counts as an authentication failure.
pub(super) async fn read_command<R: AsyncRead + Unpin>(
    r: &mut R,
    max: usize,
) -> Result<Vec<u8>, Fail> {
    let (flags, body) = read_frame(r, max).await?;
    if flags & FLAG_COMMAND == 0 {
        return Err(Fail::Breach(Breach::Command));
    }
    if let Some(reason) = curve::error_reason(&body) {
        tracing::warn!("the CURVE peer refused the handshake: {reason}");
        return Err(Fail::Breach(Breach::Authentication));
    }
    Ok(body)
}

/// The metadata of libzmq's NULL READY: the greeting and READY it sends.
pub(super) async fn null_handshake<T: AsyncRead + AsyncWrite + Unpin>(
    inside: &mut T,
    minor: u8,
    as_server: bool,
) -> Result<Vec<u8>, Fail> {
    inside
        .write_all(&greeting(b"NULL", as_server, minor))
        .await?;
    let mut g = [0u8; 64];
    inside.read_exact(&mut g).await?;
    read_greeting(&g, b"NULL")?;
    let (flags, body) = read_frame(inside, 64 * 1024).await?;
    match body.strip_prefix(b"\x05READY") {
        Some(meta) if flags & FLAG_COMMAND != 0 => Ok(meta.to_vec()),
        _ => Err(Fail::Closed),
    }
}

/// The rules' Reader, primed with the NULL greeting and READY libzmq is
/// given, so that it then reads the frames that follow.
pub(super) fn primed_reader(rules: Rules, minor: u8, ready: &[u8]) -> Result<Reader, Fail> {
    let mut reader = Reader::new(Rules {
        mechanism: b"NULL",
        ..rules
    });
    reader
        .feed(&greeting(b"NULL", false, minor))
        .and_then(|()| reader.feed(ready))
        .map_err(Fail::Breach)?;
    Ok(reader)
}
