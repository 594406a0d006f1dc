"""The protocol's messages as Python dataclasses (proto/PROTOCOL.md
sections 6 to 10), with their conversion from and to the wire's maps.

Each class lists its fields in the order the wire carries them, as
proto/schema.json does (generated from the Rust types); the package's tests
check that the two agree. Decoding ignores keys a class does not know, as
stream receivers must (section 2), and fills optional keys an older daemon
leaves out with their defaults. Poses are [x, y, z] + quaternion
[x, y, z, w], SI units, the scene's right-handed Z-up frame.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

PROTOCOL_VERSION = 2


class ProtocolError(ValueError):
    """A message that does not have the protocol's shape."""


def _convert(kind: Any, value: Any) -> Any:
    """A wire value as the annotated type `kind` (dataclasses, their lists
    and optionals; anything else as it is)."""
    if value is None:
        return None
    origin = typing.get_origin(kind)
    if origin is typing.Union:
        inner = [a for a in typing.get_args(kind) if a is not type(None)]
        return _convert(inner[0], value)
    if origin in (list, List):
        (inner,) = typing.get_args(kind)
        if not isinstance(value, (list, tuple)):
            raise ProtocolError(f"expected an array, got {value!r}")
        return [_convert(inner, v) for v in value]
    if dataclasses.is_dataclass(kind):
        return kind.from_wire(value)
    return value


def _wire(value: Any) -> Any:
    if dataclasses.is_dataclass(value):
        return value.to_wire()
    if isinstance(value, (list, tuple)):
        return [_wire(v) for v in value]
    return value


class Wire:
    """What every message class shares: `from_wire(map)` and `to_wire()`."""

    @classmethod
    def from_wire(cls, d: Dict[str, Any]):
        if not isinstance(d, dict):
            raise ProtocolError(f"{cls.__name__}: expected a map, got {type(d).__name__}")
        for key in getattr(cls, "REQUIRED", ()):
            if key not in d:
                raise ProtocolError(f"{cls.__name__}: no `{key}`")
        hints = typing.get_type_hints(cls)
        values = {}
        for f in dataclasses.fields(cls):
            if f.name in d:
                values[f.name] = _convert(hints[f.name], d[f.name])
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ProtocolError(f"{cls.__name__}: no `{f.name}`")
        return cls(**values)

    def to_wire(self) -> Dict[str, Any]:
        return {f.name: _wire(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def keys(cls) -> List[str]:
        """The keys in wire order."""
        return [f.name for f in dataclasses.fields(cls)]


def message(m: Wire) -> Dict[str, Any]:
    """A message map as sent: `v` first, then the fields."""
    return {"v": PROTOCOL_VERSION, **m.to_wire()}


@dataclass
class Pose(Wire):
    position: List[float]
    orientation: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 1.0])

    def to_wire(self):
        return {"position": [float(x) for x in self.position],
                "orientation": [float(x) for x in self.orientation]}


@dataclass
class Contact(Wire):
    point: List[float]
    normal: List[float]
    depth: float


@dataclass
class DeviceState(Wire):
    """Section 6: q_device (`pose`), the handle, and the operator's force."""
    frame_id: str
    seq: int
    t: float
    pose: Pose
    handle: Pose
    force: List[float]
    torque: List[float]
    contact: Optional[Contact] = None
    delta_p: Optional[List[float]] = None

    @classmethod
    def resting(cls, seq: int, t: float, pose: Pose) -> "DeviceState":
        """The part held still at `pose`, no force."""
        return cls("scene", seq, float(t), pose, pose, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])

    def to_wire(self):
        d = super().to_wire()
        d["force"] = [float(x) for x in self.force]
        d["torque"] = [float(x) for x in self.torque]
        d["t"] = float(self.t)
        return d


@dataclass
class ContactPlane(Wire):
    point: List[float]
    normal: List[float]
    tangent: List[float]


@dataclass
class Ellipse(Wire):
    center: List[float]
    normal: List[float]
    tangent: List[float]
    major_axis: List[float]
    semi_major: float
    semi_minor: float
    theta: float
    phi: float
    area: float


@dataclass
class Feedback(Wire):
    """Section 7: the guidance to add, and what the planner does."""
    seq: int
    t: float
    device_seq: int
    device_t: float
    force: List[float]
    torque: List[float]
    mode: str
    plane: Optional[ContactPlane] = None
    ellipse: Optional[Ellipse] = None
    pose: Optional[Pose] = None
    handle: Optional[Pose] = None
    received_t: Optional[float] = None


@dataclass
class Status(Wire):
    """Section 8. The counter maps (`sources`, `dropped`, ...) stay dicts."""
    t: float
    state: str
    iterations: int
    iterations_per_s: float
    nodes: int
    edges: int
    components: int
    collision_checks: int
    alpha: float
    solved: bool
    link: str
    device_states: int
    sources: Dict[str, Any]
    dropped: Dict[str, Any]
    elapsed_s: float
    scene: Optional[str] = None
    generation: int = 0
    roadmap_full: bool = False
    connections: Dict[str, Any] = field(default_factory=dict)
    web: Dict[str, Any] = field(default_factory=dict)
    projection: Dict[str, Any] = field(default_factory=dict)
    adaptive: Dict[str, Any] = field(default_factory=dict)


@dataclass
class RoadmapDelta(Wire):
    """Section 9: new nodes and edges, numbered as the daemon numbers them.
    `first_edge` is None from an older daemon that does not send it."""
    seq: int = 0
    generation: int = 0
    first_node: int = 0
    first_edge: Optional[int] = None
    nodes: List[Pose] = field(default_factory=list)
    edges: List[List[int]] = field(default_factory=list)
    sources: List[str] = field(default_factory=list)

    REQUIRED = ("first_node", "nodes", "edges")


@dataclass
class RoadmapPage(Wire):
    """Section 9: a page of `get_roadmap`."""
    generation: int
    delta_seq: Optional[int]
    nodes_total: int
    edges_total: int
    first_node: int
    first_edge: int
    nodes: List[Pose]
    sources: List[str]
    edges: List[List[int]]


@dataclass
class Path(Wire):
    """Section 9: the solution."""
    waypoints: List[Pose]
    length: float
    time_s: float
    sources: List[str] = field(default_factory=list)


@dataclass
class Obstacle(Wire):
    name: str
    pose: Pose
    shape: Dict[str, Any]


@dataclass
class SceneInfo(Wire):
    """Section 10, `get_scene`: one page of the scene."""
    name: str
    description: str
    bounds: Dict[str, List[float]]
    resolution: float
    start: Pose
    goal: Pose
    part: Dict[str, Any]
    obstacles_total: int
    first: int
    obstacles: List[Obstacle]
    generation: int = 0


@dataclass
class MeshChunk(Wire):
    """Section 10, `get_mesh`: at most 1,024 triangles that stand alone."""
    mesh: int
    chunk: int
    chunks: int
    positions: List[float]
    indices: List[int]


# Each stream topic and the class of its payload.
TOPICS = {
    "device": DeviceState,
    "feedback": Feedback,
    "status": Status,
    "roadmap": RoadmapDelta,
    "path": Path,
}


def decode_stream(topic: str, payload: Dict[str, Any]):
    """A stream message's map as its class; refuses another version."""
    if payload.get("v") != PROTOCOL_VERSION:
        raise ProtocolError(f"protocol version {payload.get('v')!r}, this client speaks {PROTOCOL_VERSION}")
    kind = TOPICS.get(topic)
    if kind is None:
        raise ProtocolError(f"unknown topic {topic!r}")
    return kind.from_wire(payload)
