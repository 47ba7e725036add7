//! The README's exit codes (0 success, 2 usage error, 3 input read only in part), at the
//! process boundary, for every subcommand of the umbrella binary, the quickstart included.

use crate::common;

use std::os::unix::ffi::OsStrExt as _;

use common::{redrock, s, sim, tmp};

fn code(args: &[&str]) -> Option<i32> {
    redrock().args(args).output().unwrap().status.code()
}

#[test]
fn every_subcommand_follows_the_exit_codes() {
    let dir = tmp();
    let run = dir.path().join("run.mcap");
    let o = sim(&common::run_args(
        s(&run),
        &["--iterations", "60", "--record", "frames"],
    ));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&run).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let under_file = file.join("out");

    // Success.
    assert_eq!(code(&["analyze", "summary", s(&run)]), Some(0));
    // Usage errors: 2.
    for args in [
        vec!["sim", "run", "--group", "ZZ", "--out", s(&under_file)],
        vec!["sim", "experiment", "status", s(dir.path())],
        vec!["analyze", "summary", s(&dir.path().join("nowhere"))],
        vec!["analyze", "report", s(&run), "--out", s(&under_file)],
        vec!["replay", s(&dir.path().join("nowhere.mcap"))],
        vec!["replay", s(&file)],
        vec!["quickstart", "--preset", "smoke", "--out", s(&under_file)],
    ] {
        assert_eq!(code(&args), Some(2), "{args:?}");
    }
    // A quickstart directory whose name is not UTF-8: a usage error raised inside the
    // quickstart itself, not by a tool it chains.
    let bad = std::ffi::OsStr::from_bytes(b"qs-\xff");
    let o = redrock()
        .args(["quickstart", "--preset", "smoke", "--out"])
        .arg(dir.path().join(bad))
        .output()
        .unwrap();
    common::expect_code(&o, 2);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not valid UTF-8"), "{err}");
    assert!(
        !dir.path().join(bad).join("runs").exists(),
        "refused before the experiment"
    );
    // Input read only in part: 3.
    for args in [
        vec!["analyze", "summary", s(&cut)],
        vec!["analyze", "roles", s(&cut)],
        vec!["replay", s(&cut), "-o", s(&dir.path().join("cut.rrd"))],
    ] {
        assert_eq!(code(&args), Some(3), "{args:?}");
    }
    // A reader that closes stdout early (`| head`) is not an error: 0, and no panic.
    for args in [
        vec!["sim", "groups"],
        vec!["analyze", "summary", s(&run)],
        vec!["replay", s(&run), "-o", s(&dir.path().join("piped.rrd"))],
    ] {
        let o = redrock_schemas::exit::run_with_closed_stdout(redrock().args(&args)).unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
