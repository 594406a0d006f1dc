//! `get_roadmap` (PROTOCOL.md section 9): a client that misses roadmap
//! deltas rebuilds the roadmap from pages and ends with every node and edge
//! the status counts; a client that joins after the solve gets the whole
//! roadmap; `reset` starts a new generation, which the status, `get_scene`,
//! the deltas and the pages all show.

mod common;

use std::time::{Duration, Instant};

use common::Control;
use hrrtc_proto::{Command, Event, Response, RoadmapDelta, RoadmapPage};

const LONG: Duration = Duration::from_secs(60);

/// A client's copy of the roadmap: the nodes and edges it holds, numbered
/// as the daemon numbers them.
#[derive(Default)]
struct Copy {
    generation: u64,
    nodes: u64,
    edges: Vec<[u64; 2]>,
    gaps: u64,
}

impl Copy {
    /// Takes what lies past what it holds; whether the delta joined on (a
    /// delta starting past its nodes or edges is a gap).
    fn apply(&mut self, d: &RoadmapDelta) -> bool {
        if d.generation != self.generation {
            *self = Copy {
                generation: d.generation,
                gaps: self.gaps,
                ..Copy::default()
            };
        }
        let first_edge = d.first_edge.expect("hrrtcd sends first_edge");
        if d.first_node > self.nodes || first_edge > self.edges.len() as u64 {
            self.gaps += 1;
            return false;
        }
        let end = d.first_node + d.nodes.len() as u64;
        self.nodes = self.nodes.max(end);
        let skip = self.edges.len() as u64 - first_edge;
        self.edges.extend(d.edges.iter().skip(skip as usize));
        true
    }

    /// Pages from where it stands until it holds what the deltas carried.
    fn catch_up(&mut self, control: &mut Control) -> RoadmapPage {
        loop {
            let page = page(control, self.nodes, self.edges.len() as u64);
            assert_eq!(page.generation, self.generation);
            assert_eq!(page.sources.len(), page.nodes.len());
            self.nodes += page.nodes.len() as u64;
            self.edges.extend(&page.edges);
            if page.nodes.is_empty() && page.edges.is_empty() {
                return page;
            }
        }
    }
}

fn page(control: &mut Control, first_node: u64, first_edge: u64) -> RoadmapPage {
    match control.ok(Command::GetRoadmap {
        first_node,
        first_edge,
    }) {
        Response::GetRoadmap(p) => *p,
        other => panic!("get_roadmap answered {other:?}"),
    }
}

#[test]
fn a_client_that_drops_deltas_catches_up_from_pages_and_a_late_one_gets_everything() {
    let daemon = common::start(Some("wall_hole"), true);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["roadmap"]);

    // This client drops every third delta, as a slow viewer's mailbox
    // does, and catches up from pages whenever one does not join on.
    let mut copy = Copy::default();
    let mut seen = 0u64;
    let until = Instant::now() + LONG;
    let status = loop {
        assert!(Instant::now() < until, "not solved and caught up in time");
        if let Some(Event::Roadmap(d)) = common::next_event(&watch) {
            seen += 1;
            // Every third delta is lost (`is_multiple_of` is newer than
            // the workspace's Rust 1.85).
            if seen % 3 != 2 && !copy.apply(&d) {
                copy.catch_up(&mut control);
            }
        }
        let s = control.status();
        if s.solved && copy.nodes == s.nodes && copy.edges.len() as u64 == s.edges {
            break s;
        }
        if s.solved {
            // Planning stopped and the last delta may have been dropped:
            // pages until the totals are the status's (PROTOCOL.md §9).
            copy.catch_up(&mut control);
        }
    };
    assert!(copy.gaps > 0, "the dropped deltas left gaps");
    assert!(status.nodes > 2, "{status:?}");

    // A client that joins after the solve: pages from 0 give the very same
    // roadmap, which the status counts.
    let mut late = Copy {
        generation: status.generation,
        ..Copy::default()
    };
    let last = late.catch_up(&mut control);
    assert_eq!(
        (late.nodes, late.edges.len() as u64),
        (status.nodes, status.edges)
    );
    assert_eq!(late.edges, copy.edges);
    assert_eq!(
        (last.nodes_total, last.edges_total),
        (status.nodes, status.edges)
    );
    assert!(last.delta_seq.is_some());

    // Past what the deltas carried: an empty page, with the totals and the
    // generation, so a client of an older generation sees the reset.
    let past = page(&mut control, status.nodes + 1, 0);
    assert!(past.nodes.is_empty() && past.edges.is_empty());
    assert_eq!(
        (past.generation, past.nodes_total),
        (status.generation, status.nodes)
    );
    daemon.stop();
}

#[test]
fn a_reset_starts_a_new_generation_that_every_message_shows() {
    let daemon = common::start(Some("wall_hole"), false);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["roadmap"]);
    let before = control.status().generation;
    let scene_generation = |control: &mut Control| match control.ok(Command::GetScene { first: 0 })
    {
        Response::GetScene(s) => s.generation,
        other => panic!("get_scene answered {other:?}"),
    };
    assert_eq!(scene_generation(&mut control), before);

    // The watcher is connected once a reset's empty delta reaches it (the
    // PUB socket drops what it sends before that).
    let until = Instant::now() + LONG;
    let delta = loop {
        assert!(Instant::now() < until, "no delta after the resets");
        control.ok(Command::Reset);
        if let Some(Event::Roadmap(d)) = common::next_event(&watch) {
            break d;
        }
    };
    let now = control.status().generation;
    assert!(now > before, "{before} then {now}");
    assert!(delta.generation > before && delta.generation <= now);
    assert_eq!((delta.first_node, delta.first_edge), (0, Some(0)));
    assert_eq!(scene_generation(&mut control), now);
    let p = page(&mut control, 0, 0);
    assert_eq!((p.generation, p.nodes_total, p.edges_total), (now, 0, 0));

    // Planning again: the new generation's deltas and pages carry it.
    control.ok(Command::Start);
    let until = Instant::now() + LONG;
    loop {
        assert!(Instant::now() < until, "no delta with nodes");
        if let Some(Event::Roadmap(d)) = common::next_event(&watch) {
            if !d.nodes.is_empty() {
                assert_eq!(d.generation, now);
                break;
            }
        }
    }
    assert_eq!(page(&mut control, 0, 0).generation, now);
    daemon.stop();
}
