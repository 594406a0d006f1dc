//! `hrrtc bench`: regenerate the paper's tables with simulated operators.
//!
//! Every row of a table runs over several seeds in lockstep (the arm, the
//! operator and the planner on one virtual clock, see
//! `experiments::lockstep`), two runs at a time. The table is printed in the
//! paper's columns with success and spread, and written as CSV, as an OMPL
//! benchmark log and, for the α tables, as SVG plots.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::Context;
use hrrtc_arm::ArmWorld;
use hrrtc_core::scene::Scene;

use crate::experiments::lockstep::{self, Operator, RunConfig, RunResult};
use crate::experiments::report;
use crate::experiments::scenarios::{rows, Table};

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
    /// Directory of the scene files.
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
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
    if let Some(a) = args.alpha {
        table.retain(|r| (r.alpha - a).abs() < 1e-9);
        if table.is_empty() {
            anyhow::bail!("no row of this table has α = {a}");
        }
    }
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
        for _ in 0..args.jobs.max(1) {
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
                };
                match lockstep::run(&cfg) {
                    Ok(r) => {
                        eprintln!(
                            "[{:>4}/{}] {} α={} seed {seed}: {} in {:.1} s (virtual), {} nodes, {:.1} s CPU",
                            k + 1,
                            jobs.len(),
                            row.label,
                            row.alpha,
                            if r.solved { "solved" } else { "NOT solved" },
                            r.time_s,
                            r.nodes,
                            r.cpu_s
                        );
                        results.lock().expect("results").get_mut(i).expect("row").push((seed, r));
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
    let name = match args.table {
        Table::One => "table1",
        Table::Two => "table2",
        Table::Three => "table3",
        Table::Ablation => "ablation",
        Table::Smoke => "smoke",
    };
    let title = format!(
        "{name}: {} seeds, cap {cap} s, {} planner iterations per 1 ms tick",
        seeds,
        lockstep::ITERATIONS_PER_TICK
    );
    println!("{}", report::table(&title, &table, &summaries, cap));
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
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
    eprintln!(
        "wrote {}/{name}.{{csv,log,md}} in {total:.0} s",
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
