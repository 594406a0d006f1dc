//! Known-answer tests: the guard's boxes and CurveZMQ commands against
//! bytes computed elsewhere, so that an error shared by both sides of the
//! guard's own round trips (a nonce prefix, a field order, a MAC placed
//! last) cannot pass unseen. The vectors are data, each with its source.

use super::handshake::{initiate_with_vouch, vouch, welcome_with_nonce};
use super::keys::{open, seal};
use super::*;

/// Hex, as the vectors are written, to bytes.
fn hex(text: &str) -> Vec<u8> {
    let pairs = text.as_bytes().chunks_exact(2);
    assert!(pairs.remainder().is_empty(), "whole bytes");
    pairs
        .map(|p| u8::from_str_radix(std::str::from_utf8(p).unwrap(), 16).expect("hex"))
        .collect()
}

fn key(text: &str) -> [u8; KEY] {
    hex(text).try_into().expect("32 bytes")
}

// crypto_box (curve25519-xsalsa20-poly1305): the worked example of D. J.
// Bernstein, "Cryptography in NaCl" (2009), Alice's and Bob's keys, the
// nonce, the 131-byte message and its box, as NaCl's tests/box.c and
// box2.c and libsodium's test/default/box.c and box2.c run it. The ciphertext is given as libsodium's crypto_box_easy lays it
// out, which is how CurveZMQ carries it: the 16-byte MAC first.
const ALICE_SECRET: &str = "77076d0a7318a57d3c16c17251b26645df4c2f87ebc0992ab177fba51db92c2a";
const ALICE_PUBLIC: &str = "8520f0098930a754748b7ddcb43ef75a0dbf3a0d26381af4eba4a98eaa9b4e6a";
const BOB_SECRET: &str = "5dab087e624a8a4b79e17f8b83800ee66f3bb1292618b6fd1c2f8b27ff88e0eb";
const BOB_PUBLIC: &str = "de9edb7d7b7dc1b4d35b61c2ece435373f8343c85b78674dadfc7e146f882b4f";
const NACL_NONCE: &str = "69696ee955b62b73cd62bda875fc73d68219e0036b7a0b37";
/// The message, 131 bytes.
const NACL_MESSAGE: &str = concat!(
    "be075fc53c81f2d5cf141316ebeb0c7b5228c52a4c62cbd44b66849b64244ffc",
    "e5ecbaaf33bd751a1ac728d45e6c61296cdc3c01233561f41db66cce314adb31",
    "0e3be8250c46f06dceea3a7fa1348057e2f6556ad6b1318a024a838f21af1fde",
    "048977eb48f59ffd4924ca1c60902e52f0a089bc76897040e082f93776384864",
    "5e0705",
);
/// The box: the MAC (16 bytes), then the ciphertext (131 bytes).
const NACL_BOX: &str = concat!(
    "f3ffc7703f9400e52a7dfb4b3d3305d98e993b9f48681273c29650ba32fc76ce",
    "48332ea7164d96a4476fb8c531a1186ac0dfc17c98dce87b4da7f011ec48c972",
    "71d2c20f9b928fe2270d6fb863d51738b48eeee314a7cc8ab932164548e526ae",
    "90224368517acfeabd6bb3732bc0e9da99832b61ca01b6de56244a9e88d5f9b3",
    "7973f622a43d14a6599b1f654cb45a74e355a5",
);

#[test]
fn nacl_key_pairs_from_their_secret_keys() {
    let alice = KeyPair::from_secret(key(ALICE_SECRET));
    let bob = KeyPair::from_secret(key(BOB_SECRET));
    assert_eq!(alice.public, key(ALICE_PUBLIC));
    assert_eq!(bob.public, key(BOB_PUBLIC));
}

#[test]
fn the_nacl_box_seals_and_opens_as_published() {
    let alice = KeyPair::from_secret(key(ALICE_SECRET));
    let bob = KeyPair::from_secret(key(BOB_SECRET));
    let nonce = hex(NACL_NONCE);
    // CurveZMQ splits each nonce into a fixed prefix and a tail; any split
    // must give the same 24 bytes.
    let (prefix, tail) = nonce.split_at(16);
    let message = hex(NACL_MESSAGE);
    let boxed = hex(NACL_BOX);
    assert_eq!((message.len(), boxed.len()), (131, 147));
    assert_eq!(
        seal(&alice.with(&bob.public), prefix, tail, &message),
        boxed
    );
    let (prefix, tail) = nonce.split_at(8);
    assert_eq!(
        open(&bob.with(&alice.public), prefix, tail, &boxed).unwrap(),
        message
    );
    // One bit off anywhere, MAC or ciphertext, and the box does not open.
    for at in [0, 15, 16, 146] {
        let mut bad = boxed.clone();
        bad[at] ^= 0x01;
        assert_eq!(
            open(&bob.with(&alice.public), prefix, tail, &bad),
            Err(CurveError::Box),
            "byte {at}"
        );
    }
}

// CurveZMQ (RFC 26): one handshake and a MESSAGE each way with fixed keys
// and nonces, computed with libsodium's crypto_box through PyNaCl by
// vectors/curvezmq.py, which builds each command from RFC 26's grammar.
// The long-term keys are the NaCl example's (Alice the client C, Bob the
// server S); the transient secret keys are the bytes 1 to 32 (C') and 33
// to 64 (S'); the cookie is 96 bytes 7i mod 256.

/// HELLO, 200 bytes.
const HELLO: &str = concat!(
    "0548454c4c4f0100000000000000000000000000000000000000000000000000",
    "0000000000000000000000000000000000000000000000000000000000000000",
    "0000000000000000000000000000000007a37cbc142093c8b755dc1b10e86cb4",
    "26374ad16aa853ed0bdfc0b2b86d1c7c000000000000000195c4344bf590d804",
    "11ea64532555890c39165cf4b2335675ea4022bbb7129d5cb29a889ef2a1d773",
    "9ebb422fec69911603ace113ca50ba26f6624abdfa26eede9992247a2703fbe7",
    "6ca1eb8c3f2dce68",
);

/// WELCOME, 168 bytes.
const WELCOME: &str = concat!(
    "0757454c434f4d4577656c636f6d65206e6f6e63652031368c0a4d1dae2b32a4",
    "215b0a7a74659098500da051eee8035ad46534e888d24a691f075fe793389c77",
    "e67546ea64f7af13f821caa5acb7205b5290b8ecc6623c40293eb2f88f5c82a8",
    "d47548dfa04fbfe8e19d55a49480d21d982a6f8c6096558836801857309a79b1",
    "699107d853613a2dc073af1a99afac044011e98503c38917eb84413507232268",
    "d3e014684a0b701f",
);

/// VOUCH, 96 bytes.
const VOUCH: &str = concat!(
    "766f756368206e6f6e636520313662799021f6363154e105eb2fb59073f5e836",
    "412e01e8bfbd973a28f1113a146c198a7a0a5949c9bc9920f953521ecc44458c",
    "2c245f1367430413240604026adeba750b95327fdac790c9676598dc58d15b1a",
);

/// INITIATE, 279 bytes.
const INITIATE: &str = concat!(
    "08494e49544941544500070e151c232a31383f464d545b626970777e858c939a",
    "a1a8afb6bdc4cbd2d9e0e7eef5fc030a11181f262d343b424950575e656c737a",
    "81888f969da4abb2b9c0c7ced5dce3eaf1f8ff060d141b222930373e454c535a",
    "61686f767d848b92990000000000000002def67d063e218692edcbbba183a6cc",
    "adca108b50b1793cb9f32a07d4e11e82d023f4db228653a724565cb21b381f76",
    "f96b5e10edcf3ce24050dce887feae5f8904ff3d54bc021bd88507b10267f599",
    "d27bc546bf75a4c09832d176bcb3f0392a3bd560cf75a2b5116730c4d43e1159",
    "959327171030e01e29227867f8206fe95d7070cbc1b8d73a2e3a61135eddc7f5",
    "e67523cdb6612d1dcd2e3c1025f1b8642572653b809633",
);

/// READY, 52 bytes.
const READY: &str = concat!(
    "0552454144590000000000000001adc2fa6feb5ec88b3caab334c82cde81e5b9",
    "76c483ec0654f901c19a18bef5ba8a058356adbb",
);

/// MESSAGE_C, 37 bytes.
const MESSAGE_C: &str = concat!(
    "074d45535341474500000000000000034af9d4fde652e5ff3ec1898948ef79dd",
    "233f3da1fe",
);

/// MESSAGE_S, 37 bytes.
const MESSAGE_S: &str = concat!(
    "074d455353414745000000000000000257170318653071df4dbaefd4d606ce8d",
    "2051eb18fa",
);

const WELCOME_NONCE: &[u8; 16] = b"welcome nonce 16";
const VOUCH_NONCE: &[u8; 16] = b"vouch nonce 16by";
const CLIENT_META: &[u8] = b"\x0bSocket-Type\x00\x00\x00\x06DEALER";
const SERVER_META: &[u8] = b"\x0bSocket-Type\x00\x00\x00\x06ROUTER";

/// The four key pairs of the vectors: C, S, C', S'.
fn curvezmq_keys() -> [KeyPair; 4] {
    let bytes = |from: u8| std::array::from_fn(|i| from + i as u8);
    [
        KeyPair::from_secret(key(ALICE_SECRET)),
        KeyPair::from_secret(key(BOB_SECRET)),
        KeyPair::from_secret(bytes(1)),
        KeyPair::from_secret(bytes(33)),
    ]
}

fn curvezmq_cookie() -> [u8; COOKIE] {
    std::array::from_fn(|i| (7 * i % 256) as u8)
}

#[test]
fn the_handshake_writes_the_commands_rfc_26_gives() {
    let [client, server, c_t, s_t] = curvezmq_keys();
    let cookie = curvezmq_cookie();
    let (mut cn, mut sn) = (Nonces::default(), Nonces::default());

    let h = hello(&c_t, &server.public, &mut cn);
    assert_eq!(h, hex(HELLO), "HELLO");
    assert_eq!(read_hello(&h, &server, &mut sn), Ok(c_t.public));

    let w = welcome_with_nonce(&server, &c_t.public, &s_t, &cookie, *WELCOME_NONCE);
    assert_eq!(w, hex(WELCOME), "WELCOME");
    assert_eq!(
        read_welcome(&w, &c_t, &server.public),
        Ok((s_t.public, cookie))
    );

    let v = vouch(
        &client,
        &c_t.public,
        &server.public,
        &s_t.public,
        *VOUCH_NONCE,
    );
    assert_eq!(v, hex(VOUCH), "the vouch");
    let i = initiate_with_vouch(
        &client,
        &c_t,
        &s_t.public,
        &cookie,
        &v,
        CLIENT_META,
        &mut cn,
    );
    assert_eq!(i, hex(INITIATE), "INITIATE");
    assert_eq!(
        read_initiate(&i, &cookie, &server.public, &s_t, &c_t.public, &mut sn),
        Ok((client.public, CLIENT_META.to_vec()))
    );

    let r = ready(&s_t, &c_t.public, SERVER_META, &mut sn);
    assert_eq!(r, hex(READY), "READY");
    assert_eq!(
        read_ready(&r, &c_t, &s_t.public, &mut cn),
        Ok(SERVER_META.to_vec())
    );

    let (mut client_out, mut client_in) = channel(&c_t, &s_t.public, false, cn);
    let (mut server_out, mut server_in) = channel(&s_t, &c_t.public, true, sn);
    let m = client_out.message(MORE, b"ping");
    assert_eq!(m, hex(MESSAGE_C), "MESSAGE from the client");
    assert_eq!(server_in.read_message(&m), Ok((MORE, b"ping".to_vec())));
    let m = server_out.message(0, b"pong");
    assert_eq!(m, hex(MESSAGE_S), "MESSAGE from the server");
    assert_eq!(client_in.read_message(&m), Ok((0, b"pong".to_vec())));
}

/// The commands of the vectors, read by the side they are for, each with
/// one byte changed: each is refused, and for the reason that byte gives.
#[test]
fn a_changed_byte_in_a_known_command_is_refused() {
    let [_, server, c_t, s_t] = curvezmq_keys();
    let cookie = curvezmq_cookie();
    let flip = |text: &str, at: usize| {
        let mut b = hex(text);
        b[at] ^= 0x01;
        b
    };
    // The box's last byte, the short nonce's, the client key's first.
    for at in [199, 113, 80] {
        assert_eq!(
            read_hello(&flip(HELLO, at), &server, &mut Nonces::default()),
            Err(CurveError::Box),
            "HELLO byte {at}"
        );
    }
    assert_eq!(
        read_welcome(&flip(WELCOME, 167), &c_t, &server.public),
        Err(CurveError::Box)
    );
    let read = |i: &[u8]| {
        let mut sn = Nonces::default();
        sn.check(&1u64.to_be_bytes()).unwrap();
        read_initiate(i, &cookie, &server.public, &s_t, &c_t.public, &mut sn)
    };
    assert!(read(&hex(INITIATE)).is_ok());
    // The cookie's first and last bytes, then the box's last.
    assert_eq!(read(&flip(INITIATE, 9)), Err(CurveError::Cookie));
    assert_eq!(
        read(&flip(INITIATE, 9 + COOKIE - 1)),
        Err(CurveError::Cookie)
    );
    assert_eq!(read(&flip(INITIATE, 278)), Err(CurveError::Box));
    // A replayed short nonce: the server has already had INITIATE's, 2.
    let mut sn = Nonces::default();
    sn.check(&2u64.to_be_bytes()).unwrap();
    assert_eq!(
        read_initiate(
            &hex(INITIATE),
            &cookie,
            &server.public,
            &s_t,
            &c_t.public,
            &mut sn
        ),
        Err(CurveError::Nonce)
    );
}
