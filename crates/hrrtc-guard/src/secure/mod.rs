//! One CURVE connection, the server side ([`serve`]) or the client side
//! ([`dial`]): the guard does the CurveZMQ handshake with the network peer,
//! speaks NULL to libzmq behind it, and turns each frame into a boxed
//! MESSAGE command and back. The frames bound for libzmq still go through
//! the ZMTP [`Reader`](crate::zmtp::Reader) and its limits, now that the
//! guard sees them in the clear.

pub(crate) mod frames;
mod tunnel;

use std::collections::HashSet;
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::time::Instant;

use crate::curve::{self, KeyPair, Nonces, KEY};
use crate::relay::{Ending, Handshake};
use crate::zmtp::{frame, greeting, Breach, Rules, FLAG_COMMAND};
use frames::{null_handshake, primed_reader, read_command, read_greeting, Fail};
use tunnel::relay;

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

/// The server side of one connection: `outside` is the network peer,
/// `connect_inside` opens the way to libzmq once the peer is authenticated.
pub async fn serve<U, T, F>(
    mut outside: U,
    connect_inside: F,
    server: &CurveServer,
    rules: Rules,
    handshake: Duration,
    mut report: impl FnMut(Handshake) -> bool,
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
        report(Handshake::Advanced);
        let mut nonces = Nonces::default();
        let hello = read_command(&mut outside, HANDSHAKE_FRAME).await?;
        let c_t = curve::read_hello(&hello, &server.keys, &mut nonces)?;
        report(Handshake::Advanced);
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
    if !report(Handshake::Complete) {
        return Ending::Full;
    }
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
    mut report: impl FnMut(Handshake) -> bool,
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
    if !report(Handshake::Complete) {
        return Ending::Full;
    }
    let (sealer, opener) = curve::channel(&c_t, &s_t, false, nonces);
    relay(outside, inside, sealer, opener, reader, rules).await
}
