"""Unity's left-handed, Y-up frame and the scene's right-handed, Z-up one
(proto/PROTOCOL.md section 4). Unity's X is the scene's X, its Y (up) the
scene's Z and its Z (forward) the scene's Y: a reflection, so vectors,
axial vectors and quaternions convert differently. Each conversion is its
own inverse: the same function goes either way."""

from __future__ import annotations

from typing import Sequence

from .messages import Pose


def vector(v: Sequence[float]):
    """Positions, displacements, forces, normals, axes."""
    x, y, z = v
    return [float(x), float(z), float(y)]


def axial(v: Sequence[float]):
    """Torques and angular velocities."""
    x, y, z = v
    return [-float(x), -float(z), -float(y)]


def quaternion(q: Sequence[float]):
    """[x, y, z, w]."""
    x, y, z, w = q
    return [-float(x), -float(z), -float(y), float(w)]


def pose(p: Pose) -> Pose:
    return Pose(vector(p.position), quaternion(p.orientation))
