//! `redrock-sim config`: prints the effective configuration, or the table of every setting.

use std::process::ExitCode;

use redrock_schemas::config::settings::markdown_table;

use super::ConfigFlags;

/// Arguments of `config`.
#[derive(Debug, clap::Args)]
pub struct ConfigArgs {
    /// Print the table of every setting instead (key, default, valid values, what it is, the
    /// value before it existed), in Markdown: the table of docs/settings.md.
    #[arg(long)]
    table: bool,
    #[command(flatten)]
    source: ConfigFlags,
}

/// Prints the effective config as TOML (or, with `--table`, the settings table with its
/// defaults) to stdout.
pub fn run(args: &ConfigArgs) -> anyhow::Result<ExitCode> {
    let cfg = args.source.source().load()?;
    let text = if args.table {
        markdown_table(&cfg.to_toml())
    } else {
        cfg.to_toml()
    };
    redrock_schemas::exit::print(&text)?;
    Ok(ExitCode::SUCCESS)
}
