//! A digest of the contact queries' answers, to show that a change to the
//! geometry made them faster and not different:
//! `cargo run --release -p hrrtc-core --example contact_digest` before and
//! after, and compare the digests.
//!
//! On 400 configurations of each shipped contact scene (uniform in the
//! bounds, and near the route with σ 4 mm and 2.3° of noise), it records
//! every contact within 6 mm with its surface normal, the distance, the
//! touched set, and from a push of 3 N there 20 draws of each contact
//! shooter (one plane, multi-surface). Collision checks are counted but
//! not in the digest: a faster build may skip a redundant one.
use hrrtc_core::contact::{
    ContactDetector, DeviceReading, EllipseParams, OperatorState, DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::contact::{ContactShooter, Draw, ShooterKind, ShooterParams, Touched};
use hrrtc_core::na::{Translation3, UnitQuaternion, Vector3};
use hrrtc_core::rng::Rng;
use hrrtc_core::scene::Scene;
use hrrtc_core::validation::Validator;
use hrrtc_core::Config;
use std::fmt::Write;

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for name in [
        "wall_hole",
        "narrow_tunnels",
        "crossing_planes",
        "peg_in_hole",
        "ring_puzzle",
    ] {
        let scene = Scene::load(dir.join(format!("{name}.toml"))).unwrap();
        let w = &scene.world;
        let v = Validator::for_scene(&scene, scene.resolution.unwrap_or(0.005));
        let mut rng = Rng::new(7);
        let mut out = String::new();
        let mut contacts = 0;
        // Poses near the route, and uniform ones.
        for k in 0..400 {
            let q = if k % 2 == 0 {
                scene.space.sample_uniform(&mut rng)
            } else {
                let i = (rng.uniform() * (scene.route.len() - 1) as f64) as usize;
                let t = rng.uniform() as f32;
                let a = &scene.route[i];
                let b = &scene.route[i + 1];
                let p = a.translation.vector.lerp(&b.translation.vector, t)
                    + Vector3::new(
                        rng.normal() as f32,
                        rng.normal() as f32,
                        rng.normal() as f32,
                    ) * 0.004;
                let r = a.rotation.slerp(&b.rotation, t)
                    * UnitQuaternion::from_scaled_axis(
                        Vector3::new(
                            rng.normal() as f32,
                            rng.normal() as f32,
                            rng.normal() as f32,
                        ) * 0.04,
                    );
                Config::from_parts(Translation3::from(p), r)
            };
            for c in w.contacts(&q, 0.006) {
                contacts += 1;
                let n = w.surface_normal(&q, &c);
                writeln!(
                    out,
                    "{} {:?} {:?} {:?} {} {:?}",
                    c.obstacle, c.point_on_part, c.point_on_obstacle, c.normal, c.distance, n
                )
                .unwrap();
            }
            writeln!(out, "d {:?}", w.distance(&q, 0.05)).unwrap();
            writeln!(out, "t {:?}", Touched::of(w, &q, DEFAULT_CONTACT_THRESHOLD)).unwrap();
            // Contact draws from a state in contact at this pose.
            let det = ContactDetector::new(w, DEFAULT_CONTACT_THRESHOLD);
            let Ok(state) = OperatorState::update(
                None,
                &DeviceReading {
                    pose: q,
                    force: Vector3::new(0.0, 0.0, -3.0),
                },
                &det,
                &EllipseParams::default(),
            ) else {
                continue;
            };
            let (Some(contact), Some(ellipse)) = (state.contact, state.ellipse) else {
                continue;
            };
            for multi in [false, true] {
                let s = ContactShooter::new(ShooterKind::Hrrtc, ShooterParams::default(), w, &v);
                let s = if multi {
                    s.with_multi_surface(scene.space.radius)
                } else {
                    s
                };
                let draw = Draw {
                    contact: &contact,
                    ellipse: Some(&ellipse),
                    touched: &state.touched,
                    scale: 1.0,
                };
                let mut r2 = Rng::new(k);
                for _ in 0..20 {
                    let shot = s.shoot_in(&draw, &q, &v, &mut r2);
                    writeln!(out, "s {:?} {:?}", shot.point, shot.outcome).unwrap();
                }
            }
        }
        let mut h: u64 = 0xcbf29ce484222325;
        for b in out.bytes() {
            h = (h ^ b as u64).wrapping_mul(0x100000001b3);
        }
        println!(
            "{name}: {contacts} contacts, {} lines, digest {h:016x}, checks {}",
            out.lines().count(),
            v.checks()
        );
    }
}
