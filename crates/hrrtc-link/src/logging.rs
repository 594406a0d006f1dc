//! The programs' start: `tracing` to stderr, filtered by `RUST_LOG` when it
//! is set, and the command line read with one exit-code convention.

use tracing_subscriber::EnvFilter;

/// Logs to stderr at `default` (e.g. `"info"`) unless `RUST_LOG` says
/// otherwise. A second call does nothing.
pub fn init(default: &str) {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// Logs into the test harness's captured output, off unless `RUST_LOG` is
/// set; for tests.
pub fn init_for_tests() {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("off"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_test_writer()
        .try_init();
}

/// The command line as `T`, or the exit code to stop with after clap has
/// printed why: 0 for `--help` and `--version`, 1 for a usage error (the
/// programs keep 2 for "not solved").
pub fn parse_args<T: clap::Parser>() -> Result<T, std::process::ExitCode> {
    T::try_parse().map_err(|e| {
        let code = if e.use_stderr() { 1 } else { 0 };
        let _ = e.print();
        std::process::ExitCode::from(code)
    })
}
