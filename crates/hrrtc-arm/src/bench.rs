//! The measurements behind docs/BENCHMARKS.md, run in-process by
//! `hrrtc-arm --bench`: distance-field build time and memory per scene, the
//! servo tick's cost in lockstep (route following, and pressing into the
//! nearest obstacle: the many-contact worst case), and the real-time loop's
//! lateness.

use std::sync::Arc;
use std::time::{Duration, Instant};

use hrrtc_core::na::Vector3;
use hrrtc_core::scene::Scene;
use hrrtc_core::{Config, Real};

use crate::arm::{ArmWorld, VirtualArm};
use crate::operator::{Operator, RouteOperator, RouteParams, StillOperator};
use crate::params::{ArmParams, ParamError};
use crate::servo::{Discard, ServoConfig, ServoLoop, ServoReport};
use hrrtc_core::stats::Summary;

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Field(#[from] crate::field::distance_field::FieldError),
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error("cannot start the servo thread: {0}")]
    Thread(#[from] std::io::Error),
}

/// Per-scene numbers.
#[derive(Clone, Debug)]
pub struct SceneBench {
    pub scene: String,
    pub build: Duration,
    pub memory_bytes: usize,
    pub dense_bricks: usize,
    pub shell_points: usize,
    /// Tick cost following the route (µs).
    pub route: Summary,
    /// Fraction of route ticks in contact.
    pub route_contact: f64,
    /// Tick cost pressing 8 N into the nearest obstacle (µs); None without
    /// obstacles.
    pub press: Option<Summary>,
    /// The same press, the arm reporting its sunk proxy rather than the
    /// pose out of the surface (µs).
    pub press_sunk: Option<Summary>,
    /// Contact points during the press (mean).
    pub press_points: f64,
}

/// Times up to 3,000 ticks pressing 8 N into the obstacle nearest the
/// start (µs per tick), and the mean number of contact points; `None`
/// without obstacles.
fn press_cost(
    world: &Arc<ArmWorld>,
    scene: &Scene,
    params: &ArmParams,
    ticks: usize,
) -> Result<(Option<Summary>, f64), BenchError> {
    let Some((pose, push)) = near_obstacle(world, scene) else {
        return Ok((None, 0.0));
    };
    let mut arm = VirtualArm::new(world.clone(), params.clone(), pose)?;
    let mut op = StillOperator::pushing(push * 8.0);
    let n = ticks.min(3000);
    let mut points = 0usize;
    let mut cost = Vec::with_capacity(n);
    for _ in 0..n {
        let t = Instant::now();
        let s = arm.step(&mut op);
        cost.push(t.elapsed().as_secs_f64() * 1e6);
        points += s.contact.map_or(0, |c| c.points);
    }
    Ok((Some(Summary::of(&cost)), points as f64 / n as f64))
}

/// Builds the scene's world and times `ticks` lockstep ticks of each
/// scenario.
pub fn bench_scene(
    scene: &Scene,
    seed: u64,
    ticks: usize,
) -> Result<(SceneBench, Arc<ArmWorld>), BenchError> {
    let t = Instant::now();
    let world = Arc::new(ArmWorld::build(scene)?);
    let build = t.elapsed();
    let params = ArmParams::for_scene(scene);

    let mut arm = VirtualArm::new(world.clone(), params.clone(), scene.start)?;
    let route = if scene.route.is_empty() {
        vec![scene.start, scene.goal]
    } else {
        scene.route.clone()
    };
    let mut op = RouteOperator::new(route, scene.space.radius, RouteParams::default(), seed);
    let (route_cost, contact) = timed(&mut arm, &mut op, ticks);

    let (press, press_points) = press_cost(&world, scene, &params, ticks)?;
    // The same press reporting the sunk proxy: what the pose out of the
    // surface (`surface_pose`) costs a tick.
    let mut sunk = params.clone();
    sunk.proxy.report_out_of_surface = false;
    let (press_sunk, _) = press_cost(&world, scene, &sunk, ticks)?;
    Ok((
        SceneBench {
            scene: scene.name.clone(),
            build,
            memory_bytes: world.field.memory_bytes(),
            dense_bricks: world.field.dense_bricks(),
            shell_points: world.shell.len(),
            route: route_cost,
            route_contact: contact,
            press,
            press_sunk,
            press_points,
        },
        world,
    ))
}

fn timed(arm: &mut VirtualArm, op: &mut dyn Operator, ticks: usize) -> (Summary, f64) {
    let mut cost = Vec::with_capacity(ticks);
    let mut contact = 0usize;
    for _ in 0..ticks {
        let t = Instant::now();
        let s = arm.step(op);
        cost.push(t.elapsed().as_secs_f64() * 1e6);
        contact += usize::from(s.in_contact());
    }
    (Summary::of(&cost), contact as f64 / ticks.max(1) as f64)
}

/// A pose 3 mm from the obstacle nearest the start (walking the part
/// along the field's gradient), and the unit direction into it.
fn near_obstacle(world: &ArmWorld, scene: &Scene) -> Option<(Config, Vector3<Real>)> {
    if scene.world.obstacles.is_empty() {
        return None;
    }
    let mut pose = scene.start;
    let mut into = Vector3::zeros();
    for _ in 0..50 {
        let (d, g) = world
            .shell
            .points
            .iter()
            .map(|p| world.field.distance_and_gradient(&(pose * p)))
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        into = -g.try_normalize(1.0e-6)?;
        if (d - 0.003).abs() < 5.0e-4 {
            return Some((pose, into));
        }
        pose.translation.vector += into * (d - 0.003);
    }
    Some((pose, into))
}

/// Runs the real-time loop for `seconds` on `world` with the route operator.
pub fn bench_loop(
    world: Arc<ArmWorld>,
    scene: &Scene,
    seconds: f64,
    seed: u64,
) -> Result<ServoReport, BenchError> {
    let params = ArmParams::for_scene(scene);
    let ticks = (seconds / params.period).round() as u64;
    let arm = VirtualArm::new(world, params, scene.start)?;
    let route = if scene.route.is_empty() {
        vec![scene.start, scene.goal]
    } else {
        scene.route.clone()
    };
    let op = RouteOperator::new(route, scene.space.radius, RouteParams::default(), seed);
    let config = ServoConfig {
        ticks: Some(ticks),
        publish_every: 10,
        ..ServoConfig::default()
    };
    Ok(ServoLoop::spawn(arm, Box::new(op), Box::new(Discard), config)?.join())
}
