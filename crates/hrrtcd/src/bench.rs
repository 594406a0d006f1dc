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
use hrrtc_core::contact::{Alpha, InteractivePlanner};
use hrrtc_core::planner::{Planner, Problem};
use hrrtc_core::scene::Scene;
use hrrtc_core::stats::quantile;
use hrrtc_link::convert::pose_from_config;
use hrrtc_link::guard::curve::KeyPair;
use hrrtc_link::guard::{CurveClient, Security};
use hrrtc_link::{ControlClient, DevicePublisher, SocketOptions};
use hrrtc_proto::{decode_stream, Command, Feedback, Response, Status};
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
    #[arg(long, default_value = "1")]
    alpha: Alpha,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// CURVE on every socket (keys made for the run), to measure its cost.
    #[arg(long)]
    curve: bool,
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
    params.check()?;
    let scene = Scene::load(&args.scene)
        .with_context(|| format!("cannot load {}", args.scene.display()))?;
    let run_for = Duration::from_secs_f64(args.seconds);

    // 1. The planner alone, in process (again after the daemon's run, so
    // that a change in the machine's load shows as a difference).
    let alone_before = alone(&scene, &params, run_for)?;
    // 2. The daemon, with a device at `rate` over loopback.
    let m = through_daemon(&args, &scene, &params, run_for)?;
    let alone_after = alone(&scene, &params, run_for)?;
    let r = report(&args, &scene, m, (alone_before, alone_after));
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

/// What the run through the daemon measured.
struct Measured {
    rtts: Vec<f64>,
    sent: u64,
    before: Status,
    status: Status,
    feedback_dropped: u64,
}

/// Runs the daemon with a device at `args.rate` over loopback while the
/// planner is busy, and measures each state's round trip to its feedback.
fn through_daemon(
    args: &Args,
    scene: &Scene,
    params: &PlannerParams,
    run_for: Duration,
) -> anyhow::Result<Measured> {
    let (server, client) = (KeyPair::generate(), KeyPair::generate());
    let daemon = Daemon::start(DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: Some(args.scene.clone()),
        params: params.clone(),
        curve: args.curve.then(|| hrrtcd::config::DaemonCurve {
            keys: server.clone(),
            clients: [client.public].into_iter().collect(),
            device: None,
        }),
        ..DaemonConfig::default()
    })?;
    let e = daemon.endpoints().clone();
    let ctx = zmq::Context::new();
    let security = if args.curve {
        Security::Client(Arc::new(CurveClient {
            keys: client,
            server: server.public,
        }))
    } else {
        Security::Null
    };
    let options = SocketOptions {
        security: security.clone(),
        ..SocketOptions::client()
    };
    let mut device = DevicePublisher::connect_with(
        &ctx,
        &e.device,
        &SocketOptions {
            immediate: true,
            ..options.clone()
        },
    )?;
    let watch = hrrtc_link::socket::connect(&ctx, zmq::SUB, &e.publish, &options)?;
    watch.set_rcvtimeo(100)?;
    watch.set_subscribe(b"feedback")?;
    let mut control =
        ControlClient::connect_with(&ctx, &e.control, Duration::from_secs(5), security)?;

    let epoch = Instant::now();
    let listener = Listener::start(watch, epoch);
    let pose = pose_from_config(&scene.start);
    let mut send = || device.send_resting(epoch.elapsed().as_secs_f64(), pose);
    // Until an answer comes back, both PUB/SUB connections are up.
    let warm = Instant::now();
    while listener.answers.load(Ordering::Relaxed) == 0 {
        if warm.elapsed() > Duration::from_secs(10) {
            bail!("the daemon never saw a device state");
        }
        send()?;
        std::thread::sleep(Duration::from_millis(10));
    }
    let before = daemon.status();
    control.request(Command::Start)?;
    listener.measuring.store(true, Ordering::Release);
    let first_seq = send()?;
    let period = Duration::from_secs_f64(1.0 / args.rate);
    let t0 = Instant::now();
    let mut next = t0;
    let mut last_seq = first_seq;
    while t0.elapsed() < run_for {
        last_seq = send()?;
        next += period;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    // Let the last answers arrive, then stop listening.
    std::thread::sleep(Duration::from_millis(200));
    listener.measuring.store(false, Ordering::Release);
    let status = match control.request(Command::GetStatus)? {
        Response::GetStatus(s) => *s,
        _ => bail!("get_status answered with something else"),
    };
    let rtts = listener.stop();
    let summary = daemon.join()?;
    Ok(Measured {
        rtts,
        sent: last_seq - first_seq + 1,
        before,
        status,
        feedback_dropped: summary.feedback_dropped,
    })
}

/// A thread on the feedback stream: it counts the answers and, while
/// measuring, records each one's round trip.
struct Listener {
    rtts: Arc<Mutex<Vec<f64>>>,
    measuring: Arc<AtomicBool>,
    done: Arc<AtomicBool>,
    answers: Arc<AtomicU64>,
    thread: std::thread::JoinHandle<()>,
}

impl Listener {
    fn start(watch: hrrtc_link::socket::Guarded, epoch: Instant) -> Listener {
        let rtts = Arc::new(Mutex::new(Vec::<f64>::new()));
        let measuring = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicBool::new(false));
        let answers = Arc::new(AtomicU64::new(0));
        let (r, m, d, a) = (
            rtts.clone(),
            measuring.clone(),
            done.clone(),
            answers.clone(),
        );
        let thread = std::thread::spawn(move || {
            while !d.load(Ordering::Acquire) {
                let Ok(frames) = watch.recv_multipart(0) else {
                    continue;
                };
                let now = epoch.elapsed().as_secs_f64();
                if let Ok(f) = decode_stream::<Feedback, _>(&frames) {
                    a.fetch_add(1, Ordering::Relaxed);
                    if m.load(Ordering::Acquire) {
                        if let Ok(mut r) = r.lock() {
                            r.push(now - f.device_t);
                        }
                    }
                }
            }
        });
        Listener {
            rtts,
            measuring,
            done,
            answers,
            thread,
        }
    }

    /// Stops the thread; the round trips recorded.
    fn stop(self) -> Vec<f64> {
        self.done.store(true, Ordering::Release);
        let _ = self.thread.join();
        self.rtts.lock().map(|r| r.clone()).unwrap_or_default()
    }
}

/// The report of a run: the round trips' quantiles, the states lost, and
/// the planner's rate alone (`alone`: before and after) and in the daemon.
fn report(args: &Args, scene: &Scene, m: Measured, alone: (f64, f64)) -> Report {
    let (alone_before, alone_after) = alone;
    let alone = (alone_before + alone_after) / 2.0;
    let mut rtts = m.rtts;
    rtts.sort_by(f64::total_cmp);
    let pct = |p: f64| quantile(&rtts, p) * 1e6;
    let status = m.status;
    let with_network = status.iterations as f64 / status.elapsed_s.max(1e-9);
    let received_states = status.device_states - m.before.device_states;
    Report {
        scene: scene.name.clone(),
        rate_hz: args.rate,
        seconds: args.seconds,
        alpha: args.alpha.get(),
        states_sent: m.sent,
        states_received: received_states,
        states_lost: m.sent.saturating_sub(received_states),
        seq_gaps: status.dropped.seq_gaps - m.before.dropped.seq_gaps,
        feedback_received: rtts.len() as u64,
        rtt_p50_us: pct(0.5),
        rtt_p99_us: pct(0.99),
        rtt_max_us: pct(1.0),
        iterations_per_s_alone: alone,
        iterations_per_s_alone_before: alone_before,
        iterations_per_s_alone_after: alone_after,
        iterations_per_s_daemon: with_network,
        throughput_ratio: with_network / alone,
        feedback_dropped_in_daemon: m.feedback_dropped,
    }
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
        Problem::of(scene),
        &scene.world,
        params.planner(scene),
        params.interactive(),
    )?;
    let started = Instant::now();
    while started.elapsed() < run_for && !planner.base().solved() {
        planner.step();
    }
    Ok(planner.base().iterations as f64 / started.elapsed().as_secs_f64())
}
