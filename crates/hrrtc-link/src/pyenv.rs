//! A Python for the tests that check hrrtc from outside: a protocol
//! client written from PROTOCOL.md alone, and python-fcl re-checking paths
//! (feature `test-util`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The Python packages the tests use: a protocol client (pyzmq, msgpack)
/// the independent geometry re-check (python-fcl, numpy), the browser
/// tests (selenium and pillow, with Debian's chromium and chromium-driver)
/// and the tests of the client package in clients/python (pytest, and
/// jsonschema for proto/schema.json).
const PACKAGES: [&str; 8] = [
    "pyzmq",
    "msgpack",
    "python-fcl",
    "numpy",
    "selenium",
    "pillow",
    "pytest",
    "jsonschema",
];

/// Python with [`PACKAGES`]: `$HRRTC_PYTHON` if set, else a virtual
/// environment in `target/pyenv`, made once (with a lock file, so concurrent
/// test runs do not race) by `python3 -m venv` and pip, and again when the
/// package list changes.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("HRRTC_PYTHON") {
        return p.into();
    }
    let env = workspace().join("target/pyenv");
    let python = env.join("bin/python");
    let ready = env.join(".hrrtc-ready");
    let wanted = PACKAGES.join(" ") + "\n";
    let is_ready = || std::fs::read_to_string(&ready).is_ok_and(|s| s == wanted);
    if is_ready() {
        return python;
    }
    // `target/` may not exist yet (a build into another target directory).
    std::fs::create_dir_all(workspace().join("target")).unwrap();
    let lock_path = workspace().join("target/pyenv.lock");
    let until = Instant::now() + Duration::from_secs(600);
    let _lock = loop {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock_path)
        {
            Ok(_) => break LockFile(lock_path.clone()),
            Err(_) if is_ready() => return python,
            Err(_) => {
                // A lock left by a killed run is older than any real install.
                let stale = std::fs::metadata(&lock_path)
                    .and_then(|m| m.modified())
                    .is_ok_and(|t| t.elapsed().unwrap_or_default() > Duration::from_secs(600));
                if stale {
                    let _ = std::fs::remove_file(&lock_path);
                }
                assert!(Instant::now() < until, "waited too long for {lock_path:?}");
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    };
    if is_ready() {
        return python;
    }
    let run = |cmd: &mut std::process::Command| {
        let out = cmd.output().expect("runs");
        assert!(
            out.status.success(),
            "{cmd:?} failed:\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(std::process::Command::new("python3")
        .args(["-m", "venv"])
        .arg(&env));
    run(std::process::Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .args(PACKAGES));
    std::fs::write(&ready, wanted).unwrap();
    python
}

/// The lock file, removed when the environment is ready or the install failed.
struct LockFile(PathBuf);

impl Drop for LockFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
