//! `redrock replay --foxglove` end to end: a real run in, a Foxglove MCAP file out, read back
//! with the `mcap` crate. The content (entities against `/frames`, rock clouds against
//! `/events`, decoding with Foxglove's published classes) is checked by the independent
//! Python reader, `tests/python/check_foxglove.py`, which CI runs; here: the schemas and
//! topics, one message per frame and per event, the same bytes twice, and bad input.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{replay, s, tmp};

/// Topic -> (schema name, messages), and the metadata records, of an output file.
fn contents(
    path: &Path,
) -> (
    BTreeMap<String, (String, usize)>,
    Vec<mcap::records::Metadata>,
) {
    let bytes = std::fs::read(path).unwrap();
    let mut topics = BTreeMap::new();
    let mut last_log_time = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        // Written in time order, so a reader streaming the file plays it as it comes.
        assert!(
            m.log_time >= last_log_time,
            "{} goes back in time",
            m.channel.topic
        );
        last_log_time = m.log_time;
        let schema = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap();
        assert_eq!(
            m.log_time % 1_000_000_000,
            0,
            "on the clock: 1 s per iteration"
        );
        topics
            .entry(m.channel.topic.clone())
            .or_insert((schema, 0))
            .1 += 1;
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let metadata = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(&bytes, i).unwrap())
        .collect();
    (topics, metadata)
}

#[test]
fn a_heuristic_run_becomes_foxglove_schemas_one_message_per_frame_and_event() {
    let dir = tmp();
    let words = "--method heuristic --group Q --structure 7 --seed 1 --iterations 300";
    let run = common::record(dir.path(), "q", words, &[]);
    let (frames, events) = {
        let (mut f, mut e) = (0, 0);
        for m in redrock_schemas::RunReader::open(&run, redrock_schemas::TopicSet::ALL).unwrap() {
            match m.unwrap().record {
                redrock_schemas::Record::Frame(_) => f += 1,
                redrock_schemas::Record::Event(_) => e += 1,
                _ => {}
            }
        }
        (f, e)
    };
    let out = dir.path().join("q-foxglove.mcap");
    let o = replay(&[s(&run), "--foxglove", s(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), s(&out));
    assert!(err.contains("contrib/foxglove/redrock.json"), "{err}");
    let (topics, metadata) = contents(&out);
    let schema = |t: &str| topics.get(t).map(|(s, _)| s.as_str());
    let n = |t: &str| topics.get(t).map_or(0, |(_, n)| *n);
    assert_eq!(schema("/scene/agents"), Some("foxglove.SceneUpdate"));
    assert_eq!(schema("/scene/world"), Some("foxglove.SceneUpdate"));
    assert_eq!(schema("/tf"), Some("foxglove.FrameTransform"));
    assert_eq!(schema("/events"), Some("foxglove.Log"));
    assert_eq!(schema("/stats"), Some("redrock.foxglove.v1.SwarmStats"));
    for t in ["/rocks/unseen", "/rocks/evaluated", "/rocks/delivered"] {
        assert_eq!(schema(t), Some("foxglove.PointCloud"), "{t}");
        // At most 100 sends over the range (a period of 3 iterations here), plus the last.
        assert!((1..=101).contains(&n(t)), "{t}: {}", n(t));
    }
    assert_eq!(n("/scene/agents"), frames);
    assert_eq!(n("/stats"), frames);
    assert_eq!(n("/events"), events);
    assert_eq!((n("/tf"), n("/scene/world")), (1, 1));
    let meta = metadata
        .iter()
        .find(|m| m.name == "redrock.replay")
        .expect("what was replayed is in the file");
    assert_eq!(meta.metadata["source"], "q.mcap");
    assert_eq!(meta.metadata["end_iteration"], "300");
    assert_eq!(meta.metadata["test"], "true");

    // The same input gives the same bytes.
    let again = dir.path().join("again.mcap");
    assert!(replay(&[s(&run), "--foxglove", s(&again)]).status.success());
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&again).unwrap());

    // --stride and --iterations select frames as for the .rrd.
    let some = dir.path().join("some.mcap");
    let o = replay(&[
        s(&run),
        "--foxglove",
        s(&some),
        "--iterations",
        "100..200",
        "--stride",
        "10",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (topics, _) = contents(&some);
    assert_eq!(topics["/scene/agents"].1, 10);
}

#[test]
fn bad_input_and_outputs_are_refused_and_partial_runs_replay_as_far_as_they_go() {
    let dir = tmp();
    // Summaries only: exit 2, with the --record level replay needs, and no file.
    let summary = common::summary_only_run(dir.path());
    let out = dir.path().join("s-foxglove.mcap");
    let o = replay(&[s(&summary), "--foxglove", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--record frames"), "{err}");
    assert!(!out.exists() && !dir.path().join("s-foxglove.mcap.partial").exists());

    // The output may not be the input, however it is spelled: the run is kept whole.
    let words = "--method heuristic --group Q --structure 7 --seed 1 --iterations 300";
    let run = common::record(dir.path(), "q", words, &[]);
    let before = std::fs::read(&run).unwrap();
    let spelled = dir.path().join(".").join("q.mcap");
    let o = replay(&[s(&run), "--foxglove", s(&spelled)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("the run file being replayed"));
    assert!(std::fs::read(&run).unwrap() == before);

    // An unwritable output is named.
    let o = replay(&[s(&run), "--foxglove", "/nonexistent-dir/x.mcap"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent-dir/x.mcap"));

    // --foxglove with -o: a usage error.
    let o = replay(&[s(&run), "--foxglove", "a.mcap", "-o", "b.rrd"]);
    assert_eq!(o.status.code(), Some(2));

    // A killed run (cut inside its frames): what is readable, a warning, exit 3.
    let cut = dir.path().join("cut.mcap.partial");
    common::cut_in_frames(&before, &cut);
    let out = dir.path().join("cut-foxglove.mcap");
    let o = replay(&[s(&cut), "--foxglove", s(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("warning:") && err.contains("truncated"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let (topics, _) = contents(&out);
    let frames = topics["/scene/agents"].1;
    assert!(frames > 0 && frames < 300, "{frames} frames of a cut file");
    assert!(!dir.path().join("cut-foxglove.mcap.partial").exists());
}
