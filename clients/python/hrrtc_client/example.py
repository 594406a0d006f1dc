"""Starts hrrtcd, solves a scene through the protocol, and stops it: the
whole client in one run. It says hello, downloads the scene and its
meshes, acts as a device resting at the start (and checks that the
feedback answers it), follows the roadmap from its deltas (catching up by
pages where one is lost), and prints the path once start and goal are
connected.

    python -m hrrtc_client.example --hrrtcd target/release/hrrtcd --scenes scenes
"""

from __future__ import annotations

import argparse
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time

from . import scene as scenes
from .control import Control, NoReply
from .messages import DeviceState
from .roadmap import Roadmap
from .streams import Device, Subscriber


def free_ports(n):
    """n TCP ports free on loopback now (the daemon binds them next)."""
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def find_hrrtcd(given):
    for candidate in (given, os.environ.get("HRRTCD"), shutil.which("hrrtcd"),
                      os.path.join("target", "release", "hrrtcd")):
        if candidate and os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return os.path.abspath(candidate)
    raise SystemExit("no hrrtcd: give --hrrtcd PATH, set $HRRTCD, or build it "
                     "(cargo build --release -p hrrtcd)")


def start_daemon(hrrtcd, scenes_dir, workdir):
    device, publish, control = (f"tcp://127.0.0.1:{p}" for p in free_ports(3))
    process = subprocess.Popen(
        [hrrtcd, "--device", device, "--publish", publish, "--control", control,
         "--scene-dir", os.path.abspath(scenes_dir), "--no-checkpoint"],
        cwd=workdir, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return process, device, publish, control


def run(args) -> int:
    hrrtcd = find_hrrtcd(args.hrrtcd)
    workdir = tempfile.mkdtemp(prefix="hrrtc-client-")
    process, device_at, publish_at, control_at = start_daemon(hrrtcd, args.scenes, workdir)
    control = Control(control_at, timeout=2.0, retries=5)
    try:
        info = control.hello("hrrtc_client example")
        print(f"connected to {info['server']}, protocol {info['protocol']}")
        control.set_params(alpha=args.alpha, seed=args.seed)
        control.load_scene(args.scene)
        world = scenes.download(control)
        print(f"scene {world.info.name}: {len(world.obstacles)} obstacles, "
              f"{len(world.meshes)} meshes, part radius {world.part_radius():.4f} m")
        watch = Subscriber(publish_at, ["roadmap", "feedback", "status"])
        device = Device(device_at)
        roadmap = Roadmap()
        control.start()
        answered, until, t0 = 0, time.monotonic() + args.timeout, time.monotonic()
        status = control.get_status()
        while time.monotonic() < until:
            device.send(DeviceState.resting(0, time.monotonic() - t0, world.info.start))
            got = watch.recv(0.004)
            while got is not None:
                topic, msg = got
                if topic == "roadmap":
                    roadmap.on_delta(msg, control)
                elif topic == "feedback" and device.answers(msg):
                    answered += 1
                elif topic == "status":
                    status = msg
                got = watch.recv(0)
            if status.solved:
                break
        status = control.get_status()
        if not status.solved:
            print(f"not solved within {args.timeout} s: {status.nodes} nodes")
            return 2
        # Planning has stopped, but the last deltas may still be on their
        # way: pages until the roadmap is the one the status counts.
        try:
            roadmap.complete(control)
        except TimeoutError as e:
            print(f"the roadmap rebuilt here differs from the daemon's: {e}", file=sys.stderr)
            return 1
        path = control.get_path()
        print(f"solved in {path.time_s:.2f} s: {len(path.waypoints)} waypoints, "
              f"length {path.length:.3f}; roadmap {len(roadmap.nodes)} nodes and "
              f"{len(roadmap.edges)} edges (status: {status.nodes}, {status.edges}), "
              f"{roadmap.gaps} gaps filled from {roadmap.pages} pages; "
              f"{answered} feedback messages answered this device")
        if answered == 0:
            print("no feedback answered this device's states", file=sys.stderr)
            return 1
        return 0
    except NoReply as e:
        print(f"the daemon did not answer: {e}", file=sys.stderr)
        return 1
    finally:
        try:
            control.shutdown()
        except Exception:
            pass
        control.close()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
        shutil.rmtree(workdir, ignore_errors=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m hrrtc_client.example",
        description="Start hrrtcd, solve a scene through the protocol, print the path.")
    p.add_argument("--hrrtcd", help="the daemon binary (default: $HRRTCD, PATH, target/release/hrrtcd)")
    p.add_argument("--scenes", default="scenes", help="the scene directory (default: ./scenes)")
    p.add_argument("--scene", default="wall_hole", help="the scene to solve (default: wall_hole)")
    p.add_argument("--alpha", type=float, default=0.5, help="α, in [0, 1] (default 0.5)")
    p.add_argument("--seed", type=int, default=1, help="the planner's seed (default 1)")
    p.add_argument("--timeout", type=float, default=60.0, help="give up after this many seconds")
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
