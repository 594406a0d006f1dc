//! The core's speed: collision checks, nearest-neighbour scaling, planner
//! iterations and BiRRT solve times. `cargo bench -p hrrtc-core --bench core`
//! prints the tables recorded in docs/BENCHMARKS.md; pass scene names (or
//! `nn`, `collision`, `iterations`, `contact`, `meshes`, `contact-rates`,
//! `solve`) to run a part; `CONTACT_SCENE=peg_in_hole` keeps one scene of
//! `contact-rates`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hrrtc_core::nn::NearestNeighbors;
use hrrtc_core::planner::{self, BiRrt, Limits, Planner, PlannerSettings, Problem};
use hrrtc_core::rng::Rng;
use hrrtc_core::scene::Scene;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn shipped() -> Vec<(String, Arc<Scene>)> {
    let mut out = Vec::new();
    for name in [
        "free",
        "wall_hole",
        "narrow_tunnels",
        "crossing_planes",
        "peg_in_hole",
        "ring_puzzle",
    ] {
        let p = scenes_dir().join(format!("{name}.toml"));
        if p.exists() {
            out.push((
                name.to_string(),
                Arc::new(Scene::load(&p).expect("shipped scene loads")),
            ));
        }
    }
    out
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    hrrtc_core::stats::quantile(v, 0.5)
}

fn collision() {
    println!("## Collision checks (random configurations in the bounds)");
    println!("| scene | obstacles | checks/s | free fraction |");
    println!("|---|---|---|---|");
    for (name, scene) in shipped() {
        let mut rng = Rng::new(1);
        let qs: Vec<_> = (0..200_000)
            .map(|_| scene.space.sample_uniform(&mut rng))
            .collect();
        let t = Instant::now();
        let free = qs.iter().filter(|q| scene.world.is_free(q)).count();
        let s = t.elapsed().as_secs_f64();
        println!(
            "| {name} | {} | {:.2e} | {:.3} |",
            scene.world.obstacles.len(),
            qs.len() as f64 / s,
            free as f64 / qs.len() as f64
        );
    }
}

fn nn() {
    println!("## Nearest neighbour (random configurations, radius 0.1 m)");
    println!("| stored | insert µs (amortised) | query µs |");
    println!("|---|---|---|");
    let space = hrrtc_core::space::ConfigSpace::new(
        hrrtc_core::na::Point3::new(-1.0, -1.0, -1.0),
        hrrtc_core::na::Point3::new(1.0, 1.0, 1.0),
        0.1,
    );
    for &n in &[1_000usize, 10_000, 100_000, 1_000_000] {
        let mut rng = Rng::new(2);
        let qs: Vec<_> = (0..n).map(|_| space.sample_uniform(&mut rng)).collect();
        let mut index = NearestNeighbors::new(space.radius);
        let t = Instant::now();
        for (i, q) in qs.iter().enumerate() {
            index.insert(i as u32, q);
        }
        let insert = t.elapsed().as_secs_f64() / n as f64;
        let queries: Vec<_> = (0..20_000)
            .map(|_| space.sample_uniform(&mut rng))
            .collect();
        let t = Instant::now();
        let mut sink = 0.0;
        for q in &queries {
            sink += index.nearest(q).map_or(0.0, |x| x.1);
        }
        let query = t.elapsed().as_secs_f64() / queries.len() as f64;
        assert!(sink > 0.0);
        println!("| {n} | {:.2} | {:.2} |", insert * 1e6, query * 1e6);
    }
}

/// BiRRT on a wall with no hole: it can never solve, so the roadmap grows
/// as long as we like and the iteration time can be read at any size.
fn iterations() {
    println!("## BiRRT iteration time against roadmap size (closed wall, never solves)");
    println!("| nodes | µs per iteration |");
    println!("|---|---|");
    let text = r#"
        [part]
        mesh = "parts/cube.obj"
        [bounds]
        min = [-0.5, -0.5, -0.5]
        max = [0.5, 0.5, 0.5]
        [start]
        position = [-0.35, 0.0, 0.0]
        [goal]
        position = [0.35, 0.0, 0.0]
        [[obstacles]]
        name = "closed wall"
        box = [0.05, 1.2, 1.2]
    "#;
    let scene = Arc::new(Scene::from_toml(text, &scenes_dir(), Path::new("closed_wall")).unwrap());
    let settings = PlannerSettings {
        seed: 3,
        ..PlannerSettings::for_scene(&scene)
    };
    let mut p = BiRrt::new(Problem::of(&scene), &scene.world, settings).unwrap();
    for &target in &[1_000usize, 10_000, 100_000, 200_000] {
        while p.base().roadmap.node_count() < target {
            p.step();
        }
        let (n0, t) = (p.base().iterations, Instant::now());
        let window = 2_000;
        for _ in 0..window {
            p.step();
        }
        let per = t.elapsed().as_secs_f64() / (p.base().iterations - n0) as f64;
        println!("| {} | {:.1} |", target, per * 1e6);
    }
}

fn solve(only: &[String]) {
    println!("## BiRRT solve time, 10 seeds (time limit 300 s each)");
    println!("| scene | solved | median s | min s | max s | median iterations | median checks |");
    println!("|---|---|---|---|---|---|---|");
    for (name, scene) in shipped() {
        if name == "free" || (!only.is_empty() && !only.contains(&name)) {
            continue;
        }
        let (mut times, mut iters, mut checks, mut solved) = (vec![], vec![], vec![], 0);
        for seed in 1..=10 {
            let settings = PlannerSettings {
                seed,
                ..PlannerSettings::for_scene(&scene)
            };
            let mut p = BiRrt::new(Problem::of(&scene), &scene.world, settings).unwrap();
            let t = Instant::now();
            let limits = Limits {
                time: Some(Duration::from_secs(300)),
                iterations: None,
            };
            let ok = planner::run(&mut p, limits, Duration::from_secs(3600), |_, _| {});
            times.push(t.elapsed().as_secs_f64());
            let s = p.base().stats();
            iters.push(s.iterations as f64);
            checks.push(s.collision_checks as f64);
            solved += ok as usize;
        }
        let (min, max) = (
            times.iter().cloned().fold(f64::INFINITY, f64::min),
            times.iter().cloned().fold(0.0, f64::max),
        );
        println!(
            "| {name} | {solved}/10 | {:.3} | {:.3} | {:.3} | {:.0} | {:.0} |",
            median(&mut times),
            min,
            max,
            median(&mut iters),
            median(&mut checks)
        );
    }
}

/// The cost of the paper's additions: one operator-state update (in and out
/// of contact) and one contact sample, on the cube resting on wall_hole's
/// wall and pushed into it while sliding.
fn contact() {
    use hrrtc_core::contact::{
        ContactDetector, DeviceReading, EllipseParams, OperatorState, DEFAULT_CONTACT_THRESHOLD,
    };
    use hrrtc_core::na::{Translation3, UnitQuaternion, Vector3};
    use hrrtc_core::Config;

    println!("## Contact sampling (wall_hole: the cube on the wall, 5 N push, sliding along y)");
    println!("| what | µs per call | note |");
    println!("|---|---|---|");
    let scene = Arc::new(Scene::load(scenes_dir().join("wall_hole.toml")).unwrap());
    let detector = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
    let on = Config::from_parts(
        Translation3::new(-0.0755, -0.2, -0.2),
        UnitQuaternion::identity(),
    );
    let off = Config::from_parts(
        Translation3::new(-0.3, -0.2, -0.2),
        UnitQuaternion::identity(),
    );
    let force = Vector3::new(5.0, 1.0, 0.0);
    let n = 100_000;
    for (what, pose) in [
        ("operator state update, in contact", on),
        ("operator state update, free", off),
    ] {
        let mut state = OperatorState::update(
            None,
            &DeviceReading { pose, force },
            &detector,
            &EllipseParams::default(),
        )
        .unwrap();
        let t = Instant::now();
        for k in 0..n {
            let mut p = pose;
            p.translation.vector.y += 1e-5 * (k % 100) as f32;
            state = OperatorState::update(
                Some(&state),
                &DeviceReading { pose: p, force },
                &detector,
                &EllipseParams::default(),
            )
            .unwrap();
        }
        let us = t.elapsed().as_secs_f64() / n as f64 * 1e6;
        println!(
            "| {what} | {us:.2} | contact = {} |",
            state.contact.is_some()
        );
    }
    first_contact(&detector, on, force);
    shooters(&scene, &detector, on, force);
}

/// One operator-state update that starts an episode (its exact contact
/// query for the plane).
fn first_contact(
    detector: &hrrtc_core::contact::ContactDetector,
    on: hrrtc_core::Config,
    force: hrrtc_core::na::Vector3<hrrtc_core::Real>,
) {
    use hrrtc_core::contact::{DeviceReading, EllipseParams, OperatorState};
    let t = Instant::now();
    for _ in 0..10_000 {
        assert!(OperatorState::update(
            None,
            &DeviceReading { pose: on, force },
            detector,
            &EllipseParams::default()
        )
        .unwrap()
        .contact
        .is_some());
    }
    let us = t.elapsed().as_secs_f64() / 10_000.0 * 1e6;
    println!("| operator state update, first contact of an episode | {us:.2} | exact contact query for the plane |");
}

/// One contact sample of each shooter, on the cube pushed into the wall
/// while sliding along y.
fn shooters(
    scene: &Scene,
    detector: &hrrtc_core::contact::ContactDetector,
    on: hrrtc_core::Config,
    force: hrrtc_core::na::Vector3<hrrtc_core::Real>,
) {
    use hrrtc_core::contact::{haptic_ellipse, DeviceReading, EllipseParams, OperatorState};
    use hrrtc_core::contact::{ContactShooter, ShooterKind, ShooterParams};
    use hrrtc_core::na::Vector3;
    use hrrtc_core::validation::Validator;
    let mut state = OperatorState::update(
        None,
        &DeviceReading { pose: on, force },
        detector,
        &EllipseParams::default(),
    )
    .unwrap();
    if let Some(c) = state.contact.as_mut() {
        c.delta_p = Vector3::new(0.0, 0.002, 0.0);
    }
    let contact = state.contact.unwrap();
    let ellipse = haptic_ellipse(&contact, &EllipseParams::default(), 0.0);
    let validator = Validator::for_scene(scene, 0.005);
    for kind in [ShooterKind::Hrrtc, ShooterKind::Irrtc] {
        let shooter = ContactShooter::new(kind, ShooterParams::default(), &scene.world, &validator);
        let mut rng = Rng::new(1);
        let draws = 50_000;
        let checks0 = validator.checks();
        let t = Instant::now();
        let ok = (0..draws)
            .filter(|_| {
                shooter
                    .shoot(&contact, Some(&ellipse), &on, &validator, &mut rng)
                    .outcome
                    .is_ok()
            })
            .count();
        let s = t.elapsed().as_secs_f64();
        println!(
            "| contact sample, {kind:?} | {:.2} per draw, {:.2} per accepted | {:.0}% accepted, {:.1} collision checks per draw |",
            s / draws as f64 * 1e6,
            s / ok.max(1) as f64 * 1e6,
            100.0 * ok as f64 / draws as f64,
            (validator.checks() - checks0) as f64 / draws as f64
        );
    }
}

/// Contact draws per second and their acceptance, one plane against
/// multi-surface, where the part touches a surface on each shipped scene
/// with contact: the cube on wall_hole's wall, the bar in narrow_tunnels'
/// tube, the peg on the rim of peg_in_hole's hole, the ring on the open
/// ring. A 3 N push into the surface, sliding at 2 mm per reading.
/// Contact draws per row of `contact-rates`.
const DRAWS: u64 = 2_000;

fn contact_rates() {
    use hrrtc_core::contact::{ContactDetector, ContactShooter, DeviceReading, Draw};
    use hrrtc_core::contact::{
        EllipseParams, OperatorState, ShooterKind, ShooterParams, DEFAULT_CONTACT_THRESHOLD,
    };
    use hrrtc_core::na::{Translation3, UnitQuaternion, Vector3};
    use hrrtc_core::validation::Validator;
    use hrrtc_core::Config;

    println!("## Contact draws (3 N push; draws per second of one core)");
    println!("| scene | where | triangles | shooter | draws/s | accepted | touched | state update (µs) |");
    println!("|---|---|---|---|---|---|---|---|");
    let at = |x: f32, y: f32, z: f32, r: UnitQuaternion<f32>| {
        Config::from_parts(Translation3::new(x, y, z), r)
    };
    let id = UnitQuaternion::identity();
    let cases = [
        (
            "wall_hole",
            "the cube on the wall",
            at(-0.0755, -0.2, -0.2, id),
            Vector3::x(),
        ),
        (
            "narrow_tunnels",
            "the bar on the tube's floor",
            at(-0.25, 0.0, -0.004, id),
            -Vector3::z(),
        ),
        (
            "peg_in_hole",
            "the peg on the hole's rim",
            at(0.045, 0.0, 0.0805, id),
            -Vector3::z(),
        ),
        (
            "ring_puzzle",
            "the ring on the open ring",
            at(
                -0.09,
                0.0,
                0.0,
                UnitQuaternion::from_quaternion(hrrtc_core::na::Quaternion::new(
                    0.0,
                    0.0,
                    -std::f32::consts::FRAC_1_SQRT_2,
                    std::f32::consts::FRAC_1_SQRT_2,
                )),
            ),
            Vector3::x(),
        ),
    ];
    let only = std::env::var("CONTACT_SCENE").ok();
    for (name, what, pose, push) in cases {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let scene = Scene::load(scenes_dir().join(format!("{name}.toml"))).unwrap();
        let detector = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
        let mut state = OperatorState::update(
            None,
            &DeviceReading {
                pose,
                force: push * 3.0,
            },
            &detector,
            &EllipseParams::default(),
        )
        .unwrap();
        let Some(mut contact) = state.contact else {
            println!("| {name} | {what}: not in contact | | | | | | |");
            continue;
        };
        contact.delta_p = pose.rotation * Vector3::new(0.002, 0.0, 0.0);
        state.contact = Some(contact);
        let ellipse = state.ellipse.unwrap();
        // The operator state's update in contact: the touched set's exact
        // contact queries, once per device reading.
        let t = Instant::now();
        let updates = 200;
        for _ in 0..updates {
            std::hint::black_box(
                OperatorState::update(
                    Some(&state),
                    &DeviceReading {
                        pose,
                        force: push * 3.0,
                    },
                    &detector,
                    &EllipseParams::default(),
                )
                .unwrap(),
            );
        }
        let update_us = t.elapsed().as_secs_f64() / updates as f64 * 1e6;
        let triangles: usize = scene
            .world
            .obstacles
            .iter()
            .map(|o| o.solid.tree.len())
            .sum();
        let validator = Validator::for_scene(&scene, scene.resolution.unwrap_or(0.005));
        for multi in [false, true] {
            let shooter = ContactShooter::new(
                ShooterKind::Hrrtc,
                ShooterParams::default(),
                &scene.world,
                &validator,
            );
            let shooter = if multi {
                shooter.with_multi_surface(scene.space.radius)
            } else {
                shooter
            };
            let draw = Draw {
                contact: &contact,
                ellipse: Some(&ellipse),
                touched: &state.touched,
                scale: 1.0,
            };
            // A fixed number of draws from a fixed seed, so that two builds
            // that draw the same samples report the same acceptance.
            let mut rng = Rng::new(1);
            let (n, mut ok) = (DRAWS, 0u64);
            let t = Instant::now();
            for _ in 0..n {
                ok += shooter
                    .shoot_in(&draw, &pose, &validator, &mut rng)
                    .outcome
                    .is_ok() as u64;
            }
            let s = t.elapsed().as_secs_f64();
            println!(
                "| {name} | {what} | {triangles} | {} | {:.0} | {:.1}% | {} | {update_us:.1} |",
                if multi { "multi-surface" } else { "one plane" },
                n as f64 / s,
                100.0 * ok as f64 / n as f64,
                state.touched.len()
            );
        }
    }
}

/// Configurations of a mesh scene: uniform in the bounds, or along its route
/// with noise (σ 5 mm, 3° per axis): the part in the passage, the meshes
/// interlocked.
fn mesh_configs(scene: &Scene, near_route: bool, n: usize, seed: u64) -> Vec<hrrtc_core::Config> {
    use hrrtc_core::na::{Translation3, UnitQuaternion, Vector3};
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            if !near_route {
                return scene.space.sample_uniform(&mut rng);
            }
            let k = (rng.uniform() * (scene.route.len() - 1) as f64) as usize;
            let t = rng.uniform() as f32;
            let q = scene
                .space
                .interpolate(&scene.route[k], &scene.route[k + 1], t);
            let mut g = || rng.normal() as f32;
            let dp = Vector3::new(g(), g(), g()) * 0.005;
            let dr = Vector3::new(g(), g(), g()) * 3f32.to_radians();
            hrrtc_core::Config::from_parts(
                Translation3::from(q.translation.vector + dp),
                UnitQuaternion::from_scaled_axis(dr) * q.rotation,
            )
        })
        .collect()
}

/// Mesh–mesh checks per second on the mesh scenes: the obstacles as they
/// are (what FCL checks), grown by δ/2 (what edge validation checks), and
/// parry3d's own composite–composite test. The configurations are written
/// to target/mesh-configs/ so that `bench/ompl/mesh_checks` times FCL on the
/// very same ones.
fn meshes() {
    println!(
        "## Mesh–mesh checks (checks/s; configurations uniform in the bounds, or near the route)"
    );
    println!("| scene | triangles (part + obstacles) | configurations | free | hrrtc | hrrtc, grown by δ/2 | parry3d composite test |");
    println!("|---|---|---|---|---|---|---|");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/mesh-configs");
    std::fs::create_dir_all(&dir).expect("target/ is writable");
    for name in ["peg_in_hole", "ring_puzzle"] {
        let scene =
            Scene::load(scenes_dir().join(format!("{name}.toml"))).expect("mesh scene loads");
        let validator = hrrtc_core::validation::Validator::for_scene(
            &scene,
            PlannerSettings::for_scene(&scene).resolution,
        );
        let triangles = scene.part_mesh.triangles.len()
            + scene
                .world
                .obstacles
                .iter()
                .map(|o| o.solid.tree.len())
                .sum::<usize>();
        for (kind, near) in [("uniform", false), ("near route", true)] {
            let qs = mesh_configs(&scene, near, 20_000, 1);
            let file = dir.join(format!(
                "{name}-{}.txt",
                if near { "route" } else { "uniform" }
            ));
            let text: String = qs
                .iter()
                .map(|q| {
                    let (p, r) = (q.translation.vector, q.rotation.coords);
                    format!("{} {} {} {} {} {} {}\n", p.x, p.y, p.z, r.x, r.y, r.z, r.w)
                })
                .collect();
            std::fs::write(&file, text).expect("configurations written");
            let rate = |f: &dyn Fn(&hrrtc_core::Config) -> bool| {
                let t = Instant::now();
                let free = qs.iter().filter(|q| f(q)).count();
                (qs.len() as f64 / t.elapsed().as_secs_f64(), free)
            };
            let (plain, free) = rate(&|q| scene.world.is_free(q));
            let (grown, _) = rate(&|q| validator.world.is_free(q));
            let (parry, _) = rate(&|q| {
                scene.world.obstacles.iter().all(|o| {
                    !parry3d::query::intersection_test(
                        q,
                        &*scene.world.part.shape,
                        &o.pose,
                        &*o.solid.shape,
                    )
                    .unwrap_or(true)
                })
            });
            println!(
                "| {name} | {triangles} | {kind} | {:.3} | {plain:.3e} | {grown:.3e} | {parry:.3e} |",
                free as f64 / qs.len() as f64
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let want = |part: &str| args.is_empty() || args.iter().any(|a| a == part);
    if want("collision") {
        collision();
    }
    if want("nn") {
        nn();
    }
    if want("iterations") {
        iterations();
    }
    if want("contact") {
        contact();
    }
    if want("meshes") {
        meshes();
    }
    if want("contact-rates") {
        contact_rates();
    }
    let scenes: Vec<String> = args
        .iter()
        .filter(|a| {
            ![
                "collision",
                "nn",
                "iterations",
                "contact",
                "meshes",
                "contact-rates",
                "solve",
            ]
            .contains(&a.as_str())
        })
        .cloned()
        .collect();
    if want("solve") || !scenes.is_empty() {
        solve(&scenes);
    }
}
