#!/usr/bin/env python3
"""Prints the mesh_rrtconnect arguments that describe an hrrtc scene file
whose part and obstacles are OBJ meshes (scale 1):

    bench/ompl/scene_args.py scenes/peg_in_hole.toml
"""
import math
import os
import sys
import tomllib


def main():
    path = sys.argv[1]
    base = os.path.dirname(os.path.abspath(path))
    with open(path, "rb") as f:
        s = tomllib.load(f)

    def mesh(shape, what):
        if "mesh" not in shape or shape.get("scale", 1.0) != 1.0 or not shape["mesh"].lower().endswith(".obj"):
            sys.exit(f"{path}: {what} must be an OBJ mesh with scale 1 for mesh_rrtconnect")
        return os.path.join(base, shape["mesh"])

    def pose(p):
        return [*p["position"], *p.get("orientation", [0.0, 0.0, 0.0, 1.0])]

    part = mesh(s["part"], "the part")
    radius = 0.0
    with open(part) as f:
        for line in f:
            w = line.split()
            if w and w[0] == "v":
                radius = max(radius, math.sqrt(sum(float(c) ** 2 for c in w[1:4])))
    args = ["--name", s.get("name", os.path.basename(path)[:-5]), "--part", part]
    for o in s.get("obstacles", []):
        args += ["--obstacle", mesh(o, o.get("name", "an obstacle")),
                 *pose({"position": o.get("position", [0, 0, 0]), "orientation": o.get("orientation", [0, 0, 0, 1])})]
    args += ["--bounds", *s["bounds"]["min"], *s["bounds"]["max"], "--start", *pose(s["start"]),
             "--goal", *pose(s["goal"]), "--radius", radius, "--resolution", s.get("resolution", 0.005)]
    print(" ".join(str(a) for a in args))


main()
