//! `hrrtc keygen`: a CURVE key pair for the daemon, the arm or a front end.

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Writes STEM.key (the pair, mode 0600) and STEM.pub (the public key);
    /// never overwrites.
    stem: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let pair = hrrtc_link::keys::write_pair(&args.stem)?;
    let public = hrrtc_link::guard::z85::encode(&pair.public).expect("32 bytes");
    println!("{public}");
    eprintln!(
        "wrote {} (keep it private) and {}",
        args.stem.with_extension("key").display(),
        args.stem.with_extension("pub").display()
    );
    Ok(ExitCode::SUCCESS)
}
