//! The fuzzer's harness: every way untrusted bytes reach the guard, driven
//! by one input of arbitrary bytes. cargo-fuzz runs [`one_input`] from
//! `fuzz/` (nightly or `RUSTC_BOOTSTRAP`), and `tests/fuzz.rs` runs it on
//! stable over deterministic random and mutated inputs, from [`seeds`].
//!
//! Nothing here may panic, hang or allocate without bound, whatever the
//! input; and beyond that, a few properties must hold (they `assert!`):
//!
//! - The ZMTP [`Reader`] gives the same verdict however a stream is cut
//!   into reads, and keeps it once a rule is broken.
//! - The full-greeting check of the CURVE side agrees with the Reader's.
//! - A known-good CURVE command left unchanged is read back.
//!
//! The input's first byte chooses what the rest is: see [`one_input`].

use std::collections::HashSet;
use std::pin::Pin;
use std::sync::OnceLock;
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};

use crate::curve::{self, KeyPair, Nonces, COOKIE, KEY, MORE};
use crate::secure::frames::read_greeting;
use crate::zmtp::{frame, greeting, Reader, Rules, FLAG_COMMAND, GREETING};
use crate::{secure, CurveClient, CurveServer};

/// Runs the bytes after the first through the part of the guard that the
/// first byte's low two bits choose: 0 the ZMTP reader, 1 the CURVE
/// command readers, 2 a CURVE connection's handshake on either side, 3
/// all three. The other bits choose rules and mutations for each part.
pub fn one_input(data: &[u8]) {
    let Some((&choice, bytes)) = data.split_first() else {
        return;
    };
    let part = choice & 0b11;
    let options = choice >> 2;
    if part == 0 || part == 3 {
        zmtp_stream(options, bytes);
    }
    if part == 1 || part == 3 {
        curve_command(options, bytes);
    }
    if part == 2 || part == 3 {
        handshake(options, bytes);
    }
}

/// Inputs that reach past the first checks: a NULL and a CURVE stream
/// with frames of each kind, and each known-good CURVE command, each
/// behind the first byte that selects it.
pub fn seeds() -> Vec<Vec<u8>> {
    let mut null = greeting(b"NULL", false, 1).to_vec();
    null.extend(command(b"READY", b"\x0bSocket-Type\x00\x00\x00\x03SUB"));
    null.extend(frame(0, b"\x01status"));
    null.extend(command(b"SUBSCRIBE", b"feedback"));
    null.extend(frame(crate::zmtp::FLAG_MORE, b"device"));
    null.extend(frame(0, &[7; 300]));
    null.extend(command(b"PING", b"\x00\x0a"));
    let f = fixture();
    let mut curve = greeting(b"CURVE", false, 1).to_vec();
    curve.extend(frame(FLAG_COMMAND, &f.commands[0]));
    let mut from_server = greeting(b"CURVE", true, 1).to_vec();
    from_server.extend(frame(FLAG_COMMAND, &f.commands[1]));
    // The first byte: the part in its low two bits, the options above.
    let mut out = vec![
        [&[0b0000_0000][..], &null].concat(),
        [&[0b0000_1000][..], &null].concat(),
        [&[0b0001_0000][..], &null].concat(),
        [&[0b0000_0100][..], &curve].concat(),
        [&[0b0000_0010][..], &curve].concat(),
        [&[0b0000_0110][..], &from_server].concat(),
    ];
    for k in 0..f.commands.len() as u8 {
        out.push(vec![1 | (k << 2)]);
        out.push(vec![1 | (k << 2), 0, 0]);
    }
    out
}

/// The rules the first byte's option bits choose: NULL or CURVE, a
/// subscriber or not, and small limits (to reach each breach soon) or the
/// daemon's.
fn rules(options: u8) -> Rules {
    let small = options & 0b100 != 0;
    Rules {
        mechanism: if options & 0b1 != 0 {
            b"CURVE"
        } else {
            b"NULL"
        },
        max_message: if small { 300 } else { 1 << 20 },
        max_parts: if small { 3 } else { 16 },
        max_command: if small { 64 } else { 16 * 1024 },
        subscriber: options & 0b10 != 0,
        max_subscription: if small { 16 } else { 256 },
        max_subscriptions: if small { 2 } else { 256 },
    }
}

fn command(name: &[u8], rest: &[u8]) -> Vec<u8> {
    frame(
        FLAG_COMMAND,
        &[&[name.len() as u8][..], name, rest].concat(),
    )
}

/// The ZMTP reader on `bytes`, read whole, a byte at a time and in reads
/// of a length the options choose; with option bit 3 the bytes follow a
/// valid greeting and handshake command.
fn zmtp_stream(options: u8, bytes: &[u8]) {
    let rules = rules(options);
    let mut stream = Vec::new();
    if options & 0b1000 != 0 {
        stream.extend_from_slice(&greeting(rules.mechanism, false, 1));
        let first: &[u8] = if rules.mechanism == b"NULL" {
            b"READY"
        } else {
            b"HELLO"
        };
        stream.extend(command(first, b""));
    }
    stream.extend_from_slice(bytes);
    let chunk = 1 + usize::from(options >> 4) * 7;
    let verdicts = [stream.len().max(1), 1, chunk].map(|n| {
        let mut r = Reader::new(rules);
        let verdict = stream.chunks(n).try_for_each(|c| r.feed(c));
        if let Err(b) = verdict {
            assert_eq!(r.feed(b"more"), Err(b), "a breach is for good");
        }
        (verdict, r.handshaken(), r.subscriptions())
    });
    assert_eq!(verdicts[0], verdicts[1], "whole against a byte at a time");
    assert_eq!(verdicts[0], verdicts[2], "whole against reads of {chunk}");
    if let Some(g) = stream.first_chunk::<GREETING>() {
        let reader = Reader::new(rules).feed(g).is_ok();
        let secure = read_greeting(g, rules.mechanism).is_ok();
        assert_eq!(reader, secure, "the two greeting checks disagree");
    }
}

/// Fixed keys and the known-good commands made with them.
struct Fixture {
    client: KeyPair,
    server: KeyPair,
    c_t: KeyPair,
    s_t: KeyPair,
    cookie: [u8; COOKIE],
    /// HELLO, WELCOME, INITIATE, READY, a MESSAGE from the client, and an
    /// ERROR.
    commands: [Vec<u8>; 6],
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let key = |b: u8| KeyPair::from_secret([b; KEY]);
        let (client, server, c_t, s_t) = (key(1), key(2), key(3), key(4));
        let cookie = [5; COOKIE];
        let mut cn = Nonces::default();
        let hello = curve::hello(&c_t, &server.public, &mut cn);
        let welcome = curve::welcome_with_nonce(&server, &c_t.public, &s_t, &cookie, [6; 16]);
        let vouch = curve::vouch(&client, &c_t.public, &server.public, &s_t.public, [7; 16]);
        let initiate =
            curve::initiate_with_vouch(&client, &c_t, &s_t.public, &cookie, &vouch, b"", &mut cn);
        let ready = curve::ready(&s_t, &c_t.public, b"", &mut Nonces::default());
        let (mut sealer, _) = curve::channel(&c_t, &s_t.public, false, Nonces::default());
        let message = sealer.message(MORE, b"data");
        let error = curve::error("denied");
        Fixture {
            client,
            server,
            c_t,
            s_t,
            cookie,
            commands: [hello, welcome, initiate, ready, message, error],
        }
    })
}

/// A CURVE command reader on bytes. Options 0 to 5 take the fixture's
/// command of that number, XOR `bytes[1..]` into it from offset `bytes[0]`
/// and, with option bit 3, cut it there; each is read by its reader, and
/// must be read back when the mutation left it as it was. Options 6 and 7
/// give `bytes` as they are to every reader.
fn curve_command(options: u8, bytes: &[u8]) {
    let f = fixture();
    let which = usize::from(options & 0b111);
    let Some(base) = f.commands.get(which) else {
        for k in 0..f.commands.len() {
            let _ = read_command(f, k, bytes);
        }
        return;
    };
    let mut body = base.clone();
    if let Some((&at, xor)) = bytes.split_first() {
        let at = usize::from(at).min(body.len());
        if options & 0b1000 != 0 {
            body.truncate(at);
        }
        for (b, x) in body[at..].iter_mut().zip(xor) {
            *b ^= x;
        }
    }
    let read = read_command(f, which, &body);
    if body == *base {
        assert!(read, "command {which} unchanged but refused");
    }
}

/// Whether the reader of command `which` takes `body`.
fn read_command(f: &Fixture, which: usize, body: &[u8]) -> bool {
    let mut nonces = Nonces::default();
    match which {
        0 => curve::read_hello(body, &f.server, &mut nonces) == Ok(f.c_t.public),
        1 => {
            let got = curve::read_welcome(body, &f.c_t, &f.server.public);
            got == Ok((f.s_t.public, f.cookie))
        }
        2 => {
            let (server, c_t) = (&f.server.public, &f.c_t.public);
            let got = curve::read_initiate(body, &f.cookie, server, &f.s_t, c_t, &mut nonces);
            got.is_ok_and(|(c, meta)| c == f.client.public && meta.is_empty())
        }
        3 => curve::read_ready(body, &f.c_t, &f.s_t.public, &mut nonces).is_ok(),
        4 => {
            let (_, mut opener) = curve::channel(&f.s_t, &f.c_t.public, true, nonces);
            opener.read_message(body) == Ok((MORE, b"data".to_vec()))
        }
        _ => curve::error_reason(body).is_some(),
    }
}

/// A CURVE connection's handshake with `bytes` as all that the network
/// peer sends: the server side with option bit 0 clear, the client side
/// with it set. libzmq behind the guard is played by a script of a valid
/// NULL greeting and READY.
fn handshake(options: u8, bytes: &[u8]) {
    thread_local! {
        static RUNTIME: tokio::runtime::Runtime = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .expect("a current-thread runtime starts");
    }
    let f = fixture();
    let rules = rules(options);
    let mut libzmq = greeting(b"NULL", options & 1 != 0, 1).to_vec();
    libzmq.extend(command(b"READY", b"\x0bSocket-Type\x00\x00\x00\x03PUB"));
    let peer = Script::new(bytes);
    // Everything is read from memory, so nothing waits: a deadline that
    // passed would mean the guard waits on a peer that has sent all.
    let deadline = Duration::from_secs(10);
    let ending = RUNTIME.with(|rt| {
        rt.block_on(async {
            if options & 1 == 0 {
                let server = CurveServer {
                    keys: f.server.clone(),
                    allowed: HashSet::from([f.client.public]),
                };
                let inside = async { Ok(Script::new(&libzmq)) };
                secure::serve(peer, inside, &server, rules, deadline, |_| true).await
            } else {
                let client = CurveClient {
                    keys: f.client.clone(),
                    server: f.server.public,
                };
                let inside = Script::new(&libzmq);
                secure::dial(peer, inside, &client, rules, deadline, |_| true).await
            }
        })
    });
    assert_ne!(ending, crate::Ending::HandshakeTimeout, "waited on nothing");
}

/// A byte stream that reads a fixed script, then the end, and takes
/// whatever is written to it.
struct Script<'a> {
    input: &'a [u8],
}

impl<'a> Script<'a> {
    fn new(input: &'a [u8]) -> Script<'a> {
        Script { input }
    }
}

impl AsyncRead for Script<'_> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        _: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        let n = buf.remaining().min(self.input.len());
        let (now, later) = self.input.split_at(n);
        buf.put_slice(now);
        self.input = later;
        Poll::Ready(Ok(()))
    }
}

impl AsyncWrite for Script<'_> {
    fn poll_write(
        self: Pin<&mut Self>,
        _: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        Poll::Ready(Ok(buf.len()))
    }

    fn poll_flush(self: Pin<&mut Self>, _: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Poll::Ready(Ok(()))
    }

    fn poll_shutdown(self: Pin<&mut Self>, _: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Poll::Ready(Ok(()))
    }
}
