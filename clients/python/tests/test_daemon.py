"""The package against a real hrrtcd: the example solves wall_hole; a
client that loses deltas rebuilds the roadmap from pages; the gateway and
CURVE work; a daemon that is not there gives NoReply, not a hang; and every
message of a 20 s `hrrtc demo` run is valid under proto/schema.json."""

import re
import subprocess
import time

import msgpack
import pytest
import zmq

from hrrtc_client import Control, DaemonError, Gateway, NoReply, Roadmap, Subscriber, scene
from hrrtc_client import example
from hrrtc_client.keys import CurveKeys
from hrrtc_client.validate import errors, message_definition


class Daemon:
    """hrrtcd on free loopback ports, stopped when the test ends."""

    def __init__(self, hrrtcd, repo, tmp_path, *extra):
        ports = example.free_ports(4)
        self.device, self.publish, self.control = (f"tcp://127.0.0.1:{p}" for p in ports[:3])
        self.web_port = ports[3]
        self.process = subprocess.Popen(
            [hrrtcd, "--device", self.device, "--publish", self.publish,
             "--control", self.control, "--scene-dir", str(repo / "scenes"),
             "--no-checkpoint", *extra],
            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def stop(self):
        self.process.terminate()
        try:
            self.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.process.kill()


@pytest.fixture
def daemon(hrrtcd, repo, tmp_path):
    d = Daemon(hrrtcd, repo, tmp_path)
    yield d
    d.stop()


def test_the_example_solves_wall_hole(hrrtcd, repo, monkeypatch):
    monkeypatch.chdir(repo)
    assert example.main(["--hrrtcd", hrrtcd, "--scenes", "scenes", "--timeout", "120"]) == 0


def test_a_client_that_loses_deltas_rebuilds_the_roadmap_from_pages(daemon):
    control = Control(daemon.control, retries=5)
    control.hello("pytest")
    control.set_params(alpha=1.0, seed=3)
    control.load_scene("wall_hole")
    world = scene.download(control)
    assert world.info.name == "wall_hole" and world.obstacles
    sub = Subscriber(daemon.publish, ["roadmap"])
    roadmap, seen = Roadmap(), 0
    control.start()
    until = time.monotonic() + 120
    while time.monotonic() < until:
        got = sub.recv(0.05)
        if got is not None:
            seen += 1
            if seen % 3 != 0:          # one delta in three is lost
                roadmap.on_delta(got[1], control)
        status = control.get_status()
        if status.solved:
            break
    assert status.solved
    roadmap.complete(control)
    status = control.get_status()
    assert (len(roadmap.nodes), len(roadmap.edges)) == (status.nodes, status.edges)
    assert roadmap.generation == status.generation
    assert len(roadmap.sources) == len(roadmap.nodes)
    # A fresh client gets the very same roadmap from pages alone.
    late = Roadmap()
    late.catch_up(control)
    assert late.edges == roadmap.edges and late.sources == roadmap.sources
    # A reset starts a new generation, which the pages show, even to a
    # client that asks from where it stood in the old one.
    control.reset()
    page = control.get_roadmap(len(roadmap.nodes), len(roadmap.edges))
    assert page.generation == status.generation + 1 and page.nodes_total == 0
    assert not page.nodes and not page.edges
    roadmap.catch_up(control)
    assert roadmap.generation == page.generation and not roadmap.nodes


def test_no_daemon_gives_no_reply_within_the_timeouts():
    (port,) = example.free_ports(1)
    control = Control(f"tcp://127.0.0.1:{port}", timeout=0.2, retries=2)
    t0 = time.monotonic()
    with pytest.raises(NoReply):
        control.get_status()
    assert time.monotonic() - t0 < 10
    assert control.resends == 3


def test_the_gateway_answers_requests_and_streams_status(hrrtcd, repo, tmp_path):
    (port,) = example.free_ports(1)
    d = Daemon(hrrtcd, repo, tmp_path, "--scene", str(repo / "scenes" / "wall_hole.toml"),
               "--web", f"127.0.0.1:{port}")
    try:
        until = time.monotonic() + 30
        while True:
            try:
                gw = Gateway("127.0.0.1", port)
                break
            except OSError:
                assert time.monotonic() < until, "the gateway never listened"
                time.sleep(0.1)
        status = gw.request("get_status")
        assert status["scene"] == "wall_hole"
        assert errors("Status", status) == []
        got = None
        until = time.monotonic() + 30
        while time.monotonic() < until and (got is None or got[0] != "status"):
            got = gw.recv(1.0)
        assert got is not None and got[0] == "status"
        assert errors("StatusMessage", got[1]) == []
        with pytest.raises(DaemonError):
            gw.request("get_path")
        gw.close()
    finally:
        d.stop()


def test_curve_keys_let_the_client_in_and_no_keys_keep_it_out(hrrtcd, repo, tmp_path):
    def pair(stem):
        public, secret = (k.decode() for k in zmq.curve_keypair())
        (tmp_path / f"{stem}.key").write_text(f'public = "{public}"\nsecret = "{secret}"\n')
        (tmp_path / f"{stem}.pub").write_text(f'public = "{public}"\n')
        return public
    pair("daemon")
    me = pair("client")
    (tmp_path / "clients").write_text(me + "\n")
    (tmp_path / "daemon.key").chmod(0o600)
    (tmp_path / "client.key").chmod(0o600)
    d = Daemon(hrrtcd, repo, tmp_path, "--curve-secret", str(tmp_path / "daemon.key"),
               "--curve-clients", str(tmp_path / "clients"))
    try:
        keys = CurveKeys.from_files(tmp_path / "daemon.pub", tmp_path / "client.key")
        control = Control(d.control, curve=keys, retries=10)
        assert control.hello("pytest, with keys")["protocol"] == 2
        stranger = Control(d.control, timeout=0.3, retries=1)
        with pytest.raises(NoReply):
            stranger.hello("pytest, without keys")
    finally:
        d.stop()


def test_every_message_of_a_demo_run_is_valid_under_the_schema(hrrtc_bin, repo, tmp_path):
    """20 s of `hrrtc demo`: everything it publishes, and its answers to
    every read-only request, recorded and checked."""
    (web,) = example.free_ports(1)
    demo = subprocess.Popen(
        [hrrtc_bin, "demo", "--output", str(tmp_path / "path.json"), "--view",
         f"127.0.0.1:{web}", "--view-wait", "0", "--hold", "30"],
        cwd=repo, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        endpoints = None
        for line in demo.stderr:
            m = re.match(r"daemon on (\S+) \(device\), (\S+) \(publish\), (\S+) \(control\)", line)
            if m:
                endpoints = m.groups()
                break
        assert endpoints, "the demo printed no endpoints"
        sub = zmq.Context.instance().socket(zmq.SUB)
        sub.setsockopt(zmq.LINGER, 0)
        sub.setsockopt(zmq.SUBSCRIBE, b"")
        sub.connect(endpoints[1])
        control = Control(endpoints[2], retries=5)
        recorded, bad = {}, []
        until = time.monotonic() + 20
        while time.monotonic() < until:
            if sub.poll(100):
                topic, payload = sub.recv_multipart()
                value = msgpack.unpackb(payload, raw=False)
                topic = topic.decode()
                recorded[topic] = recorded.get(topic, 0) + 1
                for e in errors(message_definition(topic), value):
                    bad.append(f"{topic}: {e}")
        replies = [control.reply(cmd) for cmd in
                   ("hello", "get_params", "get_status", "get_path", "get_scene", "get_roadmap")]
        replies.append(control.reply("get_mesh", mesh=0, chunk=0))
        replies.append(control.reply("get_roadmap", first_node=10 ** 9))
        replies.append(control.reply("launch"))
        for r in replies:
            bad.extend(f"reply {r.get('cmd')}: {e}" for e in errors("ReplyMessage", r))
        assert bad == [], bad[:10]
        assert recorded.get("status", 0) >= 100, recorded
        assert recorded.get("feedback", 0) >= 100 and recorded.get("roadmap", 0) >= 10, recorded
        print(f"validated {sum(recorded.values())} messages {recorded} and {len(replies)} replies")
    finally:
        demo.kill()
        demo.wait()
