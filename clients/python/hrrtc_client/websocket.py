"""The web gateway (proto/PROTOCOL.md section 15) for a client that cannot
speak ZeroMQ: a WebSocket at `/ws` carrying the protocol's own messages,
each one binary message holding two MessagePack values, the topic then the
map. A small RFC 6455 client of its own (standard library only): binary
frames, client masking, pings answered, fragments joined.

    gw = Gateway("127.0.0.1", 8080)
    gw.request("get_status")            # a control request, by `id`
    topic, msg = gw.recv(1.0)           # status, feedback, roadmap, path
"""

from __future__ import annotations

import base64
import hashlib
import itertools
import os
import socket
import struct
import time
from typing import Any, Dict, Optional, Tuple

import msgpack

from .control import DaemonError, NoReply
from .messages import PROTOCOL_VERSION

_GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
MAX_MESSAGE = 64 * 1024 + 64
# Seconds between the heartbeats of a client that only listens.
HEARTBEAT = 2.0


class GatewayError(Exception):
    """The gateway refused the connection or broke the WebSocket rules."""


class Gateway:
    def __init__(self, host: str, port: int, *, streams: bool = True, timeout: float = 5.0):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.timeout = timeout
        self._buffer = b""
        self._fragments = []
        self._ids = itertools.count(1)
        self.pending = []
        # The gateway closes a client silent too long (section 15): one
        # that only listens says something every HEARTBEAT seconds.
        self._last_sent = time.monotonic()
        self._heartbeats = set()
        key = base64.b64encode(os.urandom(16)).decode()
        path = "/ws" if streams else "/ws?streams=none"
        # No Origin: a program, not a page (section 15).
        self.sock.sendall((f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\n"
                           "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                           f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        head = self._read_until(b"\r\n\r\n").decode("latin-1")
        status = head.split("\r\n", 1)[0]
        if " 101 " not in status + " ":
            raise GatewayError(f"the gateway refused the WebSocket: {status}")
        want = base64.b64encode(hashlib.sha1((key + _GUID).encode()).digest()).decode()
        if f"sec-websocket-accept: {want}".lower() not in head.lower():
            raise GatewayError("the gateway's Sec-WebSocket-Accept does not match")

    def _read_until(self, end: bytes) -> bytes:
        while end not in self._buffer:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise GatewayError("the gateway closed the connection")
            self._buffer += chunk
            if len(self._buffer) > 16384:
                raise GatewayError("an HTTP head over 16 KiB")
        head, self._buffer = self._buffer.split(end, 1)
        return head

    def _frame(self, opcode: int, payload: bytes) -> None:
        mask = os.urandom(4)
        n = len(payload)
        if n < 126:
            header = struct.pack("!BB", 0x80 | opcode, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x80 | opcode, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x80 | opcode, 0x80 | 127, n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(header + mask + masked)
        self._last_sent = time.monotonic()

    def send(self, topic: str, msg: Dict[str, Any]) -> None:
        """One message: the topic and the map (`v` added)."""
        body = msgpack.packb(topic, use_bin_type=True) + msgpack.packb(
            {"v": PROTOCOL_VERSION, **msg}, use_bin_type=True)
        self._frame(0x2, body)

    def _fill(self, n: int) -> None:
        """At least `n` bytes in the buffer (a timeout leaves what came)."""
        while len(self._buffer) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise GatewayError("the gateway closed the connection")
            self._buffer += chunk

    def _frame_in(self):
        """The next whole frame (opcode, fin, payload), taken from the buffer
        only once all of it is in: a timeout halfway loses nothing."""
        self._fill(2)
        b0, b1 = self._buffer[0], self._buffer[1]
        n, at = b1 & 0x7F, 2
        if n == 126:
            self._fill(4)
            (n,) = struct.unpack("!H", self._buffer[2:4])
            at = 4
        elif n == 127:
            self._fill(10)
            (n,) = struct.unpack("!Q", self._buffer[2:10])
            at = 10
        if n > MAX_MESSAGE:
            raise GatewayError(f"a frame of {n} bytes, over the protocol's limit")
        self._fill(at + n)
        payload, self._buffer = self._buffer[at:at + n], self._buffer[at + n:]
        return b0 & 0x0F, bool(b0 & 0x80), payload

    def _message(self) -> bytes:
        """The next whole binary message (control frames handled)."""
        while True:
            opcode, fin, payload = self._frame_in()
            if opcode == 0x9:
                self._frame(0xA, payload)
                continue
            if opcode == 0xA:
                continue
            if opcode == 0x8:
                raise GatewayError("the gateway closed the WebSocket")
            self._fragments.append(payload)
            if fin:
                data, self._fragments = b"".join(self._fragments), []
                return data

    def recv(self, timeout: float = 1.0) -> Optional[Tuple[str, Dict[str, Any]]]:
        """The next (topic, map), or None after `timeout` seconds."""
        if self.pending:
            return self.pending.pop(0)
        return self._next(timeout)

    def _next(self, timeout: float) -> Optional[Tuple[str, Dict[str, Any]]]:
        if time.monotonic() - self._last_sent > HEARTBEAT:
            beat = next(self._ids)
            self._heartbeats.add(beat)
            self.send("control", {"id": beat, "cmd": "get_status"})
        self.sock.settimeout(timeout)
        try:
            data = self._message()
        except socket.timeout:
            return None
        finally:
            self.sock.settimeout(self.timeout)
        unpacker = msgpack.Unpacker(raw=False, max_buffer_size=MAX_MESSAGE)
        unpacker.feed(data)
        values = list(unpacker)
        if len(values) != 2 or not isinstance(values[0], str):
            raise GatewayError("a message that is not a topic and a map")
        topic, msg = values
        if topic == "reply" and isinstance(msg, dict) and msg.get("id") in self._heartbeats:
            self._heartbeats.discard(msg["id"])
            return None
        return topic, msg

    def request(self, cmd: str, timeout: float = 5.0, **args) -> Dict[str, Any]:
        """A control request through the gateway: its result, or
        DaemonError. Stream messages that arrive meanwhile are kept for
        `recv`."""
        request_id = next(self._ids)
        self.send("control", {"id": request_id, "cmd": cmd, **args})
        until = time.monotonic() + timeout
        while time.monotonic() < until:
            got = self._next(max(0.01, until - time.monotonic()))
            if got is None:
                continue
            topic, msg = got
            if topic == "reply" and msg.get("id") == request_id:
                if not msg.get("ok"):
                    e = msg.get("error") or {}
                    raise DaemonError(cmd, e.get("code", "?"), e.get("message", ""))
                return msg.get("result") or {}
            if topic != "reply":
                self.pending.append(got)
        raise NoReply(f"{cmd}: no reply through the gateway within {timeout} s")

    def close(self) -> None:
        try:
            self._frame(0x8, struct.pack("!H", 1000))
        except OSError:
            pass
        self.sock.close()
