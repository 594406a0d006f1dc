#!/usr/bin/env python3
"""Writes hrrtc's two mesh scenes and their meshes (metres, Z up).

    python3 scenes/make_mesh_scenes.py            # from the repository root
    python3 scenes/make_mesh_scenes.py --out DIR  # somewhere else

peg_in_hole: a cylindrical peg (2,560 triangles) through a chamfered hole in
a 0.7 m block (2,560 triangles): 6 mm of radial clearance in a 40 mm bore.

ring_puzzle: a ring (2,048 triangles, tube 20 mm across, hole 40 mm) linked
on an open ring (3,104 triangles, tube 30 mm across); it comes off only
through the gap, 28 mm wide at the inner edge: 4 mm on each side of the
ring's tube.

Every mesh is closed and wound outwards (the script checks its signed
volume and that every edge has one opposite edge), so hrrtc treats each as a
solid. Output is deterministic: the same script writes the same bytes.
"""

import argparse
import math
import os
import sys

# peg_in_hole
BLOCK = 0.7  # block side (m); wider than the bounds plus the peg's radius
THICK = 0.04  # block thickness
HOLE_R = 0.033  # hole radius
CHAMFER = 0.008  # 45 degree chamfer at the top
PEG_R = 0.027
PEG_L = 0.12
SEGMENTS = 256  # around the hole and the peg (a multiple of 8)
PEG_RINGS = 4  # rings of quads along the peg

# ring_puzzle
R1, T1 = 0.10, 0.015  # open ring: centre-line radius, tube radius
R2, T2 = 0.03, 0.010  # moving ring
CLEAR = 0.004  # clearance on each side of the moving ring's tube in the gap
ARC_SEGMENTS, RING_SEGMENTS, TUBE_SEGMENTS = 96, 64, 16
# Half the gap's angle: the two end caps are 2 * CLEAR + 2 * T2 apart at the
# open ring's inner edge.
HALF_GAP = math.asin((T2 + CLEAR) / (R1 - T1))


class Mesh:
    def __init__(self):
        self.v, self.f = [], []

    def vertex(self, p):
        self.v.append(p)
        return len(self.v) - 1

    def tri(self, a, b, c):
        self.f.append((a, b, c))

    def quad(self, a, b, c, d):  # counter-clockwise seen from outside
        self.tri(a, b, c)
        self.tri(a, c, d)

    def check(self, name):
        edges = {}
        for a, b, c in self.f:
            for e in ((a, b), (b, c), (c, a)):
                edges[e] = edges.get(e, 0) + 1
        bad = [e for e, n in edges.items() if n != 1 or edges.get((e[1], e[0])) != 1]
        if bad:
            sys.exit(f"{name}: {len(bad)} unmatched edges, e.g. {bad[:3]}")
        vol = 0.0
        for a, b, c in self.f:
            (ax, ay, az), (bx, by, bz), (cx, cy, cz) = self.v[a], self.v[b], self.v[c]
            vol += (ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)) / 6
        if vol <= 0:
            sys.exit(f"{name}: signed volume {vol} is not positive (wound inwards)")
        return vol

    def write(self, path, comment):
        with open(path, "w", newline="\n") as out:
            out.write(f"# {comment}\n# {len(self.v)} vertices, {len(self.f)} triangles; metres\n")
            for x, y, z in self.v:
                out.write(f"v {x:.9g} {y:.9g} {z:.9g}\n")
            for a, b, c in self.f:
                out.write(f"f {a + 1} {b + 1} {c + 1}\n")


def circle(r, z, n):
    return [(r * math.cos(2 * math.pi * i / n), r * math.sin(2 * math.pi * i / n), z) for i in range(n)]


def to_square(half, z, n):
    """The square's boundary hit by the rays of `circle` (corners included)."""
    pts = []
    for i in range(n):
        a = 2 * math.pi * i / n
        c, s = math.cos(a), math.sin(a)
        k = half / max(abs(c), abs(s))
        pts.append((k * c, k * s, z))
    return pts


def block_with_hole():
    m, n, h, t = Mesh(), SEGMENTS, BLOCK / 2, THICK / 2
    ring = lambda pts: [m.vertex(p) for p in pts]
    top_sq, bot_sq = ring(to_square(h, t, n)), ring(to_square(h, -t, n))
    top_c = ring(circle(HOLE_R + CHAMFER, t, n))  # chamfer's rim
    mid_c = ring(circle(HOLE_R, t - CHAMFER, n))  # chamfer meets the bore
    bot_c = ring(circle(HOLE_R, -t, n))
    for i in range(n):
        j = (i + 1) % n
        m.quad(top_c[i], top_sq[i], top_sq[j], top_c[j])  # top face, +z
        m.quad(bot_c[i], bot_c[j], bot_sq[j], bot_sq[i])  # bottom face, -z
        m.quad(bot_sq[i], bot_sq[j], top_sq[j], top_sq[i])  # outer sides
        m.quad(top_c[i], top_c[j], mid_c[j], mid_c[i])  # chamfer, facing the axis
        m.quad(mid_c[i], mid_c[j], bot_c[j], bot_c[i])  # bore, facing the axis
    return m


def peg():
    m, n = Mesh(), SEGMENTS
    rings = [[m.vertex(p) for p in circle(PEG_R, -PEG_L / 2 + PEG_L * k / PEG_RINGS, n)]
             for k in range(PEG_RINGS + 1)]
    bottom, top = m.vertex((0, 0, -PEG_L / 2)), m.vertex((0, 0, PEG_L / 2))
    for i in range(n):
        j = (i + 1) % n
        for k in range(PEG_RINGS):
            m.quad(rings[k][i], rings[k][j], rings[k + 1][j], rings[k + 1][i])
        m.tri(bottom, rings[0][j], rings[0][i])
        m.tri(top, rings[-1][i], rings[-1][j])
    return m


def torus(R, r, start, end, segments, tube, closed):
    """A torus in the xy-plane about the origin from angle `start` to `end`;
    an open arc gets flat end caps."""
    m = Mesh()
    count = segments if closed else segments + 1
    rings = []
    for i in range(count):
        a = start + (end - start) * i / segments
        ca, sa = math.cos(a), math.sin(a)
        rings.append([m.vertex(((R + r * math.cos(b)) * ca, (R + r * math.cos(b)) * sa, r * math.sin(b)))
                      for b in (2 * math.pi * k / tube for k in range(tube))])
    for i in range(segments):
        u, w = rings[i], rings[(i + 1) % count]
        for k in range(tube):
            l = (k + 1) % tube
            m.quad(u[k], w[k], w[l], u[l])
    if not closed:
        for ring, a, sign in ((rings[0], start, 1), (rings[-1], end, -1)):
            c = m.vertex((R * math.cos(a), R * math.sin(a), 0.0))
            for k in range(tube):
                l = (k + 1) % tube
                if sign > 0:
                    m.tri(c, ring[k], ring[l])
                else:
                    m.tri(c, ring[l], ring[k])
    return m


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def about(axis, angle):
    s = math.sin(angle / 2)
    return tuple(c * s for c in axis) + (math.cos(angle / 2),)


def fmt(v):
    return "[" + ", ".join(f"{round(x, 9) + 0.0:.7g}" for x in v) + "]"


def pose(table, p, q=(0.0, 0.0, 0.0, 1.0)):
    return f"[{table}]\nposition = {fmt(p)}\norientation = {fmt(q)}\n"


def scene_text(name, description, part, bounds, obstacle, route):
    """A scene file: one mesh part, one mesh obstacle at the origin, the
    route's first and last poses as start and goal."""
    text = f'''# Written by scenes/make_mesh_scenes.py: edit the script, not this file.
name = "{name}"
description = "{description}"
resolution = 0.005

[part]
mesh = "parts/{part}"

[bounds]
min = {fmt(bounds[0])}
max = {fmt(bounds[1])}

{pose("start", *route[0])}
{pose("goal", *route[-1])}
[[obstacles]]
name = "{obstacle[0]}"
mesh = "parts/{obstacle[1]}"
'''
    for p, q in route:
        text += "\n" + pose("[route]", p, q)
    return text


def peg_scene():
    tilt = about((1, 0, 0), math.radians(40))
    upright = (0.0, 0.0, 0.0, 1.0)
    route = [((0.15, 0.1, 0.15), tilt), ((0.0, 0.0, 0.13), upright), ((0.0, 0.0, -0.13), upright),
             ((-0.05, -0.1, -0.15), upright)]
    return scene_text("peg_in_hole", "a 54 mm peg through a 66 mm chamfered hole in a 40 mm block (meshes)",
                      "peg.obj", ((-0.25, -0.25, -0.2), (0.25, 0.25, 0.2)),
                      ("block with a chamfered hole", "chamfered_hole.obj"), route)


def ring_scene():
    # The ring's normal (its local z) along the open ring's tangent at angle a.
    def linked(a):
        q = quat_mul(about((0, 0, 1), a), about((1, 0, 0), -math.pi / 2))
        return (R1 * math.cos(a), R1 * math.sin(a), 0.0), q

    route = [linked(math.pi * (12 - k) / 12) for k in range(13)] + [((0.28, 0.0, 0.0), linked(0.0)[1])]
    return scene_text("ring_puzzle", "a ring linked on an open ring, off only through a 28 mm gap (meshes)",
                      "ring.obj", ((-0.3, -0.2, -0.15), (0.32, 0.2, 0.15)), ("open ring", "open_ring.obj"), route)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=here, help="scenes directory to write (default: this one)")
    out = ap.parse_args().out
    os.makedirs(os.path.join(out, "parts"), exist_ok=True)
    meshes = {
        "chamfered_hole.obj": (block_with_hole(), "0.7 x 0.7 x 0.04 m block, 66 mm hole, 8 mm chamfer on top"),
        "peg.obj": (peg(), "peg: cylinder 54 mm across, 120 mm long, axis z, centred"),
        "open_ring.obj": (torus(R1, T1, HALF_GAP, 2 * math.pi - HALF_GAP, ARC_SEGMENTS, TUBE_SEGMENTS, False),
                          "open ring: centre line 0.1 m, tube 15 mm, gap about +x"),
        "ring.obj": (torus(R2, T2, 0.0, 2 * math.pi, RING_SEGMENTS, TUBE_SEGMENTS, True),
                     "ring: centre line 30 mm, tube 10 mm, in the xy-plane, centred"),
    }
    for name, (mesh, comment) in meshes.items():
        mesh.check(name)
        mesh.write(os.path.join(out, "parts", name), comment)
    for name, text in (("peg_in_hole.toml", peg_scene()), ("ring_puzzle.toml", ring_scene())):
        with open(os.path.join(out, name), "w", newline="\n") as f:
            f.write(text)


if __name__ == "__main__":
    main()
