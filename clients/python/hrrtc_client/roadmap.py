"""The roadmap as the daemon numbers it, rebuilt from roadmap deltas and,
when some were lost, from `get_roadmap` pages (proto/PROTOCOL.md section 9).

`Roadmap` holds nodes [0, n) and edges [0, e) of one generation. `take`
accepts any delta or page and keeps what lies past what it holds, so
nothing is taken twice; a delta that starts beyond it is a gap, and
`catch_up` pages from where it stands until the daemon has nothing more,
and `complete`, once planning has stopped, until it holds what the status
counts.
"""

from __future__ import annotations

import time
from typing import List, Optional, Tuple

from .messages import Pose, RoadmapDelta, RoadmapPage


class Roadmap:
    def __init__(self):
        self.generation: Optional[int] = None
        self.nodes: List[Pose] = []
        self.sources: List[str] = []
        self.edges: List[Tuple[int, int]] = []
        self.gaps = 0
        self.pages = 0
        # The last delta's seq: one below it means the daemon restarted.
        self.last_seq: Optional[int] = None

    def clear(self, generation: Optional[int]) -> None:
        self.generation = generation
        self.nodes, self.sources, self.edges = [], [], []

    def take(self, piece) -> bool:
        """Takes a RoadmapDelta or RoadmapPage; False (taking nothing) when
        it starts past what this roadmap holds: deltas were lost."""
        generation = getattr(piece, "generation", None)
        # An older daemon's delta has no generation: node 0 begins a roadmap.
        old_style = isinstance(piece, RoadmapDelta) and piece.first_edge is None
        if generation != self.generation or (old_style and piece.first_node == 0):
            self.clear(generation)
        first_edge = piece.first_edge if piece.first_edge is not None else len(self.edges)
        if piece.first_node > len(self.nodes) or first_edge > len(self.edges):
            self.gaps += 1
            return False
        skip = len(self.nodes) - piece.first_node
        self.nodes.extend(piece.nodes[skip:])
        sources = piece.sources or ["unknown"] * len(piece.nodes)
        self.sources.extend(sources[skip:])
        self.edges.extend((a, b) for a, b in piece.edges[len(self.edges) - first_edge:])
        return True

    def catch_up(self, control) -> RoadmapPage:
        """Pages from where this roadmap stands until a page is empty; a
        page of another generation starts it again from 0. Returns the last
        page, whose totals the roadmap then holds."""
        while True:
            page = control.get_roadmap(len(self.nodes), len(self.edges))
            self.pages += 1
            # A reset came in between, or a restarted daemon holds less than
            # this roadmap (which never shrinks within a generation).
            shrunk = page.nodes_total < len(self.nodes) or page.edges_total < len(self.edges)
            if page.generation != self.generation or shrunk:
                self.clear(page.generation)
                continue
            self.take(page)
            if not page.nodes and not page.edges:
                return page

    def complete(self, control, timeout: float = 30.0, every: float = 0.2) -> RoadmapPage:
        """Once planning has stopped: pages until this roadmap holds what
        the status counts. Deltas trail the roadmap by a few report periods,
        after a solution too (PROTOCOL.md section 9), so one catch-up right
        after `solved` may still be short. Raises TimeoutError when the
        roadmap is still short after `timeout` seconds."""
        until = time.monotonic() + timeout
        while True:
            # The status first: once planning has stopped its totals are
            # final, and a catch-up after it holds them once they are carried.
            status = control.get_status()
            page = self.catch_up(control)
            held = (len(self.nodes), len(self.edges))
            if (status.state != "running" and status.generation == self.generation
                    and held == (status.nodes, status.edges)):
                return page
            if time.monotonic() >= until:
                raise TimeoutError(
                    f"roadmap short after {timeout} s: holds {held}, status "
                    f"{status.state} counts {(status.nodes, status.edges)}")
            time.sleep(every)

    def on_delta(self, delta: RoadmapDelta, control) -> None:
        """Takes a delta, catching up by pages when it does not join on. A
        `seq` below the last one taken is a restarted daemon: from 0."""
        restarted = self.last_seq is not None and delta.seq < self.last_seq
        self.last_seq = delta.seq
        if restarted:
            self.clear(None)
        elif self.generation is not None and delta.generation < self.generation:
            return  # late: the pages took this roadmap past its generation
        if not self.take(delta):
            self.catch_up(control)
            self.take(delta)

    def on_status(self, status, control) -> None:
        """A status of another generation than this roadmap's (a reset whose
        first, empty delta was lost): catch up, which starts again."""
        if self.generation is not None and status.generation != self.generation:
            self.catch_up(control)
