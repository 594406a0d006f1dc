//! `hrrtc`, the command line: one binary in front of the workspace's crates.
//! Each subcommand lives in its own file under `commands/`.

mod commands;
mod experiments;
mod svg;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "hrrtc",
    version,
    about = "Interactive, haptic, contact-aware motion planning (H-RRT-C)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a path for the scene's part with an automatic planner.
    Plan(commands::plan::Args),
    /// Show the contact configurations a push on a surface would make the
    /// planner sample.
    ContactSamples(commands::contact_samples::Args),
    /// Regenerate the paper's tables with simulated operators.
    Bench(commands::bench::Args),
    /// Compare two rows of `hrrtc bench` CSV files: medians, the
    /// Mann–Whitney U test and its effect size.
    Compare(commands::compare::Args),
    /// Run the daemon and the virtual arm over loopback on a paper scene
    /// until solved, with live progress; write the path.
    Demo(commands::demo::Args),
    /// Draw the paper's contact-sampling figures (SVG) from the real shooter.
    Figures(commands::figures::Args),
    /// Write a CURVE key pair (STEM.key, STEM.pub) for hrrtcd, hrrtc-arm or
    /// a front end; prints the public key.
    Keygen(commands::keygen::Args),
    /// Print a running daemon's status (get_status) as one JSON line.
    Status(commands::status::Args),
}

fn main() -> ExitCode {
    hrrtc_link::logging::init("warn");
    // Usage errors exit 1 like every other error: 2 means "not solved".
    let cli = match hrrtc_link::logging::parse_args::<Cli>() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Plan(args) => commands::plan::run(args),
        Command::ContactSamples(args) => commands::contact_samples::run(args),
        Command::Figures(args) => commands::figures::run(args),
        Command::Demo(args) => commands::demo::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::Compare(args) => commands::compare::run(args),
        Command::Keygen(args) => commands::keygen::run(args),
        Command::Status(args) => commands::status::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", hrrtc_link::logging::one_line(e.as_ref()));
            ExitCode::from(1)
        }
    }
}
