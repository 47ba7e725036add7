//! The README's exit codes at the process boundary of `redrock-sim` itself (the umbrella's
//! are in the workspace's `tests/redrock_exit_codes.rs`): 0 success, 2 usage error, 3 an experiment
//! that is not complete, and a reader that closes stdout early is not an error.

use std::ffi::OsStr;
use std::process::Command;

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_redrock-sim"))
}

#[test]
fn redrock_sim_follows_the_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("exp");
    let code = |args: &[&OsStr]| sim().args(args).output().unwrap().status.code();
    let os = OsStr::new;

    assert_eq!(code(&[os("groups")]), Some(0));
    assert_eq!(code(&[os("run"), os("--group"), os("ZZ")]), Some(2));
    assert_eq!(
        code(&[os("config"), os("--set"), os("agents.count=0")]),
        Some(2)
    );
    assert_eq!(
        code(&[os("experiment"), os("status"), dir.path().as_os_str()]),
        Some(2)
    );
    // Half of a small grid (one of two shards): the experiment is not complete, exit 3.
    let o = sim()
        .args([
            os("experiment"),
            os("--preset"),
            os("smoke"),
            os("--methods"),
        ])
        .args([
            os("heuristic"),
            os("--structures"),
            os("1"),
            os("--runs"),
            os("1"),
        ])
        .args([
            os("--shard"),
            os("1/2"),
            os("--set"),
            os("simulation.iterations=20"),
        ])
        .arg("--out")
        .arg(&exp)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        code(&[os("experiment"), os("status"), exp.as_os_str()]),
        Some(3)
    );

    // `groups | head -0`: stdout closed before the first line is written.
    for args in ["groups", "config"] {
        let o = redrock_schemas::exit::run_with_closed_stdout(sim().arg(args)).unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.code() == Some(0) && !stderr.contains("panicked"),
            "{args}: {stderr}"
        );
    }
}
