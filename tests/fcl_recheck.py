#!/usr/bin/env python3
"""Re-checks paths against a scene with independent geometry code (FCL,
through python-fcl), at a finer step than the planner's.

    python tests/fcl_recheck.py SCENE.toml PATH.json [PATH.json ...] [--fraction 10]

A path is a JSON list of {"position": [x, y, z], "orientation": [x, y, z, w]}
(what `hrrtc plan --output` and bench/ompl/mesh_rrtconnect --path-out
write). Each edge is the motion hrrtc plans with: position by linear
interpolation, orientation by slerp on the short arc, checked at
ceil(d / (resolution / fraction)) + 1 states, d = |dp| + radius * angle. The
scene is read from its TOML file with this script's own OBJ and STL readers:
nothing of hrrtc's is used. Prints one JSON line per path: states checked,
states in collision, and the first one.
"""

import argparse
import json
import math
import os
import struct
import sys
import tomllib

import fcl
import numpy as np


def read_obj(path):
    v, f = [], []
    with open(path, errors="replace") as src:
        for line in src:
            w = line.split("#")[0].split()
            if not w:
                continue
            if w[0] == "v":
                v.append([float(c) for c in w[1:4]])
            elif w[0] == "f":
                idx = [int(x.split("/")[0]) for x in w[1:]]
                idx = [i - 1 if i > 0 else len(v) + i for i in idx]
                f += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(v, float), np.array(f, int)


def read_stl(path):
    data = open(path, "rb").read()
    if len(data) >= 84:
        n = struct.unpack_from("<I", data, 80)[0]
        if 84 + 50 * n == len(data):
            v = [struct.unpack_from("<3f", data, 84 + 50 * t + 12 + 12 * k) for t in range(n) for k in range(3)]
            return np.array(v, float), np.arange(3 * n).reshape(-1, 3)
    v = [[float(c) for c in line.split()[1:4]] for line in data.decode(errors="replace").splitlines()
         if line.strip().startswith("vertex")]
    return np.array(v, float), np.arange(len(v)).reshape(-1, 3)


def geometry(shape, base):
    """An FCL geometry and the shape's vertices (for the part's radius)."""
    if "box" in shape:
        x, y, z = shape["box"]
        corners = np.array([[sx * x / 2, sy * y / 2, sz * z / 2] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return fcl.Box(x, y, z), corners
    path = os.path.join(base, shape["mesh"])
    v, f = (read_stl if path.lower().endswith(".stl") else read_obj)(path)
    v = v * shape.get("scale", 1.0)
    m = fcl.BVHModel()
    m.beginModel(len(v), len(f))
    m.addSubModel(v, f)
    m.endModel()
    return m, v


def transform(position, orientation):
    x, y, z, w = orientation
    return fcl.Transform(np.array([w, x, y, z], float), np.array(position, float))


def slerp(a, b, t):
    a, b = np.array(a, float), np.array(b, float)
    a /= np.linalg.norm(a)
    b /= np.linalg.norm(b)
    d = float(np.dot(a, b))
    if d < 0:
        b, d = -b, -d
    if d > 0.9999995:
        q = a + (b - a) * t
        return q / np.linalg.norm(q), 0.0
    th = math.acos(min(1.0, d))
    q = (math.sin((1 - t) * th) * a + math.sin(t * th) * b) / math.sin(th)
    return q / np.linalg.norm(q), 2 * th


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("paths", nargs="+")
    ap.add_argument("--fraction", type=float, default=10.0, help="check every resolution / FRACTION")
    args = ap.parse_args()
    base = os.path.dirname(os.path.abspath(args.scene))
    with open(args.scene, "rb") as f:
        scene = tomllib.load(f)
    part_geom, part_vertices = geometry(scene["part"], base)
    radius = float(np.max(np.linalg.norm(part_vertices, axis=1)))
    obstacles = []
    for o in scene.get("obstacles", []):
        g, _ = geometry(o, base)
        tf = transform(o.get("position", [0, 0, 0]), o.get("orientation", [0, 0, 0, 1]))
        obstacles.append((o.get("name", "obstacle"), fcl.CollisionObject(g, tf)))
    step = scene.get("resolution", 0.005) / args.fraction
    part = fcl.CollisionObject(part_geom, fcl.Transform())

    def colliding(p, q):
        part.setTransform(transform(p, q))
        for name, o in obstacles:
            if fcl.collide(part, o, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                return name
        return None

    for path in args.paths:
        with open(path) as f:
            poses = json.load(f)
        states, bad, first = 0, 0, None
        for k in range(len(poses) - 1):
            a, b = poses[k], poses[k + 1]
            pa, pb = np.array(a["position"], float), np.array(b["position"], float)
            _, angle = slerp(a["orientation"], b["orientation"], 1.0)
            d = float(np.linalg.norm(pb - pa)) + radius * angle
            n = max(1, math.ceil(d / step))
            for i in range(0 if k == 0 else 1, n + 1):
                t = i / n
                q, _ = slerp(a["orientation"], b["orientation"], t)
                p = pa + (pb - pa) * t
                states += 1
                hit = colliding(p, [q[0], q[1], q[2], q[3]])
                if hit:
                    bad += 1
                    if first is None:
                        first = {"edge": k, "t": t, "obstacle": hit, "position": list(p), "orientation": list(q)}
        print(json.dumps({"path": path, "waypoints": len(poses), "states": states, "colliding": bad,
                          "step": step, "first": first}))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
