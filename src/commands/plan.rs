//! `hrrtc plan`: the automatic planners (RRT, BiRRT) on a scene file.
//!
//! Exit codes: 0 solved, 2 not solved within the limits, 1 on any error.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use hrrtc_core::planner::{self, BiRrt, Limits, Planner, PlannerSettings, Problem, Rrt};
use hrrtc_core::scene::Scene;
use hrrtc_core::Real;
use hrrtc_link::convert::pose_from_config;
use hrrtc_proto::Pose;
use serde::Serialize;

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML, see scenes/README.md).
    #[arg(long)]
    scene: PathBuf,
    #[arg(long, value_enum, default_value_t = PlannerKind::Birrt)]
    planner: PlannerKind,
    /// Seed of the planner's random stream: same build, scene and seed give
    /// the same roadmap and path.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Give up after this many seconds (exit code 2).
    #[arg(long, default_value_t = 60.0)]
    time_limit: f64,
    /// Give up after this many iterations (exit code 2).
    #[arg(long)]
    max_iterations: Option<u64>,
    /// Maximum extension length in metres [default: the scene's, else
    /// unlimited: extend up to the first collision].
    #[arg(long)]
    range: Option<Real>,
    /// Edge-validation step δ in metres [default: the scene's, else 0.005].
    #[arg(long)]
    resolution: Option<Real>,
    /// Random-shortcut attempts on the solution.
    #[arg(long, default_value_t = 200)]
    shortcut: usize,
    /// Print one JSON object on stdout instead of progress and a summary.
    #[arg(long)]
    json: bool,
    /// Write the path as JSON: a list of {position, orientation}.
    #[arg(long)]
    output: Option<PathBuf>,
    /// Also write the raw path (before shortcuts), in the same format.
    #[arg(long)]
    raw_output: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum PlannerKind {
    Rrt,
    Birrt,
}

#[derive(Serialize)]
struct Report {
    scene: String,
    planner: &'static str,
    seed: u64,
    solved: bool,
    time_s: f64,
    iterations: u64,
    nodes: usize,
    edges: usize,
    components: usize,
    collision_checks: u64,
    path_length: Option<Real>,
    waypoints: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    path: Option<Vec<Pose>>,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    check(&args)?;
    let scene = Arc::new(Scene::load(&args.scene)?);
    let (mut planner, name) = planner_for(&args, &scene)?;
    let (solved, time_s) = grow(planner.as_mut(), &args);

    let base = planner.base_mut();
    if let (Some(out), Some(raw)) = (&args.raw_output, base.path()) {
        let poses: Vec<Pose> = raw.waypoints.iter().map(pose_from_config).collect();
        write_poses(out, &poses)?;
    }
    let path = if solved { base.optimized_path() } else { None };
    let stats = base.stats();
    let poses: Option<Vec<Pose>> = path
        .as_ref()
        .map(|p| p.waypoints.iter().map(pose_from_config).collect());
    if let (Some(out), Some(poses)) = (&args.output, &poses) {
        write_poses(out, poses)?;
    }
    let report = Report {
        scene: scene.name.clone(),
        planner: name,
        seed: args.seed,
        solved,
        time_s,
        iterations: stats.iterations,
        nodes: stats.nodes,
        edges: stats.edges,
        components: stats.components,
        collision_checks: stats.collision_checks,
        path_length: path.as_ref().map(|p| p.length(&base.validator)),
        waypoints: path.as_ref().map(|p| p.waypoints.len()),
        path: if args.output.is_none() { poses } else { None },
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_report(&report, &args);
    }
    Ok(if solved {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

fn check(args: &Args) -> anyhow::Result<()> {
    // A limit past a year is a mistake, and past 10^19 s cannot be a Duration.
    if !(args.time_limit.is_finite() && args.time_limit > 0.0 && args.time_limit <= 3.2e7) {
        anyhow::bail!("--time-limit must be a positive number of seconds, at most 3.2e7 (a year)");
    }
    // Shortcuts run after the time limit; each costs up to an edge check.
    if args.shortcut > 100_000 {
        anyhow::bail!("--shortcut must be at most 100000 attempts");
    }
    Ok(())
}

/// The planner asked for, with the scene's settings less what the options
/// override, and its name in the report.
fn planner_for(
    args: &Args,
    scene: &Arc<Scene>,
) -> anyhow::Result<(Box<dyn Planner>, &'static str)> {
    let mut settings = PlannerSettings::for_scene(scene);
    settings.seed = args.seed;
    settings.shortcut_iterations = args.shortcut;
    if let Some(r) = args.resolution {
        settings.resolution = r;
    }
    if args.range.is_some() {
        settings.range = args.range;
    }
    Ok(match args.planner {
        PlannerKind::Rrt => (
            Box::new(Rrt::new(Problem::of(scene), &scene.world, settings)?),
            "rrt",
        ),
        PlannerKind::Birrt => (
            Box::new(BiRrt::new(Problem::of(scene), &scene.world, settings)?),
            "birrt",
        ),
    })
}

/// Runs the planner within the limits, with a progress line on stderr
/// unless `--json`; whether it solved, and the time it took (s).
fn grow(planner: &mut dyn Planner, args: &Args) -> (bool, f64) {
    let started = Instant::now();
    let limits = Limits {
        time: Some(Duration::from_secs_f64(args.time_limit)),
        iterations: args.max_iterations,
    };
    let quiet = args.json;
    let solved = planner::run(planner, limits, Duration::from_millis(200), |b, t| {
        if !quiet {
            let s = b.stats();
            eprint!(
                "\r{:>8.1} s  {:>9} iterations  {:>8} nodes  {:>9} edges  {:>6} components",
                t.as_secs_f64(),
                s.iterations,
                s.nodes,
                s.edges,
                s.components
            );
            let _ = std::io::stderr().flush();
        }
    });
    let time_s = started.elapsed().as_secs_f64();
    if !quiet {
        eprintln!();
    }
    (solved, time_s)
}

fn print_report(report: &Report, args: &Args) {
    let verdict = if report.solved {
        "solved"
    } else {
        "NOT solved"
    };
    println!(
        "{}: {} by {} (seed {}) in {:.3} s: {} iterations, {} nodes, {} edges, {} components, {} collision checks",
        report.scene, verdict, report.planner, report.seed, report.time_s, report.iterations,
        report.nodes, report.edges, report.components, report.collision_checks
    );
    if let (Some(len), Some(n)) = (report.path_length, report.waypoints) {
        println!("path: {n} waypoints, length {len:.3} m (translation + radius × angle)");
    }
    if let Some(out) = &args.output {
        if report.solved {
            println!("path written to {}", out.display());
        }
    }
}

fn write_poses(out: &std::path::Path, poses: &[Pose]) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(poses)?;
    hrrtc_core::files::write_atomic(out, (text + "\n").as_bytes())
        .with_context(|| format!("cannot write {}", out.display()))
}
