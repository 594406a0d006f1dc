//! The Python client package, clients/python, as its users get it: its own
//! tests (the fixtures and proto/schema.json, a real daemon, the gateway,
//! CURVE, and every message of a 20 s demo run), and `pip install
//! ./clients/python` into a fresh virtual environment, whose example then
//! solves wall_hole against a daemon it starts.
//!
//! Needs the workspace's binaries (`cargo test --workspace --release`, the
//! README's test command, builds them; hrrtcd is another package's).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A binary of the workspace, beside this package's own.
fn binary(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_BIN_EXE_hrrtc")).with_file_name(name);
    assert!(
        path.exists(),
        "no {} : build the workspace first (cargo build --workspace --release)",
        path.display()
    );
    path
}

/// Runs `cmd` to its end, killed after `limit`.
fn run(cmd: &mut Command, limit: Duration) -> Output {
    let mut child: Child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let until = Instant::now() + limit;
    // The outputs are read on threads, so that a full pipe never blocks it.
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let read_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut out, &mut v).map(|_| v)
    });
    let read_err = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut err, &mut v).map(|_| v)
    });
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > until {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    Output {
        status,
        stdout: read_out.join().unwrap().unwrap_or_default(),
        stderr: read_err.join().unwrap().unwrap_or_default(),
    }
}

fn shown(out: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn the_client_packages_own_tests_pass() {
    let out = run(
        Command::new(hrrtc_link::pyenv::python())
            .current_dir(root().join("clients/python"))
            .args([
                "-m",
                "pytest",
                "-q",
                "-p",
                "no:cacheprovider",
                "-rs",
                "tests",
            ])
            .env("PYTHONPATH", root().join("clients/python"))
            .env("HRRTCD", binary("hrrtcd"))
            .env("HRRTC_BIN", env!("CARGO_BIN_EXE_hrrtc")),
        Duration::from_secs(900),
    );
    let text = shown(&out);
    assert!(out.status.success(), "{text}");
    // Nothing skipped: every test ran.
    assert!(!text.contains("skipped"), "{text}");
    assert!(text.contains(" passed"), "{text}");
}

#[test]
fn pip_installs_the_package_into_a_fresh_venv_and_its_example_solves_wall_hole() {
    let venv = root().join("target/client-venv");
    let _ = std::fs::remove_dir_all(&venv);
    let made = run(
        Command::new("python3").args(["-m", "venv"]).arg(&venv),
        Duration::from_secs(300),
    );
    assert!(made.status.success(), "{}", shown(&made));
    let python = venv.join("bin/python");
    let installed = run(
        Command::new(&python).current_dir(root()).args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "./clients/python",
        ]),
        Duration::from_secs(600),
    );
    assert!(installed.status.success(), "{}", shown(&installed));
    // From another directory: the installed package, not the source tree.
    let solved = run(
        Command::new(&python)
            .current_dir(&venv)
            .args(["-m", "hrrtc_client.example", "--hrrtcd"])
            .arg(binary("hrrtcd"))
            .arg("--scenes")
            .arg(root().join("scenes")),
        Duration::from_secs(300),
    );
    let text = shown(&solved);
    assert!(solved.status.success(), "{text}");
    assert!(text.contains("solved in"), "{text}");
    let help = run(
        Command::new(venv.join("bin/hrrtc-client-example")).arg("--help"),
        Duration::from_secs(60),
    );
    assert!(help.status.success() && shown(&help).contains("--hrrtcd"));
}
