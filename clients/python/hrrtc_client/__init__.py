"""hrrtc_client: a Python client for hrrtcd, the H-RRT-C planner daemon
(proto/PROTOCOL.md). Control requests with timeouts and resends
(`Control`), the streams (`Subscriber`, `Device`), the roadmap rebuilt
from deltas and pages (`Roadmap`), the scene and its meshes (`scene.download`),
CURVE keys (`CurveKeys`), Unity's frame (`unity`), the WebSocket gateway
(`Gateway`) and checks against proto/schema.json (`validate`).

    from hrrtc_client import Control, Subscriber, Roadmap, scene
    control = Control("tcp://127.0.0.1:5562")
    control.hello("my viewer")
    world = scene.download(control)            # obstacles and meshes
    roadmap, sub = Roadmap(), Subscriber("tcp://127.0.0.1:5561", ["roadmap"])
    roadmap.catch_up(control)                  # what was planned before we came
    while not control.get_status().solved:
        got = sub.recv(0.5)
        if got:
            roadmap.on_delta(got[1], control)  # pages fill any gap
"""

from . import scene, unity
from .control import Control, DaemonError, NoReply
from .keys import CurveKeys
from .messages import (PROTOCOL_VERSION, DeviceState, Feedback, Path, Pose, ProtocolError,
                       RoadmapDelta, RoadmapPage, SceneInfo, Status)
from .roadmap import Roadmap
from .streams import Device, Subscriber
from .websocket import Gateway

__all__ = [
    "Control", "DaemonError", "NoReply", "CurveKeys", "Device", "Subscriber", "Roadmap",
    "Gateway", "scene", "unity", "PROTOCOL_VERSION", "DeviceState", "Feedback", "Path",
    "Pose", "ProtocolError", "RoadmapDelta", "RoadmapPage", "SceneInfo", "Status",
]
__version__ = "0.1.0"
