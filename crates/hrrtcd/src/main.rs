//! `hrrtcd`: the H-RRT-C planner daemon's command line. With no subcommand
//! it runs the daemon until `shutdown`, SIGINT or SIGTERM, then writes the
//! path and the run summary and exits 0; `hrrtcd bench` measures the
//! device → feedback round trip and the planner's throughput, `hrrtcd
//! bench-web` what stalled browser tabs cost it.

mod bench;
mod bench_web;

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand};
use hrrtc_proto::Shooter;
use hrrtcd::{Daemon, DaemonConfig, FileConfig};

#[derive(Parser)]
#[command(
    name = "hrrtcd",
    version,
    about = "The H-RRT-C planner daemon: interactive motion planning over ZeroMQ",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Measure device state → feedback latency over loopback and the
    /// planner's throughput with and without the network.
    Bench(bench::Args),
    /// Measure what WebSocket clients that never read cost the planner.
    BenchWeb(bench_web::Args),
}

#[derive(Args)]
struct RunArgs {
    /// A TOML file with any of the settings below; flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// The scene to load at start (clients can also send load_scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Start planning at once (needs a scene).
    #[arg(long)]
    start: bool,
    /// SUB endpoint for device states [default: tcp://127.0.0.1:5560].
    #[arg(long)]
    device: Option<String>,
    /// PUB endpoint for feedback, status, roadmap and path [default: tcp://127.0.0.1:5561].
    #[arg(long)]
    publish: Option<String>,
    /// Control endpoint (REQ clients) [default: tcp://127.0.0.1:5562].
    #[arg(long)]
    control: Option<String>,
    /// α, the probability of a random sample outside contact, in [0, 1].
    #[arg(long)]
    alpha: Option<f64>,
    /// The contact shooter.
    #[arg(long, value_parser = parse_shooter)]
    shooter: Option<Shooter>,
    /// The planner's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Where to write the solution path (JSON) on exit.
    #[arg(long, default_value = "hrrtcd-path.json")]
    path_out: PathBuf,
    /// Where to write the run summary (JSON) on exit.
    #[arg(long, default_value = "hrrtcd-summary.json")]
    summary_out: PathBuf,
    /// The most roadmap nodes (about 340 bytes each); planning pauses there
    /// [default: 3000000].
    #[arg(long)]
    max_nodes: Option<usize>,
    /// Where the roadmap is checkpointed (atomically), for --resume.
    #[arg(long, default_value = "hrrtcd-checkpoint.bin")]
    checkpoint: PathBuf,
    /// Seconds between checkpoints (0.1 to 3600) [default: 5].
    #[arg(long)]
    checkpoint_every: Option<f64>,
    /// Write no checkpoint.
    #[arg(long, conflicts_with = "resume")]
    no_checkpoint: bool,
    /// Continue from the checkpoint if there is one (its scene, parameters,
    /// roadmap, counters and path); start as usual if there is none.
    #[arg(long)]
    resume: bool,
    /// The daemon's CURVE key pair (`hrrtc keygen`): every TCP socket then
    /// authenticates and encrypts; needs --curve-clients.
    #[arg(long, requires = "curve_clients", value_name = "FILE")]
    curve_secret: Option<PathBuf>,
    /// The client public keys let in (one per line; `cat *.pub` makes one).
    #[arg(long, requires = "curve_secret", value_name = "FILE")]
    curve_clients: Option<PathBuf>,
    /// The only client key that may connect as the device (Z85 or a .pub
    /// file) [default: any key of --curve-clients, the first to connect].
    #[arg(long, requires = "curve_secret", value_name = "KEY")]
    device_key: Option<String>,
    /// Devices connected at once; the first owns the link and later ones
    /// are refused until it leaves [default: 1].
    #[arg(long)]
    max_devices: Option<usize>,
    /// Accept binding an endpoint other hosts can reach without CURVE keys:
    /// anyone who reaches the control socket can then reset the roadmap,
    /// load a scene or stop the daemon.
    #[arg(long)]
    insecure: bool,
    /// The directory `load_scene` reads scenes from [default: the directory
    /// of --scene, else ./scenes].
    #[arg(long)]
    scene_dir: Option<PathBuf>,
    /// Largest frame (bytes) read from a peer; a larger one closes its
    /// connection. Frames above 64 KiB and below this are counted as oversized.
    #[arg(long)]
    max_frame: Option<usize>,
    /// Serve the browser front end and its WebSocket here, e.g.
    /// 127.0.0.1:8080 (off by default). An address other hosts can reach
    /// needs --insecure: the page has no authentication.
    #[arg(long, value_name = "ADDRESS")]
    web: Option<std::net::SocketAddr>,
    /// Where three.js is installed, laid out as the npm package `three`
    /// (Debian's libjs-three, or node_modules/three).
    #[arg(long, value_name = "DIR", default_value = hrrtcd::web::DEFAULT_THREE, requires = "web")]
    web_three: PathBuf,
}

/// Whether a ZeroMQ endpoint accepts connections from other hosts: any TCP
/// address but loopback (`*`, `0.0.0.0`, an interface or a host name count
/// as reachable); `ipc://` and `inproc://` do not.
fn reachable_from_other_hosts(endpoint: &str) -> bool {
    let Some(rest) = endpoint.strip_prefix("tcp://") else {
        return false;
    };
    let host = rest.rsplit_once(':').map_or(rest, |(h, _)| h);
    let host = host.trim_start_matches('[').trim_end_matches(']');
    !(host == "localhost" || host == "::1" || host.starts_with("127."))
}

/// A `--shooter` value that names no shooter.
#[derive(Debug, thiserror::Error)]
#[error("{0:?}: expected hrrtc, irrtc or none")]
struct UnknownShooter(String);

fn parse_shooter(s: &str) -> Result<Shooter, UnknownShooter> {
    Shooter::from_name(s).ok_or_else(|| UnknownShooter(s.to_string()))
}

fn main() -> ExitCode {
    hrrtc_link::logging::init("info");
    let cli = match hrrtc_link::logging::parse_args::<Cli>() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Some(Command::Bench(args)) => bench::run(args),
        Some(Command::BenchWeb(args)) => bench_web::run(args),
        None => run(cli.run),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", hrrtc_link::logging::one_line(e.as_ref()));
            ExitCode::from(1)
        }
    }
}

/// The configuration the flags and the `--config` file give, with the
/// binary's own range checks; the daemon checks the rest when it starts.
fn config(args: RunArgs) -> anyhow::Result<DaemonConfig> {
    let mut config = DaemonConfig::default();
    if let Some(file) = &args.config {
        config = from_file(file, config)?;
    }
    config.params = config.params.with(&hrrtc_proto::Params {
        alpha: args.alpha,
        shooter: args.shooter,
        seed: args.seed,
        ..Default::default()
    })?;
    config.scene = args.scene.or(config.scene);
    config.scene_dir = args.scene_dir.or(config.scene_dir);
    config.max_nodes = args.max_nodes.unwrap_or(config.max_nodes);
    if !(2..=100_000_000).contains(&config.max_nodes) {
        anyhow::bail!(
            "--max-nodes (max_nodes) must be from 2 to 100000000, got {}",
            config.max_nodes
        );
    }
    config.max_devices = args.max_devices.unwrap_or(config.max_devices);
    if !(1..=hrrtc_link::socket::MAX_CONNECTIONS).contains(&config.max_devices) {
        anyhow::bail!(
            "--max-devices (max_devices) must be from 1 to {}, got {}",
            hrrtc_link::socket::MAX_CONNECTIONS,
            config.max_devices
        );
    }
    if let Some(s) = args.checkpoint_every {
        config.checkpoint_every = hrrtcd::config::checkpoint_every(s)?;
    }
    config.checkpoint = if args.no_checkpoint {
        None
    } else {
        config.checkpoint.or(Some(args.checkpoint))
    };
    config.resume = args.resume;
    config.start |= args.start;
    let e = &mut config.endpoints;
    for (flag, slot) in [
        (args.device, &mut e.device),
        (args.publish, &mut e.publish),
        (args.control, &mut e.control),
    ] {
        if let Some(v) = flag {
            *slot = v;
        }
    }
    config.max_transport_frame = args.max_frame.unwrap_or(config.max_transport_frame);
    // Below the largest message the daemon would silently drop every one.
    if !(hrrtc_proto::MAX_FRAME_BYTES..=1 << 30).contains(&config.max_transport_frame) {
        anyhow::bail!(
            "--max-frame (max_transport_frame) must be from {} (the largest message) to {} bytes, got {}",
            hrrtc_proto::MAX_FRAME_BYTES,
            1 << 30,
            config.max_transport_frame
        );
    }
    config.path_out = config.path_out.or(Some(args.path_out));
    config.summary_out = config.summary_out.or(Some(args.summary_out));
    if let (Some(secret), Some(clients)) = (&args.curve_secret, &args.curve_clients) {
        config.curve = Some(hrrtcd::config::DaemonCurve::load(
            secret,
            clients,
            args.device_key.as_deref(),
        )?);
    }
    if let Some(listen) = args.web {
        if !listen.ip().is_loopback() && !args.insecure {
            anyhow::bail!(
                "--web {listen} can be reached from other hosts, and the page has no \
                 authentication: bind 127.0.0.1, or pass --insecure on a network you trust"
            );
        }
        config.web = Some(hrrtcd::web::WebConfig {
            listen,
            three: args.web_three.clone(),
        });
    }
    exposure(&config, args.insecure)?;
    Ok(config)
}

/// `config` with the TOML file at `file` applied over it.
fn from_file(file: &std::path::Path, config: DaemonConfig) -> anyhow::Result<DaemonConfig> {
    let bytes = hrrtc_core::files::read_regular(file, hrrtc_core::files::MAX_SCENE_BYTES)
        .with_context(|| format!("cannot read {}", file.display()))?;
    let text = String::from_utf8(bytes)
        .with_context(|| format!("{} is not UTF-8 text", file.display()))?;
    let parsed: FileConfig =
        toml::from_str(&text).with_context(|| format!("in {}", file.display()))?;
    parsed
        .apply(config)
        .with_context(|| format!("in {}", file.display()))
}

/// Refuses endpoints other hosts can reach without CURVE, unless
/// `--insecure`; says which security is on.
fn exposure(config: &DaemonConfig, insecure: bool) -> anyhow::Result<()> {
    let e = &config.endpoints;
    let exposed: Vec<&str> = [&e.device, &e.publish, &e.control]
        .into_iter()
        .filter(|ep| reachable_from_other_hosts(ep))
        .map(String::as_str)
        .collect();
    if let Some(c) = &config.curve {
        tracing::info!(
            clients = c.clients.len(),
            device_key = c.device.is_some(),
            "CURVE on: peers authenticate with an allowed key, traffic is encrypted"
        );
    } else if !exposed.is_empty() {
        if !insecure {
            anyhow::bail!(
                "{} can be reached from other hosts without authentication; give the daemon \
                 CURVE keys (--curve-secret, --curve-clients; `hrrtc keygen`), bind 127.0.0.1, \
                 or pass --insecure on a network you trust",
                exposed.join(", ")
            );
        }
        tracing::warn!(endpoints = %exposed.join(", "), "--insecure: unauthenticated endpoints reachable from other hosts");
    }
    Ok(())
}

fn run(args: RunArgs) -> anyhow::Result<()> {
    let config = config(args)?;
    let daemon = Daemon::start(config)?;
    let stopper = daemon.stopper();
    let mut signals = signal_hook::iterator::Signals::new([
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGTERM,
    ])
    .context("cannot install the signal handlers")?;
    let signal_handle = signals.handle();
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            tracing::info!(signal = sig, "stopping on signal");
            stopper.stop();
        }
    });
    // One line on stdout for whoever started the daemon (scripts, tests):
    // the endpoints actually bound, `*` ports resolved.
    let e = daemon.endpoints();
    println!(
        "hrrtcd ready device={} publish={} control={}",
        e.device, e.publish, e.control
    );
    let _ = std::io::stdout().flush();
    while !daemon.wait_stop(Duration::from_secs(1)) {}
    let summary = daemon.join()?;
    signal_handle.close();
    let s = &summary.status;
    tracing::info!(
        solved = s.solved,
        iterations = s.iterations,
        nodes = s.nodes,
        edges = s.edges,
        device_states = s.device_states,
        "stopped"
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::reachable_from_other_hosts as reachable;

    #[test]
    fn only_loopback_and_local_transports_are_private() {
        for ep in [
            "tcp://127.0.0.1:5560",
            "tcp://127.0.0.1:*",
            "tcp://localhost:1",
            "tcp://[::1]:5",
            "ipc:///tmp/x",
            "inproc://x",
        ] {
            assert!(!reachable(ep), "{ep}");
        }
        for ep in [
            "tcp://0.0.0.0:5560",
            "tcp://*:5560",
            "tcp://eth0:5560",
            "tcp://192.168.1.2:1",
            "tcp://[::]:5",
            "tcp://host.example:1",
        ] {
            assert!(reachable(ep), "{ep}");
        }
    }
}
