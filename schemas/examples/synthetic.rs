//! Writes a synthetic run file (see `redrock_schemas::synthetic`), for benchmarks of the
//! readers at sizes the simulator would take long to produce.
//!
//! `cargo run --release -p redrock-schemas --example synthetic -- OUT.mcap ITERATIONS [EPOCHS] [summaries]`

use std::path::PathBuf;
use std::process::ExitCode;

use redrock_schemas::synthetic::{SyntheticRun, write};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: synthetic OUT.mcap ITERATIONS [EPOCHS] [summaries]";
    let (Some(out), Some(iterations)) = (args.first(), args.get(1).and_then(|s| s.parse().ok()))
    else {
        eprintln!("{usage}");
        return ExitCode::from(2);
    };
    let epochs = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let spec = SyntheticRun {
        iterations,
        epochs,
        frames: args.get(3).map(String::as_str) != Some("summaries"),
        ..SyntheticRun::default()
    };
    match write(&PathBuf::from(out), &spec) {
        Ok(path) => {
            println!("{}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
