//! The arm's numbers are range-checked: a servo rate of 10⁹ Hz would never
//! end, and is refused at once.

use std::process::Command;

#[test]
fn servo_rates_and_durations_no_run_can_mean_are_refused() {
    for args in [
        ["--rate", "1e9", "--duration", "1"],
        ["--rate", "0", "--duration", "1"],
        ["--rate", "1000", "--duration", "1e300"],
        ["--rate", "nan", "--duration", "1"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_hrrtc-arm"))
            .args(args)
            .env("RUST_BACKTRACE", "0")
            .output()
            .expect("hrrtc-arm runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("--rate") || err.contains("--duration"),
            "{args:?}: {err}"
        );
    }
}
