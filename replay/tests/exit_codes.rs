//! The README's exit codes at the process boundary of `redrock-replay` itself (the umbrella's
//! are in the workspace's `tests/redrock_exit_codes.rs`): 0 success, 2 usage error, 3 input read only
//! in part, and a reader that closes stdout early is not an error.

use std::ffi::OsStr;
use std::process::Command;

use redrock_schemas::exit::run_with_closed_stdout;

#[test]
fn redrock_replay_follows_the_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let (run, cut) = redrock_schemas::synthetic::run_and_cut(dir.path(), 100).unwrap();
    let not_mcap = dir.path().join("notes.txt");
    std::fs::write(&not_mcap, "not a run").unwrap();
    let replay = || Command::new(env!("CARGO_BIN_EXE_redrock-replay"));
    let code = |args: &[&OsStr]| replay().args(args).output().unwrap().status.code();
    let out = |name: &str| dir.path().join(name).into_os_string();
    let o = OsStr::new("-o");

    assert_eq!(code(&[run.as_os_str(), o, &out("out.rrd")]), Some(0));
    assert!(dir.path().join("out.rrd").is_file());
    assert_eq!(code(&[not_mcap.as_os_str()]), Some(2));
    assert_eq!(code(&[OsStr::new("/nowhere/run.mcap")]), Some(2));
    assert_eq!(
        code(&[run.as_os_str(), OsStr::new("--stride"), OsStr::new("0")]),
        Some(2)
    );
    assert_eq!(code(&[cut.as_os_str(), o, &out("cut.rrd")]), Some(3));
    // stdout closed before the recording's path is printed: the replay is still done.
    let piped = run_with_closed_stdout(replay().args([run.as_os_str(), o, &out("piped.rrd")]));
    let piped = piped.unwrap();
    let stderr = String::from_utf8_lossy(&piped.stderr);
    assert!(
        piped.status.code() == Some(0) && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(dir.path().join("piped.rrd").is_file());
}
