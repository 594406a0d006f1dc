"""The control socket (proto/PROTOCOL.md section 10): a REQ client that
answers each call with the command's result or raises the daemon's error,
with ZeroMQ's "lazy pirate" pattern: a request that gets no reply within
the timeout is sent again, with the same `id`, on a fresh socket, a few
times, before `NoReply` is raised. So a daemon that restarts, or a lost
reply, never wedges the client."""

from __future__ import annotations

import itertools
from typing import Any, Dict, Optional

import msgpack
import zmq

from .keys import CurveKeys, apply
from .messages import (PROTOCOL_VERSION, MeshChunk, Path, ProtocolError, RoadmapPage,
                       SceneInfo, Status)


class DaemonError(Exception):
    """The daemon answered with an error: act on `code` (section 10's
    table: `bad_request`, `invalid_param`, `no_scene`, `no_path`, ...), show
    `message` to people."""

    def __init__(self, cmd: str, code: str, message: str):
        super().__init__(f"{cmd}: {code}: {message}")
        self.cmd, self.code, self.message = cmd, code, message


class NoReply(Exception):
    """No reply came after every retry: the daemon is down or unreachable."""


# Commands that change the daemon, and the longest the daemon takes to
# answer one (its planner thread has 10 s): they are sent once, with that
# long a wait, never resent, since a resent `reset` or `load_scene` would
# run twice.
CHANGING = {"load_scene", "set_params", "start", "pause", "reset", "shutdown"}
CHANGING_TIMEOUT = 12.0


class Control:
    """A control client of one daemon. Read-only requests (hello, get_*)
    are resent after `timeout`, up to `retries` times; requests that change
    the daemon are sent once and waited for up to 12 s.

    >>> c = Control("tcp://127.0.0.1:5562")
    >>> c.hello("my tool")["protocol"]
    2
    """

    def __init__(self, endpoint: str, *, timeout: float = 2.0, retries: int = 3,
                 curve: Optional[CurveKeys] = None, context: Optional[zmq.Context] = None):
        self.endpoint = endpoint
        self.timeout_ms = int(timeout * 1000)
        self.retries = retries
        self.curve = curve
        self.context = context or zmq.Context.instance()
        self._ids = itertools.count(1)
        self._socket = None
        self.resends = 0

    def _fresh(self) -> zmq.Socket:
        if self._socket is not None:
            self._socket.close(linger=0)
        s = self.context.socket(zmq.REQ)
        s.setsockopt(zmq.LINGER, 0)
        apply(s, self.curve)
        s.connect(self.endpoint)
        self._socket = s
        return s

    def close(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def __enter__(self):
        return self

    def __exit__(self, *_):
        self.close()

    def reply(self, cmd: str, **args) -> Dict[str, Any]:
        """The whole reply map to `cmd` with `args` (keys beside `cmd`)."""
        request_id = next(self._ids)
        payload = msgpack.packb({"v": PROTOCOL_VERSION, "id": request_id, "cmd": cmd, **args},
                                use_bin_type=True)
        changing = cmd in CHANGING
        tries = 1 if changing else self.retries + 1
        wait_ms = max(self.timeout_ms, int(CHANGING_TIMEOUT * 1000)) if changing else self.timeout_ms
        for attempt in range(tries):
            s = self._socket or self._fresh()
            s.send(payload)
            if s.poll(wait_ms, zmq.POLLIN):
                reply = msgpack.unpackb(s.recv(), raw=False)
                if not isinstance(reply, dict):
                    raise ProtocolError(f"{cmd}: a reply that is not a map")
                if reply.get("id") not in (request_id, None):
                    raise ProtocolError(f"{cmd}: reply to id {reply.get('id')}, sent {request_id}")
                return reply
            # Lazy pirate: this socket is stuck in its send-receive cycle.
            self._fresh()
            self.resends += 1
        raise NoReply(f"{cmd}: no reply from {self.endpoint} after {tries} tries")

    def request(self, cmd: str, **args) -> Dict[str, Any]:
        """The result of `cmd`, or `DaemonError`."""
        reply = self.reply(cmd, **args)
        if not reply.get("ok"):
            e = reply.get("error") or {}
            raise DaemonError(cmd, e.get("code", "?"), e.get("message", ""))
        return reply.get("result") or {}

    # One method per command, as section 10 lists them.

    def hello(self, client: str = "hrrtc_client") -> Dict[str, Any]:
        result = self.request("hello", client=client)
        if result.get("protocol") != PROTOCOL_VERSION:
            raise ProtocolError(f"the daemon speaks protocol {result.get('protocol')}")
        return result

    def load_scene(self, path: str) -> None:
        self.request("load_scene", path=path)

    def set_params(self, **params) -> None:
        """Any of alpha, ellipse_gain, ellipse_min_area, ellipse_max_area
        (floats), contact (bool), shooter (`hrrtc`, `irrtc`, `none`), seed
        (int). All or nothing: one refused value changes none."""
        floats = {"alpha", "ellipse_gain", "ellipse_min_area", "ellipse_max_area"}
        args = {k: (float(v) if k in floats and v is not None else v) for k, v in params.items()}
        self.request("set_params", **args)

    def get_params(self) -> Dict[str, Any]:
        return self.request("get_params")

    def start(self) -> None:
        self.request("start")

    def pause(self) -> None:
        self.request("pause")

    def reset(self) -> None:
        self.request("reset")

    def shutdown(self) -> None:
        self.request("shutdown")

    def get_status(self) -> Status:
        return Status.from_wire(self.request("get_status"))

    def get_path(self) -> Optional[Path]:
        """The solution, or None before there is one."""
        try:
            return Path.from_wire(self.request("get_path"))
        except DaemonError as e:
            if e.code == "no_path":
                return None
            raise

    def get_scene(self, first: int = 0) -> SceneInfo:
        return SceneInfo.from_wire(self.request("get_scene", first=int(first)))

    def get_mesh(self, mesh: int, chunk: int) -> MeshChunk:
        return MeshChunk.from_wire(self.request("get_mesh", mesh=int(mesh), chunk=int(chunk)))

    def get_roadmap(self, first_node: int = 0, first_edge: int = 0) -> RoadmapPage:
        return RoadmapPage.from_wire(
            self.request("get_roadmap", first_node=int(first_node), first_edge=int(first_edge)))
