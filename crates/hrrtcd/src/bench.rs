//! `hrrtcd bench`: the device state → feedback round trip over loopback at
//! a fixed device rate while the planner is busy (p50, p99, max), the device
//! states lost, and the planner's iterations per second with and without the
//! network around it. Planning uses α = 1 by default, so both runs make the
//! same iterations from the same seed and only the surroundings differ.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _};
use hrrtc_core::planner::{InteractivePlanner, Planner};
use hrrtc_core::scene::Scene;
use hrrtc_proto::{
    decode, decode_stream, encode, encode_stream, Command, DeviceState, Feedback, Reply, Request,
    Response,
};
use hrrtcd::convert::pose_from_config;
use hrrtcd::{Daemon, DaemonConfig, Endpoints, PlannerParams};

#[derive(clap::Args)]
pub struct Args {
    /// A scene the planner does not solve within the run, so it stays busy.
    #[arg(long, default_value = "scenes/narrow_tunnels.toml")]
    scene: PathBuf,
    /// Length of each measured run (s).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Device states per second.
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    #[arg(long, default_value_t = 1.0)]
    alpha: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.seconds > 0.0 && args.rate > 0.0) {
        bail!("--seconds and --rate must be > 0");
    }
    let params = PlannerParams {
        alpha: args.alpha,
        seed: args.seed,
        ..PlannerParams::default()
    };
    params.check().map_err(anyhow::Error::msg)?;
    let scene = Scene::load(&args.scene)
        .with_context(|| format!("cannot load {}", args.scene.display()))?;
    let run_for = Duration::from_secs_f64(args.seconds);

    // 1. The planner alone, in process (again after the daemon's run, so
    // that a change in the machine's load shows as a difference).
    let alone_before = alone(&scene, &params, run_for)?;
    // 2. The daemon, with a device at `rate` over loopback.
    let daemon = Daemon::start(DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: Some(args.scene.clone()),
        params: params.clone(),
        ..DaemonConfig::default()
    })?;
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let device = ctx.socket(zmq::PUB)?;
    device.set_linger(0)?;
    device.connect(&e.device)?;
    let watch = ctx.socket(zmq::SUB)?;
    watch.set_linger(0)?;
    watch.set_rcvtimeo(100)?;
    watch.set_subscribe(b"feedback")?;
    watch.connect(&e.publish)?;
    let control = ctx.socket(zmq::REQ)?;
    control.set_linger(0)?;
    control.set_rcvtimeo(5000)?;
    control.connect(&e.control)?;

    let epoch = Instant::now();
    let rtts = Arc::new(Mutex::new(Vec::<f64>::new()));
    let measuring = Arc::new(AtomicBool::new(false));
    let done = Arc::new(AtomicBool::new(false));
    let answers = Arc::new(AtomicU64::new(0));
    let received = {
        let (rtts, measuring, done) = (rtts.clone(), measuring.clone(), done.clone());
        let answers = answers.clone();
        std::thread::spawn(move || {
            while !done.load(Ordering::Acquire) {
                let Ok(frames) = watch.recv_multipart(0) else {
                    continue;
                };
                let now = epoch.elapsed().as_secs_f64();
                if let Ok(f) = decode_stream::<Feedback, _>(&frames) {
                    answers.fetch_add(1, Ordering::Relaxed);
                    if measuring.load(Ordering::Acquire) {
                        if let Ok(mut r) = rtts.lock() {
                            r.push(now - f.device_t);
                        }
                    }
                }
            }
        })
    };
    let pose = pose_from_config(&scene.start);
    let mut seq = 0u64;
    let send = |seq: &mut u64| -> anyhow::Result<()> {
        let state = DeviceState::resting(*seq, epoch.elapsed().as_secs_f64(), pose);
        let [topic, payload] = encode_stream(&state)?;
        device.send(topic, zmq::SNDMORE)?;
        device.send(payload, 0)?;
        *seq += 1;
        Ok(())
    };
    // Until an answer comes back, both PUB/SUB connections are up.
    let warm = Instant::now();
    while answers.load(Ordering::Relaxed) == 0 {
        if warm.elapsed() > Duration::from_secs(10) {
            bail!("the daemon never saw a device state");
        }
        send(&mut seq)?;
        std::thread::sleep(Duration::from_millis(10));
    }
    let before = daemon.status();
    request(&control, 1, Command::Start)?;
    measuring.store(true, Ordering::Release);
    let first_seq = seq;
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let t0 = Instant::now();
    let mut next = t0;
    while t0.elapsed() < run_for {
        send(&mut seq)?;
        next += period;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    let sent = seq - first_seq;
    // Let the last answers arrive, then stop listening.
    std::thread::sleep(Duration::from_millis(200));
    measuring.store(false, Ordering::Release);
    let status = match request(&control, 2, Command::GetStatus)? {
        Response::GetStatus(s) => s,
        _ => bail!("get_status answered with something else"),
    };
    done.store(true, Ordering::Release);
    let _ = received.join();
    let summary = daemon.join()?;
    let alone_after = alone(&scene, &params, run_for)?;
    let alone = (alone_before + alone_after) / 2.0;

    let mut rtts = rtts.lock().map(|r| r.clone()).unwrap_or_default();
    rtts.sort_by(f64::total_cmp);
    let pct = |p: f64| -> f64 {
        if rtts.is_empty() {
            return f64::NAN;
        }
        rtts[((rtts.len() - 1) as f64 * p).round() as usize] * 1e6
    };
    let with_network = status.iterations as f64 / status.elapsed_s.max(1e-9);
    let received_states = status.device_states - before.device_states;
    let r = Report {
        scene: scene.name.clone(),
        rate_hz: args.rate,
        seconds: args.seconds,
        alpha: args.alpha,
        states_sent: sent,
        states_received: received_states,
        states_lost: sent.saturating_sub(received_states),
        seq_gaps: status.dropped.seq_gaps - before.dropped.seq_gaps,
        feedback_received: rtts.len() as u64,
        rtt_p50_us: pct(0.5),
        rtt_p99_us: pct(0.99),
        rtt_max_us: pct(1.0),
        iterations_per_s_alone: alone,
        iterations_per_s_alone_before: alone_before,
        iterations_per_s_alone_after: alone_after,
        iterations_per_s_daemon: with_network,
        throughput_ratio: with_network / alone,
        feedback_dropped_in_daemon: summary.feedback_dropped,
    };
    println!(
        "{}: {} device states at {} Hz for {} s, planner busy (α = {})",
        r.scene, r.states_sent, r.rate_hz, r.seconds, r.alpha
    );
    println!(
        "  round trip state → feedback: p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs ({} answers)",
        r.rtt_p50_us, r.rtt_p99_us, r.rtt_max_us, r.feedback_received
    );
    println!(
        "  states lost: {} (seq gaps counted by the daemon: {}), feedback dropped in the daemon: {}",
        r.states_lost, r.seq_gaps, r.feedback_dropped_in_daemon
    );
    println!(
        "  planner: {:.0} iterations/s alone (before {:.0}, after {:.0}), {:.0} in the daemon ({:.1} %)",
        r.iterations_per_s_alone,
        r.iterations_per_s_alone_before,
        r.iterations_per_s_alone_after,
        r.iterations_per_s_daemon,
        100.0 * r.throughput_ratio
    );
    println!("{}", serde_json::to_string(&r)?);
    Ok(())
}

#[derive(serde::Serialize)]
struct Report {
    scene: String,
    rate_hz: f64,
    seconds: f64,
    alpha: f64,
    states_sent: u64,
    states_received: u64,
    states_lost: u64,
    seq_gaps: u64,
    feedback_received: u64,
    rtt_p50_us: f64,
    rtt_p99_us: f64,
    rtt_max_us: f64,
    iterations_per_s_alone: f64,
    iterations_per_s_alone_before: f64,
    iterations_per_s_alone_after: f64,
    iterations_per_s_daemon: f64,
    throughput_ratio: f64,
    feedback_dropped_in_daemon: u64,
}

/// Iterations per second of the planner on its own, from a fresh roadmap.
fn alone(scene: &Scene, params: &PlannerParams, run_for: Duration) -> anyhow::Result<f64> {
    let mut planner = InteractivePlanner::new(
        Arc::new(scene.clone()),
        params.planner(scene),
        params.interactive(),
    )?;
    let started = Instant::now();
    while started.elapsed() < run_for && !planner.base().solved() {
        planner.step();
    }
    Ok(planner.base().iterations as f64 / started.elapsed().as_secs_f64())
}

fn request(control: &zmq::Socket, id: u64, command: Command) -> anyhow::Result<Response> {
    control.send(encode(&Request { id, command })?, 0)?;
    let bytes = control.recv_bytes(0).context("no reply from the daemon")?;
    let reply: Reply = decode(&bytes)?;
    match reply.outcome {
        Ok(r) => Ok(r),
        Err(e) => bail!("{}: {}", e.code, e.message),
    }
}
