"""Roadmap.complete against a stand-in daemon whose deltas trail its
status after a solution, as hrrtcd's do (PROTOCOL.md section 9)."""

from types import SimpleNamespace

import pytest

from hrrtc_client.messages import RoadmapPage
from hrrtc_client.roadmap import Roadmap

POSE = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


class Trailing:
    """A solved daemon of `nodes` nodes in a chain whose deltas have carried
    `carried` of them, and carry `step` more at each status read."""

    def __init__(self, nodes, carried, step):
        self.nodes, self.carried, self.step = nodes, carried, step
        self.status_reads = 0

    def get_status(self):
        self.status_reads += 1
        self.carried = min(self.nodes, self.carried + self.step)
        return SimpleNamespace(state="solved", generation=0,
                               nodes=self.nodes, edges=self.nodes - 1)

    def get_roadmap(self, first_node, first_edge):
        end = min(self.carried, first_node + 4)
        edges = [[i - 1, i] for i in range(max(first_edge + 1, 1), end)]
        return RoadmapPage(generation=0, delta_seq=0, nodes_total=self.carried,
                           edges_total=max(self.carried - 1, 0),
                           first_node=first_node, first_edge=first_edge,
                           nodes=[POSE] * max(end - first_node, 0),
                           sources=["random"] * max(end - first_node, 0), edges=edges)


def test_complete_pages_until_the_trailing_deltas_are_all_carried():
    daemon = Trailing(nodes=30, carried=5, step=6)
    roadmap = Roadmap()
    roadmap.catch_up(daemon)
    assert len(roadmap.nodes) == 5          # what one catch-up after `solved` sees
    roadmap.complete(daemon, timeout=10, every=0)
    assert (len(roadmap.nodes), len(roadmap.edges)) == (30, 29)
    assert roadmap.edges == [(i - 1, i) for i in range(1, 30)]
    assert daemon.status_reads >= 5


def test_complete_gives_up_on_a_roadmap_that_stays_short():
    daemon = Trailing(nodes=30, carried=5, step=0)
    with pytest.raises(TimeoutError, match="short"):
        Roadmap().complete(daemon, timeout=0.2, every=0.01)
