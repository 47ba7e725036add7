//! The README's exit codes at the process boundary of `redrock-replay` itself (the umbrella's
//! are in the workspace's `tests/exit_codes.rs`): 0 success, 2 usage error, 3 input read only
//! in part, and a reader that closes stdout early is not an error.

use std::ffi::OsStr;
use std::process::{Command, Stdio};

use redrock_schemas::synthetic::{SyntheticRun, write};

fn replay() -> Command {
    Command::new(env!("CARGO_BIN_EXE_redrock-replay"))
}

#[test]
fn redrock_replay_follows_the_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let spec = SyntheticRun {
        agents: 10,
        iterations: 100,
        ..SyntheticRun::default()
    };
    let run = write(&dir.path().join("run.mcap"), &spec).unwrap();
    let bytes = std::fs::read(&run).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let not_mcap = dir.path().join("notes.txt");
    std::fs::write(&not_mcap, "not a run").unwrap();
    let rrd = dir.path().join("out.rrd");
    let code = |args: &[&OsStr]| replay().args(args).output().unwrap().status.code();

    assert_eq!(
        code(&[run.as_os_str(), OsStr::new("-o"), rrd.as_os_str()]),
        Some(0)
    );
    assert!(rrd.is_file());
    assert_eq!(code(&[not_mcap.as_os_str()]), Some(2));
    assert_eq!(code(&[OsStr::new("/nowhere/run.mcap")]), Some(2));
    assert_eq!(
        code(&[run.as_os_str(), OsStr::new("--stride"), OsStr::new("0")]),
        Some(2)
    );
    assert_eq!(
        code(&[
            cut.as_os_str(),
            OsStr::new("-o"),
            dir.path().join("cut.rrd").as_os_str()
        ]),
        Some(3)
    );

    // stdout closed before the recording's path is printed: the replay is still done.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let piped = dir.path().join("piped.rrd");
    let o = replay()
        .args([run.as_os_str(), OsStr::new("-o"), piped.as_os_str()])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(piped.is_file());
}
