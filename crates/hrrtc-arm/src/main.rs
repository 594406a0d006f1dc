//! `hrrtc-arm`: the virtual haptic arm as a program. Offline mode runs the
//! arm and a simulated operator without a planner and records the
//! trajectory; `--connect HOST` runs it in real time as the device of the
//! planner daemon `hrrtcd` on HOST; `--bench` prints the measurements of
//! docs/BENCHMARKS.md.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::{Parser, ValueEnum};
use hrrtc_arm::bench::{bench_loop, bench_scene};
use hrrtc_arm::net::{self, NetArm, NetConfig};
use hrrtc_arm::operator::{
    Operator, PersonOperator, PersonParams, ReplayOperator, RouteOperator, RouteParams,
    StillOperator,
};
use hrrtc_arm::record::Trajectory;
use hrrtc_arm::servo::{ChannelSink, ServoConfig, ServoLoop};
use hrrtc_arm::{ArmParams, ArmWorld, DeviceState, VirtualArm};
use hrrtc_core::scene::Scene;
use hrrtc_link::LinkError;
use tracing::info;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum OperatorKind {
    /// The oracle: follows the scene's verified route with tremor and lag.
    #[value(alias = "oracle")]
    Route,
    /// The simulated person of docs/RESULTS.md (`PersonParams` as
    /// published there), taking the part along the route once.
    Person,
    /// Holds the handle still.
    Still,
    /// Plays back a recorded trajectory (--replay FILE).
    Replay,
}

/// A simulated Haption Virtuose 6D with a simulated operator.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Scene file (TOML).
    #[arg(long, default_value = "scenes/wall_hole.toml")]
    scene: PathBuf,
    #[arg(long, value_enum, default_value = "route")]
    operator: OperatorKind,
    /// Seed of the operator's tremor, drift and errors.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run time (s): real time, or virtual time with --lockstep.
    #[arg(long, default_value_t = 20.0)]
    duration: f64,
    /// Write the trajectory here (.csv or .msgpack).
    #[arg(long)]
    record: Option<PathBuf>,
    /// The trajectory to play back with --operator replay.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Render no force: a non-actuated 6D mouse.
    #[arg(long)]
    no_feedback: bool,
    /// Servo rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Route speed (scene m/s).
    #[arg(long, default_value_t = 0.15)]
    speed: f32,
    /// Run on the virtual clock as fast as possible instead of in real time.
    #[arg(long)]
    lockstep: bool,
    /// Stop once the route operator reaches the end of the route.
    #[arg(long)]
    stop_at_end: bool,
    /// Run as the device of the daemon on this host (default 127.0.0.1):
    /// publish device states, add its guidance to what the hand feels.
    #[arg(long, value_name = "HOST", num_args = 0..=1, default_missing_value = "127.0.0.1")]
    connect: Option<String>,
    /// The daemon's device port (its SUB socket) [default: 5560].
    #[arg(long, requires = "connect")]
    device_port: Option<u16>,
    /// The daemon's publish port (feedback; its PUB socket) [default: 5561].
    #[arg(long, requires = "connect")]
    feedback_port: Option<u16>,
    /// The daemon's control port, for the version handshake [default: 5562].
    #[arg(long, requires = "connect")]
    control_port: Option<u16>,
    /// The arm's CURVE key pair (`hrrtc keygen`), to authenticate to a
    /// daemon that has CURVE on; needs --server-key.
    #[arg(long, requires = "server_key", value_name = "FILE")]
    curve_secret: Option<PathBuf>,
    /// The daemon's CURVE public key: 40 Z85 characters or its .pub file.
    #[arg(long, requires = "curve_secret", value_name = "KEY")]
    server_key: Option<String>,
    /// Device states per second sent to the daemon (up to the servo rate).
    #[arg(long, default_value_t = hrrtc_proto::DEVICE_RATE_HZ, requires = "connect")]
    device_rate: f64,
    /// Print the benchmark numbers for these scenes (comma-separated files;
    /// none: every scenes/*.toml) and exit.
    #[arg(long, value_delimiter = ',', num_args = 0.., value_name = "SCENES")]
    bench: Option<Vec<PathBuf>>,
    /// Lockstep ticks per benchmark scenario.
    #[arg(long, default_value_t = 20_000)]
    bench_ticks: usize,
    /// Real-time loop seconds in the benchmark.
    #[arg(long, default_value_t = 10.0)]
    bench_seconds: f64,
}

fn main() -> std::process::ExitCode {
    hrrtc_link::logging::init("info");
    let args = match hrrtc_link::logging::parse_args::<Args>() {
        Ok(args) => args,
        Err(code) => return code,
    };
    let result = if let Some(scenes) = &args.bench {
        bench(&args, scenes)
    } else if let Some(host) = &args.connect {
        connected(&args, host)
    } else {
        offline(&args)
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // One line, as hrrtcd and hrrtc print theirs: a usage slip is
            // not a crash, and gets no backtrace.
            eprintln!("error: {}", hrrtc_link::logging::one_line(e.as_ref()));
            std::process::ExitCode::from(1)
        }
    }
}

/// The servo rate and the run's length, within what a run can mean: a
/// haptic servo runs at 1 kHz, and 10⁹ Hz would never end.
fn check_rate_and_duration(args: &Args) -> Result<()> {
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= 10_000.0) {
        bail!("--rate must be a servo rate in Hz, above 0 and at most 10000");
    }
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= 86_400.0) {
        bail!("--duration must be a number of seconds above 0 and at most 86400 (a day)");
    }
    Ok(())
}

/// The scene's route operator (or the others) and where the arm starts.
type Setup = (Box<dyn Operator>, hrrtc_core::Config, hrrtc_core::Config);

/// The arm as the daemon's device, in real time, for `--duration` seconds
/// (or until the route's end with `--stop-at-end`).
fn connected(args: &Args, host: &str) -> Result<()> {
    if args.lockstep || args.record.is_some() {
        bail!("--connect runs in real time and records nothing: drop --lockstep and --record");
    }
    check_rate_and_duration(args)?;
    let (d, f, c) = net::default_ports();
    let mut config = NetConfig::for_ports(
        host,
        args.device_port.unwrap_or(d),
        args.feedback_port.unwrap_or(f),
    );
    config.rate_hz = args.device_rate;
    if let (Some(secret), Some(server)) = (&args.curve_secret, &args.server_key) {
        config.security =
            hrrtc_link::guard::Security::Client(Arc::new(hrrtc_link::guard::CurveClient {
                keys: hrrtc_link::keys::load_pair(secret)?,
                server: hrrtc_link::keys::public_key(server)?,
            }));
        info!("CURVE on: the arm authenticates to the daemon");
    }
    let control = net::tcp_endpoint(host, args.control_port.unwrap_or(c));
    let client = format!("hrrtc-arm {}", env!("CARGO_PKG_VERSION"));
    let (scene, params) = arm_setup(args)?;
    match net::hello_with(
        &control,
        &client,
        Duration::from_secs(2),
        config.security.clone(),
    ) {
        Ok(info) => {
            info!(
                "{} at {control}, protocol {}, scene {}",
                info.server,
                info.protocol,
                info.scene.as_deref().unwrap_or("(none)")
            );
            // The arm renders contact with its own scene: another one on the
            // daemon's side means feedback and contact from different worlds.
            if let Some(theirs) = info.scene.as_deref().filter(|s| *s != scene.name) {
                tracing::warn!(
                    "the daemon plans in scene '{theirs}' but this arm renders '{}'",
                    scene.name
                );
            }
        }
        // The daemon may start later: the sockets connect when it does.
        Err(e @ LinkError::NoReply { .. }) => tracing::warn!("{e}; publishing anyway"),
        Err(e) => return Err(e.into()),
    }

    let (operator, start, handle) = operator(args, &scene)?;
    let world = Arc::new(ArmWorld::build(&scene)?);
    let arm = VirtualArm::with_handle(world, params.clone(), start, handle)?;
    let servo = ServoConfig {
        ticks: Some((args.duration / params.period).round() as u64),
        stop_when_finished: args.stop_at_end,
        ..ServoConfig::default()
    };
    let link = NetArm::spawn(arm, operator, servo, config)?;
    let mut next_log = Instant::now() + Duration::from_secs(5);
    while !link.is_finished() {
        std::thread::sleep(Duration::from_millis(50));
        if Instant::now() >= next_log {
            let s = link.stats();
            info!(
                "sent {} states ({} dropped), {} feedback, mode {:?}, fresh {}",
                s.sent,
                s.dropped_queue + s.dropped_send + s.invalid,
                s.feedback,
                s.mode,
                s.feedback_fresh
            );
            next_log += Duration::from_secs(5);
        }
    }
    let r = link.join();
    let s = &r.stats;
    println!(
        "servo loop: {} ticks at {} Hz in {:.2} s, {} overruns; lateness {}",
        r.servo.ticks,
        args.rate,
        r.servo.wall_time.as_secs_f64(),
        r.servo.overruns,
        r.servo.lateness
    );
    println!(
        "device states at {:.0} Hz: {} sent, {} dropped in the queue, {} refused by the socket, {} invalid",
        s.rate_hz, s.sent, s.dropped_queue, s.dropped_send, s.invalid
    );
    println!(
        "feedback: {} received, {} refused, {} for another device's states (not applied), last mode {:?}; round trip {}",
        s.feedback, s.feedback_refused, s.feedback_foreign, s.mode, r.round_trip
    );
    summarize(&r.servo.arm, &[], r.servo.operator.finished(), &params);
    Ok(())
}

fn offline(args: &Args) -> Result<()> {
    check_rate_and_duration(args)?;
    let (scene, params) = arm_setup(args)?;

    let (operator, start, handle) = operator(args, &scene)?;
    let t = Instant::now();
    let world = Arc::new(ArmWorld::build(&scene)?);
    info!(
        "distance field of {}: {:.2} s, {:.1} MB, {} dense bricks; {} shell points",
        scene.name,
        t.elapsed().as_secs_f64(),
        world.field.memory_bytes() as f64 / 1e6,
        world.field.dense_bricks(),
        world.shell.len()
    );
    let arm = VirtualArm::with_handle(world, params.clone(), start, handle)?;
    let ticks = (args.duration / params.period).round() as u64;

    let (states, arm, operator) = if args.lockstep {
        let (mut arm, mut operator) = (arm, operator);
        let mut states = vec![*arm.state()];
        let t = Instant::now();
        for _ in 0..ticks {
            states.push(arm.step(operator.as_mut()));
            if args.stop_at_end && operator.finished() {
                break;
            }
        }
        info!(
            "lockstep: {} ticks in {:.2} s",
            states.len() - 1,
            t.elapsed().as_secs_f64()
        );
        (states, arm, operator)
    } else {
        let config = ServoConfig {
            ticks: Some(ticks),
            stop_when_finished: args.stop_at_end,
            ..ServoConfig::default()
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let servo = ServoLoop::spawn(arm, operator, Box::new(ChannelSink(tx)), config)?;
        let sink = servo.join();
        println!(
            "servo loop: {} ticks at {} Hz in {:.2} s, {} overruns\n  lateness  {}\n  tick cost {}",
            sink.ticks,
            args.rate,
            sink.wall_time.as_secs_f64(),
            sink.overruns,
            sink.lateness,
            sink.tick_cost
        );
        (rx.try_iter().collect(), sink.arm, sink.operator)
    };
    summarize(&arm, &states, operator.finished(), &params);
    if let Some(path) = &args.record {
        let mut traj = Trajectory::new(&scene.name, params.period);
        for s in &states {
            traj.push(s);
        }
        traj.save(path)?;
        println!(
            "recorded {} samples to {}",
            traj.samples.len(),
            path.display()
        );
    }
    Ok(())
}

fn operator(args: &Args, scene: &Scene) -> Result<Setup> {
    let setup: Setup = match args.operator {
        OperatorKind::Route => {
            let route = if scene.route.is_empty() {
                vec![scene.start, scene.goal]
            } else {
                scene.route.clone()
            };
            let p = RouteParams {
                speed: args.speed,
                ..RouteParams::default()
            };
            (
                Box::new(RouteOperator::new(route, scene.space.radius, p, args.seed)),
                scene.start,
                scene.start,
            )
        }
        OperatorKind::Person => {
            let route = if scene.route.is_empty() {
                vec![scene.start, scene.goal]
            } else {
                scene.route.clone()
            };
            let person = PersonOperator::new(route, PersonParams::default(), args.seed);
            (Box::new(person), scene.start, scene.start)
        }
        OperatorKind::Still => (Box::new(StillOperator::default()), scene.start, scene.start),
        OperatorKind::Replay => {
            let path = args
                .replay
                .as_ref()
                .context("--operator replay needs --replay FILE")?;
            let t = Trajectory::load(path)?;
            let first = &t.samples[0];
            let proxy = first
                .proxy_pose()
                .map_err(|m| anyhow::anyhow!("{}: sample 0: proxy: {m}", path.display()))?;
            let op = ReplayOperator::new(&t)?;
            let handle = op.first();
            (Box::new(op), proxy, handle)
        }
    };
    Ok(setup)
}

fn summarize(arm: &VirtualArm, states: &[DeviceState], finished: bool, params: &ArmParams) {
    let st = &arm.stats;
    let last = arm.state();
    println!(
        "{} ticks; contact {:.2} s ({:.0}% of the time); mean contact force {:.2} N; max penetration {:.2} mm; \
         {} deep-penetration projections; operator finished: {}",
        st.ticks,
        st.contact_time(params.period),
        100.0 * st.contact_ticks as f64 / st.ticks.max(1) as f64,
        st.mean_contact_force(),
        st.max_penetration.max(0.0) * 1e3,
        st.projections,
        finished
    );
    let p = last.proxy.translation.vector;
    println!(
        "final proxy position [{:.4}, {:.4}, {:.4}] at t = {:.3} s ({} states kept)",
        p.x,
        p.y,
        p.z,
        last.time,
        states.len()
    );
}

fn bench(args: &Args, scenes: &[PathBuf]) -> Result<()> {
    let scenes: Vec<PathBuf> = if scenes.is_empty() {
        // Every shipped scene.
        let mut all: Vec<PathBuf> = std::fs::read_dir("scenes")
            .context("--bench without scene files reads scenes/*.toml from the working directory")?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        all.sort();
        all
    } else {
        scenes.to_vec()
    };
    let mut last = None;
    for path in &scenes {
        let scene = Scene::load(path)?;
        let (b, world) = bench_scene(&scene, args.seed, args.bench_ticks)?;
        println!(
            "{}: field build {:.3} s, {:.1} MB ({} dense bricks of 8³ cells at 2.5 mm), shell {} points",
            b.scene,
            b.build.as_secs_f64(),
            b.memory_bytes as f64 / 1e6,
            b.dense_bricks,
            b.shell_points
        );
        println!(
            "  route tick ({:.0}% in contact): {}",
            100.0 * b.route_contact,
            b.route
        );
        match &b.press {
            Some(p) => {
                println!("  press tick ({:.0} contact points): {p}", b.press_points);
                if let Some(q) = &b.press_sunk {
                    println!("  press tick reporting the sunk proxy: {q}");
                }
            }
            None => println!("  press tick: no obstacles"),
        }
        last = Some((scene, world));
    }
    if let Some((scene, world)) = last {
        let r = bench_loop(world, &scene, args.bench_seconds, args.seed)?;
        println!(
            "real-time loop on {} ({} ticks, {:.2} s): lateness {}; tick cost {}; {} overruns",
            scene.name,
            r.ticks,
            r.wall_time.as_secs_f64(),
            r.lateness,
            r.tick_cost,
            r.overruns
        );
    }
    Ok(())
}

/// The scene and the arm's parameters from the flags, checked.
fn arm_setup(args: &Args) -> Result<(Scene, ArmParams)> {
    let scene = Scene::load(&args.scene)?;
    let mut params = ArmParams::for_scene(&scene);
    params.period = 1.0 / args.rate;
    params.feedback = !args.no_feedback;
    params.check()?;
    Ok((scene, params))
}
