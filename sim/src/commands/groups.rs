//! `redrock-sim groups`: lists the heuristic group types.

use std::process::ExitCode;

use crate::groups::GROUP_TYPES;

/// Arguments of `groups`.
#[derive(Debug, clap::Args)]
pub struct GroupsArgs {
    /// Number of explorers to round shares for.
    #[arg(long, default_value_t = 100)]
    agents: u32,
}

fn frac((n, d): (u32, u32)) -> String {
    if n == 0 {
        "0".to_owned()
    } else if n == d {
        "1".to_owned()
    } else {
        format!("{n}/{d}")
    }
}

/// Prints one line per group type.
pub fn run(args: &GroupsArgs) -> anyhow::Result<ExitCode> {
    redrock_schemas::outln!(
        "{:<4} {:>5} {:>5} {:>5}  {:>9} {:>10} {:>13}  {:<11} {:<11}",
        "type",
        "DP",
        "EP",
        "CP",
        "detectors",
        "evaluators",
        "communicators",
        "paper",
        "rule(>50%)"
    )?;
    for g in &GROUP_TYPES {
        let [d, e, c] = g.counts(args.agents.max(1));
        let den = g.detectors.1 * g.evaluators.1;
        let cp = (
            den - g.detectors.0 * g.evaluators.1 - g.evaluators.0 * g.detectors.1,
            den,
        );
        let reduce = |(n, d): (u32, u32)| {
            let g = gcd(n, d).max(1);
            (n / g, d / g)
        };
        let label = |s: bool| if s { "specialized" } else { "non-spec." };
        redrock_schemas::outln!(
            "{:<4} {:>5} {:>5} {:>5}  {:>9} {:>10} {:>13}  {:<11} {:<11}",
            g.name,
            frac(g.detectors),
            frac(g.evaluators),
            frac(reduce(cp)),
            d,
            e,
            c,
            label(g.paper_specialized),
            label(g.specialized_by_rule(args.agents.max(1))),
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}
