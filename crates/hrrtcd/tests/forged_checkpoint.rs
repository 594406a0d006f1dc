//! A checkpoint is trusted only after checking: its hash is easy to
//! recompute, so a forged roadmap or path that goes through a wall, a
//! checkpoint of a scene whose mesh changed since, and one larger than
//! `--max-nodes` are each refused in one line; a real one still resumes.

mod common;

use std::path::Path;
use std::time::Duration;

use hrrtc_core::contact::SourceCounters;
use hrrtc_core::planner::{saved_config, SavedRoadmap, StoredConfig};
use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::scene::Scene;
use hrrtc_proto::PlannerState;
use hrrtcd::checkpoint::{fnv1a, fnv1a_from, Checkpoint, RunHeader, SavedSolution};
use hrrtcd::{Daemon, DaemonConfig, PlannerParams};

/// A checkpoint of narrow_tunnels with `nodes` and `edges`, and `solution`
/// as its found path, hashed as the daemon hashes it.
fn forged(
    scene: &Path,
    nodes: Vec<StoredConfig>,
    edges: Vec<(u32, u32)>,
    solution: Option<Vec<StoredConfig>>,
) -> Checkpoint {
    let sources = (0..nodes.len())
        .map(|i| match i {
            0 => NodeSource::Start,
            1 => NodeSource::Goal,
            _ => NodeSource::Random,
        })
        .collect();
    Checkpoint {
        run: RunHeader {
            scene_name: "narrow_tunnels".into(),
            scene_path: scene.to_owned(),
            // The scene file's bytes, then its meshes' (the part's).
            scene_digest: Scene::load(scene)
                .unwrap()
                .meshes
                .iter()
                .fold(fnv1a(&std::fs::read(scene).unwrap()), |h, m| {
                    fnv1a_from(h, &std::fs::read(m).unwrap())
                }),
            params: PlannerParams::default(),
        },
        state: if solution.is_some() {
            PlannerState::Solved
        } else {
            PlannerState::Running
        },
        elapsed_s: 1.0,
        counters: SourceCounters::default(),
        roadmap: SavedRoadmap {
            nodes,
            edges,
            sources,
            iterations: 10,
            collision_checks: 10,
        },
        solution: solution.map(|waypoints| SavedSolution {
            sources: vec![NodeSource::Random; waypoints.len()],
            raw_sources: vec![],
            length: 1.0,
            time_s: 1.0,
            waypoints,
        }),
    }
}

fn resume(scene: &Path, file: &Path, max_nodes: usize) -> Result<(), String> {
    let config = DaemonConfig {
        scene: Some(scene.to_owned()),
        checkpoint: Some(file.to_owned()),
        resume: true,
        max_nodes,
        ..common::config(None, false)
    };
    match Daemon::start(config) {
        Ok(daemon) => {
            daemon.stop();
            Ok(())
        }
        Err(e) => Err(e.to_string()),
    }
}

#[test]
fn a_forged_roadmap_or_path_through_a_wall_is_refused_in_one_line() {
    common::logs();
    let dir = common::scratch("forged-checkpoint");
    let scene_file = common::scene("narrow_tunnels");
    let scene = Scene::load(&scene_file).unwrap();
    let (start, goal) = (saved_config(&scene.start), saved_config(&scene.goal));
    let file = dir.join("ck.bin");
    let write = |c: &Checkpoint| std::fs::write(&file, c.to_bytes()).unwrap();

    // Start and goal are in different chambers: the edge between them,
    // and the two-waypoint path, go through the plates.
    write(&forged(
        &scene_file,
        vec![start, goal],
        vec![(0, 1)],
        Some(vec![start, goal]),
    ));
    let e = resume(&scene_file, &file, 1000).unwrap_err();
    assert!(
        e.contains("saved edge 0 (0, 1) is not a free motion"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    write(&forged(
        &scene_file,
        vec![start, goal],
        vec![],
        Some(vec![start, goal]),
    ));
    let e = resume(&scene_file, &file, 1000).unwrap_err();
    assert!(
        e.contains("the saved path has a step that is not a free motion"),
        "{e}"
    );
    // A node inside a plate.
    let plate = scene.world.obstacles[0].pose.translation.vector;
    let inside = [plate.x, plate.y, plate.z, 0.0, 0.0, 0.0, 1.0];
    write(&forged(
        &scene_file,
        vec![start, goal, inside],
        vec![],
        None,
    ));
    let e = resume(&scene_file, &file, 1000).unwrap_err();
    assert!(
        e.contains("saved node 2 is not a free configuration"),
        "{e}"
    );
    // More nodes than --max-nodes: refused before the roadmap is built.
    let free = forged(&scene_file, vec![start, goal], vec![], None);
    write(&free);
    let e = resume(&scene_file, &file, 1).unwrap_err();
    assert!(
        e.contains("more than the 1 nodes --max-nodes allows"),
        "{e}"
    );
    // And the same checkpoint, honest and within the cap, resumes.
    assert_eq!(resume(&scene_file, &file, 1000), Ok(()));
}

#[test]
fn a_checkpoint_of_a_mesh_scene_is_refused_once_its_mesh_changed() {
    common::logs();
    let dir = common::scratch("checkpoint-mesh");
    let scenes = common::workspace().join("scenes");
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    for f in ["ring_puzzle.toml", "parts/ring.obj", "parts/open_ring.obj"] {
        std::fs::copy(scenes.join(f), dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
    let scene = dir.join("ring_puzzle.toml");
    let file = dir.join("ck.bin");
    // A real run writes the checkpoint.
    let config = DaemonConfig {
        scene: Some(scene.clone()),
        checkpoint: Some(file.clone()),
        checkpoint_every: Duration::from_millis(100),
        ..common::config(None, true)
    };
    let daemon = Daemon::start(config).unwrap();
    assert!(hrrtc_link::testing::wait_until(
        Duration::from_secs(60),
        || {
            Checkpoint::load(&file, 1_000_000)
                .ok()
                .flatten()
                .is_some_and(|c| c.roadmap.nodes.len() > 2)
        }
    ));
    daemon.stop();
    assert_eq!(resume(&scene, &file, 1_000_000), Ok(()));
    // One byte of a mesh changed: another scene.
    let mesh = dir.join("parts/open_ring.obj");
    let mut text = std::fs::read_to_string(&mesh).unwrap();
    text.push_str("# changed\n");
    std::fs::write(&mesh, text).unwrap();
    let e = resume(&scene, &file, 1_000_000).unwrap_err();
    assert!(e.contains("is not that file as it was then"), "{e}");
}
