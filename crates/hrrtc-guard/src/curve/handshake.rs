//! The CurveZMQ handshake (RFC 26, section "The CurveZMQ handshake"):
//! HELLO, WELCOME, INITIATE and READY, each side's function to write its
//! command and the other's to read it, and the short nonces that number
//! the commands each side sends.

use subtle::ConstantTimeEq;

use super::command::{command, key_at, strip};
use super::keys::{open, random, seal};
use super::{CurveError, KeyPair, COOKIE, KEY, MAC};

/// Short nonces: each side numbers the commands it sends from 1; a peer's
/// must increase strictly.
#[derive(Debug, Default)]
pub struct Nonces {
    pub(super) sent: u64,
    pub(super) received: u64,
}

impl Nonces {
    /// The short nonce of the next command this side sends.
    fn next(&mut self) -> [u8; 8] {
        self.sent += 1;
        self.sent.to_be_bytes()
    }

    /// Takes the peer's short nonce `tail` if it is higher than the last.
    pub(super) fn check(&mut self, tail: &[u8]) -> Result<(), CurveError> {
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
    let zeros = open(
        &server.with_peer(&c_t)?,
        b"CurveZMQHELLO---",
        tail,
        &b[114..],
    )?;
    if zeros.iter().any(|&z| z != 0) {
        return Err(CurveError::Box);
    }
    Ok(c_t)
}

/// The server's WELCOME: its transient key and the cookie, boxed from its
/// long-term key to the client's transient one.
pub fn welcome(server: &KeyPair, c_t: &[u8; KEY], s_t: &KeyPair, cookie: &[u8; COOKIE]) -> Vec<u8> {
    welcome_with_nonce(server, c_t, s_t, cookie, random())
}

/// WELCOME under the long nonce `n` (random in [`welcome`]; fixed in the
/// known-answer tests).
pub(crate) fn welcome_with_nonce(
    server: &KeyPair,
    c_t: &[u8; KEY],
    s_t: &KeyPair,
    cookie: &[u8; COOKIE],
    n: [u8; 16],
) -> Vec<u8> {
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
    let s_t = key_at(&plain, 0);
    // The server's transient key is boxed by the server, but checked as
    // every key from the network is.
    c_t.with_peer(&s_t)?;
    Ok((s_t, cookie))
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
    let vouch = vouch(client, &c_t.public, server, s_t, random());
    initiate_with_vouch(client, c_t, s_t, cookie, &vouch, metadata, nonces)
}

/// The vouch under the long nonce `n`: `n`, then a box from the client's
/// long-term key to the server's transient one holding the client's
/// transient key and the server's long-term key (RFC 26's `vouch`).
pub(crate) fn vouch(
    client: &KeyPair,
    c_t: &[u8; KEY],
    server: &[u8; KEY],
    s_t: &[u8; KEY],
    n: [u8; 16],
) -> Vec<u8> {
    let mut vouched = c_t.to_vec();
    vouched.extend_from_slice(server);
    let mut out = n.to_vec();
    out.extend(seal(&client.with(s_t), b"VOUCH---", &n, &vouched));
    out
}

/// INITIATE carrying `vouch` (see [`vouch`]).
pub(crate) fn initiate_with_vouch(
    client: &KeyPair,
    c_t: &KeyPair,
    s_t: &[u8; KEY],
    cookie: &[u8; COOKIE],
    vouch: &[u8],
    metadata: &[u8],
    nonces: &mut Nonces,
) -> Vec<u8> {
    let mut plain = client.public.to_vec();
    plain.extend_from_slice(vouch);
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
    // In constant time: how long a wrong cookie takes to refuse must not
    // tell an attacker how much of it was right.
    if !bool::from(b[..COOKIE].ct_eq(cookie)) {
        return Err(CurveError::Cookie);
    }
    let tail = &b[COOKIE..COOKIE + 8];
    let plain = open(&s_t.with(c_t), b"CurveZMQINITIATE", tail, &b[COOKIE + 8..])?;
    nonces.check(tail)?;
    let client = key_at(&plain, 0);
    let vouched = open(
        &s_t.with_peer(&client)?,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::{channel, error, error_reason, COMMAND, MORE};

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

    /// Keys of low order: the all-zero key and the point of order 1 (its
    /// encoding is 1), whose shared secrets with any key are all zero.
    const WEAK: [[u8; KEY]; 2] = {
        let mut one = [0u8; KEY];
        one[0] = 1;
        [[0u8; KEY], one]
    };

    #[test]
    fn a_hello_or_a_vouch_from_a_key_of_low_order_is_refused() {
        let (server, client, s_t) = (
            KeyPair::generate(),
            KeyPair::generate(),
            KeyPair::generate(),
        );
        for weak in WEAK {
            // Anyone can make the box of a weak transient key: its shared
            // secret with the server is all zero, whatever key seals it.
            let forger = KeyPair::generate();
            let n = 1u64.to_be_bytes();
            let signature = seal(&forger.with(&weak), b"CurveZMQHELLO---", &n, &[0u8; 64]);
            let h = command(b"HELLO", &[&[1, 0], &[0u8; 72], &weak, &n, &signature]);
            assert_eq!(
                read_hello(&h, &server, &mut Nonces::default()),
                Err(CurveError::WeakKey)
            );
            // A long-term client key of low order in INITIATE.
            let c_t = KeyPair::generate();
            let cookie = cookie();
            let mut cn = Nonces::default();
            let forged_vouch = {
                let n = random::<16>();
                let mut v = n.to_vec();
                v.extend(seal(
                    &forger.with(&weak),
                    b"VOUCH---",
                    &n,
                    &[&c_t.public[..], &server.public[..]].concat(),
                ));
                v
            };
            // INITIATE naming the weak key as the client's, as
            // `initiate_with_vouch` lays it out.
            let n = cn.next();
            let plain = [&weak[..], &forged_vouch[..]].concat();
            let boxed = seal(&c_t.with(&s_t.public), b"CurveZMQINITIATE", &n, &plain);
            let i = command(b"INITIATE", &[&cookie, &n, &boxed]);
            let read = read_initiate(
                &i,
                &cookie,
                &server.public,
                &s_t,
                &c_t.public,
                &mut Nonces::default(),
            );
            assert_eq!(read.map(|_| ()), Err(CurveError::WeakKey));
        }
        // A real key still passes.
        assert!(client.with_peer(&server.public).is_ok());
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
