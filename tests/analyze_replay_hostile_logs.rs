//! Hostile logs: real runs rewritten with `mcap::Writer` (through the typed `RunWriter`), one
//! hostile field at a time, through every command that reads it. Each case must end in exit
//! code 2 (nothing readable: the header is unusable) or 3 (read as far as valid, with a
//! warning), and the message must name the field; commands that never read the topic are
//! unaffected (exit 0). Expected codes are the README's contract, not read from the code.
//!
//! `REDROCK_TEST_BIN=target/release/redrock cargo test --test analyze_replay_hostile_logs` runs the same
//! cases against a release build (docs/robustness.md).

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{redrock, s, sim, sim_with};
use redrock_schemas::{Record, proto};

/// The real runs every case starts from.
struct Base {
    dir: tempfile::TempDir,
    /// Heuristic, frames level: 20 agents, 150 iterations (has events).
    heuristic: PathBuf,
    /// CONE, frames level (smoke preset, shortened): generations and checkpoints.
    cone: PathBuf,
}

/// One hostile case: its name, the edit of one message, and the field the error must name.
type Case<M> = (&'static str, fn(&mut M), &'static str);
/// The same, for the message at an index of its topic.
type IndexedCase<M> = (&'static str, usize, fn(&mut M), &'static str);

fn base() -> &'static Base {
    static BASE: OnceLock<Base> = OnceLock::new();
    BASE.get_or_init(|| {
        let dir = common::tmp();
        let heuristic = dir.path().join("h.mcap");
        let o = sim(&common::run_args(
            s(&heuristic),
            &["--iterations", "150", "--set", "agents.explorers=20"],
        ));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let cone = dir.path().join("cone.mcap");
        let o = sim_with(
            "run --method cone --structure 4 --seed 3 --preset smoke --generations 3",
            &[
                "--epoch-iterations",
                "20",
                "--iterations",
                "30",
                "--set",
                "agents.explorers=10",
                "--set",
                "evolution.population=20",
                "--set",
                "evolution.epochs=2",
                "--out",
                s(&cone),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        Base {
            dir,
            heuristic,
            cone,
        }
    })
}

/// Exit code and stderr of `redrock <args>`.
fn run(args: &[&str]) -> (Option<i32>, String) {
    let o = redrock().args(args).output().expect("redrock runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The commands a case goes through, with the exit code each must give.
#[derive(Debug, Clone, Copy)]
struct Expect {
    roles: i32,
    summary: i32,
    report: i32,
    replay: i32,
}

/// Both readers of the header refuse a file whose `/run` breaks a rule (exit 2); the
/// multi-file commands skip it with a warning (exit 3).
const BAD_HEADER: Expect = Expect {
    roles: 2,
    summary: 3,
    report: 3,
    replay: 2,
};

/// Every command reads the topic: a partial answer, exit 3.
const PARTIAL: Expect = Expect {
    roles: 3,
    summary: 3,
    report: 3,
    replay: 3,
};

/// `/events`: only the replay reads them.
const EVENTS_ONLY: Expect = Expect {
    roles: 0,
    summary: 0,
    report: 0,
    replay: 3,
};

/// `/frames`: roles (its cross-check) and the replay read them.
const FRAMES_ONLY: Expect = Expect {
    roles: 3,
    summary: 0,
    report: 0,
    replay: 3,
};

/// Rewrites `src` with the `index`-th `topic` message edited, runs every command on the
/// result, and checks each exit code and that a message names `field`.
fn case(
    name: &str,
    src: &Path,
    topic: &str,
    index: usize,
    edit: impl FnOnce(&mut Record),
    field: &str,
    expect: Expect,
) {
    let dir = base().dir.path().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.mcap"));
    common::with_edited_message(src, &file, topic, index, |r| {
        edit(r);
        true
    });
    check(name, &file, field, expect);
}

fn check(name: &str, file: &Path, field: &str, expect: Expect) {
    let dir = file.parent().unwrap();
    let report = dir.join("report");
    let rrd = dir.join("out.rrd");
    let foxglove = dir.join("out-foxglove.mcap");
    for (command, args, code) in [
        (
            "roles",
            vec!["analyze", "roles", s(file), "--format", "json"],
            expect.roles,
        ),
        (
            "summary",
            vec!["analyze", "summary", s(file), "--format", "json"],
            expect.summary,
        ),
        (
            "report",
            vec!["analyze", "report", s(file), "--out", s(&report)],
            expect.report,
        ),
        (
            "replay",
            vec!["replay", s(file), "-o", s(&rrd)],
            expect.replay,
        ),
        // The Foxglove output reads through the same catalog and epoch pass.
        (
            "replay --foxglove",
            vec!["replay", s(file), "--foxglove", s(&foxglove)],
            expect.replay,
        ),
    ] {
        let (got, err) = run(&args);
        assert_eq!(got, Some(code), "{name}: {command}: {err}");
        if code != 0 {
            assert!(
                err.contains(&format!("field {field}:")),
                "{name}: {command} names the field {field}: {err}"
            );
        }
        assert!(!err.contains("panicked"), "{name}: {command}: {err}");
    }
}

fn run_info(edit: fn(&mut proto::RunInfo)) -> impl FnOnce(&mut Record) {
    move |r| {
        if let Record::Run(run) = r {
            edit(run);
        }
    }
}

fn world(edit: fn(&mut proto::World)) -> impl FnOnce(&mut Record) {
    move |r| {
        if let Record::World(w) = r {
            edit(w);
        }
    }
}

fn frame(edit: fn(&mut proto::Frame)) -> impl FnOnce(&mut Record) {
    move |r| {
        if let Record::Frame(f) = r {
            edit(f);
        }
    }
}

fn summary(edit: fn(&mut proto::EpochSummary)) -> impl FnOnce(&mut Record) {
    move |r| {
        if let Record::Epoch(e) = r {
            edit(e);
        }
    }
}

fn event(edit: fn(&mut proto::Event)) -> impl FnOnce(&mut Record) {
    move |r| {
        if let Record::Event(e) = r {
            edit(e);
        }
    }
}

fn generation(edit: fn(&mut proto::GenerationSummary)) -> impl FnOnce(&mut Record) {
    move |r| {
        if let Record::Generation(g) = r {
            edit(g);
        }
    }
}

#[test]
fn the_untouched_runs_pass_every_command() {
    for file in [&base().heuristic, &base().cone] {
        for args in [
            vec!["analyze", "roles", s(file)],
            vec!["analyze", "summary", s(file)],
        ] {
            let (code, err) = run(&args);
            assert_eq!(code, Some(0), "{args:?}: {err}");
            assert!(!err.contains("warning"), "{args:?}: {err}");
        }
    }
    // The replay of the untouched heuristic run is checked in tests/replay.rs.
}

#[test]
fn hostile_run_headers_are_refused() {
    let h = &base().heuristic;
    let cases: [Case<proto::RunInfo>; 8] = [
        ("agents-max", |r| r.agent_count = u32::MAX, "agent_count"),
        ("agents-zero", |r| r.agent_count = 0, "agent_count"),
        (
            "world-above-ceiling",
            |r| r.world_size_voxels = 5000,
            "world_size_voxels",
        ),
        (
            "iterations-max",
            |r| r.iterations_per_epoch = u32::MAX,
            "iterations_per_epoch",
        ),
        (
            "clock",
            |r| r.log_time_nanos_per_iteration = 1,
            "log_time_nanos_per_iteration",
        ),
        ("types", |r| r.agent_types.truncate(3), "agent_types"),
        ("stride", |r| r.frame_stride = 0, "frame_stride"),
        ("method", |r| r.method = 77, "method"),
    ];
    for (name, edit, field) in cases {
        case(name, h, "/run", 0, run_info(edit), field, BAD_HEADER);
    }
}

#[test]
fn a_run_header_contradicting_its_world() {
    // Within the ceilings, but not the /world's size: the world (and so its epoch) is left
    // out; nothing is left to analyze or replay.
    case(
        "world-size-contradiction",
        &base().heuristic,
        "/run",
        0,
        run_info(|r| r.world_size_voxels = 300),
        "size_voxels",
        PARTIAL,
    );
}

#[test]
fn hostile_worlds() {
    let h = &base().heuristic;
    let cases: [Case<proto::World>; 5] = [
        (
            "rock-past-world",
            // The last cell, so the cells stay ascending and as many as counted.
            |w| *w.valued_rock_cells.last_mut().unwrap() = 200 * 200 + 5,
            "valued_rock_cells",
        ),
        (
            "rock-count",
            |w| w.valued_rock_count = u32::MAX,
            "valued_rock_count",
        ),
        (
            "lander",
            |w| w.lander_x_voxels = u32::MAX,
            "lander_x_voxels",
        ),
        (
            "first-iteration",
            |w| w.first_global_iteration = u64::MAX,
            "first_global_iteration",
        ),
        (
            "centroid",
            |w| w.centroids[0].x_voxels = f64::INFINITY,
            "centroids",
        ),
    ];
    for (name, edit, field) in cases {
        case(name, h, "/world", 0, world(edit), field, PARTIAL);
    }
}

/// Index of the first `/events` message of `file` whose kind is a rock event.
fn first_rock_event(file: &Path) -> usize {
    redrock_schemas::RunReader::open(file, redrock_schemas::TopicSet::ALL)
        .unwrap()
        .filter_map(|m| match m.unwrap().record {
            Record::Event(e) => Some(e),
            _ => None,
        })
        .position(|e| {
            matches!(
                e.kind(),
                proto::EventKind::Evaluation | proto::EventKind::Delivery
            )
        })
        .expect("the run has rock events")
}

#[test]
fn hostile_events() {
    let h = &base().heuristic;
    let rock = first_rock_event(h);
    let cases: [IndexedCase<proto::Event>; 5] = [
        (
            "rock-at-max",
            rock,
            |e| {
                e.rock_x_voxels = u32::MAX;
                e.rock_y_voxels = u32::MAX;
            },
            "rock_x_voxels",
        ),
        ("event-agent", 0, |e| e.agent = u32::MAX, "agent"),
        ("event-kind", 0, |e| e.kind = 99, "kind"),
        ("event-relay", rock, |e| e.relays = vec![u32::MAX], "relays"),
        (
            "event-iteration",
            0,
            |e| e.iteration = u32::MAX,
            "iteration",
        ),
    ];
    for (name, index, edit, field) in cases {
        case(name, h, "/events", index, event(edit), field, EVENTS_ONLY);
    }
}

#[test]
fn hostile_frames() {
    let h = &base().heuristic;
    let cases: [Case<proto::Frame>; 7] = [
        ("frame-x", |f| f.x_voxels[3] = u32::MAX, "x_voxels"),
        ("frame-z", |f| f.z_voxels[0] = 200, "z_voxels"),
        ("frame-iteration", |f| f.iteration = u32::MAX, "iteration"),
        (
            "frame-empty",
            |f| {
                f.x_voxels.clear();
                f.y_voxels.clear();
                f.z_voxels.clear();
            },
            "x_voxels",
        ),
        ("frame-activity", |f| f.activity[1] = 9, "activity"),
        ("frame-fov", |f| f.fov_voxels[1] = 3, "fov_voxels"),
        ("frame-epoch", |f| f.generation = 7, "epoch"),
    ];
    for (name, edit, field) in cases {
        case(name, h, "/frames", 5, frame(edit), field, FRAMES_ONLY);
    }
}

#[test]
fn hostile_summaries() {
    let h = &base().heuristic;
    let cases: [Case<proto::EpochSummary>; 10] = [
        (
            "short-arrays",
            |e| e.iterations_detect.truncate(12),
            "iterations_detect",
        ),
        ("short-credit", |e| e.credit.clear(), "credit"),
        (
            "activity-sum",
            |e| e.iterations_move[4] += 1,
            "iterations_detect..iterations_idle",
        ),
        ("iterations-max", |e| e.iterations = u32::MAX, "iterations"),
        (
            "energy-nan",
            |e| e.energy_final_units[2] = f64::NAN,
            "energy_final_units",
        ),
        (
            "fov-final",
            |e| e.fov_final_voxels[0] = 2,
            "fov_final_voxels",
        ),
        (
            "short-auto-sends",
            |e| e.auto_communications.truncate(5),
            "auto_communications",
        ),
        (
            "committed-over-evaluate",
            |e| e.iterations_evaluate_committed[3] = e.iterations_evaluate[3] + 1,
            "iterations_evaluate_committed",
        ),
        (
            "evaluated-over-supply",
            |e| {
                let x = e.exhaustion.as_mut().unwrap();
                x.valued_evaluated = x.valued_rocks + 1;
            },
            "exhaustion",
        ),
        (
            "ninety-before-half",
            |e| {
                let x = e.exhaustion.as_mut().unwrap();
                x.iteration_half_evaluated = Some(9);
                x.iteration_ninety_evaluated = Some(3);
            },
            "exhaustion",
        ),
    ];
    for (name, edit, field) in cases {
        case(name, h, "/epochs", 0, summary(edit), field, PARTIAL);
        // The summary is left out: the roles come from the frames, over all 150 iterations.
        let file = base().dir.path().join(name).join(format!("{name}.mcap"));
        let o = redrock()
            .args(["analyze", "roles", s(&file), "--format", "json"])
            .output()
            .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["counts"]["source"], "frames", "{name}");
        assert_eq!(
            v["counts"]["iterations"],
            serde_json::json!([0, 150]),
            "{name}"
        );
        assert_eq!(v["agents"].as_array().unwrap().len(), 20, "{name}");
    }
}

#[test]
fn a_missing_world() {
    let dir = base().dir.path().join("no-world");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("no-world.mcap");
    common::without_message(&base().heuristic, &file, "/world", 0);
    // Frames and summary have no world to be checked against: left out, named.
    check("no-world", &file, "epoch", PARTIAL);
}

#[test]
fn hostile_generations() {
    let cone = &base().cone;
    let cases: [Case<proto::GenerationSummary>; 10] = [
        (
            "deployed-counts",
            |g| {
                g.deployed_detectors = u32::MAX;
                g.deployed_evaluators = u32::MAX;
            },
            "deployed_detectors..deployed_inactive",
        ),
        (
            "fov-counts",
            |g| g.deployed_fov_counts = vec![u32::MAX; 4],
            "deployed_fov_counts",
        ),
        (
            "subpopulations",
            |g| {
                g.subpopulation_fitness_mean.pop();
            },
            "subpopulation_fitness_mean",
        ),
        ("generation-method", |g| g.method = 1, "method"),
        (
            "expressed-genes",
            |g| g.expressed_input_genes[0] = 7,
            "expressed_input_genes",
        ),
        ("test-rrvg", |g| g.test_rrvg = Some(u32::MAX), "test_rrvg"),
        (
            "gene-spread",
            |g| {
                g.gene_spread.pop();
            },
            "gene_spread",
        ),
        (
            "slot-spread",
            |g| g.slot_gene_spread[2] = f64::NAN,
            "slot_gene_spread",
        ),
        (
            "repeatability",
            |g| g.fitness_repeatability = Some(3.0),
            "fitness_repeatability",
        ),
        (
            "action-shares",
            |g| g.deployed_action_shares[0] += 0.5,
            "deployed_action_shares",
        ),
    ];
    for (name, edit, field) in cases {
        case(
            name,
            cone,
            "/generations",
            1,
            generation(edit),
            field,
            PARTIAL,
        );
    }
}

/// A killed CONE run whose kept prefix holds one hostile message: resume refuses it (exit 2,
/// naming the field) and leaves the file as it was.
fn resume_case(name: &str, topic: &str, index: usize, edit: impl FnOnce(&mut Record), field: &str) {
    let dir = base().dir.path().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let whole = dir.join("whole.mcap");
    common::with_edited_message(&base().cone, &whole, topic, index, |r| {
        edit(r);
        true
    });
    let bytes = std::fs::read(&whole).unwrap();
    let partial = redrock_schemas::partial_path(&dir.join("killed.mcap"));
    // As if killed mid-run: a checkpoint is on disk, the last generations are not (a cut
    // at 4/5 of this file falls after the last checkpoint, where resume only reruns the test).
    std::fs::write(&partial, &bytes[..bytes.len() / 2]).unwrap();
    let (code, err) = run(&["sim", "run", "--resume", s(&partial)]);
    assert_eq!(code, Some(2), "{name}: {err}");
    assert!(err.contains(&format!("field {field}:")), "{name}: {err}");
    assert_eq!(
        std::fs::read(&partial).unwrap(),
        &bytes[..bytes.len() / 2],
        "{name}: the partial file is left as it was"
    );
}

#[test]
fn resume_refuses_a_hostile_prefix() {
    resume_case(
        "resume-epoch",
        "/epochs",
        0,
        summary(|e| e.iterations_idle.truncate(2)),
        "iterations_idle",
    );
    resume_case(
        "resume-frame",
        "/frames",
        0,
        frame(|f| f.y_voxels[0] = u32::MAX),
        "y_voxels",
    );
    resume_case(
        "resume-checkpoint",
        "/genomes",
        0,
        |r| {
            if let Record::Checkpoint(c) = r {
                c.shape = vec![u32::MAX, u32::MAX, 58];
            }
        },
        "shape",
    );
    resume_case(
        "resume-archive",
        "/genomes",
        0,
        |r| {
            if let Record::Checkpoint(c) = r {
                c.archive_fitness = vec![1.0];
            }
        },
        "archive_genes",
    );
    resume_case(
        "resume-genes",
        "/genomes",
        0,
        |r| {
            if let Record::Checkpoint(c) = r {
                c.genes[0] = f32::NAN;
            }
        },
        "genes",
    );
    // The untouched prefix resumes.
    let dir = base().dir.path().join("resume-ok");
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = std::fs::read(&base().cone).unwrap();
    let partial = redrock_schemas::partial_path(&dir.join("killed.mcap"));
    std::fs::write(&partial, &bytes[..bytes.len() / 2]).unwrap();
    let (code, err) = run(&["sim", "run", "--resume", s(&partial)]);
    assert_eq!(code, Some(0), "{err}");
}
