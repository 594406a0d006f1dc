//! The automatic planners solve the smoke scenes, return collision-free
//! paths, reproduce a run from its seed, and cannot tunnel through thin walls.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use hrrtc_core::na::{Translation3, UnitQuaternion, Vector3};
use hrrtc_core::planner::{
    self, BiRrt, Limits, Planner, PlannerBase, PlannerSettings, Problem, Rrt,
};
use hrrtc_core::rng::Rng;
use hrrtc_core::roadmap::NodeSource;
use hrrtc_core::scene::Scene;
use hrrtc_core::validation::Validator;
use hrrtc_core::{Config, Real};

fn scene(name: &str) -> Arc<Scene> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml"));
    Arc::new(Scene::load(p).unwrap())
}

fn settings(scene: &Scene, seed: u64) -> PlannerSettings {
    PlannerSettings {
        seed,
        ..PlannerSettings::for_scene(scene)
    }
}

/// Generous iteration caps (no wall-clock limits in tests): BiRRT needs a
/// median of ~30k iterations on wall_hole.
const CAP: Limits = Limits {
    time: None,
    iterations: Some(1_500_000),
};

fn solve(p: &mut dyn Planner) -> bool {
    planner::run(p, CAP, std::time::Duration::from_secs(3600), |_, _| {})
}

/// Re-checks every segment at a quarter of the planner's step against the
/// true (not grown) obstacles.
fn assert_path_free(scene: &Arc<Scene>, base: &mut PlannerBase) {
    let path = base.optimized_path().expect("a solved planner has a path");
    let w = &path.waypoints;
    assert!(scene.space.distance(&w[0], &scene.start) < 1e-4);
    assert!(scene.space.distance(w.last().unwrap(), &scene.goal) < 1e-4);
    let fine = base.settings.resolution / 4.0;
    for pair in w.windows(2) {
        let steps = (scene.space.distance(&pair[0], &pair[1]) / fine).ceil() as usize + 1;
        for i in 0..=steps {
            let q = scene
                .space
                .interpolate(&pair[0], &pair[1], i as Real / steps as Real);
            assert!(scene.world.is_free(&q), "path collides at {q:?}");
        }
    }
    // The shortcut never lengthens the path.
    let raw = base.path().unwrap();
    assert!(path.length(&base.validator) <= raw.length(&base.validator) + 1e-3);
}

#[test]
fn birrt_and_rrt_solve_free_at_once() {
    let s = scene("free");
    let mut b = BiRrt::new(Problem::of(&s), &s.world, settings(&s, 1)).unwrap();
    assert!(solve(&mut b));
    assert!(
        b.base().iterations <= 1,
        "the direct start-goal edge is free"
    );
    let mut r = Rrt::new(Problem::of(&s), &s.world, settings(&s, 1)).unwrap();
    assert!(solve(&mut r));
    assert_path_free(&s, r.base_mut());
}

#[test]
fn birrt_solves_wall_hole_for_several_seeds() {
    let s = scene("wall_hole");
    for seed in 1..=5 {
        let mut b = BiRrt::new(Problem::of(&s), &s.world, settings(&s, seed)).unwrap();
        assert!(solve(&mut b), "seed {seed}");
        let st = b.base().stats();
        assert_eq!(st.components, b.base().roadmap.component_count());
        assert!(
            st.edges >= 2 * (st.nodes - 1),
            "a connected roadmap has at least a tree's edges"
        );
        assert_path_free(&s, b.base_mut());
    }
}

#[test]
fn rrt_solves_wall_hole_for_several_seeds() {
    let s = scene("wall_hole");
    for seed in 1..=3 {
        let mut r = Rrt::new(Problem::of(&s), &s.world, settings(&s, seed)).unwrap();
        assert!(solve(&mut r), "seed {seed}");
        // A single tree: edges are exactly two per node but the root.
        let st = r.base().stats();
        assert_eq!(st.edges, 2 * (st.nodes - 1), "seed {seed}");
        assert_path_free(&s, r.base_mut());
    }
}

#[test]
fn a_seed_reproduces_the_run() {
    let s = scene("wall_hole");
    let run = |seed| {
        let mut b = BiRrt::new(Problem::of(&s), &s.world, settings(&s, seed)).unwrap();
        solve(&mut b);
        let nodes: Vec<Config> = b.base().roadmap.nodes().iter().map(|n| n.config).collect();
        let edges = b.base().roadmap.edges().to_vec();
        let path = b.base_mut().optimized_path().unwrap();
        (nodes, edges, path)
    };
    let (a, b, c) = (run(2), run(2), run(3));
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
}

#[test]
fn add_configuration_joins_components_with_valid_edges_only() {
    let s = scene("wall_hole");
    let mut base = PlannerBase::new(Problem::of(&s), &s.world, settings(&s, 1)).unwrap();
    assert_eq!(base.roadmap.component_count(), 2);
    // In the hole: visible from neither start nor goal.
    let hole = Config::from_parts(
        Translation3::new(0.0, 0.15, 0.1),
        UnitQuaternion::identity(),
    );
    let added = base.add_configuration(&hole, NodeSource::Operator);
    assert!(added.node.is_some());
    assert_eq!(added.connections, 0);
    // In front of the hole on the start side: sees the start and the hole node.
    let front = Config::from_parts(
        Translation3::new(-0.15, 0.15, 0.1),
        UnitQuaternion::identity(),
    );
    let added = base.add_configuration(&front, NodeSource::Operator);
    assert_eq!(added.connections, 2);
    assert!(base.roadmap.same_component(base.start, added.node.unwrap()));
    // Behind the hole: joins the hole node (now in the start's component) and the goal.
    let back = Config::from_parts(
        Translation3::new(0.15, 0.15, 0.1),
        UnitQuaternion::identity(),
    );
    base.add_configuration(&back, NodeSource::Operator);
    assert!(base.solved());
    // A configuration inside the wall is refused and adds nothing.
    let nodes = base.roadmap.node_count();
    let inside = Config::from_parts(
        Translation3::new(0.0, -0.3, 0.0),
        UnitQuaternion::identity(),
    );
    assert_eq!(
        base.add_configuration(&inside, NodeSource::Operator).node,
        None
    );
    assert_eq!(base.roadmap.node_count(), nodes);
    for &(a, b) in base.roadmap.edges() {
        assert!(base
            .validator
            .edge_is_valid(base.roadmap.config(a), base.roadmap.config(b)));
    }
}

#[test]
fn range_limits_every_extension() {
    let s = scene("wall_hole");
    let mut st = settings(&s, 4);
    st.range = Some(0.1);
    let mut b = BiRrt::new(Problem::of(&s), &s.world, st).unwrap();
    for _ in 0..2000 {
        b.step();
    }
    let r = b.base();
    let longest = r
        .roadmap
        .edges()
        .iter()
        .map(|&(x, y)| s.space.distance(r.roadmap.config(x), r.roadmap.config(y)))
        .fold(0.0, Real::max);
    // Joining the two trees is not an extension and may be longer.
    let joins = r
        .roadmap
        .edges()
        .iter()
        .filter(|&&(x, y)| s.space.distance(r.roadmap.config(x), r.roadmap.config(y)) > 0.1 + 1e-4)
        .count();
    assert!(
        joins <= 1,
        "longest edge {longest}, {joins} edges longer than the range"
    );
}

fn thin_wall_scene(part_mesh: &str, wall: &str, delta: Real) -> Scene {
    let text = format!(
        r#"
        resolution = {delta}
        [part]
        {part_mesh}
        [bounds]
        min = [-0.5, -0.5, -0.5]
        max = [0.5, 0.5, 0.5]
        [start]
        position = [-0.3, 0.0, 0.0]
        [goal]
        position = [0.3, 0.0, 0.0]
        [[obstacles]]
        name = "thin wall"
        {wall}
        "#
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    Scene::from_toml(&text, &dir, Path::new("thin_wall")).unwrap()
}

/// A wall 2δ thick, as a box and as a mesh: no edge that the validator
/// accepts ends on the other side, whatever the orientations.
#[test]
fn no_accepted_edge_crosses_a_wall_two_resolutions_thick() {
    let delta: Real = 0.01;
    let dir: PathBuf = std::env::temp_dir().join(format!("hrrtc-thin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wall_obj = dir.join("wall.obj");
    let m = hrrtc_core::geometry::mesh::Mesh::cuboid([2.0 * delta, 2.0, 2.0]);
    let mut obj = String::new();
    for v in &m.vertices {
        obj += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    for t in &m.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(&wall_obj, obj).unwrap();
    let walls = [
        format!("box = [{}, 2.0, 2.0]", 2.0 * delta),
        format!("mesh = {:?}", wall_obj.to_string_lossy()),
    ];
    for part in ["mesh = \"parts/bar.obj\"", "box = [0.004, 0.004, 0.3]"] {
        for wall in &walls {
            let s = Arc::new(thin_wall_scene(part, wall, delta));
            let v = Validator::for_scene(&s, delta);
            let mut rng = Rng::new(5);
            let (mut tried, mut accepted) = (0, 0);
            while tried < 20_000 {
                // Free configurations on either side of the wall, any orientation.
                let mut q = s.space.sample_uniform(&mut rng);
                q.translation.vector.x = -q.translation.vector.x.abs().max(0.2);
                let mut q2 = s.space.sample_uniform(&mut rng);
                q2.translation.vector.x = q2.translation.vector.x.abs().max(0.2);
                if !(v.is_free(&q) && v.is_free(&q2)) {
                    continue;
                }
                tried += 1;
                if v.edge_is_valid(&q, &q2) {
                    accepted += 1;
                }
                // Also short edges, with large rotations, that graze the wall.
                let near = Config::from_parts(
                    Translation3::from(q.translation.vector + Vector3::new(0.35, 0.0, 0.0)),
                    rng.unit_quaternion(),
                );
                if near.translation.vector.x > 0.0 && v.is_free(&near) && v.edge_is_valid(&q, &near)
                {
                    accepted += 1;
                }
            }
            assert_eq!(accepted, 0, "{part} / {wall}: an edge crossed the wall");
        }
    }
}

#[test]
fn add_configuration_refuses_configurations_outside_the_bounds() {
    let scene = scene("free");
    let mut base = PlannerBase::new(
        Problem::of(&scene),
        &scene.world,
        PlannerSettings::for_scene(&scene),
    )
    .unwrap();
    let space = &scene.space;
    let inside = Config::from_parts(
        Translation3::from((space.min.coords + space.max.coords) / 2.0),
        UnitQuaternion::identity(),
    );
    assert!(base
        .add_configuration(&inside, NodeSource::Operator)
        .node
        .is_some());
    // Free (there is nothing out there) but 25 cm beyond the bounds.
    let outside = Config::from_parts(
        Translation3::new(
            space.min.x - 0.25,
            inside.translation.y,
            inside.translation.z,
        ),
        UnitQuaternion::identity(),
    );
    let nodes = base.roadmap.node_count();
    assert!(scene.world.is_free(&outside));
    assert_eq!(
        base.add_configuration(&outside, NodeSource::Operator).node,
        None
    );
    assert_eq!(base.roadmap.node_count(), nodes);
}
