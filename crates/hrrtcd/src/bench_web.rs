//! `hrrtcd bench-web`: what a browser tab that stopped reading costs the
//! planner. Runs alternate, from the same seed at α = 1 (the same
//! iterations each time): the daemon with its web gateway and no client,
//! then with `--clients` WebSocket clients that finished the handshake and
//! never read. Reports iterations per second, their ratio, the process's
//! memory growth and what the gateway dropped.

use hrrtc_core::contact::Alpha;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _};
use hrrtc_link::ControlClient;
use hrrtc_proto::{Command, Response, Status};
use hrrtcd::web::WebConfig;
use hrrtcd::{Daemon, DaemonConfig, Endpoints, PlannerParams};

#[derive(clap::Args)]
pub struct Args {
    /// A scene the planner does not solve within a run.
    #[arg(long, default_value = "scenes/narrow_tunnels.toml")]
    scene: PathBuf,
    /// Measured seconds of each run (after one second of warm-up).
    #[arg(long, default_value_t = 5.0)]
    seconds: f64,
    /// Pairs of runs (without, then with the stalled clients).
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// Stalled clients in the second run of each pair.
    #[arg(long, default_value_t = 4)]
    clients: usize,
}

/// A WebSocket client that completes the handshake and then reads nothing.
fn stalled_client(web: SocketAddr) -> anyhow::Result<TcpStream> {
    let mut s = TcpStream::connect(web)?;
    write!(
        s,
        "GET /ws HTTP/1.1\r\nHost: {web}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
    )?;
    let mut head = Vec::new();
    let mut byte = [0u8];
    while !head.ends_with(b"\r\n\r\n") {
        s.read_exact(&mut byte)?;
        head.push(byte[0]);
    }
    if !head.starts_with(b"HTTP/1.1 101") {
        bail!("the gateway refused the upgrade");
    }
    Ok(s)
}

struct Run {
    rate: f64,
    grown: u64,
    status: Status,
}

fn status(control: &mut ControlClient) -> anyhow::Result<Status> {
    match control.request(Command::GetStatus)? {
        Response::GetStatus(s) => Ok(*s),
        other => bail!("unexpected reply {other:?}"),
    }
}

fn one_run(args: &Args, clients: usize) -> anyhow::Result<Run> {
    let daemon = Daemon::start(DaemonConfig {
        endpoints: Endpoints::loopback_any_port(),
        scene: Some(args.scene.clone()),
        params: PlannerParams {
            alpha: Alpha::new(1.0).expect("1 is a valid α"),
            ..PlannerParams::default()
        },
        web: Some(WebConfig {
            listen: "127.0.0.1:0".parse()?,
            three: hrrtcd::web::DEFAULT_THREE.into(),
        }),
        ..DaemonConfig::default()
    })?;
    let web = daemon.web_address().context("no gateway")?;
    let ctx = zmq::Context::new();
    let mut control =
        ControlClient::connect(&ctx, &daemon.endpoints().control, Duration::from_secs(2))?;
    let _stalled: Vec<TcpStream> = (0..clients)
        .map(|_| stalled_client(web))
        .collect::<anyhow::Result<_>>()?;
    control.request(Command::Start)?;
    std::thread::sleep(Duration::from_secs(1));
    let (before, rss_before, t0) = (
        status(&mut control)?,
        hrrtc_link::process::rss(),
        Instant::now(),
    );
    std::thread::sleep(Duration::from_secs_f64(args.seconds));
    let after = status(&mut control)?;
    let elapsed = t0.elapsed().as_secs_f64();
    let grown = hrrtc_link::process::rss().saturating_sub(rss_before);
    daemon.stop();
    Ok(Run {
        rate: (after.iterations - before.iterations) as f64 / elapsed,
        grown,
        status: after,
    })
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.seconds > 0.0 && args.rounds > 0) {
        bail!("--seconds and --rounds must be > 0");
    }
    let (mut without, mut with) = (Vec::new(), Vec::new());
    for round in 1..=args.rounds {
        let a = one_run(&args, 0)?;
        let b = one_run(&args, args.clients)?;
        println!(
            "round {round}: {:.0} it/s without, {:.0} it/s with {} stalled clients \
             (ratio {:.3}); memory +{:.1} MB / +{:.1} MB; with: {} dropped for the stalled, {} closed",
            a.rate,
            b.rate,
            args.clients,
            b.rate / a.rate,
            a.grown as f64 / 1e6,
            b.grown as f64 / 1e6,
            b.status.web.dropped_out,
            b.status.web.closed,
        );
        without.push(a.rate);
        with.push(b.rate);
    }
    let (ma, sa) = mean_sd(&without);
    let (mb, sb) = mean_sd(&with);
    println!(
        "without: {ma:.0} ± {sa:.0} it/s; with {} stalled: {mb:.0} ± {sb:.0} it/s; ratio of means {:.3}",
        args.clients,
        mb / ma
    );
    Ok(())
}
