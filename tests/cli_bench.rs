//! `hrrtc bench` on its smoke table: the harness runs, writes its files, and
//! a seed reproduces every lockstep run.

use std::path::Path;
use std::process::Command;

/// `hrrtc bench ARGS --out OUT` from the repository's root.
fn hrrtc_bench(args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hrrtc"))
        .arg("bench")
        .args(args)
        .arg("--out")
        .arg(out)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")))
        .output()
        .expect("the hrrtc binary runs")
}

fn bench(out: &Path) -> std::process::Output {
    hrrtc_bench(&["--table", "smoke", "--seeds", "2", "--cap", "40"], out)
}

/// The CSV without its CPU-time column, which is the machine's, not the run's.
fn runs_without_cpu(csv: &str) -> Vec<String> {
    csv.lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(6);
            f.join(",")
        })
        .collect()
}

#[test]
fn smoke_table_writes_its_files_and_reproduces_from_the_seeds() {
    let base = std::env::temp_dir().join(format!("hrrtc-bench-{}", std::process::id()));
    let (a, b) = (base.join("a"), base.join("b"));
    for dir in [&a, &b] {
        let out = bench(dir);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let table = String::from_utf8_lossy(&out.stdout);
        assert!(table.contains("| H-RRT-C | 0.5 |"), "{table}");
    }
    let csv = std::fs::read_to_string(a.join("smoke.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 6, "3 rows × 2 seeds");
    for r in &rows {
        assert!(
            r.contains(",true,"),
            "every smoke run solves within 40 s: {r}"
        );
    }
    assert_eq!(
        runs_without_cpu(&csv),
        runs_without_cpu(&std::fs::read_to_string(b.join("smoke.csv")).unwrap())
    );
    // OMPL's log: three planners of two runs each, each block closed by '.'.
    let log = std::fs::read_to_string(a.join("smoke.log")).unwrap();
    assert!(log.contains("\n3 planners\n") && log.contains("2 runs per planner"));
    assert_eq!(log.lines().filter(|l| *l == ".").count(), 3);
    assert_eq!(log.lines().filter(|l| *l == "2 runs").count(), 3);
    assert!(a.join("smoke.md").exists());
    assert!(
        !a.join("smoke.partial.csv").exists(),
        "removed once the table is whole"
    );
    // Where the part was: wall_hole marks its one hole, and every run says
    // how far through it the part had got.
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        let (passed, of) = (f[col("passages_passed")], f[col("passages")]);
        if r.starts_with("\"BiRRT") {
            assert_eq!((passed, of), ("0", "0"), "no device, no part: {r}");
        } else {
            assert_eq!(of, "1", "{r}");
            assert!(["0", "1"].contains(&passed), "{r}");
        }
    }
}

#[test]
fn operator_person_runs_a_table_with_the_person_in_place_of_the_oracle() {
    let out_dir = std::env::temp_dir().join(format!("hrrtc-bench-person-{}", std::process::id()));
    let out = hrrtc_bench(
        &[
            "--table",
            "smoke",
            "--operator",
            "person",
            "--seeds",
            "1",
            "--cap",
            "5",
        ],
        &out_dir,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(out_dir.join("smoke_person.csv")).unwrap();
    let labels: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split('"').nth(1).unwrap())
        .collect();
    // The operator rows change hands; BiRRT has no operator to replace.
    assert_eq!(
        labels,
        ["H-RRT-C, person", "H-RRT-C, person", "BiRRT (no operator)"]
    );
    assert!(!out_dir.join("smoke.csv").exists());
}

#[test]
fn rows_runs_only_the_rows_it_names() {
    let out_dir = std::env::temp_dir().join(format!("hrrtc-bench-rows-{}", std::process::id()));
    let run = |text: &str| {
        hrrtc_bench(
            &[
                "--table", "smoke", "--rows", text, "--seeds", "1", "--cap", "2",
            ],
            &out_dir,
        )
    };
    let out = run("BiRRT");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(out_dir.join("smoke_rows.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        2,
        "a header and BiRRT's one run: {csv}"
    );
    assert!(csv.contains("\"BiRRT (no operator)\""));
    let out = run("no such row");
    assert_ne!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no such row"));
}

#[test]
fn realtime_smoke_runs_the_daemon_and_the_arm_and_leaves_out_what_they_cannot_run() {
    let out_dir = std::env::temp_dir().join(format!("hrrtc-bench-rt-{}", std::process::id()));
    let out = hrrtc_bench(
        &[
            "--table",
            "smoke",
            "--realtime",
            "--seeds",
            "1",
            "--cap",
            "60",
        ],
        &out_dir,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("left out in real time: BiRRT (no operator)"),
        "{stderr}"
    );
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("wall clock"), "{table}");
    let csv = std::fs::read_to_string(out_dir.join("smoke_realtime.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "the two H-RRT-C rows, one seed each: {csv}");
    // wall_hole is solved in well under a second of planning once the
    // operator has moved; 60 s is the margin for a loaded machine.
    assert!(rows.iter().any(|r| r.contains(",true,")), "{csv}");
    assert!(out_dir.join("smoke_realtime.log").exists());
}

#[test]
fn merged_shards_give_the_table_a_whole_run_gives() {
    let base = std::env::temp_dir().join(format!("hrrtc-bench-shards-{}", std::process::id()));
    let (whole, parts, merged) = (base.join("whole"), base.join("parts"), base.join("merged"));
    let options = ["--table", "smoke", "--seeds", "2", "--cap", "40"];
    let ok = |out: std::process::Output| {
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    ok(hrrtc_bench(&options, &whole));
    // Three shards of six runs, the last given more jobs than it has runs.
    for (k, jobs) in [("1/3", "1"), ("2/3", "2"), ("3/3", "4")] {
        let mut args = options.to_vec();
        args.extend(["--shard", k, "--jobs", jobs]);
        ok(hrrtc_bench(&args, &parts));
    }
    let files: Vec<std::path::PathBuf> = (1..=3)
        .map(|k| parts.join(format!("smoke_shard{k}of3.runs.json")))
        .collect();
    for k in 1..=3 {
        let csv = std::fs::read_to_string(parts.join(format!("smoke_shard{k}of3.csv"))).unwrap();
        assert_eq!(csv.lines().count(), 1 + 2, "two runs in shard {k}");
    }
    let merge_into = |out: &Path, files: &[std::path::PathBuf]| {
        Command::new(env!("CARGO_BIN_EXE_hrrtc"))
            .args(["bench", "merge", "--out"])
            .arg(out)
            .args(files)
            .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")))
            .output()
            .expect("the hrrtc binary runs")
    };
    let merge = |files: &[std::path::PathBuf]| merge_into(&merged, files);
    // A missing shard is refused, by name.
    let short = merge(&files[..2]);
    assert_eq!(short.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&short.stderr).contains("missing shards: 3/3"));
    ok(merge(&files));
    // The merged runs are a whole table's: merged again, the same table.
    let again = base.join("again");
    ok(merge_into(&again, &[merged.join("smoke.runs.json")]));
    let read = |dir: &Path, file: &str| std::fs::read_to_string(dir.join(file)).unwrap();
    assert_eq!(read(&again, "smoke.csv"), read(&merged, "smoke.csv"));
    assert_eq!(
        runs_without_cpu(&read(&merged, "smoke.csv")),
        runs_without_cpu(&read(&whole, "smoke.csv"))
    );
    // The printed table: the same but for the CPU column, the machine's.
    let table = |dir: &Path| -> Vec<String> {
        let text = read(dir, "smoke.md");
        let header = text.lines().find(|l| l.contains("CPU (s)")).unwrap();
        let col = header.split('|').position(|c| c.contains("CPU")).unwrap();
        text.lines()
            .map(|l| {
                let mut cells: Vec<&str> = l.split('|').collect();
                if l.starts_with('|') && cells.len() > col {
                    cells.remove(col);
                }
                cells.join("|")
            })
            .collect()
    };
    assert_eq!(table(&merged), table(&whole));
}
