//! `hrrtc bench`: regenerate the paper's tables with simulated operators.
//!
//! Every row of a table runs over several seeds in lockstep (the arm, the
//! operator and the planner on one virtual clock, see
//! `experiments::lockstep`), two runs at a time. The table is printed in the
//! paper's columns with success and spread, and written as CSV, as an OMPL
//! benchmark log and, for the α tables, as SVG plots.
//!
//! `--realtime` runs the rows the daemon can express on the wall clock
//! instead, one at a time (each run takes the planner's core and the arm's):
//! the planner daemon and the virtual arm over loopback, as `hrrtc demo`
//! runs them (`experiments::realtime`).
//!
//! On a cluster, `--shard K/N` runs one deterministic part of a table (the
//! (row, seed) runs numbered K−1, K−1+N, ...), and `hrrtc bench merge`
//! joins the shards' `.runs.json` files into the table ([`shard`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::Context;
use hrrtc_arm::ArmWorld;
use hrrtc_core::scene::Scene;

use crate::experiments::lockstep::{self, Operator, RunConfig, RunResult};
use crate::experiments::realtime;
use crate::experiments::report;
use crate::experiments::scenarios::{rows, with_person, Row, Table, Who};

mod shard;
pub use shard::Shard;

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    merge: Option<shard::MergeCommand>,
    #[arg(long, value_enum, required = true)]
    table: Option<Table>,
    /// Seeds per row (seeds 1..=N).
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// Run only these of the seeds 1..=N (comma-separated), to look again
    /// at some runs of a table; the files say so with a `_seeds` suffix.
    #[arg(long, value_delimiter = ',')]
    only_seeds: Vec<u64>,
    /// A smoke run: 2 seeds and a 30 s cap (finishes in about two minutes).
    #[arg(long)]
    quick: bool,
    /// Virtual seconds after which a run counts as unsolved.
    #[arg(long, default_value_t = 120.0)]
    cap: f64,
    /// Runs at a time.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// Directory for the CSV, the OMPL log and the plots.
    #[arg(long, default_value = "bench-results")]
    out: PathBuf,
    /// Run only the rows with this α.
    #[arg(long)]
    alpha: Option<f64>,
    /// Run only the rows whose label contains this text; repeat it for
    /// several (files get a `_rows` suffix, so a full table's are not
    /// overwritten).
    #[arg(long)]
    rows: Vec<String>,
    /// Directory of the scene files.
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// Run on the wall clock with the daemon and the arm over loopback, one
    /// run at a time; rows the daemon cannot express are left out.
    #[arg(long)]
    realtime: bool,
    /// Planner iterations per 1 ms tick of operator time (lockstep): 10 is
    /// 10,000 a second, a rate the daemon sustains; 1 is a planner ten
    /// times slower.
    #[arg(long, default_value_t = lockstep::ITERATIONS_PER_TICK)]
    iterations_per_tick: u32,
    /// Who holds the device: `person` runs the table with the simulated
    /// person in place of the oracle (files get a `_person` suffix).
    #[arg(long, value_enum, default_value_t = Who::Table)]
    operator: Who,
    /// Run only part K of N of the table (K in 1..=N): the (row, seed) runs
    /// K−1, K−1+N, ... in table order. Files get a `_shardKofN` suffix;
    /// `hrrtc bench merge` joins the parts' `.runs.json` into the table.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// The options the table's runs were made with, as `.runs.json`
    /// records them: this process's, or the shards' when merging.
    #[arg(skip)]
    command: Vec<String>,
}

impl Args {
    fn table(&self) -> Table {
        // clap requires --table unless `merge` is given, which runs apart.
        self.table.expect("--table is required")
    }
}

pub fn run(mut args: Args) -> anyhow::Result<ExitCode> {
    if let Some(shard::MergeCommand::Merge(m)) = args.merge {
        return shard::merge(&m);
    }
    args.command = shard::command();
    let (seeds, cap) = seeds_and_cap(&args)?;
    let table = select_rows(&args)?;
    let (name, title) = name_and_title(&args, seeds, cap);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    // Each run's line is on disk as soon as the run ends, so an interrupted
    // table loses only the runs in progress.
    let partial = args.out.join(format!("{name}.partial.csv"));
    let scenes = load_scenes(&table, &args.scenes)?;
    let started = Instant::now();
    let results = run_table(&args, &table, &scenes, seeds, cap, &partial)?;
    let total = started.elapsed().as_secs_f64();
    write_table(&args, &table, &results, &name, &title, cap, total)?;
    // The whole table is written: the partial file has served.
    let _ = std::fs::remove_file(&partial);
    eprintln!(
        "wrote {}/{name}.{{csv,log,md}} in {total:.0} s",
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Seeds per row and the cap (s): `--quick` is 2 seeds and 30 s.
fn seeds_and_cap(args: &Args) -> anyhow::Result<(u64, f64)> {
    let (seeds, cap) = if args.quick {
        (2, 30.0)
    } else {
        (args.seeds.max(1), args.cap)
    };
    if !(cap.is_finite() && cap > 0.0) {
        anyhow::bail!("--cap must be a positive number of seconds");
    }
    Ok((seeds, cap))
}

/// The table's rows with the person in the oracle's place if asked, less
/// the rows `--alpha`, `--rows` and `--realtime` leave out.
fn select_rows(args: &Args) -> anyhow::Result<Vec<Row>> {
    let mut table = rows(args.table());
    if args.operator == Who::Person {
        table = with_person(table);
    }
    if let Some(a) = args.alpha {
        table.retain(|r| (r.alpha - a).abs() < 1e-9);
        if table.is_empty() {
            anyhow::bail!("no row of this table has α = {a}");
        }
    }
    if !args.rows.is_empty() {
        table.retain(|r| args.rows.iter().any(|t| r.label.contains(t.as_str())));
        if table.is_empty() {
            anyhow::bail!(
                "no row of this table has any of {:?} in its label",
                args.rows
            );
        }
    }
    if args.realtime {
        table.retain(|r| match realtime::unsupported(r) {
            Some(why) => {
                eprintln!("left out in real time: {} ({why})", r.label);
                false
            }
            None => true,
        });
        if table.is_empty() {
            anyhow::bail!("no row of this table can run in real time");
        }
    }
    Ok(table)
}

/// The stem of a table's files, before the suffixes of the options.
fn file_stem(table: Table) -> &'static str {
    match table {
        Table::One => "table1",
        Table::Two => "table2",
        Table::Three => "table3",
        Table::Ablation => "ablation",
        Table::Meshes => "meshes",
        Table::Smoke => "smoke",
        Table::OperatorAlone => "operator_alone",
        Table::Person => "person",
        Table::PersonCompare => "person_compare",
        Table::Passage => "passage",
        Table::Contact => "contact",
    }
}

/// The name of the output files (a suffix per option that changes what the
/// table measures, so no run overwrites another's) and the printed title.
fn name_and_title(args: &Args, seeds: u64, cap: f64) -> (String, String) {
    let mut table_name = match args.operator {
        Who::Table => file_stem(args.table()).to_string(),
        Who::Person => format!("{}_person", file_stem(args.table())),
    };
    if !args.rows.is_empty() {
        table_name += "_rows";
    }
    if !args.only_seeds.is_empty() {
        table_name += "_seeds";
    }
    if let Some(s) = args.shard {
        table_name += &format!("_shard{}of{}", s.k, s.n);
    }
    if args.realtime {
        let name = format!("{table_name}_realtime");
        let title = format!(
            "{name}: {seeds} seeds, cap {cap} s of wall clock, daemon and arm over loopback"
        );
        (name, title)
    } else {
        let title = format!(
            "{table_name}: {} seeds, cap {cap} s, {} planner iterations per 1 ms tick",
            seeds, args.iterations_per_tick
        );
        let name = if args.iterations_per_tick == lockstep::ITERATIONS_PER_TICK {
            table_name.clone()
        } else {
            format!("{table_name}_{}it", args.iterations_per_tick)
        };
        (name, title)
    }
}

/// A scene of the table with its arm world (the distance field), built
/// once for all the runs on it.
struct LoadedScene {
    name: &'static str,
    scene: Arc<Scene>,
    world: Arc<ArmWorld>,
}

fn load_scenes(table: &[Row], dir: &Path) -> anyhow::Result<Vec<LoadedScene>> {
    let mut scenes: Vec<LoadedScene> = Vec::new();
    for r in table {
        if !scenes.iter().any(|s| s.name == r.scene) {
            let scene = Arc::new(Scene::load(dir.join(format!("{}.toml", r.scene)))?);
            let world = Arc::new(
                ArmWorld::build(&scene)
                    .with_context(|| format!("distance field of {}", r.scene))?,
            );
            scenes.push(LoadedScene {
                name: r.scene,
                scene,
                world,
            });
        }
    }
    Ok(scenes)
}

/// Each row's runs, one per seed, in seed order.
type Runs = Vec<Vec<(u64, RunResult)>>;

/// Every row with every seed, `--jobs` runs at a time (one in real time),
/// rewriting the partial CSV after each run. The first run that fails ends
/// the table with its error.
fn run_table(
    args: &Args,
    table: &[Row],
    scenes: &[LoadedScene],
    seeds: u64,
    cap: f64,
    partial: &Path,
) -> anyhow::Result<Runs> {
    let jobs_at_once = if args.realtime { 1 } else { args.jobs.max(1) };
    let jobs = shard::jobs(table.len(), seeds, &args.only_seeds, args.shard);
    let next = AtomicUsize::new(0);
    let results: Mutex<Runs> = Mutex::new(vec![Vec::new(); table.len()]);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs_at_once {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(i, seed)) = jobs.get(k) else { break };
                let row = &table[i];
                match run_one(args, row, scenes, seed, cap) {
                    Ok(r) => {
                        log_run(args, (k, jobs.len()), row, seed, &r);
                        let mut all = results.lock().expect("results");
                        all.get_mut(i).expect("row").push((seed, r));
                        if let Err(e) = report::write(partial, &report::csv(table, &all)) {
                            eprintln!("{e:#}");
                        }
                    }
                    Err(e) => {
                        *failure.lock().expect("failure") = Some(e);
                        break;
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("failure") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("results");
    for r in &mut results {
        r.sort_by_key(|x| x.0);
    }
    Ok(results)
}

/// One run of `row` with `seed`: in lockstep, or on the wall clock.
fn run_one(
    args: &Args,
    row: &Row,
    scenes: &[LoadedScene],
    seed: u64,
    cap: f64,
) -> anyhow::Result<RunResult> {
    let loaded = scenes
        .iter()
        .find(|x| x.name == row.scene)
        .expect("scene loaded");
    if args.realtime {
        let file = args.scenes.join(format!("{}.toml", row.scene));
        return realtime::run(row, &file, &loaded.scene, &loaded.world, seed, cap);
    }
    lockstep::run(&RunConfig {
        scene: loaded.scene.clone(),
        world: (row.operator != Operator::None).then(|| loaded.world.clone()),
        planner: row.planner.clone(),
        operator: row.operator,
        seed,
        cap,
        keep_first_plane: row.keep_first_plane,
        sunk_proxy: row.sunk_proxy,
        iterations_per_tick: args.iterations_per_tick,
    })
}

/// The progress line of run `k` of `of`.
fn log_run(args: &Args, (k, of): (usize, usize), row: &Row, seed: u64, r: &RunResult) {
    eprintln!(
        "[{:>4}/{}] {} α={} seed {seed}: {} in {:.1} s ({}), {} nodes, {:.1} s CPU",
        k + 1,
        of,
        row.label,
        row.alpha,
        if r.solved { "solved" } else { "NOT solved" },
        r.time_s,
        if args.realtime {
            "wall clock"
        } else {
            "virtual"
        },
        r.nodes,
        r.cpu_s
    );
}

/// The table printed and written: CSV, OMPL log, Markdown, for the α tables
/// (I and III) the plots of time and nodes against α, and the runs at full
/// precision for `bench merge`.
fn write_table(
    args: &Args,
    table: &[Row],
    results: &Runs,
    name: &str,
    title: &str,
    cap: f64,
    total: f64,
) -> anyhow::Result<()> {
    let summaries: Vec<_> = results
        .iter()
        .map(|r| report::summarize(&r.iter().map(|x| x.1.clone()).collect::<Vec<_>>()))
        .collect();
    println!("{}", report::table(title, table, &summaries, cap));
    let file = |suffix: &str| args.out.join(format!("{name}{suffix}"));
    report::write(&file(".csv"), &report::csv(table, results))?;
    report::write(
        &file(".log"),
        &report::ompl_log(&format!("hrrtc {name}"), table, results, cap, total),
    )?;
    report::write(&file(".md"), &report::table(title, table, &summaries, cap))?;
    shard::write_runs(args, table, results, total, &file(".runs.json"))?;
    if matches!(args.table(), Table::One | Table::Three) {
        let scene = table[0].scene;
        for (suffix, what, time) in [("_time.svg", "time", true), ("_nodes.svg", "nodes", false)] {
            report::write(
                &file(suffix),
                &report::alpha_plot(
                    &format!("{scene}: {what} against α"),
                    table,
                    &summaries,
                    time,
                ),
            )?;
        }
    }
    Ok(())
}
