//! `hrrtc figures`: the paper's contact-sampling figures (Figures 4–9),
//! drawn from the real shooter. A 0.1 m cube is pushed against a wall, the
//! plane x = 0 seen from the part's side; each figure is a push (force f_u,
//! motion Δp) and the points HapticSampling drew for it, in the wall's
//! coordinates (y, z). Then hrrtc's own two, from `figures_surfaces`:
//! multi-surface contact in a tube's corner and over a ridge.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context;
use hrrtc_core::contact::{haptic_ellipse, Ellipse, EllipseParams};
use hrrtc_core::contact::{
    ContactDetector, DeviceReading, OperatorState, DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::contact::{ContactShooter, ShooterKind, ShooterParams};
use hrrtc_core::na::{Translation3, UnitQuaternion, Vector3};
use hrrtc_core::rng::Rng;
use hrrtc_core::scene::Scene;
use hrrtc_core::validation::Validator;
use hrrtc_core::{Config, Real};

use crate::svg::Plot;

#[derive(clap::Args)]
pub struct Args {
    /// Directory to write the SVG files to (created if missing).
    #[arg(long, default_value = "docs/figures")]
    out: PathBuf,
    /// Draws per push.
    #[arg(short = 'n', default_value_t = 600)]
    n: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

const WALL: &str = r#"
name = "figure wall"
resolution = 0.004
[part]
box = [0.1, 0.1, 0.1]
[bounds]
min = [-1.0, -0.9, -0.9]
max = [-0.03, 0.9, 0.9]
[start]
position = [-0.5, 0.0, 0.0]
[goal]
position = [-0.5, 0.5, 0.0]
[[obstacles]]
name = "wall"
box = [0.05, 2.0, 2.0]
position = [0.025, 0.0, 0.0]
"#;

/// One push on the wall: force and motion, scene frame.
struct Push {
    label: &'static str,
    force: Vector3<Real>,
    motion: Vector3<Real>,
    color: &'static str,
}

struct Figure {
    file: &'static str,
    title: &'static str,
    pushes: Vec<Push>,
    shooter: ShooterKind,
}

/// A push of `f` newtons into the wall (+x) leaning by `phi` towards the
/// in-wall direction `(dy, dz)`.
fn push(f: Real, phi: Real, dy: Real, dz: Real) -> Vector3<Real> {
    let lean = Vector3::new(0.0, dy, dz).normalize();
    Vector3::new(f * phi.cos(), 0.0, 0.0) + lean * (f * phi.sin())
}

fn figures() -> Vec<Figure> {
    let along_y = Vector3::new(0.0, 0.001, 0.0);
    vec![
        Figure {
            file: "fig4_small_push.svg",
            title: "Fig. 4: a small push (2 N along the normal)",
            pushes: vec![Push {
                label: "2 N",
                force: push(2.0, 0.0, 1.0, 0.0),
                motion: along_y,
                color: "#1f77b4",
            }],
            shooter: ShooterKind::Hrrtc,
        },
        Figure {
            file: "fig5_big_then_bigger_push.svg",
            title: "Fig. 5: a big then a bigger push (4 N, then 12 N)",
            pushes: vec![
                Push {
                    label: "12 N",
                    force: push(12.0, 0.15, 1.0, 0.0),
                    motion: along_y,
                    color: "#ff7f0e",
                },
                Push {
                    label: "4 N",
                    force: push(4.0, 0.15, 1.0, 0.0),
                    motion: along_y,
                    color: "#1f77b4",
                },
            ],
            shooter: ShooterKind::Hrrtc,
        },
        Figure {
            file: "fig7_normal_push.svg",
            title: "Fig. 7: a push along the normal gives a disk (φ = 0)",
            pushes: vec![Push {
                label: "8 N, φ = 0",
                force: push(8.0, 0.0, 1.0, 0.0),
                motion: along_y,
                color: "#2ca02c",
            }],
            shooter: ShooterKind::Hrrtc,
        },
        Figure {
            file: "fig8_tangential_push.svg",
            title: "Fig. 8: a strongly tangential push elongates the ellipse (φ = 0.9)",
            pushes: vec![Push {
                label: "8 N, φ = 0.9",
                force: push(8.0, 0.9, 1.0, 0.0),
                motion: along_y,
                color: "#d62728",
            }],
            shooter: ShooterKind::Hrrtc,
        },
        Figure {
            file: "fig9_motion_orients_the_ellipse.svg",
            title: "Fig. 9: the motion along the wall orients the major axis",
            pushes: vec![
                Push {
                    label: "moving up-right",
                    force: push(6.0, 0.6, 1.0, 1.0),
                    motion: Vector3::new(0.0, 0.001, 0.001),
                    color: "#9467bd",
                },
                Push {
                    label: "moving down-right",
                    force: push(6.0, 0.6, 1.0, -1.0),
                    motion: Vector3::new(0.0, 0.001, -0.001),
                    color: "#8c564b",
                },
            ],
            shooter: ShooterKind::Hrrtc,
        },
        Figure {
            file: "irrtc_whole_plane.svg",
            title: "I-RRT-C for contrast: the whole plane within the bounds",
            pushes: vec![Push {
                label: "any push",
                force: push(6.0, 0.6, 1.0, 1.0),
                motion: along_y,
                color: "#7f7f7f",
            }],
            shooter: ShooterKind::Irrtc,
        },
    ]
}

fn outline(e: &Ellipse) -> Vec<(f64, f64)> {
    (0..=96)
        .map(|k| {
            let a = k as Real / 96.0 * std::f64::consts::TAU as Real;
            let p = e.center
                + e.major_axis.into_inner() * (e.semi_major * a.cos())
                + e.minor_axis().into_inner() * (e.semi_minor * a.sin());
            (p.y as f64, p.z as f64)
        })
        .collect()
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let scene = Arc::new(Scene::from_toml(
        WALL,
        Path::new("."),
        Path::new("figure wall"),
    )?);
    let validator = Validator::for_scene(&scene, 0.004);
    let detector = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
    // The cube 0.5 mm from the wall, square to it, centred at (y, z) = (0, 0).
    let pose = Config::from_parts(
        Translation3::new(-0.0505, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    for fig in figures() {
        let mut plot = Plot::new(
            fig.title,
            "y on the wall (m)",
            "z on the wall (m)",
            (-0.35, 0.35),
            (-0.35, 0.35),
            true,
        );
        if fig.shooter == ShooterKind::Irrtc {
            plot = Plot::new(
                fig.title,
                "y on the wall (m)",
                "z on the wall (m)",
                (-1.0, 1.0),
                (-1.0, 1.0),
                true,
            );
        }
        let mut rng = Rng::new(args.seed);
        for p in &fig.pushes {
            let mut state = OperatorState::update(
                None,
                &DeviceReading {
                    pose,
                    force: p.force,
                },
                &detector,
                &EllipseParams::default(),
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?;
            let contact = state
                .contact
                .as_mut()
                .context("the figure cube must touch the wall")?;
            contact.delta_p = p.motion;
            let contact = *contact;
            let e = haptic_ellipse(&contact, &EllipseParams::default(), 0.0);
            let shooter = ContactShooter::new(
                fig.shooter,
                ShooterParams::default(),
                &scene.world,
                &validator,
            );
            let (mut ok, mut bad) = (vec![], vec![]);
            for _ in 0..args.n {
                let shot = shooter.shoot(&contact, Some(&e), &pose, &validator, &mut rng);
                let xy = (shot.point.y as f64, shot.point.z as f64);
                if shot.outcome.is_ok() {
                    ok.push(xy)
                } else {
                    bad.push(xy)
                }
            }
            plot.points(&bad, "#bbbbbb", 1.6, None);
            let label = if fig.shooter == ShooterKind::Hrrtc {
                format!(
                    "{}: {} accepted, area {:.4} m², {:.3} × {:.3} m",
                    p.label,
                    ok.len(),
                    e.area(),
                    e.semi_major,
                    e.semi_minor
                )
            } else {
                format!("{} accepted of {}", ok.len(), args.n)
            };
            plot.points(&ok, p.color, 2.0, Some(&label));
            if fig.shooter == ShooterKind::Hrrtc {
                plot.line(&outline(&e), p.color, true, None);
            }
        }
        plot.cross(0.0, 0.0, "#000000");
        let path = args.out.join(fig.file);
        std::fs::write(&path, plot.render())
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("{}", path.display());
    }
    for path in super::figures_surfaces::write(&args.out, args.n, args.seed)? {
        println!("{}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
