//! The route operator gets where a person would: to the end of the route in
//! `free`, and through the hole of `wall_hole`, for several seeds, within a
//! bounded virtual time.

mod common;

use std::sync::{Arc, OnceLock};

use common::*;
use hrrtc_arm::operator::{Operator, RouteOperator, RouteParams};
use hrrtc_arm::{ArmParams, ArmWorld};
use hrrtc_core::scene::Scene;

fn fast() -> RouteParams {
    RouteParams {
        speed: 0.25,
        ..RouteParams::default()
    }
}

/// Ticks for the whole route at the operator's speed, with 50% slack and
/// 2 s to settle at the end.
fn budget(scene: &Scene) -> usize {
    let len: f32 = scene
        .route
        .windows(2)
        .map(|w| (w[1].translation.vector - w[0].translation.vector).norm())
        .sum();
    ((1.5 * len / fast().speed + 2.0) * 1000.0) as usize
}

#[test]
fn the_route_operator_reaches_the_end_in_free() {
    let s = shipped("free.toml");
    let w = world(&s, 0.005);
    for seed in 1..=3 {
        let mut arm = arm(&w, ArmParams::for_scene(&s), s.start);
        let mut op = RouteOperator::new(s.route.clone(), s.space.radius, fast(), seed);
        let limit = budget(&s);
        let ticks = (0..limit).take_while(|_| {
            arm.step(&mut op);
            !op.finished()
        });
        let used = ticks.count();
        assert!(
            op.reached_end(&arm.state().proxy),
            "seed {seed}: not at the end after {limit} ticks"
        );
        assert!(used < limit);
    }
}

fn wall_hole() -> &'static (Scene, Arc<ArmWorld>) {
    static W: OnceLock<(Scene, Arc<ArmWorld>)> = OnceLock::new();
    W.get_or_init(|| {
        // A 1 cm field: the wall is 5 cells thick and the hole's 2 cm
        // clearance 2 cells, enough for a route that should not touch; the
        // benchmark runs the 2.5 mm default.
        let s = shipped("wall_hole.toml");
        let w = world(&s, 0.01);
        (s, w)
    })
}

#[test]
fn the_route_operator_gets_through_the_hole_of_wall_hole() {
    let (s, w) = wall_hole();
    for seed in 1..=3 {
        let mut arm = arm(w, ArmParams::for_scene(s), s.start);
        let mut op = RouteOperator::new(s.route.clone(), s.space.radius, fast(), seed);
        let limit = budget(s);
        let mut crossed = None;
        for _ in 0..limit {
            let st = arm.step(&mut op);
            let p = st.proxy.translation.vector;
            // Every pose with the part inside the wall's slab is in the hole
            // (y 0.08–0.22, z 0.03–0.17), and the part is never deep in the wall.
            if p.x.abs() < 0.025 {
                assert!(
                    p.y > 0.08 && p.y < 0.22 && p.z > 0.03 && p.z < 0.17,
                    "seed {seed}: through the wall at {p:?}"
                );
                crossed.get_or_insert(st.time);
            }
            assert!(st.penetration() < 0.003, "seed {seed}: {st:?}");
            if op.finished() {
                break;
            }
        }
        assert!(crossed.is_some(), "seed {seed}: never crossed the wall");
        assert!(
            op.reached_end(&arm.state().proxy),
            "seed {seed}: stopped at {:?}",
            arm.state().proxy
        );
    }
}

/// The narrow-tunnels tube is built from four blocks whose faces cover each
/// other in part: the arm must keep the part in the channel (a field that
/// measured depth to the tube's far end threw it through the wall), and the
/// operator must not chase a surface that is no longer there when the part
/// leaves the tube (its hand used to run off out of the scene).
#[test]
fn the_route_operator_goes_through_narrow_tunnels_and_stays_in_the_scene() {
    let s = shipped("narrow_tunnels.toml");
    let w = Arc::new(ArmWorld::build(&s).expect("field"));
    let params = ArmParams::for_scene(&s);
    // One tick moves the part at most its speed limit, plus a projection
    // out of the deepest allowed penetration.
    let step_limit = params.proxy.max_speed * params.period as f32 + params.contact.max_depth;
    let (lo, hi) = (s.space.min, s.space.max);
    let margin = 0.01;
    for seed in 1..=3 {
        let mut arm = arm(&w, params.clone(), s.start);
        let mut op = RouteOperator::new(
            s.route.clone(),
            s.space.radius,
            RouteParams::default(),
            seed,
        );
        let mut last = s.start.translation.vector;
        for _ in 0..60_000 {
            let st = arm.step(&mut op);
            let p = st.proxy.translation.vector;
            assert!(
                (p - last).norm() <= step_limit,
                "seed {seed}: the part jumped {:.4} m at t = {:.3} s",
                (p - last).norm(),
                st.time
            );
            assert!(
                (0..3).all(|k| p[k] > lo[k] - margin && p[k] < hi[k] + margin),
                "seed {seed}: the part left the scene at {p:?}, t = {:.3} s",
                st.time
            );
            last = p;
            if op.finished() {
                break;
            }
        }
        assert!(
            op.reached_end(&arm.state().proxy),
            "seed {seed}: stopped at {:?}",
            arm.state().proxy.translation
        );
    }
}
