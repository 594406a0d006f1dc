//! `hrrtc contact-samples`: what a push would make the planner sample.
//!
//! Places the part at a pose (touching or slightly into a surface), computes
//! the operator state as the daemon's OperatorThread does, draws N contact
//! configurations with the chosen shooter, and prints the contact, the
//! ellipse and every accepted configuration with its distance to the surface.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{bail, Context};
use hrrtc_core::contact::{face_distance, ContactShooter, Rejection, ShooterKind, ShooterParams};
use hrrtc_core::contact::{haptic_ellipse, Contact, Ellipse, EllipseParams};
use hrrtc_core::contact::{
    ContactDetector, DeviceReading, OperatorState, DEFAULT_CONTACT_THRESHOLD,
};
use hrrtc_core::na::{Translation3, Vector3};
use hrrtc_core::planner::PlannerSettings;
use hrrtc_core::rng::Rng;
use hrrtc_core::scene::{unit_quaternion, Scene};
use hrrtc_core::validation::Validator;
use hrrtc_core::{Config, Real};
use hrrtc_link::convert::pose_from_config;
use hrrtc_proto::Pose;
use serde::Serialize;

#[derive(clap::Args)]
pub struct Args {
    #[arg(long)]
    scene: PathBuf,
    /// The part's pose: x,y,z,qx,qy,qz,qw (metres, unit quaternion).
    #[arg(long, allow_hyphen_values = true)]
    pose: String,
    /// The operator's force f_u: fx,fy,fz (newtons, scene frame).
    #[arg(long, allow_hyphen_values = true)]
    force: String,
    /// The last device motion Δp: dx,dy,dz (metres).
    #[arg(long, allow_hyphen_values = true, default_value = "0,0,0")]
    motion: String,
    /// Number of draws.
    #[arg(short = 'n', default_value_t = 200)]
    n: usize,
    #[arg(long, value_enum, default_value_t = Shooter::Hrrtc)]
    shooter: Shooter,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Edge-validation step δ [default: the scene's, else 0.005].
    #[arg(long)]
    resolution: Option<Real>,
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Shooter {
    Hrrtc,
    Irrtc,
}

fn numbers<const N: usize>(what: &str, text: &str) -> anyhow::Result<[Real; N]> {
    let v: Vec<Real> = text
        .split(',')
        .map(|w| w.trim().parse::<Real>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--{what} takes {N} comma-separated numbers, got '{text}'"))?;
    if v.len() != N || !v.iter().all(|x| x.is_finite()) {
        bail!("--{what} takes {N} finite comma-separated numbers, got '{text}'");
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(out)
}

#[derive(Serialize)]
struct Accepted {
    pose: Pose,
    point: [Real; 3],
    /// To the contact face: the nearest obstacle whose point nearest to the
    /// part lies on the contact plane.
    distance_to_surface: Real,
    /// To the nearest obstacle, whichever it is.
    distance_to_nearest: Real,
}

#[derive(Serialize, Default)]
struct Rejections {
    out_of_bounds: usize,
    penetrating: usize,
    floating: usize,
    no_point: usize,
}

#[derive(Serialize)]
struct Report {
    contact_point: [Real; 3],
    normal: [Real; 3],
    tangent: [Real; 3],
    ellipse: Option<EllipseJson>,
    accepted: Vec<Accepted>,
    rejected: usize,
    rejections: Rejections,
    contact_band: [Real; 2],
}

#[derive(Serialize)]
struct EllipseJson {
    center: [Real; 3],
    major_axis: [Real; 3],
    semi_major: Real,
    semi_minor: Real,
    theta: Real,
    phi: Real,
    area: Real,
}

fn arr(v: &Vector3<Real>) -> [Real; 3] {
    [v.x, v.y, v.z]
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let scene = Arc::new(Scene::load(&args.scene)?);
    let push = Push::from_args(&args, &scene)?;
    let sampling = EllipseParams::default();
    let contact = contact_of(&scene, &push, &sampling)?;

    let validator = Validator::for_scene(&scene, push.resolution);
    let kind = match args.shooter {
        Shooter::Hrrtc => ShooterKind::Hrrtc,
        Shooter::Irrtc => ShooterKind::Irrtc,
    };
    let params = ShooterParams::default();
    let shooter = ContactShooter::new(kind, params, &scene.world, &validator);
    // The ellipse of this contact with the given motion, as the operator
    // state would carry it.
    let drawn_in = haptic_ellipse(&contact, &sampling, 0.0);
    let mut rng = Rng::new(args.seed);
    let margin = push.resolution / 2.0;
    let draws = Draws {
        scene: &scene,
        shooter: &shooter,
        validator: &validator,
        contact: &contact,
        ellipse: &drawn_in,
        pose: &push.pose,
        // Distances are looked for this far: far past the contact band.
        far: 10.0 * (margin + params.tolerance),
        tolerance: params.tolerance,
    };
    let (accepted, rejected, rejections) = draws.run(args.n, &mut rng);
    let report = Report {
        contact_point: arr(&contact.point.coords),
        normal: arr(&contact.normal),
        tangent: arr(&contact.tangent),
        ellipse: (kind == ShooterKind::Hrrtc).then(|| EllipseJson::of(&drawn_in)),
        accepted,
        rejected,
        rejections,
        contact_band: [margin, margin + params.tolerance],
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_report(&report);
    }
    Ok(ExitCode::SUCCESS)
}

/// The push asked for: the part's pose, the operator's force, the last
/// device motion, and the edge-validation step.
struct Push {
    pose: Config,
    force: Vector3<Real>,
    motion: Vector3<Real>,
    resolution: Real,
}

impl Push {
    fn from_args(args: &Args, scene: &Scene) -> anyhow::Result<Push> {
        let p = numbers::<7>("pose", &args.pose)?;
        let rotation = unit_quaternion([p[3], p[4], p[5], p[6]])
            .map_err(|m| anyhow::anyhow!("--pose: {m}"))?;
        let pose = Config::from_parts(Translation3::new(p[0], p[1], p[2]), rotation);
        let force = Vector3::from(numbers::<3>("force", &args.force)?);
        let motion = Vector3::from(numbers::<3>("motion", &args.motion)?);
        let resolution = args
            .resolution
            .unwrap_or(PlannerSettings::for_scene(scene).resolution);
        if !(resolution.is_finite() && resolution > 0.0) {
            bail!("--resolution must be a positive length");
        }
        Ok(Push {
            pose,
            force,
            motion,
            resolution,
        })
    }
}

/// The contact the operator state finds for `push`, as the daemon's
/// OperatorThread computes it, with the push's motion as its Δp.
fn contact_of(scene: &Scene, push: &Push, sampling: &EllipseParams) -> anyhow::Result<Contact> {
    let detector = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
    let reading = DeviceReading {
        pose: push.pose,
        force: push.force,
    };
    let state = OperatorState::update(None, &reading, &detector, sampling)
        .map_err(|e| anyhow::anyhow!("--pose: {e}"))?;
    let Some(mut contact) = state.contact else {
        bail!(
            "the part at this pose touches nothing (contact starts within {DEFAULT_CONTACT_THRESHOLD} m of an \
             obstacle, or in collision): move it onto a surface"
        );
    };
    contact.delta_p = push.motion;
    Ok(contact)
}

/// What the draws are made with.
struct Draws<'a> {
    scene: &'a Scene,
    shooter: &'a ContactShooter,
    validator: &'a Validator,
    contact: &'a Contact,
    ellipse: &'a Ellipse,
    pose: &'a Config,
    far: Real,
    tolerance: Real,
}

impl Draws<'_> {
    /// `n` draws: the accepted configurations with their distances, and the
    /// rejections by reason.
    fn run(&self, n: usize, rng: &mut Rng) -> (Vec<Accepted>, usize, Rejections) {
        let (mut accepted, mut rejected) = (Vec::new(), 0);
        let mut rejections = Rejections::default();
        for _ in 0..n {
            let shot = self.shooter.shoot(
                self.contact,
                Some(self.ellipse),
                self.pose,
                self.validator,
                rng,
            );
            match shot.outcome {
                Ok(q) => accepted.push(self.accepted(&q, &shot.point.coords)),
                Err(why) => {
                    rejected += 1;
                    *rejections.count(why) += 1;
                }
            }
        }
        if accepted.is_empty() && n > 0 {
            tracing::warn!(
                draws = n,
                out_of_bounds = rejections.out_of_bounds,
                penetrating = rejections.penetrating,
                floating = rejections.floating,
                no_point = rejections.no_point,
                "no contact configuration was accepted"
            );
        }
        (accepted, rejected, rejections)
    }

    fn accepted(&self, q: &Config, point: &Vector3<Real>) -> Accepted {
        let world = &self.scene.world;
        Accepted {
            pose: pose_from_config(q),
            point: arr(point),
            distance_to_surface: face_distance(world, q, self.contact, self.far, self.tolerance)
                .unwrap_or(Real::INFINITY),
            distance_to_nearest: world.distance(q, self.far).map_or(Real::INFINITY, |d| d.1),
        }
    }
}

impl Rejections {
    fn count(&mut self, why: Rejection) -> &mut usize {
        match why {
            Rejection::OutOfBounds => &mut self.out_of_bounds,
            Rejection::Penetrating => &mut self.penetrating,
            Rejection::Floating => &mut self.floating,
            Rejection::NoPoint => &mut self.no_point,
        }
    }
}

impl EllipseJson {
    fn of(e: &Ellipse) -> EllipseJson {
        EllipseJson {
            center: arr(&e.center.coords),
            major_axis: arr(&e.major_axis),
            semi_major: e.semi_major,
            semi_minor: e.semi_minor,
            theta: e.theta,
            phi: e.phi,
            area: e.area(),
        }
    }
}

/// The report as text: the contact, the ellipse, the counts, and each
/// accepted configuration.
fn print_report(report: &Report) {
    let v = |a: [Real; 3]| format!("[{:.4}, {:.4}, {:.4}]", a[0], a[1], a[2]);
    println!(
        "contact point {}  normal {}  tangent {}",
        v(report.contact_point),
        v(report.normal),
        v(report.tangent)
    );
    if let Some(e) = &report.ellipse {
        println!(
            "ellipse: centre {}  semi-axes {:.4} m × {:.4} m  θ {:.3} rad  φ {:.3} rad  area {:.5} m²  major axis {}",
            v(e.center), e.semi_major, e.semi_minor, e.theta, e.phi, e.area, v(e.major_axis)
        );
    } else {
        println!(
            "I-RRT-C: points over the whole contact plane within the bounds, orientation fixed"
        );
    }
    let r = &report.rejections;
    println!(
        "{} accepted, {} rejected ({} out of bounds, {} penetrating, {} floating, {} no point; \
         contact band: {:.4} to {:.4} m from the contact face)",
        report.accepted.len(),
        report.rejected,
        r.out_of_bounds,
        r.penetrating,
        r.floating,
        r.no_point,
        report.contact_band[0],
        report.contact_band[1]
    );
    for a in &report.accepted {
        let (p, q) = (a.pose.position, a.pose.orientation);
        println!(
            "  position [{:.4}, {:.4}, {:.4}]  orientation [{:.4}, {:.4}, {:.4}, {:.4}]  distance {:.4} m \
             (nearest obstacle {:.4} m)",
            p[0], p[1], p[2], q[0], q[1], q[2], q[3], a.distance_to_surface, a.distance_to_nearest
        );
    }
}
