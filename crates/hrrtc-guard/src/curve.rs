//! CurveZMQ (RFC 26), ZMTP's CURVE mechanism: the handshake commands and
//! the encrypted MESSAGE command, as pure functions on command bodies (the
//! bytes after a ZMTP command frame's header). The guard runs them on the
//! network side of each connection; libzmq behind it speaks NULL.
//!
//! Keys: each side has a long-term key pair (C for the client, S for the
//! server) and makes a transient one per connection (C', S'). The client
//! must know S beforehand; the server learns C in INITIATE, vouched for by
//! a box from C, and checks it against its allow-list. Boxes are NaCl's
//! crypto_box (X25519, XSalsa20-Poly1305), MAC first, as libsodium writes
//! them.

use crypto_box::aead::{Aead, OsRng};
use crypto_box::{PublicKey, SalsaBox, SecretKey};

pub const KEY: usize = 32;
const MAC: usize = 16;
/// The size of the cookie the server hands out in WELCOME and must get
/// back in INITIATE (RFC 26: a 16-byte nonce and an 80-byte box). The guard
/// keeps each connection's state, so its cookie is 96 random bytes it
/// compares, rather than a box it opens.
pub const COOKIE: usize = 96;

/// A long-term or transient key pair.
#[derive(Clone)]
pub struct KeyPair {
    pub public: [u8; KEY],
    secret: SecretKey,
}

/// Shows the public key only: a secret key never reaches a log.
impl std::fmt::Debug for KeyPair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // In hex: Z85 is for key files, which the guard does not read.
        let public: String = self.public.iter().map(|b| format!("{b:02x}")).collect();
        f.debug_struct("KeyPair")
            .field("public", &public)
            .finish_non_exhaustive()
    }
}

impl KeyPair {
    pub fn generate() -> KeyPair {
        KeyPair::from_secret(SecretKey::generate(&mut OsRng).to_bytes())
    }

    pub fn from_secret(secret: [u8; KEY]) -> KeyPair {
        let secret = SecretKey::from_bytes(secret);
        KeyPair {
            public: secret.public_key().to_bytes(),
            secret,
        }
    }

    pub fn secret_bytes(&self) -> [u8; KEY] {
        self.secret.to_bytes()
    }

    /// The box between this key pair and `peer`'s public key.
    fn with(&self, peer: &[u8; KEY]) -> SalsaBox {
        SalsaBox::new(&PublicKey::from_bytes(*peer), &self.secret)
    }
}

/// Why a handshake or message was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveError {
    /// Not the command expected, or not its size.
    Malformed,
    /// A box that does not open: the wrong key, or tampered with.
    Box,
    /// A short nonce that did not increase (a replay).
    Nonce,
    /// INITIATE with another cookie than the one handed out.
    Cookie,
    /// A vouch that does not bind the client's keys to this server.
    Vouch,
}

fn nonce(prefix: &[u8], tail: &[u8]) -> crypto_box::Nonce {
    let mut n = [0u8; 24];
    n[..prefix.len()].copy_from_slice(prefix);
    n[prefix.len()..].copy_from_slice(tail);
    n.into()
}

fn seal(b: &SalsaBox, prefix: &[u8], tail: &[u8], plain: &[u8]) -> Vec<u8> {
    b.encrypt(&nonce(prefix, tail), plain)
        .expect("XSalsa20-Poly1305 encrypts any length a frame can have")
}

fn open(b: &SalsaBox, prefix: &[u8], tail: &[u8], boxed: &[u8]) -> Result<Vec<u8>, CurveError> {
    if boxed.len() < MAC {
        return Err(CurveError::Malformed);
    }
    b.decrypt(&nonce(prefix, tail), boxed)
        .map_err(|_| CurveError::Box)
}

fn random<const N: usize>() -> [u8; N] {
    use crypto_box::aead::rand_core::RngCore;
    let mut b = [0u8; N];
    OsRng.fill_bytes(&mut b);
    b
}

/// The body of the command `name` (length-prefixed), or `None`.
fn strip<'a>(body: &'a [u8], name: &[u8]) -> Option<&'a [u8]> {
    let rest = body.strip_prefix(&[name.len() as u8][..])?;
    rest.strip_prefix(name)
}

fn command(name: &[u8], parts: &[&[u8]]) -> Vec<u8> {
    let mut out = vec![name.len() as u8];
    out.extend_from_slice(name);
    for p in parts {
        out.extend_from_slice(p);
    }
    out
}

fn key_at(b: &[u8], at: usize) -> [u8; KEY] {
    b[at..at + KEY].try_into().expect("checked length")
}

/// Whether `body` is an ERROR command, and its reason.
pub fn error_reason(body: &[u8]) -> Option<String> {
    let rest = strip(body, b"ERROR")?;
    let (&len, reason) = rest.split_first()?;
    Some(String::from_utf8_lossy(&reason[..usize::from(len).min(reason.len())]).into_owned())
}

/// An ERROR command with `reason`.
pub fn error(reason: &str) -> Vec<u8> {
    let r = &reason.as_bytes()[..reason.len().min(255)];
    command(b"ERROR", &[&[r.len() as u8], r])
}

/// Short nonces: each side numbers the commands it sends from 1; a peer's
/// must increase strictly.
#[derive(Debug, Default)]
pub struct Nonces {
    sent: u64,
    received: u64,
}

impl Nonces {
    fn next(&mut self) -> [u8; 8] {
        self.sent += 1;
        self.sent.to_be_bytes()
    }

    fn check(&mut self, tail: &[u8]) -> Result<(), CurveError> {
        let n = u64::from_be_bytes(tail.try_into().map_err(|_| CurveError::Malformed)?);
        if n <= self.received {
            return Err(CurveError::Nonce);
        }
        self.received = n;
        Ok(())
    }
}

/// The client's HELLO: its transient key, and a box to the server's
/// long-term key that proves it knows it.
pub fn hello(c_t: &KeyPair, server: &[u8; KEY], nonces: &mut Nonces) -> Vec<u8> {
    let n = nonces.next();
    let signature = seal(&c_t.with(server), b"CurveZMQHELLO---", &n, &[0u8; 64]);
    command(
        b"HELLO",
        &[&[1, 0], &[0u8; 72], &c_t.public, &n, &signature],
    )
}

/// The server reads HELLO: the client's transient key.
pub fn read_hello(
    body: &[u8],
    server: &KeyPair,
    nonces: &mut Nonces,
) -> Result<[u8; KEY], CurveError> {
    let b = strip(body, b"HELLO").ok_or(CurveError::Malformed)?;
    if b.len() != 2 + 72 + KEY + 8 + 80 || b[0] != 1 {
        return Err(CurveError::Malformed);
    }
    let c_t = key_at(b, 74);
    let tail = &b[106..114];
    nonces.check(tail)?;
    let zeros = open(&server.with(&c_t), b"CurveZMQHELLO---", tail, &b[114..])?;
    if zeros.iter().any(|&z| z != 0) {
        return Err(CurveError::Box);
    }
    Ok(c_t)
}

/// The server's WELCOME: its transient key and the cookie, boxed from its
/// long-term key to the client's transient one.
pub fn welcome(server: &KeyPair, c_t: &[u8; KEY], s_t: &KeyPair, cookie: &[u8; COOKIE]) -> Vec<u8> {
    let n: [u8; 16] = random();
    let mut plain = s_t.public.to_vec();
    plain.extend_from_slice(cookie);
    let boxed = seal(&server.with(c_t), b"WELCOME-", &n, &plain);
    command(b"WELCOME", &[&n, &boxed])
}

/// The client reads WELCOME: the server's transient key and the cookie.
pub fn read_welcome(
    body: &[u8],
    c_t: &KeyPair,
    server: &[u8; KEY],
) -> Result<([u8; KEY], [u8; COOKIE]), CurveError> {
    let b = strip(body, b"WELCOME").ok_or(CurveError::Malformed)?;
    if b.len() != 16 + MAC + KEY + COOKIE {
        return Err(CurveError::Malformed);
    }
    let plain = open(&c_t.with(server), b"WELCOME-", &b[..16], &b[16..])?;
    let cookie = plain[KEY..].try_into().map_err(|_| CurveError::Malformed)?;
    Ok((key_at(&plain, 0), cookie))
}

/// A new cookie for WELCOME.
pub fn cookie() -> [u8; COOKIE] {
    random()
}

/// The client's INITIATE: the cookie back, then, boxed from its transient
/// key to the server's, its long-term key, the vouch (a box from that key
/// binding its transient key to this server) and its metadata.
#[allow(clippy::too_many_arguments)]
pub fn initiate(
    client: &KeyPair,
    c_t: &KeyPair,
    server: &[u8; KEY],
    s_t: &[u8; KEY],
    cookie: &[u8; COOKIE],
    metadata: &[u8],
    nonces: &mut Nonces,
) -> Vec<u8> {
    let vn: [u8; 16] = random();
    let mut vouched = c_t.public.to_vec();
    vouched.extend_from_slice(server);
    let vouch = seal(&client.with(s_t), b"VOUCH---", &vn, &vouched);
    let mut plain = client.public.to_vec();
    plain.extend_from_slice(&vn);
    plain.extend_from_slice(&vouch);
    plain.extend_from_slice(metadata);
    let n = nonces.next();
    let boxed = seal(&c_t.with(s_t), b"CurveZMQINITIATE", &n, &plain);
    command(b"INITIATE", &[cookie, &n, &boxed])
}

/// The server reads INITIATE: the client's long-term key (to check against
/// the allow-list) and its metadata.
pub fn read_initiate(
    body: &[u8],
    cookie: &[u8; COOKIE],
    server: &[u8; KEY],
    s_t: &KeyPair,
    c_t: &[u8; KEY],
    nonces: &mut Nonces,
) -> Result<([u8; KEY], Vec<u8>), CurveError> {
    let b = strip(body, b"INITIATE").ok_or(CurveError::Malformed)?;
    if b.len() < COOKIE + 8 + MAC + KEY + 16 + 80 {
        return Err(CurveError::Malformed);
    }
    if !constant_time_eq(&b[..COOKIE], cookie) {
        return Err(CurveError::Cookie);
    }
    let tail = &b[COOKIE..COOKIE + 8];
    let plain = open(&s_t.with(c_t), b"CurveZMQINITIATE", tail, &b[COOKIE + 8..])?;
    nonces.check(tail)?;
    let client = key_at(&plain, 0);
    let vouched = open(
        &s_t.with(&client),
        b"VOUCH---",
        &plain[KEY..KEY + 16],
        &plain[KEY + 16..KEY + 16 + 80],
    )
    .map_err(|_| CurveError::Vouch)?;
    if vouched[..KEY] != c_t[..] || vouched[KEY..] != server[..] {
        return Err(CurveError::Vouch);
    }
    Ok((client, plain[KEY + 16 + 80..].to_vec()))
}

/// The server's READY: its metadata, boxed between the transient keys.
pub fn ready(s_t: &KeyPair, c_t: &[u8; KEY], metadata: &[u8], nonces: &mut Nonces) -> Vec<u8> {
    let n = nonces.next();
    let boxed = seal(&s_t.with(c_t), b"CurveZMQREADY---", &n, metadata);
    command(b"READY", &[&n, &boxed])
}

/// The client reads READY: the server's metadata.
pub fn read_ready(
    body: &[u8],
    c_t: &KeyPair,
    s_t: &[u8; KEY],
    nonces: &mut Nonces,
) -> Result<Vec<u8>, CurveError> {
    let b = strip(body, b"READY").ok_or(CurveError::Malformed)?;
    if b.len() < 8 + MAC {
        return Err(CurveError::Malformed);
    }
    let plain = open(&c_t.with(s_t), b"CurveZMQREADY---", &b[..8], &b[8..])?;
    nonces.check(&b[..8])?;
    Ok(plain)
}

/// Flags inside a MESSAGE's box (RFC 26 with ZMTP 3.1, as libzmq sets them).
pub const MORE: u8 = 0x01;
pub const COMMAND: u8 = 0x02;

/// One direction of an established connection: MESSAGE commands boxed
/// between the transient keys, numbered on from the handshake's nonces.
pub struct Sealer {
    shared: SalsaBox,
    prefix: &'static [u8; 16],
    sent: u64,
}

/// The other direction: opens the peer's MESSAGE commands, and refuses a
/// nonce that does not increase.
pub struct Opener {
    shared: SalsaBox,
    prefix: &'static [u8; 16],
    received: u64,
}

/// The two directions for the side holding `mine`, talking to `theirs`.
pub fn channel(
    mine: &KeyPair,
    theirs: &[u8; KEY],
    server: bool,
    nonces: Nonces,
) -> (Sealer, Opener) {
    let (send, receive) = if server {
        (b"CurveZMQMESSAGES", b"CurveZMQMESSAGEC")
    } else {
        (b"CurveZMQMESSAGEC", b"CurveZMQMESSAGES")
    };
    (
        Sealer {
            shared: mine.with(theirs),
            prefix: send,
            sent: nonces.sent,
        },
        Opener {
            shared: mine.with(theirs),
            prefix: receive,
            received: nonces.received,
        },
    )
}

impl Sealer {
    /// A MESSAGE command carrying one frame.
    pub fn message(&mut self, flags: u8, data: &[u8]) -> Vec<u8> {
        self.sent += 1;
        let n = self.sent.to_be_bytes();
        let mut plain = Vec::with_capacity(1 + data.len());
        plain.push(flags);
        plain.extend_from_slice(data);
        let boxed = seal(&self.shared, self.prefix, &n, &plain);
        command(b"MESSAGE", &[&n, &boxed])
    }
}

impl Opener {
    /// The frame a MESSAGE command carries: its flags and data.
    pub fn read_message(&mut self, body: &[u8]) -> Result<(u8, Vec<u8>), CurveError> {
        let b = strip(body, b"MESSAGE").ok_or(CurveError::Malformed)?;
        if b.len() < 8 + MAC + 1 {
            return Err(CurveError::Malformed);
        }
        let mut plain = open(&self.shared, self.prefix, &b[..8], &b[8..])?;
        let n = u64::from_be_bytes(b[..8].try_into().map_err(|_| CurveError::Malformed)?);
        if n <= self.received {
            return Err(CurveError::Nonce);
        }
        self.received = n;
        if plain.is_empty() || plain[0] & !(MORE | COMMAND) != 0 {
            return Err(CurveError::Malformed);
        }
        let flags = plain.remove(0);
        Ok((flags, plain))
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole handshake between the two sides, then messages both ways.
    #[test]
    fn a_handshake_then_messages_both_ways() {
        let (server, client) = (KeyPair::generate(), KeyPair::generate());
        let (c_t, s_t) = (KeyPair::generate(), KeyPair::generate());
        let (mut cn, mut sn) = (Nonces::default(), Nonces::default());
        let h = hello(&c_t, &server.public, &mut cn);
        assert_eq!(h.len(), 200);
        let got_ct = read_hello(&h, &server, &mut sn).unwrap();
        assert_eq!(got_ct, c_t.public);
        let cookie = cookie();
        let w = welcome(&server, &got_ct, &s_t, &cookie);
        assert_eq!(w.len(), 168);
        let (got_st, got_cookie) = read_welcome(&w, &c_t, &server.public).unwrap();
        assert_eq!((got_st, got_cookie), (s_t.public, cookie));
        let meta = b"\x0bSocket-Type\x00\x00\x00\x03PUB";
        let i = initiate(
            &client,
            &c_t,
            &server.public,
            &got_st,
            &got_cookie,
            meta,
            &mut cn,
        );
        let (who, their_meta) =
            read_initiate(&i, &cookie, &server.public, &s_t, &got_ct, &mut sn).unwrap();
        assert_eq!((who, &their_meta[..]), (client.public, &meta[..]));
        let r = ready(&s_t, &got_ct, b"server-meta", &mut sn);
        assert_eq!(
            read_ready(&r, &c_t, &got_st, &mut cn).unwrap(),
            b"server-meta"
        );

        let (mut client_out, mut client_in) = channel(&c_t, &got_st, false, cn);
        let (mut server_out, mut server_in) = channel(&s_t, &got_ct, true, sn);
        for k in 0..5u8 {
            let m = client_out.message(MORE, &[k; 10]);
            assert_eq!(server_in.read_message(&m).unwrap(), (MORE, vec![k; 10]));
            let back = server_out.message(COMMAND, b"\x04PING");
            assert_eq!(
                client_in.read_message(&back).unwrap(),
                (COMMAND, b"\x04PING".to_vec())
            );
        }
        // A replayed message is refused.
        let m = client_out.message(0, b"once");
        server_in.read_message(&m).unwrap();
        assert_eq!(server_in.read_message(&m), Err(CurveError::Nonce));
        // A message boxed the other way round (a reflection) does not open.
        let reflected = server_out.message(0, b"mirror");
        assert_eq!(server_in.read_message(&reflected), Err(CurveError::Box));
    }

    #[test]
    fn a_client_without_the_server_key_or_with_a_forged_vouch_fails() {
        let (server, client, other) = (
            KeyPair::generate(),
            KeyPair::generate(),
            KeyPair::generate(),
        );
        let (c_t, s_t) = (KeyPair::generate(), KeyPair::generate());
        let h = hello(&c_t, &other.public, &mut Nonces::default());
        assert_eq!(
            read_hello(&h, &server, &mut Nonces::default()),
            Err(CurveError::Box)
        );
        let cookie = cookie();
        // A vouch made by another key than the one claimed.
        let mut cn = Nonces::default();
        let i = initiate(
            &client,
            &c_t,
            &other.public,
            &s_t.public,
            &cookie,
            b"",
            &mut cn,
        );
        assert_eq!(
            read_initiate(
                &i,
                &cookie,
                &server.public,
                &s_t,
                &c_t.public,
                &mut Nonces::default()
            ),
            Err(CurveError::Vouch)
        );
        let i = initiate(
            &client,
            &c_t,
            &server.public,
            &s_t.public,
            &[7; COOKIE],
            b"",
            &mut cn,
        );
        assert_eq!(
            read_initiate(
                &i,
                &cookie,
                &server.public,
                &s_t,
                &c_t.public,
                &mut Nonces::default()
            ),
            Err(CurveError::Cookie)
        );
        assert_eq!(error_reason(&error("denied")).as_deref(), Some("denied"));
    }
}
