//! `hrrtc demo`: the paper's two-computer setup on one machine. The planner
//! daemon (`hrrtcd`, embedded) and the virtual haptic arm with a simulated
//! operator (the route-following oracle, or with `--operator person` the
//! simulated person of the project's results) talk over loopback TCP exactly as
//! they would between two computers: device states one way, feedback the
//! other, control requests on the third socket. The command shows the
//! planner's progress on one line, stops when start and goal are connected,
//! prints a summary and writes the path. With `--view`, the daemon's web
//! gateway serves the viewer too, and planning waits for a page.
//!
//! Exit codes: 0 solved, 2 not solved within the time limit, 1 on any error.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use hrrtc_arm::net::{self, NetArm, NetConfig, NetReport};
use hrrtc_arm::operator::{BackAndForth, Operator, PersonOperator, PersonParams, RouteParams};
use hrrtc_arm::servo::ServoConfig;
use hrrtc_arm::{ArmParams, ArmWorld, VirtualArm};
use hrrtc_core::contact::Alpha;
use hrrtc_core::scene::Scene;
use hrrtc_proto::{Command, Link, SourceCounts, Status};
use hrrtcd::{Daemon, DaemonConfig, DaemonHandle, Endpoints, PlannerParams, Summary};

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML): the paper's second environment by default.
    #[arg(long, default_value = "scenes/crossing_planes.toml")]
    scene: PathBuf,
    /// Seed of the planner's random stream and of the operator's tremor and
    /// errors.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// α: outside contact, the probability of a random sample (else the
    /// operator's configuration), in [0, 1].
    #[arg(long, default_value = "0.5")]
    alpha: Alpha,
    /// Give up after this many seconds of planning (exit code 2).
    #[arg(long, default_value_t = 120.0)]
    time_limit: f64,
    /// Write the path here: a JSON list of {position, orientation}.
    #[arg(long, default_value = "demo_path.json")]
    output: PathBuf,
    /// Device states per second from the arm to the daemon (up to 1000).
    #[arg(long, default_value_t = hrrtc_proto::DEVICE_RATE_HZ)]
    rate: f64,
    /// Watch it in a browser: serve the viewer here (the daemon's `--web`)
    /// and print its URL. Planning starts once a page has connected (or
    /// after --view-wait seconds), and the view stays up --hold seconds
    /// after the solution.
    #[arg(long, value_name = "ADDRESS", num_args = 0..=1, default_missing_value = "127.0.0.1:8080")]
    view: Option<std::net::SocketAddr>,
    /// Where three.js is installed (see `hrrtcd --web-three`).
    #[arg(long, value_name = "DIR", default_value = hrrtcd::web::DEFAULT_THREE)]
    web_three: PathBuf,
    /// With --view: the longest wait for a page before planning starts (s).
    #[arg(long, default_value_t = 60.0)]
    view_wait: f64,
    /// With --view: how long the view stays up after the end (s).
    #[arg(long, default_value_t = 30.0)]
    hold: f64,
    /// Who holds the handle: the oracle, who walks the scene's verified
    /// route back and forth with tremor and lag (the default: the demo
    /// solves every time), or the simulated person of docs/RESULTS.md, who
    /// sees the scene from one viewpoint and can jam in a passage.
    #[arg(long, value_enum, default_value = "oracle")]
    operator: DemoOperator,
}

/// The simulated operators the demo can hand the arm to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DemoOperator {
    Oracle,
    Person,
}

/// How often the progress line is redrawn, and how often a line is printed
/// when stderr is not a terminal.
const REDRAW: Duration = Duration::from_millis(100);
const LOG_EVERY: Duration = Duration::from_secs(5);
/// How long the arm has to reach the daemon before planning starts anyway.
const LINK_WAIT: Duration = Duration::from_secs(5);
const CONTROL_TIMEOUT: Duration = Duration::from_secs(2);

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    check(&args)?;
    let scene =
        Scene::load(&args.scene).with_context(|| format!("loading {}", args.scene.display()))?;
    eprintln!(
        "hrrtc demo: {} ({}), seed {}, α {}, operator {:?}",
        scene.name,
        args.scene.display(),
        args.seed,
        args.alpha,
        args.operator
    );
    // The arm's distance field first, so that its build does not take CPU
    // from the planner.
    let (arm, operator) = arm_and_operator(&scene, args.operator, args.seed)?;
    let daemon = start_daemon(&args)?;
    let endpoints = daemon.endpoints().clone();
    let client = format!("hrrtc demo {}", env!("CARGO_PKG_VERSION"));
    net::hello(&endpoints.control, &client, CONTROL_TIMEOUT).context("hello to the daemon")?;
    let link = NetArm::spawn(
        arm,
        operator,
        ServoConfig::default(),
        NetConfig {
            rate_hz: args.rate,
            ..NetConfig::for_endpoints(&endpoints.device, &endpoints.publish)
        },
    )
    .context("connecting the arm")?;
    wait_before_planning(&args, &daemon);
    net::request(&endpoints.control, Command::Start, CONTROL_TIMEOUT)
        .context("starting the planner")?;
    watch(&daemon, &link, args.time_limit);

    let path = daemon.path();
    if let (Some(path), true) = (&path, args.view.is_some()) {
        write_path(&args.output, path)?;
    }
    if args.view.is_some() && args.hold > 0.0 {
        eprintln!("the view stays up {} s (Ctrl-C ends it)", args.hold);
        std::thread::sleep(Duration::from_secs_f64(args.hold));
    }
    let report = link.stop();
    let summary = daemon.join().context("stopping the daemon")?;
    print_summary(&summary, &report, args.time_limit);
    match path {
        Some(path) if summary.status.solved => {
            write_path(&args.output, &path)?;
            print_path(&path, &summary, &args.output);
            Ok(ExitCode::SUCCESS)
        }
        _ => {
            println!("not solved within {} s", args.time_limit);
            Ok(ExitCode::from(2))
        }
    }
}

fn check(args: &Args) -> anyhow::Result<()> {
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        bail!("--time-limit must be a positive number of seconds");
    }
    if !(args.hold.is_finite()
        && args.hold >= 0.0
        && args.view_wait.is_finite()
        && args.view_wait >= 0.0)
    {
        bail!("--hold and --view-wait are seconds, 0 or more");
    }
    Ok(())
}

/// The virtual arm at the scene's start, and the operator who takes the part
/// along the scene's route (start to goal when it has none): the oracle
/// again and again, the person once.
fn arm_and_operator(
    scene: &Scene,
    who: DemoOperator,
    seed: u64,
) -> anyhow::Result<(VirtualArm, Box<dyn Operator>)> {
    let built = Instant::now();
    let world = Arc::new(ArmWorld::build(scene).context("building the arm's distance field")?);
    let params = ArmParams::for_scene(scene);
    let arm = VirtualArm::new(world, params, scene.start).context("the virtual arm")?;
    let route = if scene.route.is_empty() {
        vec![scene.start, scene.goal]
    } else {
        scene.route.clone()
    };
    let operator: Box<dyn Operator> = match who {
        DemoOperator::Oracle => Box::new(BackAndForth::new(
            route,
            scene.space.radius,
            RouteParams::default(),
            seed,
        )),
        DemoOperator::Person => Box::new(PersonOperator::new(route, PersonParams::default(), seed)),
    };
    eprintln!(
        "arm ready in {:.1} s (workspace scale {:.2})",
        built.elapsed().as_secs_f64(),
        arm.params().scale
    );
    Ok((arm, operator))
}

/// The embedded daemon on free ports (the demo never collides with a
/// daemon already running), its planner not started, with the viewer if
/// `--view` asks for it.
fn start_daemon(args: &Args) -> anyhow::Result<DaemonHandle> {
    let daemon = Daemon::start(DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: Some(args.scene.clone()),
        start: false,
        params: PlannerParams {
            alpha: args.alpha,
            seed: args.seed,
            ..PlannerParams::default()
        },
        web: args.view.map(|listen| hrrtcd::web::WebConfig {
            listen,
            three: args.web_three.clone(),
        }),
        ..DaemonConfig::default()
    })
    .context("starting the daemon")?;
    if let Some(address) = daemon.web_address() {
        if !address.ip().is_loopback() {
            bail!("--view {address}: the viewer has no authentication; give a loopback address");
        }
        eprintln!("view: http://{address}/");
    }
    let endpoints = daemon.endpoints();
    eprintln!(
        "daemon on {} (device), {} (publish), {} (control)",
        endpoints.device, endpoints.publish, endpoints.control
    );
    Ok(daemon)
}

/// Plan with the operator from the first sample: wait for the daemon to
/// see the arm and, with `--view`, for a page to open the view.
fn wait_before_planning(args: &Args, daemon: &DaemonHandle) {
    let waited = Instant::now();
    while daemon.status().link != Link::Up && waited.elapsed() < LINK_WAIT {
        std::thread::sleep(Duration::from_millis(10));
    }
    if daemon.status().link != Link::Up {
        eprintln!(
            "warning: the daemon has no device state after {LINK_WAIT:?}; planning without it"
        );
    }
    if args.view.is_some() {
        let waited = Instant::now();
        eprintln!("waiting for a page to open the view...");
        while daemon.status().web.clients == 0 && waited.elapsed().as_secs_f64() < args.view_wait {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Shows the progress line (redrawn on a terminal, else a line every few
/// seconds) until solved or `time_limit` seconds.
fn watch(daemon: &DaemonHandle, link: &NetArm, time_limit: f64) {
    let started = Instant::now();
    let live = std::io::stderr().is_terminal();
    let mut last_log = started;
    loop {
        std::thread::sleep(REDRAW);
        let status = daemon.status();
        let stats = link.stats();
        let line = progress(&status, stats.mode);
        if live {
            eprint!("\r\x1b[2K{line}");
            let _ = std::io::stderr().flush();
        } else if last_log.elapsed() >= LOG_EVERY {
            eprintln!("{line}");
            last_log = Instant::now();
        }
        if status.solved || started.elapsed().as_secs_f64() >= time_limit {
            break;
        }
    }
    if live {
        eprintln!();
    }
}

/// The solution's line: its waypoints by source, after and before
/// shortcutting.
fn print_path(path: &hrrtc_proto::Path, summary: &Summary, output: &Path) {
    let from = |t: &Option<std::collections::BTreeMap<&str, usize>>| {
        t.as_ref()
            .map(|t| {
                t.iter()
                    .map(|(k, v)| format!("{v} {k}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default()
    };
    println!(
        "path: {} waypoints ({}) written to {}; before shortcutting: {}",
        path.waypoints.len(),
        from(&summary.path_sources),
        output.display(),
        from(&summary.raw_path_sources)
    );
}

/// The live line: time, roadmap, per-source counts (accepted/drawn), the
/// planner's mode as the arm last heard it, and the device link.
fn progress(s: &Status, mode: Option<hrrtc_proto::Mode>) -> String {
    let c = |c: &SourceCounts| format!("{}/{}", c.accepted, c.drawn);
    format!(
        "{:6.1} s  nodes {}  edges {}  components {}  random {}  operator {}  contact {}  mode {}  link {}",
        s.elapsed_s,
        s.nodes,
        s.edges,
        s.components,
        c(&s.sources.random),
        c(&s.sources.operator),
        c(&s.sources.contact),
        mode.map_or("-".to_string(), |m| format!("{m:?}").to_lowercase()),
        format!("{:?}", s.link).to_lowercase(),
    )
}

fn print_summary(summary: &Summary, report: &NetReport, time_limit: f64) {
    let s = &summary.status;
    match summary.solution_time_s {
        Some(t) => println!(
            "solved in {t:.2} s: path of {} waypoints, length {:.3}",
            summary.path_waypoints.unwrap_or(0),
            summary.path_length.unwrap_or(0.0)
        ),
        None => println!("not solved in {time_limit} s"),
    }
    println!(
        "roadmap: {} nodes, {} edges, {} components; {} iterations, {} collision checks",
        s.nodes, s.edges, s.components, s.iterations, s.collision_checks
    );
    for (name, c) in [
        ("random", &s.sources.random),
        ("operator", &s.sources.operator),
        ("contact", &s.sources.contact),
    ] {
        println!(
            "  {name:<8} drawn {:>7}  accepted {:>6}  rejected {:>7}",
            c.drawn, c.accepted, c.rejected
        );
    }
    let (p, m) = (&s.sources.projected, &s.projection);
    println!(
        "  of the operator's, projected out of contact: {} ({} added), moved {:.2} mm and {:.2}° on average, at most {:.2} mm and {:.2}°",
        p.drawn, p.accepted, m.mean_mm, m.mean_deg, m.max_mm, m.max_deg
    );
    let i = &s.sources.inserted;
    println!(
        "  of the contact iterations, insertion probes: {} ({} pushed in)",
        i.drawn, i.accepted
    );
    let a = &s.adaptive;
    println!(
        "  at the end: contact spread {:.2} × the paper's, α drawn with {:.2}{}",
        a.spread_scale,
        a.alpha,
        if a.operator_stuck {
            " (the operator is stuck)"
        } else {
            ""
        }
    );
    let servo = &report.servo;
    println!(
        "arm: {} servo ticks in {:.1} s ({} overruns)",
        servo.ticks,
        servo.wall_time.as_secs_f64(),
        servo.overruns,
    );
    let n = &report.stats;
    println!(
        "device link: {} states sent at {:.0} Hz ({} dropped by the arm), {} received by the daemon \
         ({} missing); {} feedback messages, round trip p50 {:.2} ms, p99 {:.2} ms",
        n.sent,
        n.rate_hz,
        n.dropped_queue + n.dropped_send + n.invalid,
        s.device_states,
        s.dropped.seq_gaps,
        n.feedback,
        report.round_trip.p50 / 1e3,
        report.round_trip.p99 / 1e3,
    );
}

/// The path as `hrrtcd --path-out` writes it (the protocol's path message
/// as JSON: waypoints, length, time, the source of each waypoint),
/// atomically.
fn write_path(file: &Path, path: &hrrtc_proto::Path) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(path)? + "\n";
    hrrtc_core::files::write_atomic(file, text.as_bytes())
        .with_context(|| format!("writing {}", file.display()))
}
