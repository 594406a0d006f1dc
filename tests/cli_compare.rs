//! `hrrtc compare` reads two rows of a bench CSV, labels with commas
//! included, and reports the Mann–Whitney test of their times.

use std::process::Command;

#[test]
fn compare_reports_medians_and_the_test_of_two_rows() {
    let dir = std::env::temp_dir().join(format!("hrrtc-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("runs.csv");
    let mut text = String::from("scenario,scene,alpha,seed,solved,time_s\n");
    for seed in 1..=10 {
        text += &format!("\"fast, with a comma\",s,0.1,{seed},true,{}\n", seed);
        text += &format!("\"slow\",s,0.1,{seed},{},{}\n", seed < 8, 10 + seed);
    }
    std::fs::write(&csv, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hrrtc"))
        .args(["compare", "--csv"])
        .arg(&csv)
        .args(["--a", "fast, with a comma", "--b", "slow"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("fast, with a comma: 10 runs, 10 solved, time_s median [IQR] 5.50"),
        "{stdout}"
    );
    assert!(
        stdout.contains("slow: 10 runs, 7 solved, time_s median [IQR] 15.50"),
        "{stdout}"
    );
    // Every fast run is faster than every slow one.
    assert!(
        stdout.contains("U = 0.0") && stdout.contains("r = -1.00"),
        "{stdout}"
    );
    let missing = Command::new(env!("CARGO_BIN_EXE_hrrtc"))
        .args(["compare", "--csv"])
        .arg(&csv)
        .args(["--a", "none such", "--b", "slow"])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(1));
}
