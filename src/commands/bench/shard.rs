//! A table in parts, for a cluster: `--shard K/N` runs the (row, seed) runs
//! numbered K−1, K−1+N, K−1+2N, ... of the table's list (rows in order,
//! seeds in order), so N jobs of a Slurm array or GNU parallel split it
//! evenly and deterministically; every run, sharded or not, leaves its
//! results in `NAME.runs.json` beside the table. `hrrtc bench merge` reads
//! the parts' files, checks that they are the same table's (the same bench
//! options) and that together they hold each run exactly once, and writes
//! the table's CSV, OMPL log and Markdown as one run of the whole would.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::str::FromStr;

use anyhow::{bail, Context};
use clap::Parser;

use super::{name_and_title, seeds_and_cap, select_rows, write_table, Args, Runs};
use crate::experiments::lockstep::RunResult;
use crate::experiments::scenarios::Row;

/// Part `k` of `n` (1 ≤ k ≤ n).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("{s:?}: a shard is K/N with 1 ≤ K ≤ N, e.g. 3/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

/// The runs to make: every (row, seed) of the table in order, the seeds
/// `only_seeds` keeps, and of them this shard's.
pub fn jobs(
    rows: usize,
    seeds: u64,
    only_seeds: &[u64],
    shard: Option<Shard>,
) -> Vec<(usize, u64)> {
    (0..rows)
        .flat_map(|i| (1..=seeds).map(move |s| (i, s)))
        .filter(|(_, s)| only_seeds.is_empty() || only_seeds.contains(s))
        .enumerate()
        .filter(|(j, _)| shard.is_none_or(|s| j % s.n == s.k - 1))
        .map(|(_, job)| job)
        .collect()
}

#[derive(clap::Subcommand)]
pub enum MergeCommand {
    /// Join the `.runs.json` files of a table's shards into the table.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Directory for the table's files.
    #[arg(long, default_value = "bench-results")]
    out: PathBuf,
    /// The shards' `NAME_shardKofN.runs.json` files, all N of them.
    #[arg(required = true)]
    files: Vec<PathBuf>,
}

/// What a bench run leaves for `merge`.
#[derive(serde::Serialize, serde::Deserialize)]
struct RunsFile {
    format: u32,
    /// The bench options, as given, less `--shard`, `--out` and `--jobs`:
    /// the shards of one table have the same.
    command: Vec<String>,
    shard: Option<Shard>,
    /// Wall-clock seconds the shard took.
    total_s: f64,
    runs: Vec<SavedRun>,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct SavedRun {
    /// The row's number in the table (labels repeat across α) and label.
    row: usize,
    label: String,
    seed: u64,
    result: RunResult,
}

const FORMAT: u32 = 1;

/// This process's bench options, less those that do not change the table.
pub(super) fn command() -> Vec<String> {
    let all: Vec<String> = std::env::args().collect();
    let from = all
        .iter()
        .position(|a| a == "bench")
        .map_or(all.len(), |i| i + 1);
    let mut out = Vec::new();
    let mut skip_value = false;
    for a in &all[from..] {
        if skip_value {
            skip_value = false;
            continue;
        }
        let name = a.split('=').next().unwrap_or("");
        if matches!(name, "--shard" | "--out" | "--jobs") {
            skip_value = !a.contains('=');
            continue;
        }
        out.push(a.clone());
    }
    out
}

/// Writes the runs of this bench (a shard or the whole) to `file`.
pub(super) fn write_runs(
    args: &Args,
    table: &[Row],
    results: &Runs,
    total_s: f64,
    file: &Path,
) -> anyhow::Result<()> {
    let runs = table
        .iter()
        .zip(results)
        .enumerate()
        .flat_map(|(i, (row, runs))| {
            runs.iter().map(move |(seed, result)| SavedRun {
                row: i,
                label: row.label.clone(),
                seed: *seed,
                result: result.clone(),
            })
        })
        .collect();
    let saved = RunsFile {
        format: FORMAT,
        command: args.command.clone(),
        shard: args.shard,
        total_s,
        runs,
    };
    let text = serde_json::to_string(&saved).context("the runs as JSON")?;
    crate::experiments::report::write(file, &text)
}

/// `bench` parsed again from a shard's options.
#[derive(Parser)]
struct Again {
    #[command(flatten)]
    args: Args,
}

/// `hrrtc bench merge`.
pub(super) fn merge(m: &MergeArgs) -> anyhow::Result<ExitCode> {
    let parts: Vec<RunsFile> = m
        .files
        .iter()
        .map(|f| {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            let part: RunsFile = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a bench runs file", f.display()))?;
            if part.format != FORMAT {
                bail!(
                    "{}: runs file format {}, this hrrtc reads {FORMAT}",
                    f.display(),
                    part.format
                );
            }
            Ok(part)
        })
        .collect::<anyhow::Result<_>>()?;
    check_parts(&parts, &m.files)?;
    let command = &parts[0].command;
    let again =
        Again::try_parse_from(std::iter::once("bench".to_string()).chain(command.iter().cloned()))
            .with_context(|| format!("the shards' options {command:?}"))?;
    let mut args = again.args;
    args.out = m.out.clone();
    args.command = command.clone();
    let (seeds, cap) = seeds_and_cap(&args)?;
    let table = select_rows(&args)?;
    let (name, title) = name_and_title(&args, seeds, cap);
    let results = gather(
        &parts,
        &table,
        &super::shard::jobs(table.len(), seeds, &args.only_seeds, None),
    )?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let total: f64 = parts.iter().map(|p| p.total_s).sum();
    write_table(&args, &table, &results, &name, &title, cap, total)?;
    eprintln!(
        "merged {} shards into {}/{name}.{{csv,log,md}}",
        parts.len(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The parts are one table's shards, each once, all of them.
fn check_parts(parts: &[RunsFile], files: &[PathBuf]) -> anyhow::Result<()> {
    let first = &parts[0];
    for (p, f) in parts.iter().zip(files) {
        if p.command != first.command {
            bail!(
                "{} is another table's: options {:?}, not {:?}",
                f.display(),
                p.command,
                first.command
            );
        }
    }
    let n = match first.shard {
        Some(s) => s.n,
        None if parts.len() == 1 => return Ok(()),
        None => bail!(
            "{}: a whole table's runs, not a shard's",
            files[0].display()
        ),
    };
    let mut seen = vec![false; n];
    for (p, f) in parts.iter().zip(files) {
        let Some(s) = p.shard.filter(|s| s.n == n && (1..=n).contains(&s.k)) else {
            bail!("{}: not one of {n} shards", f.display());
        };
        if std::mem::replace(&mut seen[s.k - 1], true) {
            bail!("shard {}/{n} given twice", s.k);
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !seen[k - 1])
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        bail!("missing shards: {}", missing.join(", "));
    }
    Ok(())
}

/// The runs of every part, by row and seed, each of the table's runs
/// exactly once.
fn gather(parts: &[RunsFile], table: &[Row], jobs: &[(usize, u64)]) -> anyhow::Result<Runs> {
    let mut results: Runs = vec![Vec::new(); table.len()];
    for run in parts.iter().flat_map(|p| &p.runs) {
        let i = run.row;
        if table.get(i).is_none_or(|r| r.label != run.label) {
            bail!(
                "a run of row {i} {:?}, which this table does not have",
                run.label
            );
        }
        if results[i].iter().any(|(s, _)| *s == run.seed) {
            bail!("row {i} {:?} seed {} is in two shards", run.label, run.seed);
        }
        results[i].push((run.seed, run.result.clone()));
    }
    for &(i, seed) in jobs {
        if !results[i].iter().any(|(s, _)| *s == seed) {
            bail!("row {:?} seed {seed}: no shard ran it", table[i].label);
        }
    }
    for r in &mut results {
        r.sort_by_key(|x| x.0);
    }
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_runs_evenly_each_once() {
        let all = jobs(3, 10, &[], None);
        assert_eq!(all.len(), 30);
        let mut joined: Vec<(usize, u64)> = (1..=4)
            .flat_map(|k| jobs(3, 10, &[], Some(Shard { k, n: 4 })))
            .collect();
        joined.sort();
        let mut sorted = all.clone();
        sorted.sort();
        assert_eq!(joined, sorted);
        for k in 1..=4 {
            let len = jobs(3, 10, &[], Some(Shard { k, n: 4 })).len();
            assert!((7..=8).contains(&len), "{len}");
        }
    }

    #[test]
    fn a_shard_is_k_of_n() {
        assert_eq!("3/8".parse(), Ok(Shard { k: 3, n: 8 }));
        for bad in ["0/8", "9/8", "3", "a/b", "3/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
