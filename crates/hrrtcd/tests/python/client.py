"""A front end written from proto/PROTOCOL.md alone, with pyzmq and msgpack
(libzmq, not hrrtc's Rust code): hello, load the scene, set parameters,
start, move the part along the scene's route through the wall's hole at
250 Hz, read feedback and status until solved, get the path, shut down.

usage: client.py DEVICE PUBLISH CONTROL SCENE_PATH
With HRRTC_SERVER_KEY (the daemon's public key) and HRRTC_CLIENT_SECRET
(this client's secret key), both Z85, every socket uses CURVE.
Prints one JSON line with what it saw; exits non-zero on any failure."""

import json
import math
import os
import sys
import time

import msgpack
import zmq

V = 2
device_ep, publish_ep, control_ep, scene_name = sys.argv[1:5]
ctx = zmq.Context()
SERVER_KEY = os.environ.get("HRRTC_SERVER_KEY")
CLIENT_SECRET = os.environ.get("HRRTC_CLIENT_SECRET")


def socket(kind):
    s = ctx.socket(kind)
    if SERVER_KEY:
        s.curve_serverkey = SERVER_KEY.encode()
        s.curve_secretkey = CLIENT_SECRET.encode()
        s.curve_publickey = zmq.curve_public(CLIENT_SECRET.encode())
    return s


control = socket(zmq.REQ)
control.setsockopt(zmq.LINGER, 0)
control.setsockopt(zmq.RCVTIMEO, 5000)
control.connect(control_ep)
next_id = 0


def request(cmd, **args):
    global next_id
    next_id += 1
    control.send(msgpack.packb({"v": V, "id": next_id, "cmd": cmd, **args}))
    reply = msgpack.unpackb(control.recv())
    assert reply["v"] == V and reply["id"] == next_id, reply
    if not reply["ok"]:
        raise RuntimeError(f'{cmd}: {reply["error"]["code"]}: {reply["error"]["message"]}')
    assert reply["cmd"] == cmd, reply
    return reply["result"]


hello = request("hello", client="python test client")
assert hello["protocol"] == V, hello
if hello["scene"] is None:
    request("load_scene", path=scene_name)
assert request("hello", client="python test client")["scene"] == "wall_hole"
request("set_params", alpha=0.5, seed=7, shooter="hrrtc", contact=True)

device = socket(zmq.PUB)
device.setsockopt(zmq.LINGER, 0)
device.connect(device_ep)
watch = socket(zmq.SUB)
watch.setsockopt(zmq.LINGER, 0)
watch.setsockopt(zmq.RCVHWM, 100)
watch.connect(publish_ep)
for topic in (b"feedback", b"status", b"path"):
    watch.setsockopt(zmq.SUBSCRIBE, topic)

# The scene's route (scenes/wall_hole.toml): through the hole, turning 90°
# about z on the last leg.
s = math.sqrt(0.5)
route = [
    ([-0.35, -0.25, -0.2], [0.0, 0.0, 0.0, 1.0]),
    ([-0.15, 0.15, 0.1], [0.0, 0.0, 0.0, 1.0]),
    ([0.15, 0.15, 0.1], [0.0, 0.0, 0.0, 1.0]),
    ([0.35, 0.25, 0.25], [0.0, 0.0, s, s]),
]


def pose_at(u):
    """The pose a fraction u in [0, 1] along the route (by leg)."""
    legs = len(route) - 1
    i = min(int(u * legs), legs - 1)
    f = u * legs - i
    (p0, q0), (p1, q1) = route[i], route[i + 1]
    p = [a + (b - a) * f for a, b in zip(p0, p1)]
    q = [a + (b - a) * f for a, b in zip(q0, q1)]
    n = math.sqrt(sum(c * c for c in q))
    return {"position": p, "orientation": [c / n for c in q]}


seen = {"feedback": 0, "status": 0, "path": 0, "modes": set(), "guiding_force": 0.0}
last_status = None
seq, t0, started = 0, time.monotonic(), False
previous = pose_at(0.0)["position"]
deadline = t0 + 60.0
solved = False
while time.monotonic() < deadline:
    # Back and forth along the route, 4 s each way.
    phase = ((time.monotonic() - t0) / 4.0) % 2.0
    u = phase if phase <= 1.0 else 2.0 - phase
    pose = pose_at(u)
    state = {
        "v": V, "frame_id": "scene", "seq": seq, "t": time.monotonic(),
        "pose": pose, "handle": pose,
        "force": [0.0, 0.0, 0.0], "torque": [0.0, 0.0, 0.0],
        "contact": None,
        "delta_p": [a - b for a, b in zip(pose["position"], previous)],
    }
    previous = pose["position"]
    device.send_multipart([b"device", msgpack.packb(state)])
    seq += 1
    while watch.poll(0):
        topic, payload = watch.recv_multipart()
        msg = msgpack.unpackb(payload)
        assert msg["v"] == V, msg
        name = topic.decode()
        seen[name] += 1
        if name == "feedback":
            seen["modes"].add(msg["mode"])
            if msg["mode"] == "guiding":
                seen["guiding_force"] = max(
                    seen["guiding_force"], math.sqrt(sum(c * c for c in msg["force"])))
            assert math.sqrt(sum(c * c for c in msg["force"])) <= 5.0 + 1e-9, msg
        elif name == "status":
            last_status = msg
    # Start once the daemon has seen the device, so the operator counts.
    if not started and last_status is not None and last_status["link"] == "up":
        request("start")
        started = True
    if started and last_status is not None and last_status["solved"] and "guiding" in seen["modes"]:
        solved = True
        break
    time.sleep(1 / 250)

assert solved, f"not solved within 60 s: {last_status}"
status = request("get_status")
assert status["solved"] and status["state"] == "solved", status
assert status["link"] == "up", status
assert status["sources"]["operator"]["drawn"] > 0, status["sources"]
assert status["dropped"]["undecodable"] == 0 and status["dropped"]["invalid"] == 0, status
path = request("get_path")
first, last = path["waypoints"][0], path["waypoints"][-1]
assert all(abs(a - b) < 1e-4 for a, b in zip(first["position"], route[0][0])), first
assert all(abs(a - b) < 1e-4 for a, b in zip(last["position"], route[-1][0])), last
assert path["length"] > 0.0, path
request("shutdown")
print(json.dumps({
    "waypoints": len(path["waypoints"]),
    "length": path["length"],
    "nodes": status["nodes"],
    "operator_drawn": status["sources"]["operator"]["drawn"],
    "states_sent": seq,
    "feedback": seen["feedback"],
    "status_messages": seen["status"],
    "modes": sorted(seen["modes"]),
    "guiding_force": seen["guiding_force"],
}))
