//! The pose the arm reports stays out of the surface it presses into
//! (issue 22: at most 0.1 mm of penetration under a 5 N push), on a box
//! face and on a mesh face, while the hand feels the same push as with the
//! sunk proxy. Penetration is measured with the part's own corners against
//! the known face, not with the arm's distance field.

mod common;

use std::path::Path;

use common::*;
use hrrtc_arm::operator::StillOperator;
use hrrtc_arm::{ArmParams, DeviceState};
use hrrtc_core::na::{Point3, Vector3};
use hrrtc_core::scene::Scene;
use hrrtc_core::{Config, Real};

/// How far the 0.1 m cube at `pose` reaches past the plane x = `face`
/// (positive: into the obstacle beyond it).
fn depth_past(pose: &Config, face: Real) -> Real {
    let mut deepest = Real::MIN;
    for i in 0..8 {
        let c = |b: usize| if i & b == 0 { -0.05 } else { 0.05 };
        let p = pose * Point3::new(c(1), c(2), c(4));
        deepest = deepest.max(p.x - face);
    }
    deepest
}

/// The steady part of a push along +x from 0.5 mm off a face at x =
/// `face` (the hand holds where it started, so its own spring takes a
/// little of the 6 N it pushes with): the states of the last second of
/// three, each pressing with at least 5 N.
fn press(scene: &Scene, face: Real, report_out_of_surface: bool) -> Vec<DeviceState> {
    let w = world(scene, 0.005);
    let mut params = ArmParams::for_scene(scene);
    params.proxy.report_out_of_surface = report_out_of_surface;
    let mut arm = arm(&w, params, scene.start);
    let mut op = StillOperator::pushing(Vector3::new(6.0, 0.0, 0.0));
    let states = run(&mut arm, &mut op, 3000);
    let tail = states[2000..].to_vec();
    assert!(
        tail.iter()
            .all(|s| s.contact.is_some_and(|c| c.force.norm() >= 5.0)),
        "pressing with 5 N or more: {:?}",
        tail.last()
    );
    // The sunk proxy itself is still in the face (what the hand feels).
    assert!(depth_past(&arm.proxy().pose, face) > 0.0);
    tail
}

fn check(scene: &Scene, face: Real) {
    let corrected = press(scene, face, true);
    let sunk = press(scene, face, false);
    let worst = |s: &[DeviceState]| {
        s.iter()
            .map(|d| depth_past(&d.proxy, face))
            .fold(Real::MIN, Real::max)
    };
    let (out, before) = (worst(&corrected), worst(&sunk));
    assert!(out <= 1.0e-4, "the reported pose is {out} m in the face");
    assert!(
        before > out,
        "the sunk proxy was {before} m in, reported {out} m"
    );
    // The same push is felt: the feedback comes from the sunk proxy.
    let felt = |s: &[DeviceState]| s.last().unwrap().feedback_force;
    assert!((felt(&corrected) - felt(&sunk)).norm() < 1.0e-3);
    assert!(felt(&corrected).x <= -5.0, "{:?}", felt(&corrected));
}

#[test]
fn a_5_newton_push_on_a_box_face_is_reported_out_of_it() {
    let s = scene(0.3, WALL, &[[ON_WALL - 0.0005, 0.0, 0.0]]);
    check(&s, -0.025);
}

#[test]
fn a_5_newton_push_on_a_mesh_face_is_reported_out_of_it() {
    // The shipped 0.1 m cube mesh as the obstacle, its -x face at x = 0.05.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let text = "name = \"mesh face\"\n[part]\nbox = [0.1, 0.1, 0.1]\n\
        [bounds]\nmin = [-0.3, -0.3, -0.3]\nmax = [0.3, 0.3, 0.3]\n\
        [start]\nposition = [-0.0005, 0.0, 0.0]\n[goal]\nposition = [-0.0005, 0.0, 0.0]\n\
        [[obstacles]]\nname = \"cube mesh\"\nmesh = \"parts/cube.obj\"\nposition = [0.1, 0.0, 0.0]\n";
    let s = Scene::from_toml(text, &dir, Path::new("mesh_face.toml")).unwrap();
    check(&s, 0.05);
}
