//! One CURVE connection: the guard does the CurveZMQ handshake with the
//! network peer, speaks NULL to libzmq behind it, and turns each frame into
//! a boxed MESSAGE command and back. The frames bound for libzmq still go
//! through the ZMTP [`Reader`] and its limits, now that the guard sees them
//! in the clear.

use std::collections::HashSet;
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, BufReader};
use tokio::time::Instant;

use super::curve::{self, CurveError, KeyPair, Nonces, KEY};
use super::relay::Ending;
use super::zmtp::{frame, greeting, Breach, Reader, Rules, FLAG_COMMAND, FLAG_LONG, FLAG_MORE};

/// The server side of CURVE: its key pair and the client keys it lets in.
#[derive(Debug)]
pub struct CurveServer {
    pub keys: KeyPair,
    pub allowed: HashSet<[u8; KEY]>,
}

/// The client side: its key pair and the server key it expects.
#[derive(Debug)]
pub struct CurveClient {
    pub keys: KeyPair,
    pub server: [u8; KEY],
}

/// HELLO and WELCOME are 200 and 168 bytes; READY and INITIATE carry the
/// metadata, bounded by the rules' command size.
const HANDSHAKE_FRAME: usize = 512;
/// What a MESSAGE adds to the frame it carries: its name, the nonce, the
/// MAC and the flags byte.
const MESSAGE_OVERHEAD: usize = 8 + 8 + 16 + 1;

enum Fail {
    Closed,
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
fn read_greeting(g: &[u8; 64], mechanism: &[u8]) -> Result<u8, Fail> {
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
async fn read_frame<R: AsyncRead + Unpin>(r: &mut R, max: usize) -> Result<(u8, Vec<u8>), Fail> {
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
async fn read_command<R: AsyncRead + Unpin>(r: &mut R, max: usize) -> Result<Vec<u8>, Fail> {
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
async fn null_handshake<T: AsyncRead + AsyncWrite + Unpin>(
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
fn primed_reader(rules: Rules, minor: u8, ready: &[u8]) -> Result<Reader, Fail> {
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

/// After the handshakes: boxes libzmq's frames for the network and opens
/// the network's for libzmq, until either side ends.
async fn relay<U, T>(
    outside: U,
    inside: T,
    mut sealer: curve::Sealer,
    mut opener: curve::Opener,
    mut reader: Reader,
    rules: Rules,
) -> Ending
where
    U: AsyncRead + AsyncWrite + Unpin,
    T: AsyncRead + AsyncWrite + Unpin,
{
    let (or, mut ow) = tokio::io::split(outside);
    let (ir, mut iw) = tokio::io::split(inside);
    let (mut or, mut ir) = (BufReader::new(or), BufReader::new(ir));
    let max = rules.max_message.max(rules.max_command);
    let inward = async {
        loop {
            // libzmq sends MESSAGE in a plain frame, not a command frame.
            let (_, body) = read_frame(&mut or, max + MESSAGE_OVERHEAD).await?;
            if let Some(reason) = curve::error_reason(&body) {
                tracing::warn!("the CURVE peer closed the connection: {reason}");
                return Err(Fail::Closed);
            }
            let (flags, data) = opener.read_message(&body)?;
            let mut f = if flags & curve::COMMAND != 0 {
                FLAG_COMMAND
            } else {
                0
            };
            if flags & curve::MORE != 0 {
                f |= FLAG_MORE;
            }
            let bytes = frame(f, &data);
            reader.feed(&bytes).map_err(Fail::Breach)?;
            iw.write_all(&bytes).await?;
        }
    };
    let outward = async {
        loop {
            // libzmq's frames, bounded only so that a bug cannot ask for
            // terabytes.
            let (flags, body) = read_frame(&mut ir, 1 << 31).await?;
            let mut f = 0;
            if flags & FLAG_COMMAND != 0 {
                f |= curve::COMMAND;
            }
            if flags & FLAG_MORE != 0 {
                f |= curve::MORE;
            }
            let m = sealer.message(f, &body);
            // As libzmq frames it: a plain frame, the MORE flag inside the box.
            let bytes = frame(0, &m);
            let write = ow.write_all(&bytes);
            match tokio::time::timeout(super::relay::WRITE_STALL, write).await {
                Ok(r) => r?,
                // A peer that takes nothing (see `WRITE_STALL`).
                Err(_) => return Err(Fail::Closed),
            }
        }
    };
    let r: Result<(), Fail> = tokio::select! {
        r = inward => r,
        r = outward => r,
    };
    match r {
        Ok(()) => Ending::Closed,
        Err(f) => f.into(),
    }
}

/// The server side of one connection: `outside` is the network peer,
/// `connect_inside` opens the way to libzmq once the peer is authenticated.
pub async fn serve<U, T, F>(
    mut outside: U,
    connect_inside: F,
    server: &CurveServer,
    rules: Rules,
    handshake: Duration,
    handshaken: impl FnOnce(),
) -> Ending
where
    U: AsyncRead + AsyncWrite + Unpin,
    T: AsyncRead + AsyncWrite + Unpin,
    F: std::future::Future<Output = std::io::Result<T>>,
{
    let deadline = Instant::now() + handshake;
    let shake = async {
        outside.write_all(&greeting(b"CURVE", true, 1)).await?;
        let mut g = [0u8; 64];
        // A NULL peer (libzmq without keys) closes as soon as it reads the
        // mechanism: that is a refused greeting too.
        outside
            .read_exact(&mut g)
            .await
            .map_err(|_| Fail::Breach(Breach::Greeting))?;
        let minor = read_greeting(&g, b"CURVE")?;
        let mut nonces = Nonces::default();
        let hello = read_command(&mut outside, HANDSHAKE_FRAME).await?;
        let c_t = curve::read_hello(&hello, &server.keys, &mut nonces)?;
        let s_t = KeyPair::generate();
        let cookie = curve::cookie();
        let welcome = curve::welcome(&server.keys, &c_t, &s_t, &cookie);
        outside.write_all(&frame(FLAG_COMMAND, &welcome)).await?;
        let initiate = read_command(&mut outside, HANDSHAKE_FRAME + rules.max_command).await?;
        let (client, metadata) = curve::read_initiate(
            &initiate,
            &cookie,
            &server.keys.public,
            &s_t,
            &c_t,
            &mut nonces,
        )?;
        if !server.allowed.contains(&client) {
            let _ = outside
                .write_all(&frame(
                    FLAG_COMMAND,
                    &curve::error("client key not allowed"),
                ))
                .await;
            return Err(Fail::Breach(Breach::Authentication));
        }
        let mut inside = connect_inside.await?;
        let ready = frame(FLAG_COMMAND, &[&b"\x05READY"[..], &metadata].concat());
        let theirs = null_handshake(&mut inside, minor, false).await?;
        inside.write_all(&ready).await?;
        let reply = curve::ready(&s_t, &c_t, &theirs, &mut nonces);
        outside.write_all(&frame(FLAG_COMMAND, &reply)).await?;
        let reader = primed_reader(rules, minor, &ready)?;
        Ok::<_, Fail>((inside, s_t, c_t, nonces, reader))
    };
    let (inside, s_t, c_t, nonces, reader) = match tokio::time::timeout_at(deadline, shake).await {
        Err(_) => return Ending::HandshakeTimeout,
        Ok(Err(f)) => return f.into(),
        Ok(Ok(v)) => v,
    };
    handshaken();
    let (sealer, opener) = curve::channel(&s_t, &c_t, true, nonces);
    relay(outside, inside, sealer, opener, reader, rules).await
}

/// The client side of one connection: `inside` is libzmq, `outside` the
/// TCP connection to the CURVE server.
pub async fn dial<U, T>(
    mut outside: U,
    mut inside: T,
    client: &CurveClient,
    rules: Rules,
    handshake: Duration,
    handshaken: impl FnOnce(),
) -> Ending
where
    U: AsyncRead + AsyncWrite + Unpin,
    T: AsyncRead + AsyncWrite + Unpin,
{
    let deadline = Instant::now() + handshake;
    let shake = async {
        outside.write_all(&greeting(b"CURVE", false, 1)).await?;
        let mut g = [0u8; 64];
        outside.read_exact(&mut g).await?;
        let minor = read_greeting(&g, b"CURVE")?;
        let metadata = null_handshake(&mut inside, minor, true).await?;
        let mut nonces = Nonces::default();
        let c_t = KeyPair::generate();
        let hello = curve::hello(&c_t, &client.server, &mut nonces);
        outside.write_all(&frame(FLAG_COMMAND, &hello)).await?;
        let welcome = read_command(&mut outside, HANDSHAKE_FRAME).await?;
        let (s_t, cookie) = curve::read_welcome(&welcome, &c_t, &client.server)?;
        let initiate = curve::initiate(
            &client.keys,
            &c_t,
            &client.server,
            &s_t,
            &cookie,
            &metadata,
            &mut nonces,
        );
        outside.write_all(&frame(FLAG_COMMAND, &initiate)).await?;
        let ready = read_command(&mut outside, HANDSHAKE_FRAME + rules.max_command).await?;
        let theirs = curve::read_ready(&ready, &c_t, &s_t, &mut nonces)?;
        let ready = frame(FLAG_COMMAND, &[&b"\x05READY"[..], &theirs].concat());
        inside.write_all(&ready).await?;
        let reader = primed_reader(rules, minor, &ready)?;
        Ok::<_, Fail>((c_t, s_t, nonces, reader))
    };
    let (c_t, s_t, nonces, reader) = match tokio::time::timeout_at(deadline, shake).await {
        Err(_) => return Ending::HandshakeTimeout,
        Ok(Err(f)) => return f.into(),
        Ok(Ok(v)) => v,
    };
    handshaken();
    let (sealer, opener) = curve::channel(&c_t, &s_t, false, nonces);
    relay(outside, inside, sealer, opener, reader, rules).await
}
