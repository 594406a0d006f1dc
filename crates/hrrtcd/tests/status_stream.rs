//! What the streams say agrees with `get_status` and the final summary: the
//! last status published, the roadmap deltas added up, and the path.

mod common;

use std::time::Duration;

use common::{wait_until, Control};
use hrrtc_link::testing::planner_counts;
use hrrtc_proto::{Command, Event, Response};

const LONG: Duration = Duration::from_secs(30);

#[test]
fn the_status_stream_and_roadmap_deltas_match_get_status_and_the_summary() {
    let daemon = common::start(Some("wall_hole"), false);
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &e.control);
    let watch = common::watcher(&ctx, &e.publish, &["status", "roadmap", "path"]);
    // The subscription is in place once status arrives; then start, so no
    // roadmap delta is missed.
    assert!(wait_until(LONG, || matches!(
        common::next_event(&watch),
        Some(Event::Status(_))
    )));
    assert!(matches!(control.ok(Command::Start), Response::Start));

    let (mut nodes, mut edges, mut last, mut path) = (0u64, 0u64, None, None);
    assert!(wait_until(LONG, || {
        while let Some(ev) = common::next_event_now(&watch) {
            match ev {
                Event::Roadmap(d) => {
                    if d.first_node == 0 {
                        (nodes, edges) = (0, 0);
                    }
                    assert_eq!(d.first_node, nodes, "deltas arrive in order");
                    nodes += d.nodes.len() as u64;
                    edges += d.edges.len() as u64;
                }
                Event::Status(s) => last = Some(s),
                Event::Path(p) => path = Some(p),
                _ => {}
            }
        }
        // Deltas come at most one a status period, so they may still be
        // catching up with the roadmap when the solution is found.
        path.is_some()
            && last
                .as_ref()
                .is_some_and(|s| s.solved && s.nodes == nodes && s.edges == edges)
    }));
    let last = last.unwrap();
    let got = control.status();
    assert_eq!(planner_counts(&last), planner_counts(&got));
    // Status counts undirected edges, as the deltas carry them.
    assert_eq!((nodes, edges), (got.nodes, got.edges));
    let Response::GetPath(from_control) = control.ok(Command::GetPath) else {
        panic!("get_path")
    };
    assert_eq!(path.unwrap(), from_control);

    let summary = daemon.join().unwrap();
    assert_eq!(planner_counts(&summary.status), planner_counts(&got));
    assert_eq!(summary.path_waypoints, Some(from_control.waypoints.len()));
}
