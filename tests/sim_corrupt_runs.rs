//! A finished run file is checked before it is trusted: one byte flipped inside a chunk of
//! one file and the footer cut off another, in a `--vary` sweep. `experiment status` flags
//! the cut footer (structural check), `experiment verify` both (full check), `--resume`
//! re-runs the cut one, `--resume --verify` the flipped one too; the sweep ends
//! byte-identical to an undamaged one, with both damaged copies kept as `.corrupt`.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{redrock, s, tmp};

const POINT: &str = "valued_rocks=3000";
const FLIPPED: &str = "heuristic-A-s2-r00.mcap";
const CUT: &str = "heuristic-Q-s2-r00.mcap";

fn experiment(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "--methods",
        "heuristic",
        "--structures",
        "2",
        "--runs",
        "1",
        "--vary",
        "world.valued_rocks=300,3000",
    ];
    args.extend_from_slice(extra);
    common::experiment("smoke", out, &args)
}

fn sweep_action(action: &str, dir: &Path) -> std::process::Output {
    redrock()
        .args(["sim", "experiment", action, s(dir)])
        .output()
        .unwrap()
}

/// Every `*.mcap` of every point, with its bytes.
fn runs(sweep: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    for point in ["valued_rocks=300", POINT] {
        for f in common::files(&sweep.join(point)) {
            if f.extension().is_some_and(|x| x == "mcap") {
                let bytes = std::fs::read(&f).unwrap();
                out.insert(f.strip_prefix(sweep).unwrap().to_path_buf(), bytes);
            }
        }
    }
    out
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn damaged_finished_files_are_found_and_run_again() {
    let dir = tmp();
    let reference = dir.path().join("reference");
    let work = dir.path().join("work");
    for d in [&reference, &work] {
        let o = experiment(d, &[]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let want = runs(&reference);
    assert_eq!(runs(&work), want, "the two sweeps start identical");
    let point = work.join(POINT);

    // One byte in the middle of the first chunk, found through the file's own summary.
    let flipped = point.join(FLIPPED);
    let mut bytes = std::fs::read(&flipped).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let chunk = &summary.chunk_indexes[0];
    let at = usize::try_from(chunk.chunk_start_offset + chunk.chunk_length / 2).unwrap();
    bytes[at] ^= 0x10;
    std::fs::write(&flipped, &bytes).unwrap();
    let flipped_bytes = bytes;
    // The footer and closing magic cut off another file.
    let cut = point.join(CUT);
    let bytes = std::fs::read(&cut).unwrap();
    let cut_bytes = bytes[..bytes.len() - 30].to_vec();
    std::fs::write(&cut, &cut_bytes).unwrap();

    // status: the cut file is corrupt and the sweep not complete; the flipped one passes the
    // structural check.
    let o = sweep_action("status", &work);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("1 corrupt"), "{t}");
    assert!(t.contains(CUT) && !t.contains(FLIPPED), "{t}");
    // The point's own directory says the same.
    let o = sweep_action("status", &point);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));

    // verify: both, by name.
    let o = sweep_action("verify", &work);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains(CUT) && out.contains(FLIPPED), "{out}");
    assert!(out.contains(": 2 corrupt"), "{out}");

    // --resume: the cut file is set aside and run again; the flipped one is trusted.
    let o = experiment(&work, &["--resume"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        std::fs::read(point.join(format!("{CUT}.corrupt"))).unwrap(),
        cut_bytes
    );
    let got = runs(&work);
    let cut_key = Path::new(POINT).join(CUT);
    let flipped_key = Path::new(POINT).join(FLIPPED);
    assert_eq!(
        got[&cut_key], want[&cut_key],
        "the cut run is written again"
    );
    assert_eq!(
        got[&flipped_key], flipped_bytes,
        "a structural check passes it"
    );

    // --resume --verify: the flipped one too, kept as .corrupt beside the first.
    let o = experiment(&work, &["--resume", "--verify"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains(&format!("{FLIPPED}: corrupt, moved to")),
        "the run set aside is named in a log: {}",
        text(&o)
    );
    assert_eq!(
        std::fs::read(point.join(format!("{FLIPPED}.corrupt"))).unwrap(),
        flipped_bytes
    );
    assert_eq!(
        runs(&work),
        want,
        "the sweep ends byte-identical to the reference"
    );
    for action in ["status", "verify"] {
        let o = sweep_action(action, &work);
        assert!(o.status.success(), "{action}: {}", text(&o));
    }
    // A third damage of the same run keeps the earlier copy: `.corrupt.2`.
    std::fs::write(point.join(CUT), &cut_bytes).unwrap();
    let o = experiment(&work, &["--resume"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(point.join(format!("{CUT}.corrupt.2")).is_file());
    assert_eq!(runs(&work), want);
}
