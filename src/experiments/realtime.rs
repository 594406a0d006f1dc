//! One real-time run: the planner daemon and the virtual arm with its
//! simulated operator, talking over loopback TCP on the wall clock, as
//! `hrrtc demo` runs them. It checks that the lockstep figures hold in the
//! real setting, where the planner runs as fast as the machine lets it and
//! the arm's device states arrive at their own rate.
//!
//! Only rows the daemon can express run this way: an interactive planner
//! (H-RRT-C or I-RRT-C) with an operator, the default contact shooter
//! settings and hrrtc's contact rule. Times are wall-clock seconds from the
//! planner's start; CPU is the whole process's (planner, arm and operator).

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use hrrtc_arm::net::{self, NetArm, NetConfig, NetReport};
use hrrtc_arm::servo::ServoConfig;
use hrrtc_arm::{ArmParams, ArmWorld, VirtualArm};
use hrrtc_core::contact::{EllipseParams, InteractiveSettings};
use hrrtc_core::contact::{ShooterKind, ShooterParams};
use hrrtc_core::contact::{SourceCounter, SourceCounters};
use hrrtc_core::scene::Scene;
use hrrtc_link::convert::wide;
use hrrtc_proto::{Command, Link, Shooter, SourceCounts};
use hrrtcd::{Daemon, DaemonConfig, DaemonHandle, Endpoints, PlannerParams, Summary};

use super::lockstep::{cpu_seconds, Operator, PlannerKind, RunResult};
use super::scenarios::Row;

const CONTROL_TIMEOUT: Duration = Duration::from_secs(2);
/// How long the daemon may go without the arm's device states, at the
/// start or during a run, before the run is an error.
const LINK_WAIT: Duration = Duration::from_secs(5);
/// How often the daemon's status is read while planning.
const POLL: Duration = Duration::from_millis(10);

/// Why a row cannot run in real time, or `None` when it can.
pub fn unsupported(row: &Row) -> Option<&'static str> {
    let PlannerKind::Interactive(s) = &row.planner else {
        return Some("no operator: the daemon plans only interactively");
    };
    if row.operator == Operator::None {
        return Some("no operator");
    }
    // The daemon takes the ellipse's gain and area limits, nothing else.
    let e = &s.ellipse;
    let expressible = EllipseParams {
        gain: e.gain,
        min_area: e.min_area,
        max_area: e.max_area,
        ..EllipseParams::default()
    };
    if s.shooter_params != ShooterParams::default()
        || s.ellipse != expressible
        || s.device_min_motion.is_some()
    {
        return Some("an ablation setting the daemon does not take");
    }
    if row.keep_first_plane {
        return Some("the paper's contact rule, which the daemon does not take");
    }
    if s.extensions != hrrtc_core::contact::Extensions::default() || row.sunk_proxy {
        return Some("an ablation of the extensions or the proxy, which the daemon does not take");
    }
    None
}

/// Runs `row` with `seed` on the daemon and the arm, until solved or `cap`
/// wall-clock seconds.
pub fn run(
    row: &Row,
    scene_file: &Path,
    scene: &Arc<Scene>,
    world: &Arc<ArmWorld>,
    seed: u64,
    cap: f64,
) -> anyhow::Result<RunResult> {
    if let Some(why) = unsupported(row) {
        bail!("{} cannot run in real time: {why}", row.label);
    }
    let PlannerKind::Interactive(settings) = &row.planner else {
        unreachable!("checked by unsupported")
    };
    let daemon = Daemon::start(DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: Some(scene_file.to_path_buf()),
        start: false,
        params: planner_params(settings, seed),
        ..DaemonConfig::default()
    })
    .context("starting the daemon")?;
    let endpoints = daemon.endpoints().clone();
    let client = format!("hrrtc bench {}", env!("CARGO_PKG_VERSION"));
    net::hello(&endpoints.control, &client, CONTROL_TIMEOUT).context("hello to the daemon")?;
    let link = connect_arm(row, scene, world, seed, &endpoints)?;
    let (daemon, link) = wait_for_link(daemon, link)?;

    let cpu = cpu_seconds("/proc/self/stat");
    net::request(&endpoints.control, Command::Start, CONTROL_TIMEOUT)
        .context("starting the planner")?;
    let started = Instant::now();
    let (daemon, link) = plan(daemon, link, started, cap)?;
    let report = link.stop();
    let cpu_s = match (cpu, cpu_seconds("/proc/self/stat")) {
        (Some(a), Some(b)) => b - a,
        _ => started.elapsed().as_secs_f64(),
    };
    let summary = daemon.join().context("stopping the daemon")?;
    Ok(run_result(&summary, &report, cap, cpu_s))
}

/// The daemon's settings for the row's interactive planner: the daemon
/// takes α, the shooter and the ellipse's gain and area limits.
fn planner_params(settings: &InteractiveSettings, seed: u64) -> PlannerParams {
    let e = &settings.ellipse;
    PlannerParams {
        alpha: settings.alpha,
        shooter: match settings.shooter {
            ShooterKind::Hrrtc => Shooter::Hrrtc,
            ShooterKind::Irrtc => Shooter::Irrtc,
            ShooterKind::None => Shooter::None,
        },
        contact: settings.shooter != ShooterKind::None,
        ellipse_gain: wide(e.gain),
        ellipse_min_area: wide(e.min_area),
        ellipse_max_area: wide(e.max_area),
        seed,
    }
}

/// The virtual arm with the lockstep runs' operator, sending to the daemon.
fn connect_arm(
    row: &Row,
    scene: &Arc<Scene>,
    world: &Arc<ArmWorld>,
    seed: u64,
    endpoints: &Endpoints,
) -> anyhow::Result<NetArm> {
    let mut arm_params = ArmParams::for_scene(scene);
    arm_params.feedback = row.operator.feedback();
    let arm = VirtualArm::new(world.clone(), arm_params, scene.start)?;
    let operator = row
        .operator
        .make(scene, seed)
        .ok_or_else(|| anyhow::anyhow!("a real-time run needs an operator"))?;
    NetArm::spawn(
        arm,
        operator,
        ServoConfig::default(),
        NetConfig::for_endpoints(&endpoints.device, &endpoints.publish),
    )
    .context("connecting the arm")
}

/// Waits for the daemon to hear the arm; past [`LINK_WAIT`] both are
/// stopped and the run is an error.
fn wait_for_link(daemon: DaemonHandle, link: NetArm) -> anyhow::Result<(DaemonHandle, NetArm)> {
    let waited = Instant::now();
    while daemon.status().link != Link::Up {
        if waited.elapsed() > LINK_WAIT {
            let _ = link.stop();
            let _ = daemon.join();
            bail!("the daemon saw no device state in {LINK_WAIT:?}");
        }
        std::thread::sleep(POLL);
    }
    Ok((daemon, link))
}

/// Lets the planner run until solved or `cap` seconds after `started`. A
/// run whose arm went quiet is an error, not an unsolved run.
fn plan(
    daemon: DaemonHandle,
    link: NetArm,
    started: Instant,
    cap: f64,
) -> anyhow::Result<(DaemonHandle, NetArm)> {
    let mut heard = Instant::now();
    loop {
        let status = daemon.status();
        if status.solved || started.elapsed().as_secs_f64() >= cap {
            return Ok((daemon, link));
        }
        if status.link == Link::Up {
            heard = Instant::now();
        } else if heard.elapsed() > LINK_WAIT {
            let _ = link.stop();
            let _ = daemon.join();
            bail!("the daemon lost the arm's device states for {LINK_WAIT:?}");
        }
        std::thread::sleep(POLL);
    }
}

/// The run's figures in the lockstep runs' terms.
fn run_result(summary: &Summary, report: &NetReport, cap: f64, cpu_s: f64) -> RunResult {
    let s = &summary.status;
    let solved = s.solved && summary.solution_time_s.is_some_and(|t| t <= cap);
    let stats = &report.servo.arm.stats;
    let counter = |c: &SourceCounts| SourceCounter {
        drawn: c.drawn,
        accepted: c.accepted,
        rejected: c.rejected,
    };
    RunResult {
        solved,
        time_s: if solved {
            summary.solution_time_s.unwrap_or(cap)
        } else {
            cap
        },
        cpu_s,
        iterations: s.iterations,
        nodes: s.nodes as usize,
        // The paper's tables count directed edges, the protocol undirected.
        edges: 2 * s.edges as usize,
        collision_checks: s.collision_checks,
        counters: SourceCounters {
            random: counter(&s.sources.random),
            operator: counter(&s.sources.operator),
            contact: counter(&s.sources.contact),
            projected: counter(&s.sources.projected),
            inserted: counter(&s.sources.inserted),
            operator_unchanged: s.sources.unchanged,
            ..SourceCounters::default()
        },
        contact_fraction: stats.contact_ticks as f64 / stats.ticks.max(1) as f64,
        route_done: report.servo.operator.finished(),
        path_sources: summary
            .raw_path_sources
            .as_ref()
            .map(|t| t.iter().map(|(k, v)| (k.to_string(), *v)).collect())
            .unwrap_or_default(),
        ..RunResult::default()
    }
}
