//! What a table's runs add up to: medians and interquartile ranges, the
//! printed table beside the paper's numbers, one CSV line per run, OMPL's
//! benchmark log (readable by ompl_benchmark_statistics.py and Planner
//! Arena), and SVG plots of time and nodes against α.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;

use super::lockstep::RunResult;
use super::scenarios::Row;
use crate::svg::Plot;

pub use hrrtc_core::stats::quantile;

#[derive(Clone, Debug)]
pub struct Spread {
    pub median: f64,
    pub q1: f64,
    pub q3: f64,
}

fn spread(mut v: Vec<f64>) -> Spread {
    v.sort_by(|a, b| a.total_cmp(b));
    Spread {
        median: quantile(&v, 0.5),
        q1: quantile(&v, 0.25),
        q3: quantile(&v, 0.75),
    }
}

/// A row's runs summed up. Unsolved runs count at the cap in the time
/// statistics, so a median at the cap reads "more than the cap".
#[derive(Clone, Debug)]
pub struct Summary {
    pub solved: usize,
    pub runs: usize,
    pub time: Spread,
    pub nodes: Spread,
    pub edges: Spread,
    pub cpu: Spread,
    /// Of the solved runs, how many solved after the part had gone through
    /// the scene's last passage (`None` when the scene marks none).
    pub solved_past_last: Option<usize>,
}

pub fn summarize(runs: &[RunResult]) -> Summary {
    let f = |g: &dyn Fn(&RunResult) -> f64| spread(runs.iter().map(g).collect());
    Summary {
        solved: runs.iter().filter(|r| r.solved).count(),
        runs: runs.len(),
        time: f(&|r| r.time_s),
        nodes: f(&|r| r.nodes as f64),
        edges: f(&|r| r.edges as f64),
        cpu: f(&|r| r.cpu_s),
        solved_past_last: runs.iter().any(|r| r.passages > 0).then(|| {
            runs.iter()
                .filter(|r| r.solved && r.passages > 0 && r.passages_passed == r.passages)
                .count()
        }),
    }
}

fn alpha_text(a: f64) -> String {
    format!("{a}")
}

/// The table in the paper's columns (α, time, nodes, edges) with success and
/// spread, and the paper's numbers beside them.
pub fn table(title: &str, rows: &[Row], summaries: &[Summary], cap: f64) -> String {
    let mut s = format!("### {title}\n\n");
    s += "| scenario | α | time (s), median [IQR] | nodes | edges | solved | of which the part was past the last passage | CPU (s) | paper: time (s) | nodes | edges |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (r, m) in rows.iter().zip(summaries) {
        let capped = if m.time.median >= cap - 1e-9 { ">" } else { "" };
        let (pt, pn, pe) = match &r.paper {
            Some(p) => (
                format!("{}", p.time_s),
                format!("{}", p.nodes),
                format!("{}", p.edges),
            ),
            None => ("–".into(), "–".into(), "–".into()),
        };
        let past = m
            .solved_past_last
            .map_or("–".to_string(), |k| format!("{k}/{}", m.solved));
        let _ = writeln!(
            s,
            "| {} | {} | {capped}{:.1} [{:.1}–{:.1}] | {:.0} | {:.0} | {}/{} | {past} | {:.1} | {pt} | {pn} | {pe} |",
            r.label,
            alpha_text(r.alpha),
            m.time.median,
            m.time.q1,
            m.time.q3,
            m.nodes.median,
            m.edges.median,
            m.solved,
            m.runs,
            m.cpu.median
        );
    }
    s
}

/// The columns of the runs' CSV, in order: one line per run.
const RUN_COLUMNS: [&str; 39] = [
    "scenario",
    "scene",
    "alpha",
    "seed",
    "solved",
    "time_s",
    "cpu_s",
    "iterations",
    "nodes",
    "edges",
    "collision_checks",
    "random_drawn",
    "random_accepted",
    "operator_drawn",
    "operator_accepted",
    "operator_unchanged",
    "contact_drawn",
    "contact_accepted",
    "contact_fraction",
    "route_done",
    "path_waypoints",
    "path_random",
    "path_operator",
    "path_contact",
    "route_reached",
    "trajectory_valid_s",
    "trajectory_broken",
    "passages_passed",
    "passages",
    "projected_drawn",
    "projected_accepted",
    "projected_mean_mm",
    "projected_max_mm",
    "projected_mean_deg",
    "projected_max_deg",
    "operator_nodes_in_passages",
    "contact_in_passages",
    "inserted_drawn",
    "inserted_accepted",
];

/// One line per run, in [`RUN_COLUMNS`].
///
/// The file format predates the csv crate and is kept byte for byte: the
/// label is always quoted (`hrrtc compare` and readers of docs/results
/// find a row by its quoted label), no other field is (numbers, booleans
/// and scene names need no quotes), and the numbers keep their decimals.
pub fn csv(rows: &[Row], results: &[Vec<(u64, RunResult)>]) -> String {
    let mut out = csv::WriterBuilder::new()
        .quote_style(csv::QuoteStyle::Never)
        .from_writer(Vec::new());
    // Writing to memory cannot fail.
    out.write_record(RUN_COLUMNS).expect("CSV in memory");
    for (r, runs) in rows.iter().zip(results) {
        let label = quoted(&r.label);
        for (seed, x) in runs {
            out.write_record(run_fields(&label, r, *seed, x))
                .expect("CSV in memory");
        }
    }
    let bytes = out.into_inner().expect("CSV in memory");
    String::from_utf8(bytes).expect("the fields are UTF-8")
}

/// `field` as one quoted CSV field, its own quotes doubled: the label's
/// quoting, which the line's writer (quoting nothing) passes through.
fn quoted(field: &str) -> String {
    let mut w = csv::WriterBuilder::new()
        .quote_style(csv::QuoteStyle::Always)
        .from_writer(Vec::new());
    w.write_record([field]).expect("CSV in memory");
    let line = String::from_utf8(w.into_inner().expect("CSV in memory")).expect("UTF-8");
    // Without the record's terminator.
    line.strip_suffix('\n').unwrap_or(&line).to_string()
}

/// A run's fields in [`RUN_COLUMNS`], formatted as the file has them.
fn run_fields(label: &str, r: &Row, seed: u64, x: &RunResult) -> [String; 39] {
    let c = &x.counters;
    let source = |k: &str| x.path_sources.get(k).copied().unwrap_or(0);
    [
        label.to_string(),
        r.scene.to_string(),
        r.alpha.to_string(),
        seed.to_string(),
        x.solved.to_string(),
        format!("{:.3}", x.time_s),
        format!("{:.3}", x.cpu_s),
        x.iterations.to_string(),
        x.nodes.to_string(),
        x.edges.to_string(),
        x.collision_checks.to_string(),
        c.random.drawn.to_string(),
        c.random.accepted.to_string(),
        c.operator.drawn.to_string(),
        c.operator.accepted.to_string(),
        c.operator_unchanged.to_string(),
        c.contact.drawn.to_string(),
        c.contact.accepted.to_string(),
        format!("{:.4}", x.contact_fraction),
        x.route_done.to_string(),
        x.path_sources.values().sum::<usize>().to_string(),
        source("random").to_string(),
        source("operator").to_string(),
        source("contact").to_string(),
        format!("{:.3}", x.route_reached),
        format!("{:.3}", x.trajectory_valid_s),
        x.trajectory_broken.to_string(),
        x.passages_passed.to_string(),
        x.passages.to_string(),
        c.projected.drawn.to_string(),
        c.projected.accepted.to_string(),
        format!(
            "{:.3}",
            mean(c.projected_um_sum, c.projected.accepted) / 1.0e3
        ),
        format!("{:.3}", c.projected_um_max as f64 / 1.0e3),
        format!(
            "{:.3}",
            mean(c.projected_mdeg_sum, c.projected.accepted) / 1.0e3
        ),
        format!("{:.3}", c.projected_mdeg_max as f64 / 1.0e3),
        joined(
            x.passage_tallies
                .iter()
                .map(|t| t.operator_nodes.to_string()),
        ),
        joined(
            x.passage_tallies
                .iter()
                .map(|t| format!("{}/{}", t.contact_accepted, t.contact_drawn)),
        ),
        c.inserted.drawn.to_string(),
        c.inserted.accepted.to_string(),
    ]
}

fn mean(sum: u64, n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        sum as f64 / n as f64
    }
}

/// Per-passage values in one field, in the passages' order: `a|b|c`.
fn joined(values: impl Iterator<Item = String>) -> String {
    values.collect::<Vec<_>>().join("|")
}

/// OMPL's benchmark log: one "planner" per row, one run line per seed.
pub fn ompl_log(
    experiment: &str,
    rows: &[Row],
    results: &[Vec<(u64, RunResult)>],
    cap: f64,
    total_s: f64,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "hrrtc version {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "Experiment {experiment}");
    let host = std::fs::read_to_string("/etc/hostname").unwrap_or_else(|_| "unknown".into());
    let _ = writeln!(s, "Running on {}", host.trim());
    let _ = writeln!(
        s,
        "Starting at {}",
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs())
    );
    let _ = writeln!(s, "<<<|\nlockstep runs: the virtual arm, a simulated operator and the planner on a 1 ms virtual clock\n|>>>");
    let _ = writeln!(s, "<<<|\n|>>>");
    let _ = writeln!(s, "0 is the random seed");
    let _ = writeln!(s, "{cap} seconds per run");
    let _ = writeln!(s, "-1 MB per run");
    let _ = writeln!(
        s,
        "{} runs per planner",
        results.first().map_or(0, |r| r.len())
    );
    let _ = writeln!(s, "{total_s:.1} seconds spent to collect the data");
    let _ = writeln!(s, "0 enum types");
    let _ = writeln!(s, "{} planners", rows.len());
    let props = [
        ("time", "REAL"),
        ("solved", "BOOLEAN"),
        ("cpu_time", "REAL"),
        ("iterations", "INTEGER"),
        ("graph_states", "INTEGER"),
        ("graph_motions", "INTEGER"),
        ("collision_checks", "INTEGER"),
        ("seed", "INTEGER"),
    ];
    for (r, runs) in rows.iter().zip(results) {
        let _ = writeln!(s, "{} alpha={}", r.label, r.alpha);
        let _ = writeln!(s, "1 common properties\nscene STRING = {}", r.scene);
        let _ = writeln!(s, "{} properties for each run", props.len());
        for (name, ty) in props {
            let _ = writeln!(s, "{name} {ty}");
        }
        let _ = writeln!(s, "{} runs", runs.len());
        for (seed, x) in runs {
            let _ = writeln!(
                s,
                "{:.3}; {}; {:.3}; {}; {}; {}; {}; {seed}; ",
                x.time_s,
                x.solved as u8,
                x.cpu_s,
                x.iterations,
                x.nodes,
                x.edges,
                x.collision_checks
            );
        }
        s += ".\n";
    }
    s
}

/// Time and nodes against α, median with the interquartile range, for the
/// rows that vary α with the same planner.
pub fn alpha_plot(title: &str, rows: &[Row], summaries: &[Summary], time: bool) -> String {
    let pts: Vec<(f64, &Spread)> = rows
        .iter()
        .zip(summaries)
        .filter(|(r, _)| r.label.split(',').next() == Some("H-RRT-C"))
        .map(|(r, m)| (r.alpha, if time { &m.time } else { &m.nodes }))
        .collect();
    let top = pts.iter().map(|p| p.1.q3).fold(1.0, f64::max) * 1.1;
    let y_label = if time {
        "operator time to solve (s)"
    } else {
        "roadmap nodes"
    };
    let mut plot = Plot::new(
        title,
        "α (authority sharing)",
        y_label,
        (-0.05, 1.05),
        (0.0, top),
        false,
    );
    let line: Vec<(f64, f64)> = pts.iter().map(|(a, s)| (*a, s.median)).collect();
    plot.line(
        &line,
        "#1f77b4",
        false,
        Some("H-RRT-C, median and interquartile range"),
    );
    plot.points(&line, "#1f77b4", 3.5, None);
    let bars: Vec<(f64, f64, f64)> = pts.iter().map(|(a, s)| (*a, s.q1, s.q3)).collect();
    plot.error_bars(&bars, "#1f77b4");
    plot.render()
}

pub fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
