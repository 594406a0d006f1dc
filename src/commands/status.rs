//! `hrrtc status`: a running daemon's status, as `get_status` returns it,
//! printed as one JSON line; with CURVE keys for a daemon that has them.
//!
//! Exit codes: 0 answered, 1 no answer (or an error).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use hrrtc_link::guard::{CurveClient, Security};
use hrrtc_proto::{Command, Response};

#[derive(clap::Args)]
pub struct Args {
    /// The daemon's host.
    #[arg(long, default_value = "127.0.0.1")]
    connect: String,
    /// The daemon's control port.
    #[arg(long, default_value_t = 5562)]
    control_port: u16,
    /// This client's CURVE key pair (`hrrtc keygen`); needs --server-key.
    #[arg(long, requires = "server_key", value_name = "FILE")]
    curve_secret: Option<PathBuf>,
    /// The daemon's CURVE public key: 40 Z85 characters or its .pub file.
    #[arg(long, requires = "curve_secret", value_name = "KEY")]
    server_key: Option<String>,
    /// How long to wait for the answer (s).
    #[arg(long, default_value_t = 2.0)]
    timeout: f64,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if !(args.timeout.is_finite() && args.timeout > 0.0 && args.timeout <= 3600.0) {
        anyhow::bail!("--timeout must be from 0 to 3600 s");
    }
    let security = match (&args.curve_secret, &args.server_key) {
        (Some(secret), Some(server)) => Security::Client(Arc::new(CurveClient {
            keys: hrrtc_link::keys::load_pair(secret)?,
            server: hrrtc_link::keys::public_key(server)?,
        })),
        _ => Security::Null,
    };
    let endpoint = hrrtc_arm::net::tcp_endpoint(&args.connect, args.control_port);
    let timeout = Duration::from_secs_f64(args.timeout);
    match hrrtc_link::control::request_with(&endpoint, Command::GetStatus, timeout, security)? {
        Response::GetStatus(s) => {
            println!("{}", serde_json::to_string(&s).context("status as JSON")?);
            Ok(ExitCode::SUCCESS)
        }
        other => anyhow::bail!("get_status answered as {}", other.command()),
    }
}
