"""The daemon's scene, downloaded with `get_scene` and `get_mesh` (proto/
PROTOCOL.md section 10): every obstacle page and every mesh chunk, so a
front end draws the planner's own geometry without the scene's files. A
`load_scene` while the pages come in (the generation changes) starts the
download again."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Tuple

from .messages import Obstacle, Pose, SceneInfo


@dataclass
class Mesh:
    """A triangle mesh in its own frame: vertices (m) and triangles, as the
    chunks gave them (each chunk's vertices apart)."""
    vertices: List[Tuple[float, float, float]] = field(default_factory=list)
    triangles: List[Tuple[int, int, int]] = field(default_factory=list)


@dataclass
class Scene:
    info: SceneInfo
    obstacles: List[Obstacle]
    meshes: Dict[int, Mesh]

    @property
    def generation(self) -> int:
        return self.info.generation

    def part_radius(self) -> float:
        """The largest distance from the part's origin to its vertices: the
        radius in a path's `length` (section 9)."""
        part = self.info.part
        if part["kind"] == "box":
            return math.sqrt(sum(s * s for s in part["size"])) / 2.0
        return max(math.sqrt(sum(c * c for c in v)) for v in self.meshes[part["mesh"]].vertices)


def _mesh_ids(info: SceneInfo, obstacles: List[Obstacle]):
    shapes = [info.part] + [o.shape for o in obstacles]
    return [(s["mesh"], s["chunks"]) for s in shapes if s.get("kind") == "mesh"]


def download(control, attempts: int = 3) -> Scene:
    """The whole scene: its pages, then its meshes."""
    for _ in range(attempts):
        first = control.get_scene(0)
        obstacles = list(first.obstacles)
        same = True
        while len(obstacles) < first.obstacles_total:
            page = control.get_scene(len(obstacles))
            if page.generation != first.generation or page.name != first.name:
                same = False
                break
            if not page.obstacles:
                raise ValueError(f"get_scene {len(obstacles)}: an empty page before the end")
            obstacles.extend(page.obstacles)
        if not same:
            continue
        meshes = {}
        for mesh, chunks in _mesh_ids(first, obstacles):
            m = Mesh()
            for chunk in range(chunks):
                c = control.get_mesh(mesh, chunk)
                base = len(m.vertices)
                p = c.positions
                m.vertices.extend((p[i], p[i + 1], p[i + 2]) for i in range(0, len(p), 3))
                ix = c.indices
                m.triangles.extend((base + ix[i], base + ix[i + 1], base + ix[i + 2])
                                   for i in range(0, len(ix), 3))
            meshes[mesh] = m
        if control.get_status().generation == first.generation:
            return Scene(first, obstacles, meshes)
    raise RuntimeError("the scene kept changing while it was downloaded")


