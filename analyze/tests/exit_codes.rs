//! The README's exit codes at the process boundary of `redrock-analyze` itself (the umbrella's
//! are in the workspace's `tests/exit_codes.rs`): 0 success, 2 usage error, 3 input read only
//! in part, and a reader that closes stdout early is not an error.

use std::process::{Command, Stdio};

use redrock_schemas::synthetic::{SyntheticRun, write};

fn analyze() -> Command {
    Command::new(env!("CARGO_BIN_EXE_redrock-analyze"))
}

#[test]
fn redrock_analyze_follows_the_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let spec = SyntheticRun {
        agents: 10,
        iterations: 200,
        ..SyntheticRun::default()
    };
    let run = write(&dir.path().join("run.mcap"), &spec).unwrap();
    let bytes = std::fs::read(&run).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let code = |args: &[&std::ffi::OsStr]| analyze().args(args).output().unwrap().status.code();
    let os = |s: &'static str| std::ffi::OsStr::new(s);

    assert_eq!(code(&[os("summary"), run.as_os_str()]), Some(0));
    assert_eq!(code(&[os("summary"), os("/nowhere/at/all")]), Some(2));
    assert_eq!(code(&[os("summary"), os("--no-such-flag")]), Some(2));
    assert_eq!(code(&[os("summary"), cut.as_os_str()]), Some(3));
    assert_eq!(code(&[os("roles"), cut.as_os_str()]), Some(3));

    // `summary | head -0`: stdout closed before the first line is written.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = analyze()
        .args([os("summary"), run.as_os_str()])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
