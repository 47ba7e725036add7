//! `redrock-analyze compare EXPERIMENT_DIR... --out DIR`: experiments side by side
//! (`compare.md`, `compare.csv`, `compare.svg`).

use std::path::PathBuf;
use std::process::ExitCode;

use polars::prelude::{Column, CsvWriter, DataFrame, SerWriter};

use crate::claims::Options;
use crate::compare;
use crate::error::{Exit, UsageError};
use crate::plots::{Effect, effect_chart};
use crate::runs::read_rows;

/// Arguments of `compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Experiment directories (or run files); a directory holding several configurations
    /// counts as one experiment per configuration.
    #[arg(required = true, num_args = 1..)]
    inputs: Vec<PathBuf>,
    /// Directory for compare.md, compare.csv and compare.svg.
    #[arg(long)]
    out: PathBuf,
    /// C3's equivalence margin (TOST), as a fraction of the specialized heuristic's mean.
    #[arg(long, default_value_t = 0.1, value_parser = super::report::margin)]
    equivalence_margin: f64,
}

fn claims_frame(experiments: &[compare::Experiment]) -> anyhow::Result<DataFrame> {
    let pairs: Vec<(&compare::Experiment, &crate::claims::ClaimResult)> = experiments
        .iter()
        .flat_map(|e| e.claims.iter().map(move |c| (e, c)))
        .collect();
    let text =
        |name: &str, f: &dyn Fn(&compare::Experiment, &crate::claims::ClaimResult) -> String| {
            Column::new(
                name.into(),
                pairs.iter().map(|(e, c)| f(e, c)).collect::<Vec<_>>(),
            )
        };
    let num = |name: &str, f: &dyn Fn(&crate::claims::ClaimResult) -> Option<f64>| {
        Column::new(
            name.into(),
            pairs.iter().map(|(_, c)| f(c)).collect::<Vec<_>>(),
        )
    };
    Ok(DataFrame::new(
        pairs.len(),
        vec![
            text("claim", &|_, c| c.id.to_owned()),
            text("experiment", &|e, _| e.name.clone()),
            text("verdict", &|_, c| c.verdict.word().to_owned()),
            num("d_z", &|c| c.effect.map(|x| x.d_z)),
            num("d_z_low_90", &|c| c.effect.map(|x| x.d_z_interval.0)),
            num("d_z_high_90", &|c| c.effect.map(|x| x.d_z_interval.1)),
            num("mean_difference", &|c| c.effect.map(|x| x.mean)),
            num("p_value", &|c| c.p_value),
        ],
    )?)
}

/// Writes the comparison of the experiments in the inputs.
pub fn run(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    let options = Options {
        equivalence_margin: args.equivalence_margin,
    };
    let mut sources = Vec::new();
    let mut problems = 0;
    for input in &args.inputs {
        let (rows, p) = read_rows(std::slice::from_ref(input), None)?;
        problems += p;
        if rows.is_empty() {
            return Err(UsageError(format!("{}: no runs to compare", input.display())).into());
        }
        sources.push((input.display().to_string(), rows));
    }
    let experiments = compare::experiments(sources, options);
    if experiments.len() < 2 {
        return Err(UsageError(
            "compare needs at least two experiments (directories of different configurations)"
                .to_owned(),
        )
        .into());
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| UsageError(format!("--out {}: {e}", args.out.display())))?;
    std::fs::write(
        args.out.join("compare.md"),
        compare::markdown(&experiments, options),
    )?;
    let mut df = claims_frame(&experiments)?;
    CsvWriter::new(std::fs::File::create(args.out.join("compare.csv"))?)
        .include_header(true)
        .finish(&mut df)?;
    // Rows grouped by claim, C1 at the top (plot rows count from the bottom).
    let claims = experiments.first().map_or(0, |e| e.claims.len());
    let effects: Vec<Effect> = (0..claims)
        .rev()
        .flat_map(|c| {
            experiments
                .iter()
                .enumerate()
                .rev()
                .filter_map(move |(k, e)| {
                    let claim = &e.claims[c];
                    claim.effect.map(|x| Effect {
                        label: format!("{} · {}", claim.id, e.name),
                        series: k,
                        g: (x.d_z, x.d_z_interval.0, x.d_z_interval.1),
                    })
                })
        })
        .collect();
    let legend: Vec<String> = experiments.iter().map(|e| e.name.clone()).collect();
    effect_chart(
        &args.out.join("compare.svg"),
        "Claims C1-C3: effect sizes per experiment",
        &effects,
        &legend,
    )?;
    redrock_schemas::outln!("{}", args.out.join("compare.md").display())?;
    Ok(if problems > 0 {
        ExitCode::from(Exit::Partial)
    } else {
        ExitCode::SUCCESS
    })
}
