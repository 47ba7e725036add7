//! `redrock-sim config`: prints the effective configuration.

use std::process::ExitCode;

use super::ConfigSource;

/// Arguments of `config`.
#[derive(Debug, clap::Args)]
pub struct ConfigArgs {
    #[command(flatten)]
    source: ConfigSource,
}

/// Prints the effective config as TOML to stdout.
pub fn run(args: &ConfigArgs) -> anyhow::Result<ExitCode> {
    let cfg = args.source.load()?;
    redrock_schemas::exit::print(&cfg.to_toml())?;
    Ok(ExitCode::SUCCESS)
}
