//! Whole runs against their recorded bytes. An optimization must leave a run's output
//! byte-identical (BENCHMARKS.md, issue 13); `scripts/output-hashes.sh` checks 24 runs by
//! hand, and this test checks five of them in every `cargo test`: each method, structures 2
//! and 8, each record level, both readings of section 8.2. The expected hashes are FNV-1a
//! (64-bit) of the files written by `510ce64`, computed with Python from those files, whose
//! SHA-256 are the ones `scripts/output-hashes.sh` printed before the stop 17 work.
//!
//! `world.structure_sigma_scale` (the calibration issue) added one line to the configuration
//! every file records, so the values below are those of the commit that added it; the
//! first case was checked with Python's FNV-1a of the file.
//!
//! The calibration (docs/calibration.md) changed four defaults: the five cases run with
//! `--config configs/uncalibrated.toml`, the defaults before it, and still give the bytes
//! recorded before the change (the model itself did not change); a sixth case pins a run at
//! the calibrated defaults, its FNV-1a computed with Python from the file.
//!
//! Schema 1.3 (the exhaustion-and-baselines issue) added fields and a method to the schema
//! embedded in every file, the exhaustion of every epoch, the new `/generations` fields
//! and three settings to the recorded configuration. Decoded with Python's mcap reader,
//! every message of the old and new files of four of these cases is the same once the new
//! fields, settings and the minor version are removed: the simulation did not change. The
//! values below are the new files'; the first was checked with Python's FNV-1a. The
//! detection events of the verdicts issue (`EVENT_KIND_DETECTION`, schema 1.3) changed
//! them again: with those events also removed, the same four cases still decode to the
//! old files' messages. `detection.max_altitude_voxels` (the recalibration's sensing reach,
//! every altitude by default) adds a line to every recorded configuration: the same check
//! holds with it removed.
//!
//! Schema 1.4 (issue 40: burst mutation, the best evaluated controllers, the genotype indices
//! of every lifetime epoch) adds fields to the embedded schema, `/epochs`, `/generations` and
//! `/genomes`, three settings to every recorded configuration, and changes the defaults to
//! the second calibration's point. The five cases keep `configs/uncalibrated.toml` (which now
//! names `detection.max_altitude_voxels` and `evolution.burst = "off"`, the values those runs
//! had); decoded with Python's mcap reader, every message of each of them is the one the
//! build before (`f7091f3`) wrote, once the new fields, the configuration text and the minor
//! version are removed. The run at the calibrated defaults is now at the second calibration's
//! point, a different run; a seventh case pins the first calibration's point through
//! `configs/calibrated-1.toml`, whose messages decode to the old sixth case's the same way.
//! The values below are the new files' FNV-1a, computed with Python from the files.
//!
//! A change that is meant to alter the outputs (the model, a random stream, or the version,
//! which every file records) updates these values in the same commit, and says so.

use std::path::Path;
use std::process::Command;

/// FNV-1a, 64-bit (a fixed, documented hash: std's hashers promise no stability).
fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn run(dir: &Path, name: &str, args: &str) -> Vec<u8> {
    let out = dir.join(format!("{name}.mcap"));
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_redrock-sim"));
    cmd.arg("run");
    // Each case's configuration: the first calibration's point, today's defaults, or the
    // defaults before any calibration.
    if name.starts_with("calibrated-1-") {
        cmd.arg("--config").arg(configs.join("calibrated-1.toml"));
    } else if !name.starts_with("calibrated-") {
        cmd.arg("--config").arg(configs.join("uncalibrated.toml"));
    }
    let status = cmd
        .args(args.split_whitespace())
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("redrock-sim runs");
    assert!(status.success(), "{name}: {status}");
    std::fs::read(&out).expect("the run's file")
}

#[test]
fn runs_keep_their_recorded_bytes() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    // Name, arguments of `redrock-sim run` (as scripts/output-hashes.sh gives them), FNV-1a
    // and length of the file.
    let cases: [(&str, &str, u64, usize); 7] = [
        (
            "heuristic-Q-s2-frames",
            "--method heuristic --group Q --structure 2 --seed 3 --record frames",
            0x3572_39a7_6afa_1057,
            1_212_825,
        ),
        (
            "heuristic-F-s8-events-activities",
            "--method heuristic --group F --structure 8 --seed 3 --record events \
             --set model.discovery=activities",
            0x5f6f_298a_cc82_60d7,
            392_099,
        ),
        (
            "conventional-s2-summary",
            "--method conventional --structure 2 --seed 3 --preset smoke --record summary",
            0xb19c_30fc_195b_3494,
            811_567,
        ),
        (
            "cone-s8-frames",
            "--method cone --structure 8 --seed 3 --preset smoke --record frames",
            0x56ba_633a_c529_81b8,
            7_352_757,
        ),
        (
            "cone-s2-activities",
            "--method cone --structure 2 --seed 3 --preset smoke \
             --set model.discovery=activities",
            0x42df_5d71_3988_00f9,
            4_609_274,
        ),
        (
            "calibrated-heuristic-Q-s5-events",
            "--method heuristic --group Q --structure 5 --seed 3 --record events",
            0x4763_d0fe_cb55_8e8d,
            449_929,
        ),
        (
            "calibrated-1-heuristic-Q-s5-events",
            "--method heuristic --group Q --structure 5 --seed 3 --record events",
            0x9339_d364_9464_3d3e,
            344_181,
        ),
    ];
    let mut changed = Vec::new();
    for (name, args, hash, len) in cases {
        let bytes = run(dir.path(), name, args);
        let got = fnv1a64(&bytes);
        if got != hash || bytes.len() != len {
            changed.push(format!(
                "{name}: {} bytes, FNV-1a {got:#018x} (recorded: {len} bytes, {hash:#018x})",
                bytes.len()
            ));
        }
    }
    assert!(
        changed.is_empty(),
        "outputs changed:\n{}",
        changed.join("\n")
    );
}

/// The hash itself, on the published FNV-1a test vectors.
#[test]
fn fnv1a64_matches_its_test_vectors() {
    assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
}
