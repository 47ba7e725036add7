//! `redrock-analyze cycle RUN.mcap...`: where each delivered rock's time goes in a run's
//! test simulation (see [`crate::cycle`]).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use redrock_schemas::RunSource;

use crate::cycle::{Cycle, CycleError, Spread, cycle};
use crate::error::{Exit, UsageError};

/// Arguments of `cycle`.
#[derive(Debug, clap::Args)]
pub struct CycleArgs {
    /// Run files (recorded with events; frames add the detection times).
    #[arg(required = true, num_args = 1..)]
    files: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = CycleFormat::Table)]
    format: CycleFormat,
}

/// Output format of `cycle`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CycleFormat {
    /// A table per run, for people.
    Table,
    /// One JSON array, for tools.
    Json,
}

fn spread(s: Option<&Spread>) -> String {
    match s {
        Some(Spread {
            n,
            median: Some(m),
            p90: Some(p),
        }) => format!("median {m}, p90 {p} ({n} rocks)"),
        Some(s) => format!("- ({} rocks)", s.n),
        None => "- (no frames recorded)".to_owned(),
    }
}

/// One run's decomposition as a table.
#[must_use]
pub fn table(c: &Cycle) -> String {
    let name = if c.group.is_empty() {
        c.method.clone()
    } else {
        format!("{} {}", c.method, c.group)
    };
    let mut t = format!(
        "{}: {name}, structure {}, test RRVG {} of {} valued rocks ({} deliveries)\n",
        c.file, c.structure, c.rrvg, c.valued_rocks, c.delivered
    );
    let share = |k: usize| {
        if c.delivered == 0 {
            0.0
        } else {
            100.0 * k as f64 / c.delivered as f64
        }
    };
    let (label, missing) = match c.detection_source {
        "detection events" => (
            "detection -> evaluation (iterations)",
            "without their detection event",
        ),
        _ => (
            "detection -> evaluation, upper bound",
            "not found in the frames",
        ),
    };
    let rows = [
        (
            label.to_owned(),
            format!(
                "{}; {} {missing}; {} evaluated by another agent than their detector",
                spread(c.detection_to_evaluation.as_ref()),
                c.detection_not_found,
                c.evaluated_by_another
            ),
        ),
        (
            "evaluation -> delivery (iterations)".to_owned(),
            spread(Some(&c.evaluation_to_delivery)),
        ),
        (
            "delivered".to_owned(),
            format!(
                "{} direct by the evaluator ({:.1}%), {} relayed ({:.1}%), {:.2} agents between evaluator and lander on average",
                c.direct,
                share(c.direct),
                c.relayed,
                share(c.relayed),
                c.mean_hops
            ),
        ),
        (
            "base within the lander's range".to_owned(),
            format!(
                "{:.1}% of the cells{}",
                100.0 * c.base_in_range,
                c.valued_in_range.map_or(String::new(), |v| format!(
                    ", {:.1}% of the valued rocks",
                    100.0 * v
                ))
            ),
        ),
    ];
    for (k, v) in rows {
        let _ = writeln!(t, "  {k:<38} {v}");
    }
    let st = &c.stranded;
    let _ = writeln!(
        t,
        "  {:<38} {} of {} evaluated valued rocks ({:.1}%), {} of them within the lander's range",
        "evaluated, never delivered",
        st.never_delivered,
        st.evaluated,
        if st.evaluated == 0 {
            0.0
        } else {
            100.0 * st.never_delivered as f64 / st.evaluated as f64
        },
        st.within_range
    );
    if !st.by_distance.is_empty() {
        let bins: Vec<String> = st
            .by_distance
            .iter()
            .map(|b| format!("{}-{}: {}", b.from_voxels, b.to_voxels, b.rocks))
            .collect();
        let _ = writeln!(
            t,
            "    {:<36} {}",
            "by distance from the lander (voxels)",
            bins.join(", ")
        );
    }
    if let Some(p) = c.per_rock {
        t.push_str("  agent-iterations per delivered rock:\n");
        for (k, v) in [
            ("detect", p.detect),
            ("evaluate (chosen)", p.evaluate_chosen),
            ("evaluate (committed flight)", p.evaluate_committed),
            ("communicate (chosen)", p.communicate),
            ("move", p.moves),
            ("recharge", p.recharge),
            ("idle", p.idle),
            (
                "automatic sends (beside an activity)",
                p.auto_communications,
            ),
        ] {
            let _ = writeln!(t, "    {k:<38} {v:>8.1}");
        }
    }
    t
}

/// Prints the decomposition of every file.
pub fn run(args: &CycleArgs) -> anyhow::Result<ExitCode> {
    for f in &args.files {
        if !f.is_file() {
            return Err(UsageError(format!("{}: no such file", f.display())).into());
        }
    }
    let mut out = Vec::new();
    let mut damaged = false;
    for f in &args.files {
        let (c, warnings) = cycle(&RunSource::from(f)).map_err(|e| match e {
            // A file of another kind, or without what the decomposition needs: the user's
            // input, exit 2.
            CycleError::Missing { ref lost, .. } if !lost.is_empty() => {
                anyhow::Error::new(crate::error::PartialError {
                    warnings: lost.clone(),
                    message: e.to_string(),
                })
            }
            CycleError::Missing { .. } => anyhow::Error::new(UsageError(e.to_string())),
            CycleError::Read(r) => anyhow::Error::new(crate::ingest::IngestError::Read(r)),
        })?;
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        damaged |= !warnings.is_empty();
        out.push(c);
    }
    match args.format {
        CycleFormat::Json => redrock_schemas::outln!("{}", serde_json::to_string_pretty(&out)?)?,
        CycleFormat::Table => {
            for c in &out {
                redrock_schemas::outln!("{}", table(c))?;
            }
        }
    }
    Ok(if damaged {
        ExitCode::from(Exit::Partial)
    } else {
        ExitCode::SUCCESS
    })
}
