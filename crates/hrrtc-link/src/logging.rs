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

/// An error and its causes on one line, as `{:#}` prints an `anyhow`
/// chain, except that a cause its error's own text already quotes is not
/// written again: many errors say "cannot load scene X: {cause}" and also
/// give the cause as their source. What the binaries print before they
/// exit 1; never a backtrace, whatever `RUST_BACKTRACE` says.
pub fn one_line(error: &(dyn std::error::Error + 'static)) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        let said = c.to_string();
        if !text.contains(&said) {
            text.push_str(": ");
            text.push_str(&said);
        }
        cause = c.source();
    }
    text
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

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("no such file")]
    struct Missing;

    #[derive(Debug, thiserror::Error)]
    #[error("cannot read scene a.toml: {source}")]
    struct Quoting {
        source: Missing,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("cannot start")]
    struct Terse {
        #[source]
        cause: Quoting,
    }

    #[test]
    fn a_cause_already_quoted_is_not_repeated_and_one_not_quoted_is_added() {
        let e = Terse {
            cause: Quoting { source: Missing },
        };
        assert_eq!(
            one_line(&e),
            "cannot start: cannot read scene a.toml: no such file"
        );
        assert_eq!(one_line(&Missing), "no such file");
    }
}
