"""CURVE keys (proto/PROTOCOL.md section 1): the daemon's public key and
the client's key pair, read from the files `hrrtc keygen` writes (a `.key`
holds `public = "..."` and `secret = "..."`, a `.pub` the public line), and
set on a socket before it connects."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional

import zmq

_LINE = re.compile(r'^\s*(public|secret)\s*=\s*"([0-9A-Za-z.\-:+=^!/*?&<>()\[\]{}@%$#]{40})"\s*$')


class KeyFileError(ValueError):
    """A key file that does not hold what `hrrtc keygen` writes."""


def read_key_file(path) -> Dict[str, str]:
    """The Z85 keys a `.key` or `.pub` file holds, by name."""
    found = {}
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        m = _LINE.match(line)
        if not m:
            raise KeyFileError(f"{path}:{n}: not `public = \"<40 Z85 characters>\"` or `secret = ...`")
        found[m.group(1)] = m.group(2)
    if "public" not in found:
        raise KeyFileError(f"{path}: no public key")
    return found


@dataclass(frozen=True)
class CurveKeys:
    """What a client needs: the daemon's public key and its own pair (Z85)."""
    server_public: str
    public: str
    secret: str

    @classmethod
    def from_files(cls, daemon_pub, client_key) -> "CurveKeys":
        server = read_key_file(daemon_pub)["public"]
        mine = read_key_file(client_key)
        if "secret" not in mine:
            raise KeyFileError(f"{client_key}: no secret key (a .key file, not a .pub)")
        return cls(server, mine["public"], mine["secret"])

    @classmethod
    def from_secret(cls, server_public: str, secret: str) -> "CurveKeys":
        """From the daemon's public key and the client's secret alone."""
        public = zmq.curve_public(secret.encode()).decode()
        return cls(server_public, public, secret)

    def apply(self, socket: zmq.Socket) -> None:
        """Makes `socket` a CURVE client of the daemon (before connect)."""
        socket.curve_serverkey = self.server_public.encode()
        socket.curve_publickey = self.public.encode()
        socket.curve_secretkey = self.secret.encode()


def apply(socket: zmq.Socket, keys: Optional[CurveKeys]) -> None:
    if keys is not None:
        keys.apply(socket)
