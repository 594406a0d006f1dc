//! The shipped scenes (`scenes/*.toml`) are usable as shipped: each loads,
//! its start and goal are valid for the planner, and its route — the lerp +
//! slerp polyline through the route poses — is a path the planner's own edge
//! validation accepts. The route is what the simulated operators follow, and
//! it proves that the scene can be solved at the resolution it sets.
//!
//! The checks are also run on damaged copies of the paper scenes (a waypoint
//! removed, a plate moved, a gap closed) to show that they catch such faults.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use hrrtc_core::geometry::collision::{CollisionWorld, Obstacle};
use hrrtc_core::na::{Translation3, Vector3};
use hrrtc_core::planner::{PlannerBase, PlannerSettings, Problem};
use hrrtc_core::scene::{PassageProgress, Scene};
use hrrtc_core::{Config, Real};

/// The scenes scenes/README.md documents.
const SHIPPED: [&str; 6] = [
    "free",
    "wall_hole",
    "narrow_tunnels",
    "crossing_planes",
    "peg_in_hole",
    "ring_puzzle",
];

/// How close (in the configuration-space metric, metres) the route's ends
/// must be to the start and goal poses.
const END_TOLERANCE: Real = 1.0e-3;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn load(name: &str) -> Scene {
    let path = scenes_dir().join(format!("{name}.toml"));
    Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn describe(q: &Config) -> String {
    let p = q.translation.vector;
    let r = q.rotation.coords;
    format!(
        "[{:.4}, {:.4}, {:.4}] [{:.4}, {:.4}, {:.4}, {:.4}]",
        p.x, p.y, p.z, r.x, r.y, r.z, r.w
    )
}

/// Everything a shipped scene must satisfy; the error says what is wrong.
fn check(scene: Scene) -> Result<(), String> {
    let name = scene.name.clone();
    let settings = PlannerSettings::for_scene(&scene);
    let delta = settings.resolution;
    let base = PlannerBase::new(Problem::of(&scene), &scene.world, settings)
        .map_err(|e| format!("{name}: the planner refuses the scene: {e}"))?;
    let scene = &scene;
    let space = &scene.space;
    let v = &base.validator;

    // Walls and plates at least 2δ thick: an edge cannot jump through them.
    for o in &scene.world.obstacles {
        if let Some(c) = o.solid.shape.as_cuboid() {
            let thinnest = 2.0 * c.half_extents.min();
            if thinnest < 2.0 * delta - 1.0e-6 {
                return Err(format!(
                    "{name}: obstacle '{}' is {thinnest} m thick, less than 2δ = {} m",
                    o.name,
                    2.0 * delta
                ));
            }
        }
    }

    let route = &scene.route;
    let (Some(first), Some(last)) = (route.first(), route.last()) else {
        return Err(format!("{name}: the route is empty"));
    };
    for (which, end, pose) in [("start", first, &scene.start), ("goal", last, &scene.goal)] {
        let d = space.distance(end, pose);
        if d > END_TOLERANCE {
            return Err(format!(
                "{name}: the route does not begin/end at the {which} pose ({d} m away)"
            ));
        }
    }
    for (i, q) in route.iter().enumerate() {
        if !space.contains(q) {
            return Err(format!(
                "{name}: route pose {} {} is outside the bounds",
                i + 1,
                describe(q)
            ));
        }
    }
    for (i, w) in route.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        if let Some(o) = v.blocking_obstacle(a) {
            return Err(format!(
                "{name}: route pose {} {} is within δ/2 of '{o}'",
                i + 1,
                describe(a)
            ));
        }
        if !v.edge_is_valid(a, b) {
            return Err(format!(
                "{name}: the route edge from pose {} {} to pose {} {} is invalid for the planner",
                i + 1,
                describe(a),
                i + 2,
                describe(b)
            ));
        }
        // Four times denser than the validator's own steps, against the same
        // grown obstacles: no part of the polyline comes within δ/2 of a box.
        let steps = 4 * v.steps(a, b);
        for k in 0..=steps {
            let q = space.interpolate(a, b, k as Real / steps as Real);
            if let Some(o) = v.blocking_obstacle(&q) {
                return Err(format!(
                    "{name}: route edge {}–{} touches '{o}' at {}",
                    i + 1,
                    i + 2,
                    describe(&q)
                ));
            }
        }
    }
    // The route goes through every marked opening, in order: the marks
    // are where the scene's geometry has its openings.
    let mut progress = PassageProgress::new(first.translation.vector.into());
    for w in route.windows(2) {
        let steps = 4 * v.steps(&w[0], &w[1]);
        for k in 1..=steps {
            let q = space.interpolate(&w[0], &w[1], k as Real / steps as Real);
            progress.update(&scene.passages, q.translation.vector.into());
        }
    }
    if progress.passed() != scene.passages.len() {
        return Err(format!(
            "{name}: the route goes through {} of its {} passages; the next is '{}'",
            progress.passed(),
            scene.passages.len(),
            scene.passages[progress.passed()].name
        ));
    }
    Ok(())
}

#[test]
fn every_scene_file_is_a_documented_shipped_scene() {
    let found: BTreeSet<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    let shipped: BTreeSet<String> = SHIPPED.iter().map(|s| s.to_string()).collect();
    assert_eq!(
        found, shipped,
        "scenes/ holds exactly the scenes documented in scenes/README.md and listed here"
    );
    let readme = std::fs::read_to_string(scenes_dir().join("README.md")).unwrap();
    for name in SHIPPED {
        assert!(
            readme.contains(&format!("{name}.toml")),
            "scenes/README.md documents {name}"
        );
    }
}

#[test]
fn shipped_scenes_load_and_their_routes_are_valid_paths() {
    for name in SHIPPED {
        let scene = load(name);
        assert_eq!(scene.name, name);
        assert!(!scene.description.is_empty(), "{name} has a description");
        assert!(
            scene.resolution.is_some() || name == "free",
            "{name} sets its resolution"
        );
        if let Err(e) = check(scene) {
            panic!("{e}");
        }
    }
    // The scenes the experiments report on mark their openings.
    for (name, n) in [
        ("wall_hole", 1),
        ("crossing_planes", 2),
        ("narrow_tunnels", 3),
    ] {
        assert_eq!(load(name).passages.len(), n, "{name}'s passages");
    }
}

#[test]
fn a_passage_marked_beside_its_opening_is_refused() {
    // Plate 1's hole marked 5 cm down, in the plate: the route goes
    // through the plate's real hole, not through the mark.
    let mut s = load("narrow_tunnels");
    s.passages[1].pose.translation.vector.z -= 0.05;
    refused(s, "plate 1's hole");
    // Slot 2's mark turned the wrong way (its way through along -x).
    let mut s = load("crossing_planes");
    s.passages[1].pose.rotation =
        hrrtc_core::na::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::PI);
    refused(s, "slot 2");
}

#[test]
fn the_obstacle_scenes_are_not_solved_by_the_direct_edge() {
    for name in [
        "wall_hole",
        "narrow_tunnels",
        "crossing_planes",
        "peg_in_hole",
        "ring_puzzle",
    ] {
        let scene = load(name);
        let base = PlannerBase::new(
            Problem::of(&scene),
            &scene.world,
            PlannerSettings::for_scene(&scene),
        )
        .unwrap();
        assert!(
            !base.validator.edge_is_valid(&scene.start, &scene.goal),
            "{name}: the straight start–goal motion must be blocked"
        );
    }
}

// The checks can fail: damaged copies of the paper scenes are refused.

fn without_route_pose(mut scene: Scene, index: usize) -> Scene {
    scene.route.remove(index);
    scene
}

/// Moves every obstacle whose name starts with `prefix` by `offset` (metres).
fn moved(mut scene: Scene, prefix: &str, offset: Vector3<Real>) -> Scene {
    let mut count = 0;
    let obstacles: Vec<Obstacle> = scene
        .world
        .obstacles
        .iter()
        .cloned()
        .map(|mut o| {
            if o.name.starts_with(prefix) {
                o.pose = Translation3::from(offset) * o.pose;
                o.aabb = o.solid.shape.compute_aabb(&o.pose);
                count += 1;
            }
            o
        })
        .collect();
    assert!(count > 0, "no obstacle named '{prefix}…'");
    scene.world = CollisionWorld::new(scene.world.part.clone(), obstacles);
    scene
}

fn refused(scene: Scene, expect: &str) {
    match check(scene) {
        Ok(()) => panic!("a damaged scene passed the checks ({expect})"),
        Err(e) => assert!(e.contains(expect), "expected '{expect}' in: {e}"),
    }
}

#[test]
fn a_route_that_skips_a_passage_is_refused() {
    // Straight from in front of plate 1 to in front of plate 2.
    refused(without_route_pose(load("narrow_tunnels"), 4), "is invalid");
    // Through the tube without the pose that lines the bar up with it.
    refused(without_route_pose(load("narrow_tunnels"), 1), "is invalid");
    // Into slot 2 without first turning the plate onto its edge (the two
    // poses where it turns, in the chamber and in front of slot 2).
    refused(
        without_route_pose(without_route_pose(load("crossing_planes"), 5), 4),
        "is invalid",
    );
    // A route that does not reach the goal.
    let mut s = load("crossing_planes");
    s.route.pop();
    refused(s, "goal pose");
}

#[test]
fn a_moved_plate_or_a_closed_gap_is_refused() {
    // Plate 2 slid 1 cm along its own surface: the hole is off the route.
    let s = load("narrow_tunnels");
    let along = s
        .world
        .obstacles
        .iter()
        .find(|o| o.name.starts_with("plate 2"))
        .unwrap()
        .pose
        .rotation
        * Vector3::y();
    refused(moved(s, "plate 2", along * 0.01), "is invalid");
    // The tube's floor raised by 4 mm.
    refused(
        moved(load("narrow_tunnels"), "tube, bottom", Vector3::z() * 0.004),
        "is invalid",
    );
    // The lower plane of pair 1 raised by 4 mm: less than δ/2 of clearance left.
    refused(
        moved(
            load("crossing_planes"),
            "pair 1, below",
            Vector3::z() * 0.004,
        ),
        "is invalid",
    );
    // A plate thinner than 2δ.
    let mut s = load("narrow_tunnels");
    let delta = s.resolution.unwrap();
    s.resolution = Some(delta * 2.0);
    refused(s, "thick");
}

#[test]
fn an_stl_part_touches_with_its_distinct_corners() {
    // plate.stl lists each of its 8 corners once per triangle that meets
    // there; the contact point is the middle of the nearest corners, so a
    // corner repeated 6 times must not weigh 6 times.
    let scene = Scene::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/crossing_planes.toml"),
    )
    .unwrap();
    let file = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/parts/plate.stl"),
    )
    .unwrap();
    // 12 triangles, 36 corner records, welded into 8 vertices at load.
    assert_eq!(file.len(), 84 + 12 * 50);
    assert_eq!(scene.part_mesh.vertices.len(), 8);
    assert_eq!(scene.world.part.vertices.len(), 8);
    assert!(scene.world.part.solidity.is_solid());
}

#[test]
fn the_mesh_scenes_are_what_their_script_writes() {
    let out = std::env::temp_dir().join(format!("hrrtc-mesh-scenes-{}", std::process::id()));
    let status = std::process::Command::new("python3")
        .arg(scenes_dir().join("make_mesh_scenes.py"))
        .arg("--out")
        .arg(&out)
        .status()
        .expect("python3 runs");
    assert!(status.success());
    for file in [
        "peg_in_hole.toml",
        "ring_puzzle.toml",
        "parts/peg.obj",
        "parts/chamfered_hole.obj",
        "parts/ring.obj",
        "parts/open_ring.obj",
    ] {
        let shipped = std::fs::read(scenes_dir().join(file)).unwrap();
        let written = std::fs::read(out.join(file)).unwrap();
        assert!(
            shipped == written,
            "scenes/{file} differs from what make_mesh_scenes.py writes"
        );
    }
}
