//! Bad input through the real binary: one clear line, exit code 2, no output left behind.

use crate::common;

use common::{files, run_args, s, sim, tmp};

fn expect_usage_error(args: &[&str], mentions: &[&str]) {
    let o = sim(args);
    assert_eq!(
        o.status.code(),
        Some(2),
        "args {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8(o.stderr).unwrap();
    for m in mentions {
        assert!(
            err.contains(m),
            "stderr for {args:?} should mention {m:?}: {err}"
        );
    }
    assert!(o.stdout.is_empty());
}

#[test]
fn usage_errors_exit_2_and_leave_nothing() {
    let dir = tmp();
    let out = dir.path().join("run.mcap");
    let out = s(&out);
    let mut bad_group = run_args(out, &[]);
    bad_group[4] = "ZZ";
    expect_usage_error(&bad_group, &["--group ZZ", "A, B", "ZA"]);
    let mut bad_structure = run_args(out, &[]);
    bad_structure[6] = "10";
    expect_usage_error(&bad_structure, &["--structure 10", "0..=9"]);
    expect_usage_error(
        &run_args(out, &["--set", "agents.wings=2"]),
        &["agents.wings", "unknown key", "agents.explorers"],
    );
    expect_usage_error(
        &run_args(out, &["--set", "agents.explorers=many"]),
        &["agents.explorers"],
    );
    expect_usage_error(
        &run_args(out, &["--set", "heuristic.fov_voxels=8"]),
        &["heuristic.fov_voxels", "1, 9, 25, 49"],
    );
    expect_usage_error(&run_args(out, &["--set", "noequals"]), &["key=value"]);
    expect_usage_error(
        &run_args(out, &["--config", "/nonexistent/c.toml"]),
        &["/nonexistent/c.toml"],
    );
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(&bad_toml, "[world]\nsize_voxel = 3\n").unwrap();
    expect_usage_error(
        &run_args(out, &["--config", s(&bad_toml)]),
        &["bad.toml", "size_voxel"],
    );
    expect_usage_error(
        &run_args("/nonexistent/dir/run.mcap", &[]),
        &["/nonexistent/dir/run.mcap"],
    );
    expect_usage_error(&run_args(out, &["--frame-stride", "0"]), &["frame-stride"]);
    expect_usage_error(
        &run_args(out, &["--iterations", "0"]),
        &["simulation.iterations"],
    );
    expect_usage_error(&["run", "--group", "Q"], &["--structure"]);
    assert_eq!(
        files(dir.path()),
        vec![bad_toml],
        "no output file left behind"
    );
}
