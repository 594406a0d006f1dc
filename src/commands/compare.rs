//! `hrrtc compare`: two rows of `hrrtc bench` CSV files set against each
//! other: solved counts, medians and quartiles, the Mann–Whitney U test and
//! its effect size. A run not solved within the cap counts at the cap, so
//! unsolved runs rank as the slowest, tied.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use hrrtc_core::stats::{mann_whitney, quantile};

#[derive(clap::Args)]
pub struct Args {
    /// The CSV of the first row (`hrrtc bench` writes one per table).
    #[arg(long)]
    csv: PathBuf,
    /// The first row's label, as in the CSV's `scenario` column.
    #[arg(long)]
    a: String,
    /// The CSV of the second row, when not the same file.
    #[arg(long)]
    csv_b: Option<PathBuf>,
    /// The second row's label.
    #[arg(long)]
    b: String,
    /// The column compared.
    #[arg(long, default_value = "time_s")]
    column: String,
}

/// A column's values, and how many runs solved, for the runs of `label`.
fn values(file: &PathBuf, label: &str, column: &str) -> anyhow::Result<(Vec<f64>, usize)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().context("an empty CSV")?.split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("{} has no column {name}", file.display()))
    };
    let (value, solved) = (col(column)?, col("solved")?);
    let quoted = format!("\"{label}\",");
    let (mut out, mut ok) = (Vec::new(), 0);
    for line in lines.filter(|l| l.starts_with(&quoted)) {
        let fields: Vec<&str> = line[quoted.len()..].split(',').collect();
        // Fields after the quoted label, which may hold commas.
        let at = |i: usize| fields.get(i - 1).copied().unwrap_or("");
        out.push(
            at(value)
                .parse::<f64>()
                .with_context(|| format!("{column} of {line}"))?,
        );
        ok += usize::from(at(solved) == "true");
    }
    if out.is_empty() {
        bail!("no runs of {label:?} in {}", file.display());
    }
    Ok((out, ok))
}

fn spread(x: &[f64]) -> String {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    format!(
        "{:.2} [{:.2}–{:.2}]",
        quantile(&s, 0.5),
        quantile(&s, 0.25),
        quantile(&s, 0.75)
    )
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let (a, solved_a) = values(&args.csv, &args.a, &args.column)?;
    let (b, solved_b) = values(
        args.csv_b.as_ref().unwrap_or(&args.csv),
        &args.b,
        &args.column,
    )?;
    println!(
        "{}: {} runs, {} solved, {} median [IQR] {}",
        args.a,
        a.len(),
        solved_a,
        args.column,
        spread(&a)
    );
    println!(
        "{}: {} runs, {} solved, {} median [IQR] {}",
        args.b,
        b.len(),
        solved_b,
        args.column,
        spread(&b)
    );
    match mann_whitney(&a, &b) {
        Some(m) => println!(
            "Mann–Whitney U = {:.1}, z = {:.2}, p = {:.3e} (two-sided); rank-biserial r = {:+.2} \
             (positive: the first row's values are larger)",
            m.u, m.z, m.p, m.rank_biserial
        ),
        None => println!("no test: every value is the same"),
    }
    Ok(ExitCode::SUCCESS)
}
