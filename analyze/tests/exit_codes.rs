//! The README's exit codes at the process boundary of `redrock-analyze` itself (the umbrella's
//! are in the workspace's `tests/redrock_exit_codes.rs`): 0 success, 2 usage error, 3 input read only
//! in part, and a reader that closes stdout early is not an error.

use std::ffi::OsStr;
use std::process::Command;

use redrock_schemas::exit::run_with_closed_stdout;

#[test]
fn redrock_analyze_follows_the_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let (run, cut) = redrock_schemas::synthetic::run_and_cut(dir.path(), 200).unwrap();
    let analyze = || Command::new(env!("CARGO_BIN_EXE_redrock-analyze"));
    let code = |args: &[&OsStr]| analyze().args(args).output().unwrap().status.code();
    let (summary, roles) = (OsStr::new("summary"), OsStr::new("roles"));

    assert_eq!(code(&[summary, run.as_os_str()]), Some(0));
    assert_eq!(code(&[summary, OsStr::new("/nowhere/at/all")]), Some(2));
    assert_eq!(code(&[summary, OsStr::new("--no-such-flag")]), Some(2));
    assert_eq!(code(&[summary, cut.as_os_str()]), Some(3));
    assert_eq!(code(&[roles, cut.as_os_str()]), Some(3));
    // `summary | head -0`: stdout closed before the first line is written.
    let o = run_with_closed_stdout(analyze().args([summary, run.as_os_str()])).unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(0) && !stderr.contains("panicked"),
        "{stderr}"
    );
}
