#!/usr/bin/env python3
"""CurveZMQ known answers for hrrtc-guard's tests (src/curve/kat.rs).

The commands of one CurveZMQ handshake, and a MESSAGE each way, with
fixed keys and nonces, built from RFC 26 (rfc.zeromq.org/spec/26) with
libsodium's crypto_box through PyNaCl: an implementation independent of
the guard's, which uses RustCrypto's crypto_box. Not run by the tests;
run it (`pip install pynacl`) to see where the numbers in kat.rs come from.

The long-term keys are the two of D. J. Bernstein's "Cryptography in
NaCl" (Alice is the client C, Bob the server S); the transient keys,
the cookie, the long nonces and the metadata are arbitrary fixed bytes.
"""

from nacl.bindings import crypto_box, crypto_scalarmult_base

C_SECRET = bytes.fromhex("77076d0a7318a57d3c16c17251b26645df4c2f87ebc0992ab177fba51db92c2a")
S_SECRET = bytes.fromhex("5dab087e624a8a4b79e17f8b83800ee66f3bb1292618b6fd1c2f8b27ff88e0eb")
CT_SECRET = bytes(range(1, 33))  # C', the client's transient key
ST_SECRET = bytes(range(33, 65))  # S', the server's transient key
COOKIE = bytes((7 * i) % 256 for i in range(96))
WELCOME_NONCE = b"welcome nonce 16"
VOUCH_NONCE = b"vouch nonce 16by"
CLIENT_META = b"\x0bSocket-Type\x00\x00\x00\x06DEALER"
SERVER_META = b"\x0bSocket-Type\x00\x00\x00\x06ROUTER"

C, S = crypto_scalarmult_base(C_SECRET), crypto_scalarmult_base(S_SECRET)
CT, ST = crypto_scalarmult_base(CT_SECRET), crypto_scalarmult_base(ST_SECRET)


def box(plain, prefix, tail, their_public, my_secret):
    """crypto_box as libsodium's _easy form has it: MAC, then ciphertext."""
    nonce = prefix + tail
    assert len(nonce) == 24
    return crypto_box(plain, nonce, their_public, my_secret)


def command(name, *parts):
    return bytes([len(name)]) + name + b"".join(parts)


def short(n):
    return n.to_bytes(8, "big")


# RFC 26, "The HELLO Command": version 1.0, 72 bytes of padding, C', the
# short nonce, and Box[64 zero bytes](C'->S).
hello = command(
    b"HELLO", b"\x01\x00", bytes(72), CT, short(1),
    box(bytes(64), b"CurveZMQHELLO---", short(1), S, CT_SECRET),
)
# "The WELCOME Command": a long nonce and Box[S' + cookie](S->C').
welcome = command(
    b"WELCOME", WELCOME_NONCE,
    box(ST + COOKIE, b"WELCOME-", WELCOME_NONCE, CT, S_SECRET),
)
# "The INITIATE Command": the vouch is the long nonce and Box[C' + S](C->S').
vouch = VOUCH_NONCE + box(CT + S, b"VOUCH---", VOUCH_NONCE, ST, C_SECRET)
initiate = command(
    b"INITIATE", COOKIE, short(2),
    box(C + vouch + CLIENT_META, b"CurveZMQINITIATE", short(2), ST, CT_SECRET),
)
# "The READY Command": Box[metadata](S'->C').
ready = command(
    b"READY", short(1),
    box(SERVER_META, b"CurveZMQREADY---", short(1), CT, ST_SECRET),
)
# "The MESSAGE Command": Box[flags + data], C'->S' as ...MESSAGEC and
# S'->C' as ...MESSAGES; the short nonces go on from the handshake's.
message_c = command(
    b"MESSAGE", short(3),
    box(b"\x01" + b"ping", b"CurveZMQMESSAGEC", short(3), ST, CT_SECRET),
)
message_s = command(
    b"MESSAGE", short(2),
    box(b"\x00" + b"pong", b"CurveZMQMESSAGES", short(2), CT, ST_SECRET),
)

for name, value in [
    ("HELLO", hello), ("WELCOME", welcome), ("VOUCH", vouch),
    ("INITIATE", initiate), ("READY", ready),
    ("MESSAGE_C", message_c), ("MESSAGE_S", message_s),
]:
    print(f"{name} ({len(value)} bytes):")
    h = value.hex()
    for i in range(0, len(h), 64):
        print(f'    "{h[i:i + 64]}"')
