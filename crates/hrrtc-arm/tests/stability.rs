//! The contact model is stable: a steady push settles with bounded
//! penetration and no growing energy, sliding keeps contact, and a fast
//! approach does not tunnel through a thin plate.

mod common;

use common::*;
use hrrtc_arm::handle::{HandCommand, HandImpedance};
use hrrtc_arm::operator::{Observation, Operator, RouteOperator, StillOperator};
use hrrtc_arm::proxy::Wrench;
use hrrtc_arm::ArmParams;
use hrrtc_core::na::{Isometry3, Vector3};

#[test]
fn a_steady_push_into_a_wall_settles_with_bounded_penetration() {
    let s = scene(0.3, WALL, &[[ON_WALL - 0.01, 0.0, 0.0]]);
    let w = world(&s, 0.005);
    let params = ArmParams::for_scene(&s);
    // At the device's continuous force limit, the worst steady push.
    let push = params.device.max_force;
    let mut arm = arm(&w, params, s.start);
    let mut op = StillOperator::pushing(Vector3::new(push, 0.0, 0.0));
    let states = run(&mut arm, &mut op, 2500);
    assert!(
        states.iter().any(|s| s.penetration() > 0.0),
        "never reached the wall"
    );
    let max_pen = states.iter().map(|s| s.penetration()).fold(0.0, f32::max);
    assert!(max_pen < 1.0e-3, "penetration {max_pen} m");

    // The last second: always in contact, the depth no longer moves, and
    // the energy is gone (no oscillation, no growth).
    let tail = &states[1500..];
    assert!(
        tail.iter().all(|s| s.in_contact()),
        "contact lost while pushing"
    );
    let (lo, hi) = tail
        .iter()
        .map(|s| s.penetration())
        .fold((f32::MAX, 0.0f32), |(a, b), p| (a.min(p), b.max(p)));
    assert!(hi - lo < 1.0e-5, "penetration still moving: {lo}..{hi}");
    assert!(
        arm.kinetic_energy() < 1.0e-8,
        "energy {}",
        arm.kinetic_energy()
    );

    // Equilibrium: the operator's force through the coupling is what the
    // wall pushes back with, and the hand feels it.
    let last = states.last().unwrap();
    let contact = last.contact.unwrap();
    assert!((last.force + contact.force).norm() < 0.05, "{last:?}");
    assert!((last.feedback_force + last.force).norm() < 1.0e-4);
    assert!(last.force.x > 1.0 && contact.normal.x < -0.99, "{last:?}");
}

#[test]
fn energy_decays_after_an_impact() {
    // Thrown at the wall and let go: the total kinetic energy after the
    // impact never exceeds what it was at the impact.
    let s = scene(0.3, WALL, &[[ON_WALL - 0.012, 0.0, 0.0]]);
    let w = world(&s, 0.005);
    let mut arm = arm(&w, ArmParams::for_scene(&s), s.start);
    let mut op = StillOperator::pushing(Vector3::new(6.0, 0.0, 0.0));
    let mut hit = None;
    let mut energy = Vec::new();
    for t in 0..1500 {
        let st = arm.step(&mut op);
        if hit.is_none() && st.in_contact() {
            hit = Some(t);
        }
        energy.push(arm.kinetic_energy());
    }
    let hit = hit.expect("reaches the wall");
    let at_hit = energy[hit..hit + 5].iter().copied().fold(0.0, f32::max);
    let later = energy[hit + 200..].iter().copied().fold(0.0, f32::max);
    assert!(later < at_hit, "energy grew: {later} after {at_hit}");
    assert!(energy[energy.len() - 1] < 1.0e-6);
}

#[test]
fn sliding_along_a_wall_keeps_contact() {
    // The route runs along the wall's surface; the haptic operator leans on
    // it while moving sideways 40 cm.
    let s = scene(0.3, WALL, &SLIDE);
    let w = world(&s, 0.005);
    for seed in [2, 3] {
        let mut arm = arm(&w, ArmParams::for_scene(&s), s.start);
        let mut op = RouteOperator::new(s.route.clone(), s.space.radius, slide_params(), seed);
        let states = run(&mut arm, &mut op, 1800);
        let (kept, losses) = contact_keeping(&states);
        let travelled = states.last().unwrap().proxy.translation.y - s.start.translation.y;
        assert!(travelled > 0.35, "seed {seed}: slid only {travelled} m");
        assert!(
            kept > 0.95,
            "seed {seed}: in contact {kept} of the time, {losses} losses"
        );
        let max_pen = states.iter().map(|s| s.penetration()).fold(0.0, f32::max);
        assert!(max_pen < 1.0e-3, "seed {seed}: penetration {max_pen}");
    }
}

/// Flings the hand at a far target: the handle reaches several m/s.
struct Fling(Isometry3<f32>);

impl Operator for Fling {
    fn act(&mut self, _: &Observation) -> HandCommand {
        HandCommand::Hold {
            target: self.0,
            push: Wrench::default(),
            hand: HandImpedance {
                stiffness: 2000.0,
                damping: 5.0,
                ..HandImpedance::default()
            },
        }
    }
}

#[test]
fn a_fast_approach_does_not_tunnel_through_a_thin_plate() {
    // A 1 cm plate across x = 0; the part starts 12 cm away and the hand is
    // flung 40 cm past the plate.
    let plate = "[[obstacles]]\nbox = [0.01, 0.3, 0.3]\nposition = [0.0, 0.0, 0.0]\n";
    let s = scene(0.2, plate, &[[-0.17, 0.0, 0.0]]);
    let w = world(&s, 0.0025);
    let params = ArmParams::for_scene(&s);
    let mut arm = arm(&w, params.clone(), s.start);
    let target = arm
        .map()
        .to_device(&hrrtc_core::Config::translation(0.25, 0.0, 0.0));
    let states = run(&mut arm, &mut Fling(target), 800);
    let fastest = states
        .windows(2)
        .map(|w| w[1].delta_p.norm() / 1e-3)
        .fold(0.0, f32::max);
    assert!(
        fastest > 0.5 * params.proxy.max_speed,
        "too slow to test anything: {fastest} m/s"
    );
    // The cube's +x face never passes the plate's far face, and the part
    // ends pressed on the near side.
    for st in &states {
        assert!(st.proxy.translation.x + 0.05 < 0.005, "tunnelled: {st:?}");
    }
    let last = states.last().unwrap();
    assert!(last.in_contact() && last.proxy.translation.x < -0.05);
    let max_pen = states.iter().map(|s| s.penetration()).fold(0.0, f32::max);
    assert!(max_pen < 0.005, "penetration {max_pen}");
}

/// The 6D mouse (no feedback): nothing stops the part, which a hand moving
/// straight through the wall carries through it; with feedback the same
/// hand is held at the wall.
#[test]
fn the_mouses_part_goes_through_a_wall() {
    use hrrtc_arm::operator::RouteParams;
    use hrrtc_core::Config;
    let s = scene(0.3, WALL, &[[ON_WALL - 0.01, 0.0, 0.0]]);
    let w = world(&s, 0.005);
    let through = |feedback: bool| {
        let params = ArmParams {
            feedback,
            ..ArmParams::for_scene(&s)
        };
        let route = vec![
            Config::translation(ON_WALL - 0.01, 0.0, 0.0),
            Config::translation(0.2, 0.0, 0.0),
        ];
        let mut op = RouteOperator::new(route, s.space.radius, RouteParams::default(), 1);
        let mut arm = arm(&w, params, s.start);
        let states = run(&mut arm, &mut op, 4000);
        (arm.proxy().pose.translation.vector.x, states)
    };
    let (x, states) = through(false);
    assert!(
        x > 0.075,
        "the mouse's part stopped at x = {x} (the wall ends at 0.025)"
    );
    assert!(
        states.iter().any(|s| s.penetration() > 0.01),
        "it never went into the wall"
    );
    assert!(states.iter().all(|s| s.feedback_force.norm() == 0.0));
    let (x, _) = through(true);
    assert!(x < 0.0, "with feedback the part went to x = {x}");
}
