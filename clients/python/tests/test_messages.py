"""The package against the protocol's own files: proto/schema.json (the
package's copy must be it), every fixture valid under the schema and
decoded by the package's classes, whose keys are the schema's in order;
the Unity conversions; CURVE key files."""

import json
import math
from pathlib import Path

import msgpack
import pytest
import zmq

from hrrtc_client import messages, unity
from hrrtc_client.keys import CurveKeys, KeyFileError, read_key_file
from hrrtc_client.validate import errors, schema

REPO = Path(__file__).resolve().parents[3]
FIXTURES = REPO / "proto" / "fixtures"


def definition(fixture: str) -> str:
    for prefix, d in [("device_state", "DeviceStateMessage"), ("feedback", "FeedbackMessage"),
                      ("status", "StatusMessage"), ("roadmap_delta", "RoadmapDeltaMessage"),
                      ("path", "PathMessage"), ("request_", "RequestMessage"),
                      ("reply_", "ReplyMessage")]:
        if fixture.startswith(prefix):
            return d
    raise AssertionError(f"a fixture of unknown kind: {fixture}")


def fixtures():
    names = sorted(p.stem for p in FIXTURES.glob("*.msgpack"))
    assert len(names) >= 30, names
    return names


def test_the_packaged_schema_is_proto_schema_json():
    assert schema() == json.loads((REPO / "proto" / "schema.json").read_text())


@pytest.mark.parametrize("name", fixtures())
def test_every_fixture_is_valid_under_the_schema_and_matches_its_twin(name):
    value = msgpack.unpackb((FIXTURES / f"{name}.msgpack").read_bytes(), raw=False)
    twin = json.loads((FIXTURES / f"{name}.json").read_text())
    assert value == twin
    assert errors(definition(name), value) == []


@pytest.mark.parametrize("bad, why", [
    ({"v": 2, "id": 1, "cmd": "start", "force": 1}, "a key start does not take"),
    ({"v": 2, "id": 1, "cmd": "launch"}, "no such command"),
    ({"v": 2, "id": -1, "cmd": "start"}, "a negative id"),
    ({"v": 1, "id": 1, "cmd": "start"}, "another version"),
    ({"v": 2, "id": 1, "cmd": "set_params", "shooter": "HRRTC"}, "no such shooter"),
])
def test_the_schema_refuses_what_the_daemon_refuses(bad, why):
    assert errors("RequestMessage", bad), why


def test_the_schema_refuses_a_delta_or_feedback_of_the_wrong_shape():
    delta = msgpack.unpackb((FIXTURES / "roadmap_delta.msgpack").read_bytes(), raw=False)
    delta["nodes"][0]["position"] = [0.0, 1.0]
    assert errors("RoadmapDeltaMessage", delta)
    fb = msgpack.unpackb((FIXTURES / "feedback.msgpack").read_bytes(), raw=False)
    fb["mode"] = "sleeping"
    assert errors("FeedbackMessage", fb)
    del fb["mode"]
    assert errors("FeedbackMessage", fb)


STREAM = {"device_state": messages.DeviceState, "device_state_free": messages.DeviceState,
          "feedback": messages.Feedback, "feedback_guiding": messages.Feedback,
          "status": messages.Status, "roadmap_delta": messages.RoadmapDelta,
          "path": messages.Path}


@pytest.mark.parametrize("name", sorted(STREAM))
def test_stream_fixtures_decode_into_the_classes_and_back(name):
    value = msgpack.unpackb((FIXTURES / f"{name}.msgpack").read_bytes(), raw=False)
    obj = messages.decode_stream({"device_state": "device", "device_state_free": "device",
                                  "feedback": "feedback", "feedback_guiding": "feedback",
                                  "status": "status", "roadmap_delta": "roadmap",
                                  "path": "path"}[name], value)
    assert isinstance(obj, STREAM[name])
    again = messages.message(obj)
    for key, v in value.items():
        assert again[key] == v, key


def type_keys(name):
    return list(schema()["$defs"][name]["properties"])


@pytest.mark.parametrize("cls, name", [
    (messages.DeviceState, "DeviceState"), (messages.Feedback, "Feedback"),
    (messages.Status, "Status"), (messages.RoadmapDelta, "RoadmapDelta"),
    (messages.RoadmapPage, "RoadmapPage"), (messages.Path, "Path"),
    (messages.SceneInfo, "SceneInfo"), (messages.MeshChunk, "MeshChunk"),
    (messages.Pose, "Pose"), (messages.Contact, "Contact"),
    (messages.ContactPlane, "ContactPlane"), (messages.Ellipse, "Ellipse"),
])
def test_each_class_has_the_keys_of_the_rust_type_in_wire_order(cls, name):
    assert cls.keys() == type_keys(name)


def test_another_version_or_a_missing_key_is_refused():
    value = msgpack.unpackb((FIXTURES / "status.msgpack").read_bytes(), raw=False)
    with pytest.raises(messages.ProtocolError):
        messages.decode_stream("status", {**value, "v": 1})
    del value["nodes"]
    with pytest.raises(messages.ProtocolError):
        messages.decode_stream("status", value)


def rotate(q, v):
    x, y, z, w = q
    # v' = q v q*, the Hamilton product written out.
    t = [2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])]
    return [v[0] + w * t[0] + y * t[2] - z * t[1],
            v[1] + w * t[1] + z * t[0] - x * t[2],
            v[2] + w * t[2] + x * t[1] - y * t[0]]


def test_unity_conversions_are_involutions_that_keep_rotations_consistent():
    s = math.sin(0.3)
    q = [s * 0.48, s * 0.6, s * 0.64, math.cos(0.3)]
    v = [0.1, -0.2, 0.7]
    assert unity.vector(unity.vector(v)) == v
    assert unity.quaternion(unity.quaternion(q)) == q
    # Rotating then converting is converting then rotating.
    a = unity.vector(rotate(q, v))
    b = rotate(unity.quaternion(q), unity.vector(v))
    assert all(abs(x - y) < 1e-12 for x, y in zip(a, b))


def test_curve_key_files_as_keygen_writes_them(tmp_path):
    public, secret = (k.decode() for k in zmq.curve_keypair())
    key = tmp_path / "me.key"
    key.write_text(f'public = "{public}"\nsecret = "{secret}"\n')
    pub = tmp_path / "daemon.pub"
    pub.write_text(f'public = "{public}"\n')
    keys = CurveKeys.from_files(pub, key)
    assert (keys.public, keys.secret, keys.server_public) == (public, secret, public)
    assert CurveKeys.from_secret(public, secret).public == public
    with pytest.raises(KeyFileError):
        CurveKeys.from_files(pub, pub)
    (tmp_path / "bad.key").write_text('public = "short"\n')
    with pytest.raises(KeyFileError):
        read_key_file(tmp_path / "bad.key")


class Trickle:
    """A socket that gives `data` a few bytes at a time, timing out between
    pieces, as a slow link does."""

    def __init__(self, data, piece=3):
        self.pieces = [data[i:i + piece] for i in range(0, len(data), piece)]
        self.tick = 0

    def recv(self, _n):
        import socket
        self.tick += 1
        if self.tick % 2 == 0:
            raise socket.timeout()
        if not self.pieces:
            raise socket.timeout()
        return self.pieces.pop(0)

    def settimeout(self, _t):
        pass

    def sendall(self, _b):
        pass


def test_the_gateway_reader_survives_timeouts_in_the_middle_of_a_frame():
    from hrrtc_client.websocket import Gateway
    import struct

    def frame(payload, fin=True):
        n = len(payload)
        head = bytes([0x80 * fin | 0x2]) + (bytes([n]) if n < 126 else bytes([126]) + struct.pack("!H", n))
        return head + payload

    one = msgpack.packb("status") + msgpack.packb({"v": 2, "n": 1})
    big = msgpack.packb("roadmap") + msgpack.packb({"v": 2, "pad": "x" * 300})
    data = frame(one) + frame(big[:100], fin=False) + bytes([0x80, 126]) + struct.pack("!H", len(big) - 100) + big[100:]
    gw = Gateway.__new__(Gateway)
    gw.sock, gw.timeout, gw._buffer, gw._fragments = Trickle(data), 1.0, b"", []
    gw.pending, gw._heartbeats = [], set()
    import time as _time
    gw._last_sent = _time.monotonic()
    got = []
    for _ in range(1000):
        m = gw.recv(0.0)
        if m is not None:
            got.append(m)
        if len(got) == 2:
            break
    assert got == [("status", {"v": 2, "n": 1}), ("roadmap", {"v": 2, "pad": "x" * 300})]
