"""A CURVE peer on libzmq (pyzmq with libsodium), to check hrrtc's guard
against ZeroMQ's own CurveZMQ.

usage:
  curve_peer.py client ENDPOINT SERVER_PUBLIC CLIENT_SECRET N [TIMEOUT_MS]
      REQ: sends N requests b"ping K", expects b"pong K" to each.
  curve_peer.py subscriber ENDPOINT SERVER_PUBLIC CLIENT_SECRET N
      SUB on b"topic": prints how many of N messages arrived within 10 s.
  curve_peer.py publisher ENDPOINT SERVER_PUBLIC CLIENT_SECRET N
      PUB: sends b"device" messages for 10 s or until stdin closes.
  curve_peer.py server SERVER_SECRET N
      REP bound on a free port; prints the endpoint, answers N requests.
Keys are Z85. Exits non-zero on any failure."""

import sys
import time

import zmq

assert zmq.has("curve"), "pyzmq without CURVE"
mode = sys.argv[1]
ctx = zmq.Context()


def keyed(sock, server_public, client_secret):
    sock.curve_serverkey = server_public.encode()
    sock.curve_secretkey = client_secret.encode()
    sock.curve_publickey = zmq.curve_public(client_secret.encode())
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.HEARTBEAT_IVL, 100)
    sock.setsockopt(zmq.HEARTBEAT_TIMEOUT, 1000)


if mode == "client":
    endpoint, server_public, client_secret, n = sys.argv[2:6]
    timeout = int(sys.argv[6]) if len(sys.argv) > 6 else 5000
    s = ctx.socket(zmq.REQ)
    keyed(s, server_public, client_secret)
    s.setsockopt(zmq.RCVTIMEO, timeout)
    s.connect(endpoint)
    for k in range(int(n)):
        s.send_multipart([b"ping %d" % k, b"x" * (k * 100)])
        reply = s.recv()
        assert reply == b"pong %d" % k, reply
    print("ok")
elif mode == "subscriber":
    endpoint, server_public, client_secret, n = sys.argv[2:6]
    s = ctx.socket(zmq.SUB)
    keyed(s, server_public, client_secret)
    s.setsockopt(zmq.SUBSCRIBE, b"topic")
    s.connect(endpoint)
    got = 0
    until = time.time() + 10
    while got < int(n) and time.time() < until:
        if s.poll(100):
            frames = s.recv_multipart()
            assert frames[0] == b"topic", frames
            got += 1
    print(got)
elif mode == "publisher":
    endpoint, server_public, client_secret, n = sys.argv[2:6]
    s = ctx.socket(zmq.PUB)
    keyed(s, server_public, client_secret)
    s.connect(endpoint)
    until = time.time() + 10
    k = 0
    while time.time() < until:
        s.send_multipart([b"device", b"state %d" % k])
        k += 1
        time.sleep(0.01)
elif mode == "server":
    server_secret, n = sys.argv[2:4]
    s = ctx.socket(zmq.REP)
    s.curve_server = True
    s.curve_secretkey = server_secret.encode()
    s.curve_publickey = zmq.curve_public(server_secret.encode())
    s.setsockopt(zmq.LINGER, 0)
    s.setsockopt(zmq.RCVTIMEO, 10000)
    port = s.bind_to_random_port("tcp://127.0.0.1")
    print("tcp://127.0.0.1:%d" % port, flush=True)
    for k in range(int(n)):
        req = s.recv()
        s.send(req.replace(b"ping", b"pong"))
    print("ok", flush=True)
else:
    sys.exit("unknown mode " + mode)
