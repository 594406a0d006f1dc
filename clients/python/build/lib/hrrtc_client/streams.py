"""The streams (proto/PROTOCOL.md section 5): a subscriber to the daemon's
feedback, status, roadmap and path, and a device that publishes device
states. Every stream message is two frames, the topic then the MessagePack
map; a frame of another shape, topic or version is dropped and counted,
never raised, as section 11 asks of receivers."""

from __future__ import annotations

from typing import Iterable, Optional, Tuple

import msgpack
import zmq

from .keys import CurveKeys, apply
from .messages import DeviceState, ProtocolError, decode_stream, message

TOPICS = ("feedback", "status", "roadmap", "path")


class Subscriber:
    """A SUB socket on the daemon's publish endpoint. A small receive
    high-water mark makes a client that falls behind lose old messages
    rather than queue them (section 1)."""

    def __init__(self, endpoint: str, topics: Iterable[str] = TOPICS, *,
                 curve: Optional[CurveKeys] = None, hwm: int = 1000,
                 context: Optional[zmq.Context] = None):
        self.context = context or zmq.Context.instance()
        self.socket = self.context.socket(zmq.SUB)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.RCVHWM, hwm)
        apply(self.socket, curve)
        for t in topics:
            self.socket.setsockopt(zmq.SUBSCRIBE, t.encode())
        self.socket.connect(endpoint)
        self.dropped = 0

    def raw(self, timeout: float) -> Optional[Tuple[str, dict]]:
        """The next message as (topic, map) without decoding it into a
        class, or None after `timeout` seconds."""
        if not self.socket.poll(int(timeout * 1000), zmq.POLLIN):
            return None
        frames = self.socket.recv_multipart()
        if len(frames) != 2:
            self.dropped += 1
            return None
        try:
            topic = frames[0].decode()
            payload = msgpack.unpackb(frames[1], raw=False)
        except (UnicodeDecodeError, ValueError, msgpack.ExtraData):
            self.dropped += 1
            return None
        return topic, payload

    def recv(self, timeout: float = 1.0):
        """The next message as (topic, message object), or None."""
        got = self.raw(timeout)
        if got is None:
            return None
        topic, payload = got
        try:
            return topic, decode_stream(topic, payload)
        except ProtocolError:
            self.dropped += 1
            return None

    def close(self):
        self.socket.close(linger=0)


class Device:
    """A device: publishes DeviceStates with its own `seq`. A device that
    wants force feedback also subscribes to `feedback` (a Subscriber) and
    applies a feedback only when its `device_seq` and `device_t` are those
    of a state it sent (section 7)."""

    def __init__(self, endpoint: str, *, curve: Optional[CurveKeys] = None,
                 context: Optional[zmq.Context] = None):
        self.context = context or zmq.Context.instance()
        self.socket = self.context.socket(zmq.PUB)
        self.socket.setsockopt(zmq.LINGER, 0)
        apply(self.socket, curve)
        self.socket.connect(endpoint)
        self.seq = 0
        self.sent = {}

    def send(self, state: DeviceState) -> DeviceState:
        """Sends `state` with this device's next seq; returns what was sent."""
        state.seq = self.seq
        self.seq += 1
        self.socket.send_multipart([b"device", msgpack.packb(message(state), use_bin_type=True)])
        self.sent[state.seq] = state.t
        if len(self.sent) > 4096:
            self.sent.pop(next(iter(self.sent)))
        return state

    def answers(self, feedback) -> bool:
        """Whether `feedback` answers a state this device sent lately."""
        return self.sent.get(feedback.device_seq) == feedback.device_t

    def close(self):
        self.socket.close(linger=0)
