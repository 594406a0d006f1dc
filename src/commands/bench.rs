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

use std::path::PathBuf;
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
use crate::experiments::scenarios::{rows, with_person, Table, Who};

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, value_enum)]
    table: Table,
    /// Seeds per row (seeds 1..=N).
    #[arg(long, default_value_t = 10)]
    seeds: u64,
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
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let (seeds, cap) = if args.quick {
        (2, 30.0)
    } else {
        (args.seeds.max(1), args.cap)
    };
    if !(cap.is_finite() && cap > 0.0) {
        anyhow::bail!("--cap must be a positive number of seconds");
    }
    let mut table = rows(args.table);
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
    let table_name = match args.table {
        Table::One => "table1",
        Table::Two => "table2",
        Table::Three => "table3",
        Table::Ablation => "ablation",
        Table::Meshes => "meshes",
        Table::Smoke => "smoke",
        Table::OperatorAlone => "operator_alone",
        Table::Person => "person",
        Table::PersonCompare => "person_compare",
    };
    let mut table_name = match args.operator {
        Who::Table => table_name.to_string(),
        Who::Person => format!("{table_name}_person"),
    };
    if !args.rows.is_empty() {
        table_name += "_rows";
    }
    let (name, title) = if args.realtime {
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
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    // Each run's line is on disk as soon as the run ends, so an interrupted
    // table loses only the runs in progress.
    let partial = args.out.join(format!("{name}.partial.csv"));
    let jobs_at_once = if args.realtime { 1 } else { args.jobs.max(1) };
    // Scenes and their arm worlds (distance fields) are built once.
    let mut scenes: Vec<(&str, Arc<Scene>, Arc<ArmWorld>)> = Vec::new();
    for r in &table {
        if !scenes.iter().any(|s| s.0 == r.scene) {
            let scene = Arc::new(Scene::load(args.scenes.join(format!("{}.toml", r.scene)))?);
            let world = Arc::new(
                ArmWorld::build(&scene)
                    .with_context(|| format!("distance field of {}", r.scene))?,
            );
            scenes.push((r.scene, scene, world));
        }
    }
    let jobs: Vec<(usize, u64)> = (0..table.len())
        .flat_map(|i| (1..=seeds).map(move |s| (i, s)))
        .collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Vec<(u64, RunResult)>>> = Mutex::new(vec![Vec::new(); table.len()]);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let started = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..jobs_at_once {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(i, seed)) = jobs.get(k) else { break };
                let row = &table[i];
                let (_, scene, world) = scenes.iter().find(|x| x.0 == row.scene).expect("scene loaded");
                let cfg = RunConfig {
                    scene: scene.clone(),
                    world: (row.operator != Operator::None).then(|| world.clone()),
                    planner: row.planner.clone(),
                    operator: row.operator,
                    seed,
                    cap,
                    keep_first_plane: row.keep_first_plane,
                    iterations_per_tick: args.iterations_per_tick,
                };
                let outcome = if args.realtime {
                    let file = args.scenes.join(format!("{}.toml", row.scene));
                    realtime::run(row, &file, scene, world, seed, cap)
                } else {
                    lockstep::run(&cfg)
                };
                match outcome {
                    Ok(r) => {
                        eprintln!(
                            "[{:>4}/{}] {} α={} seed {seed}: {} in {:.1} s ({}), {} nodes, {:.1} s CPU",
                            k + 1,
                            jobs.len(),
                            row.label,
                            row.alpha,
                            if r.solved { "solved" } else { "NOT solved" },
                            r.time_s,
                            if args.realtime { "wall clock" } else { "virtual" },
                            r.nodes,
                            r.cpu_s
                        );
                        let mut all = results.lock().expect("results");
                        all.get_mut(i).expect("row").push((seed, r));
                        if let Err(e) = report::write(&partial, &report::csv(&table, &all)) {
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
    let total = started.elapsed().as_secs_f64();
    let mut results = results.into_inner().expect("results");
    for r in &mut results {
        r.sort_by_key(|x| x.0);
    }
    let summaries: Vec<_> = results
        .iter()
        .map(|r| report::summarize(&r.iter().map(|x| x.1.clone()).collect::<Vec<_>>()))
        .collect();
    println!("{}", report::table(&title, &table, &summaries, cap));
    report::write(
        &args.out.join(format!("{name}.csv")),
        &report::csv(&table, &results),
    )?;
    report::write(
        &args.out.join(format!("{name}.log")),
        &report::ompl_log(&format!("hrrtc {name}"), &table, &results, cap, total),
    )?;
    report::write(
        &args.out.join(format!("{name}.md")),
        &report::table(&title, &table, &summaries, cap),
    )?;
    if matches!(args.table, Table::One | Table::Three) {
        let scene = table[0].scene;
        report::write(
            &args.out.join(format!("{name}_time.svg")),
            &report::alpha_plot(
                &format!("{scene}: time against α"),
                &table,
                &summaries,
                true,
            ),
        )?;
        report::write(
            &args.out.join(format!("{name}_nodes.svg")),
            &report::alpha_plot(
                &format!("{scene}: nodes against α"),
                &table,
                &summaries,
                false,
            ),
        )?;
    }
    // The whole table is written: the partial file has served.
    let _ = std::fs::remove_file(&partial);
    eprintln!(
        "wrote {}/{name}.{{csv,log,md}} in {total:.0} s",
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
