//! `redrock replay` end to end: real MCAP runs in, real `.rrd` out, decoded with rerun's own
//! decoder and checked against the source MCAP (entities, timelines, row counts).

use crate::common;

use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use common::rrd::{count, rows};
use common::{replay, s, tmp};
use redrock_schemas::{Record, RunReader, TopicSet};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

fn record(dir: &Path, extra: &[&str]) -> PathBuf {
    let words = "--method heuristic --group Q --structure 7 --seed 1 --iterations 300";
    common::record(dir, "q", words, extra)
}

fn mcap_counts(path: &Path) -> (usize, usize) {
    let mut frames = 0;
    let mut events = 0;
    for m in RunReader::open(path, TopicSet::ALL).unwrap() {
        match m.unwrap().record {
            Record::Frame(_) => frames += 1,
            Record::Event(_) => events += 1,
            _ => {}
        }
    }
    (frames, events)
}

#[test]
fn heuristic_run_replays_with_every_frame_and_event() {
    let dir = tmp();
    let mcap = record(dir.path(), &[]);
    let o = replay(&[s(&mcap)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rrd = dir.path().join("q.rrd");
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), s(&rrd));
    assert!(!dir.path().join("q.rrd.partial").exists());
    let (frames, events) = mcap_counts(&mcap);
    assert_eq!(frames, 300);
    assert!(events > 0, "a 300-iteration run has events");
    let r = rows(&rrd);
    assert_eq!(count(&r, "world/agents", "iteration"), frames, "{r:#?}");
    assert_eq!(count(&r, "stats/rrvg", "iteration"), frames);
    assert_eq!(count(&r, "stats/energy/min", "iteration"), frames);
    assert_eq!(count(&r, "stats/activity/detect", "iteration"), frames);
    assert_eq!(count(&r, "events", "iteration"), events);
    for entity in ["world", "world/bounds", "world/lander", "world/base", "run"] {
        assert!(
            count(&r, entity, "static") > 0,
            "{entity} is logged: {r:#?}"
        );
    }
    // Valued rocks: static positions, and colour (class id) updates on the iteration timeline.
    let tiles = r
        .keys()
        .filter(|(e, t)| e.contains("world/rocks/tile_") && t == "static")
        .count();
    assert!(tiles > 10, "{tiles} rock tiles");
    // A heuristic run has no evolution timelines.
    assert!(!r.keys().any(|(_, t)| t == "generation"));
    assert!(
        !r.keys().any(|(_, t)| t == "log_time"),
        "wall-clock time is not logged"
    );
}

#[test]
fn iteration_range_and_stride_select_frames() {
    let dir = tmp();
    let mcap = record(dir.path(), &[]);
    let rrd = dir.path().join("part.rrd");
    let o = replay(&[
        s(&mcap),
        "-o",
        s(&rrd),
        "--iterations",
        "100..200",
        "--stride",
        "10",
        "--fov",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = rows(&rrd);
    assert_eq!(count(&r, "world/agents", "iteration"), 10);
    assert_eq!(count(&r, "world/fov", "iteration"), 10);
    // Events of 100..200 only (earlier ones set the rocks' colours but are not logged).
    let mut expected = 0;
    for m in RunReader::open(&mcap, TopicSet::ALL).unwrap() {
        if let Record::Event(e) = m.unwrap().record
            && (100..200).contains(&e.iteration)
        {
            expected += 1;
        }
    }
    assert_eq!(count(&r, "events", "iteration"), expected);
}

#[test]
fn evolution_run_has_generation_timelines_and_composition() {
    let dir = tmp();
    let mcap = common::record(
        dir.path(),
        "cone",
        "--method cone --structure 3 --seed 2 --preset smoke --iterations 200",
        &[],
    );
    // Default: the test simulation.
    let o = replay(&[s(&mcap)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = rows(&dir.path().join("cone.rrd"));
    assert_eq!(count(&r, "world/agents", "iteration"), 200);
    assert_eq!(count(&r, "world/agents", "generation"), 200);
    assert_eq!(
        count(&r, "evolution/composition/detectors", "generation"),
        3,
        "one row per generation of the smoke preset: {r:#?}"
    );
    // A lifetime epoch of generation 0 (frames are kept for the first generation).
    let epoch_rrd = dir.path().join("g0e0.rrd");
    let o = replay(&[
        s(&mcap),
        "--generation",
        "0",
        "--epoch",
        "0",
        "-o",
        s(&epoch_rrd),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = rows(&epoch_rrd);
    assert_eq!(
        count(&r, "world/agents", "iteration"),
        100,
        "smoke epochs: 100 iterations"
    );
    assert_eq!(count(&r, "world/agents", "generation"), 100);
    assert_eq!(count(&r, "world/agents", "epoch"), 100);
    // An epoch that is not in the file lists those that are.
    let o = replay(&[s(&mcap), "--generation", "1", "--epoch", "99"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("generation 1 epoch 99 is not in the file")
            && err.contains("generation 0 epoch 0"),
        "{err}"
    );
}

/// What the `.rrd` holds for `world/agents`: the static hover labels, and per logged
/// iteration the agents' positions and class ids (activity).
struct AgentTrack {
    labels: Vec<String>,
    frames: BTreeMap<i64, (Vec<[f32; 3]>, Vec<u16>)>,
}

fn agent_track(rrd: &Path) -> AgentTrack {
    use rerun::components::{ClassId, Position3D, Text};
    let file = std::fs::File::open(rrd).unwrap();
    let mut track = AgentTrack {
        labels: Vec::new(),
        frames: BTreeMap::new(),
    };
    let iteration = rerun::TimelineName::from_static_str("iteration");
    for msg in DecoderApp::decode_lazy(BufReader::new(file)) {
        let LogMsg::ArrowMsg(store, arrow) = msg.unwrap() else {
            continue;
        };
        if store.kind() != rerun::StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        if chunk.entity_path().to_string().trim_start_matches('/') != "world/agents" {
            continue;
        }
        let descriptors: Vec<_> = chunk.component_descriptors().cloned().collect();
        for d in descriptors {
            let name = d.component.as_str();
            if name.ends_with(":labels") {
                for row in chunk.iter_component::<Text>(d.component) {
                    track
                        .labels
                        .extend(row.iter().map(|t| t.as_str().to_owned()));
                }
            } else if name.ends_with(":positions") || name.ends_with(":class_ids") {
                let times: Vec<i64> = chunk
                    .iter_component_indices(iteration, d.component)
                    .map(|(t, _)| t.as_i64())
                    .collect();
                if name.ends_with(":positions") {
                    for (t, row) in times
                        .iter()
                        .zip(chunk.iter_component::<Position3D>(d.component))
                    {
                        track.frames.entry(*t).or_default().0 =
                            row.iter().map(|p| [p.x(), p.y(), p.z()]).collect();
                    }
                } else {
                    for (t, row) in times
                        .iter()
                        .zip(chunk.iter_component::<ClassId>(d.component))
                    {
                        track.frames.entry(*t).or_default().1 = row.iter().map(|c| c.0.0).collect();
                    }
                }
            }
        }
    }
    track
}

#[test]
#[allow(
    clippy::float_cmp,
    reason = "voxel centres are integers plus 0.5, exact in f32"
)]
fn replayed_agents_match_the_recorded_frames() {
    let dir = tmp();
    let mcap = record(dir.path(), &[]);
    let o = replay(&[s(&mcap)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let track = agent_track(&dir.path().join("q.rrd"));
    let frames: Vec<redrock_schemas::proto::Frame> = RunReader::open(&mcap, TopicSet::ALL)
        .unwrap()
        .filter_map(|m| match m.unwrap().record {
            Record::Frame(f) => Some(f),
            _ => None,
        })
        .collect();
    assert_eq!(track.frames.len(), frames.len());
    // Positions (voxel centres) and activity class ids of a few agents, at a few iterations,
    // read back from the .rrd, against the MCAP frames.
    for f in [&frames[0], &frames[137], &frames[299]] {
        let (positions, classes) = &track.frames[&i64::from(f.iteration)];
        for a in [0usize, 17, 42, 99] {
            let want = [f.x_voxels[a], f.y_voxels[a], f.z_voxels[a]].map(|c| c as f32 + 0.5);
            assert_eq!(positions[a], want, "agent {a} at iteration {}", f.iteration);
            assert_eq!(
                i32::from(classes[a]),
                f.activity[a],
                "agent {a} at {}",
                f.iteration
            );
        }
    }
    // The hover role of every agent, from raw frame counts and the > 50% rule of section
    // 1.2 as the paper states it: more than half of the agent's active iterations (not idle)
    // in one of detect, evaluate, communicate; recharge flights count as moving.
    let n = frames[0].x_voxels.len();
    assert_eq!(track.labels.len(), n);
    let mut roles = std::collections::BTreeSet::new();
    for a in 0..n {
        let mut counts = [0u32; 6];
        for f in &frames {
            counts[f.activity[a] as usize] += 1;
        }
        let active: u32 = counts[..5].iter().sum();
        let role = if active == 0 {
            "inactive"
        } else if 2 * counts[0] > active {
            "detector"
        } else if 2 * counts[1] > active {
            "evaluator"
        } else if 2 * counts[3] > active {
            "communicator"
        } else {
            "unspecialized"
        };
        assert_eq!(track.labels[a], format!("agent {a} · {role}"), "{counts:?}");
        roles.insert(role);
    }
    assert!(roles.len() >= 2, "a run with more than one role: {roles:?}");
}

#[test]
fn bad_input_is_named_with_its_exit_code() {
    let dir = tmp();
    // Summaries only: say which --record level replay needs.
    let summary = common::summary_only_run(dir.path());
    let o = replay(&[s(&summary)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--record summary") && err.contains("--record frames"),
        "{err}"
    );
    assert!(!dir.path().join("s.rrd").exists(), "no file left behind");

    // Not an MCAP file.
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file at all").unwrap();
    let o = replay(&[s(&junk)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("junk.mcap"));

    // A truncated file (a killed run): replay what is readable, warn, exit 3.
    let mcap = record(dir.path(), &[]);
    let bytes = std::fs::read(&mcap).unwrap();
    let cut = dir.path().join("cut.mcap.partial");
    common::cut_in_frames(&bytes, &cut);
    let o = replay(&[s(&cut)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("warning:") && err.contains("truncated"),
        "{err}"
    );
    let r = rows(&dir.path().join("cut.rrd"));
    let logged = count(&r, "world/agents", "iteration");
    assert!(logged > 0 && logged < 300, "{logged} frames of a cut file");

    // A complete file with a frame that does not decode: replay the frames before it,
    // warn naming the damage, exit 3; the output is the finished .rrd, no .partial.
    let bad = dir.path().join("bad.mcap");
    common::with_bad_message(&mcap, &bad, "/frames", 150);
    let o = replay(&[s(&bad)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("warning:") && err.contains("/frames") && err.contains("does not decode"),
        "{err}"
    );
    let r = rows(&dir.path().join("bad.rrd"));
    assert_eq!(
        count(&r, "world/agents", "iteration"),
        150,
        "frames before the bad one"
    );
    assert!(!dir.path().join("bad.rrd.partial").exists());

    // An unwritable output.
    let o = replay(&[s(&mcap), "-o", "/nonexistent-dir/x.rrd"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent-dir/x.rrd"));

    // Iterations past the end of the epoch.
    let o = replay(&[s(&mcap), "--iterations", "400..500"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("0..300"));

    // --connect to an address where no viewer listens fails at once instead of retrying.
    // (A free port is found by binding and releasing it; another process may take it
    // meanwhile, so a different answer is tried again on a new port, a few times.)
    let o = (0..3)
        .map(|_| {
            let url = format!("rerun+http://127.0.0.1:{}/proxy", common::free_port());
            replay(&[s(&mcap), "--connect", &url])
        })
        .find(|o| String::from_utf8_lossy(&o.stderr).contains("no viewer is listening"))
        .expect("--connect to a free port says no viewer is listening");
    assert_eq!(o.status.code(), Some(2));

    // --spawn without a viewer on PATH says how to get one.
    let o = common::redrock()
        .args(["replay", s(&mcap), "--spawn"])
        .env("PATH", dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("pip install rerun-sdk=="));

    // A viewer that exits at once (no display) is reported at once, with its status, not
    // waited for. On a port nobody listens on: a viewer a user has open on the default port
    // would be reused.
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let fake = bin.join("rerun");
    std::fs::write(&fake, "#!/bin/sh\nexit 7\n").unwrap();
    let mut perms = std::fs::metadata(&fake).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o755);
    std::fs::set_permissions(&fake, perms).unwrap();
    let o = (0..3)
        .map(|_| {
            common::replay_spawning(&mcap, common::free_port())
                .env("PATH", &bin)
                .output()
                .unwrap()
        })
        .find(|o| o.status.code() == Some(1))
        .expect("the fake viewer's failure is reported (exit 1) on a free port");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("exited with status 7 before it listened"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
