//! The validation's tests: each rule broken on purpose, by hand-built messages.

use std::path::Path;

use super::*;
use crate::SCHEMA_VERSION;
use crate::topic::{Record, topics};

const N: u32 = 3;

fn run() -> proto::RunInfo {
    proto::RunInfo {
        schema_version: Some(SCHEMA_VERSION),
        method: proto::Method::Heuristic as i32,
        record_level: proto::RecordLevel::Frames as i32,
        frame_stride: 1,
        agent_count: N,
        world_size_voxels: 10,
        iterations_per_epoch: 4,
        log_time_nanos_per_iteration: LOG_TIME_NANOS_PER_ITERATION,
        ..Default::default()
    }
}

fn world(first: u64) -> proto::World {
    proto::World {
        test: true,
        size_voxels: 10,
        lander_x_voxels: 5,
        lander_y_voxels: 5,
        rock_count: 100,
        valued_rock_cells: vec![3, 17, 99],
        valued_rock_count: 3,
        first_global_iteration: first,
        ..Default::default()
    }
}

fn frame(iteration: u32) -> proto::Frame {
    proto::Frame {
        test: true,
        iteration,
        x_voxels: vec![0, 9, 5],
        y_voxels: vec![1, 2, 3],
        z_voxels: vec![9, 0, 0],
        activity: vec![0, 3, 5],
        energy_deciunits: vec![10, 20, 30],
        fov_voxels: vec![1, 9, 49],
        rrvg: 0,
        ..Default::default()
    }
}

fn summary() -> proto::EpochSummary {
    let n = N as usize;
    proto::EpochSummary {
        test: true,
        iterations: 4,
        iterations_detect: vec![4, 0, 1],
        iterations_evaluate: vec![0, 0, 1],
        iterations_move: vec![0, 0, 1],
        iterations_communicate: vec![0, 4, 0],
        iterations_recharge: vec![0, 0, 1],
        iterations_idle: vec![0, 0, 0],
        energy_final_units: vec![1.0; n],
        credit: vec![0.5; n],
        fov_final_voxels: vec![9; n],
        ..crate::synthetic::per_agent_summary(n)
    }
}

fn msg(at: u64, sequence: u32, record: Record) -> LogMessage {
    LogMessage {
        log_time_nanos: at * LOG_TIME_NANOS_PER_ITERATION,
        sequence,
        record,
    }
}

/// A valid epoch starting at global iteration 10: world, 4 frames, summary.
fn epoch() -> Vec<LogMessage> {
    let mut v = vec![
        msg(0, 0, Record::Run(run())),
        msg(10, 1, Record::World(world(10))),
    ];
    for i in 0..4u32 {
        v.push(msg(10 + u64::from(i), 2 + i, Record::Frame(frame(i))));
    }
    v.push(msg(13, 6, Record::Epoch(summary())));
    v
}

fn verdicts(messages: &[LogMessage]) -> (Vec<Verdict>, Integrity) {
    let mut v = Validator::new();
    let out = messages.iter().map(|m| v.check(m)).collect();
    (out, v.into_integrity())
}

/// The first violation of `messages` (a left-out world also leaves its epoch out).
fn violation(messages: &[LogMessage]) -> Violation {
    let (_, integrity) = verdicts(messages);
    let kinds = integrity.kinds();
    assert!(!kinds.is_empty(), "accepted");
    if kinds[0].first.topic != topics::WORLD {
        assert_eq!(kinds.len(), 1, "{integrity:#?}");
    }
    kinds[0].first.clone()
}

fn with(mut messages: Vec<LogMessage>, i: usize, f: impl FnOnce(&mut Record)) -> Vec<LogMessage> {
    f(&mut messages[i].record);
    messages
}

#[test]
fn a_valid_epoch_passes() {
    let (v, integrity) = verdicts(&epoch());
    assert!(v.iter().all(|v| *v == Verdict::Valid), "{v:?}");
    assert!(integrity.is_clean());
}

#[test]
fn header_ceilings_are_fatal_and_name_the_field() {
    for (field, f) in [
        (
            "agent_count",
            (|r| r.agent_count = u32::MAX) as fn(&mut proto::RunInfo),
        ),
        ("agent_count", |r| r.agent_count = 0),
        ("world_size_voxels", |r| {
            r.world_size_voxels = MAX_WORLD_SIZE_VOXELS + 1;
        }),
        ("iterations_per_epoch", |r| {
            r.iterations_per_epoch = u32::MAX;
        }),
        ("frame_stride", |r| r.frame_stride = 0),
        ("log_time_nanos_per_iteration", |r| {
            r.log_time_nanos_per_iteration = 0;
        }),
        ("method", |r| r.method = 9),
        ("record_level", |r| r.record_level = 0),
        ("agent_types", |r| r.agent_types = vec![1; 2]),
        ("agent_types", |r| r.agent_types = vec![1, 1, 7]),
        ("structure", |r| r.structure = 10),
    ] {
        let mut r = run();
        f(&mut r);
        match Validator::new().check(&msg(0, 0, Record::Run(r))) {
            Verdict::Fatal(v) => assert_eq!(v.field, field, "{v}"),
            other => panic!("{field}: {other:?}"),
        }
    }
    // At the ceiling is fine.
    let mut r = run();
    r.agent_count = MAX_AGENTS;
    r.agent_types = vec![1; MAX_AGENTS as usize];
    assert_eq!(
        Validator::new().check(&msg(0, 0, Record::Run(r))),
        Verdict::Valid
    );
}

#[test]
fn each_hostile_field_is_left_out_and_named() {
    type Edit = fn(&mut Record);
    let cases: [(usize, &str, Edit); 22] = [
        (1, "size_voxels", |r| {
            if let Record::World(w) = r {
                w.size_voxels = 11;
            }
        }),
        (1, "valued_rock_cells", |r| {
            if let Record::World(w) = r {
                w.valued_rock_cells[2] = 100;
            }
        }),
        (1, "valued_rock_cells", |r| {
            if let Record::World(w) = r {
                w.valued_rock_cells[1] = 3;
            }
        }),
        (1, "lander_x_voxels", |r| {
            if let Record::World(w) = r {
                w.lander_x_voxels = u32::MAX;
            }
        }),
        (1, "rock_count", |r| {
            if let Record::World(w) = r {
                w.rock_count = 7;
            }
        }),
        (1, "first_global_iteration", |r| {
            if let Record::World(w) = r {
                w.first_global_iteration = u64::MAX;
            }
        }),
        (1, "centroids", |r| {
            if let Record::World(w) = r {
                w.centroids = vec![proto::Centroid {
                    x_voxels: f64::NAN,
                    ..Default::default()
                }];
            }
        }),
        (3, "x_voxels", |r| {
            if let Record::Frame(f) = r {
                f.x_voxels[1] = u32::MAX;
            }
        }),
        (3, "z_voxels", |r| {
            if let Record::Frame(f) = r {
                f.z_voxels[0] = 10;
            }
        }),
        (3, "x_voxels", |r| {
            if let Record::Frame(f) = r {
                f.x_voxels.clear();
            }
        }),
        (3, "fov_voxels", |r| {
            if let Record::Frame(f) = r {
                f.fov_voxels.pop();
            }
        }),
        (3, "iteration", |r| {
            if let Record::Frame(f) = r {
                f.iteration = u32::MAX;
            }
        }),
        (3, "activity", |r| {
            if let Record::Frame(f) = r {
                f.activity[2] = 6;
            }
        }),
        (3, "activity", |r| {
            if let Record::Frame(f) = r {
                f.activity[2] = -1;
            }
        }),
        (3, "fov_voxels", |r| {
            if let Record::Frame(f) = r {
                f.fov_voxels[0] = 4;
            }
        }),
        (3, "epoch", |r| {
            if let Record::Frame(f) = r {
                f.generation = 7;
            }
        }),
        (6, "iterations_detect", |r| {
            if let Record::Epoch(e) = r {
                e.iterations_detect.pop();
            }
        }),
        (6, "rocks_rejected", |r| {
            if let Record::Epoch(e) = r {
                e.rocks_rejected.push(0);
            }
        }),
        (6, "iterations_detect..iterations_idle", |r| {
            if let Record::Epoch(e) = r {
                e.iterations_move[1] = 1;
            }
        }),
        (6, "iterations", |r| {
            if let Record::Epoch(e) = r {
                e.iterations = u32::MAX;
            }
        }),
        (6, "energy_final_units", |r| {
            if let Record::Epoch(e) = r {
                e.energy_final_units[0] = f64::NAN;
            }
        }),
        (6, "fov_final_voxels", |r| {
            if let Record::Epoch(e) = r {
                e.fov_final_voxels[2] = 0;
            }
        }),
    ];
    for (i, field, edit) in cases {
        let v = violation(&with(epoch(), i, edit));
        assert_eq!(v.field, field, "{v}");
        assert_eq!(v.sequence, u32::try_from(i).unwrap(), "{v}");
    }
}

#[test]
fn frames_and_events_follow_the_clock() {
    // A frame logged at another time than its iteration's.
    let mut m = epoch();
    m[3].log_time_nanos += 1;
    assert_eq!(violation(&m).field, "log_time");
    // A frame off the stride.
    let mut m = epoch();
    if let Record::Run(r) = &mut m[0].record {
        r.frame_stride = 2;
    }
    let (verdicts, integrity) = verdicts(&m);
    assert_eq!(
        verdicts[3],
        Verdict::LeftOut,
        "iteration 1 is off a stride of 2"
    );
    assert_eq!(verdicts[4], Verdict::Valid);
    assert_eq!(integrity.kinds()[0].first.field, "iteration");
    // A repeated frame.
    let mut m = epoch();
    m.insert(4, m[3].clone());
    assert_eq!(violation(&m).field, "iteration");
    // A world before the previous epoch's end.
    let mut m = epoch();
    m.push(msg(12, 7, Record::World(world(12))));
    assert_eq!(violation(&m).field, "first_global_iteration");
    // A summary shorter than its frames.
    let m = with(epoch(), 6, |r| {
        if let Record::Epoch(e) = r {
            e.iterations = 3;
        }
    });
    assert_eq!(violation(&m).field, "iterations");
}

#[test]
fn events_name_agents_and_rocks() {
    let event = |f: fn(&mut proto::Event)| {
        let mut e = proto::Event {
            test: true,
            iteration: 2,
            kind: proto::EventKind::Delivery as i32,
            agent: 1,
            rock_x_voxels: 7,
            rock_y_voxels: 1,
            rock_value: 1,
            detector: 0,
            evaluator: 2,
            relays: vec![0, 2],
            ..Default::default()
        };
        f(&mut e);
        let mut m = epoch();
        m.insert(4, msg(12, 9, Record::Event(e)));
        let (_, integrity) = verdicts(&m);
        integrity.kinds().first().map(|k| k.first.field)
    };
    assert_eq!(event(|_| {}), None);
    assert_eq!(event(|e| e.agent = u32::MAX), Some("agent"));
    assert_eq!(event(|e| e.rock_x_voxels = u32::MAX), Some("rock_x_voxels"));
    assert_eq!(event(|e| e.rock_y_voxels = 10), Some("rock_y_voxels"));
    assert_eq!(event(|e| e.relays = vec![3]), Some("relays"));
    assert_eq!(event(|e| e.detector = N), Some("detector"));
    assert_eq!(event(|e| e.kind = 0), Some("kind"));
    assert_eq!(
        event(|e| e.energy_units = f64::INFINITY),
        Some("energy_units")
    );
    assert_eq!(event(|e| e.iteration = 3), Some("log_time"));
    // A recharge carries no rock: its rock fields are not read.
    assert_eq!(
        event(|e| {
            e.kind = proto::EventKind::Recharge as i32;
            e.rock_x_voxels = u32::MAX;
        }),
        None
    );
}

#[test]
fn a_left_out_world_takes_its_epoch_with_it_and_warns_once_per_kind() {
    let m = with(epoch(), 1, |r| {
        if let Record::World(w) = r {
            w.size_voxels = 12;
        }
    });
    let (verdicts, integrity) = verdicts(&m);
    assert_eq!(verdicts[0], Verdict::Valid);
    assert!(verdicts[1..].iter().all(|v| *v == Verdict::LeftOut));
    let kinds: Vec<(&str, &str, u64)> = integrity
        .kinds()
        .iter()
        .map(|k| (k.first.topic, k.first.field, k.messages))
        .collect();
    assert_eq!(
        kinds,
        [
            ("/world", "size_voxels", 1),
            ("/frames", "epoch", 4),
            ("/epochs", "epoch", 1)
        ]
    );
    let warnings = integrity.warnings(Path::new("run.mcap"));
    assert_eq!(warnings.len(), 3);
    assert!(
        warnings[1].contains("run.mcap: /frames message 2, field epoch")
            && warnings[1].contains("4 /frames messages"),
        "{}",
        warnings[1]
    );
}

#[test]
fn messages_before_or_after_the_header_are_left_out() {
    let mut m = epoch();
    m.swap(0, 1);
    assert_eq!(verdicts(&m).0[0], Verdict::LeftOut);
    let mut m = epoch();
    m.push(msg(0, 8, Record::Run(run())));
    assert_eq!(violation(&m).field, "(record)");
}

#[test]
fn a_seeded_validator_checks_one_epochs_frames() {
    let header = Header::of(&run(), 0).unwrap();
    let mut facts = EpochFacts::of(&world(10));
    facts.iterations = Some(3);
    let mut v = Validator::for_epoch(header, facts);
    assert_eq!(v.check(&epoch()[2]), Verdict::Valid);
    // Iteration 3 is past the summary's 3 iterations.
    assert_eq!(v.check(&epoch()[5]), Verdict::LeftOut);
    assert_eq!(v.integrity().kinds()[0].first.field, "iteration");
}

/// Field names of the repeated fields of `message` in the compiled schema.
fn repeated_fields(message: &str) -> Vec<String> {
    use prost::Message as _;
    #[derive(Clone, PartialEq, prost::Message)]
    struct FileDescriptorSet {
        #[prost(message, repeated, tag = "1")]
        file: Vec<FileDescriptorProto>,
    }
    #[derive(Clone, PartialEq, prost::Message)]
    struct FileDescriptorProto {
        #[prost(message, repeated, tag = "4")]
        message_type: Vec<DescriptorProto>,
    }
    #[derive(Clone, PartialEq, prost::Message)]
    struct DescriptorProto {
        #[prost(string, optional, tag = "1")]
        name: Option<String>,
        #[prost(message, repeated, tag = "2")]
        field: Vec<FieldDescriptorProto>,
    }
    #[derive(Clone, PartialEq, prost::Message)]
    struct FieldDescriptorProto {
        #[prost(string, optional, tag = "1")]
        name: Option<String>,
        #[prost(int32, optional, tag = "4")]
        label: Option<i32>,
    }
    const LABEL_REPEATED: i32 = 3;
    let set = FileDescriptorSet::decode(crate::FILE_DESCRIPTOR_SET).unwrap();
    let found: Vec<&DescriptorProto> = set
        .file
        .iter()
        .flat_map(|f| &f.message_type)
        .filter(|m| m.name.as_deref() == Some(message))
        .collect();
    assert_eq!(found.len(), 1, "{message} in the schema");
    found[0]
        .field
        .iter()
        .filter(|f| f.label == Some(LABEL_REPEATED))
        .filter_map(|f| f.name.clone())
        .collect()
}

#[test]
fn every_per_agent_field_of_the_schema_is_validated() {
    // The schema says: per-agent repeated fields are indexed by agent id. Every repeated
    // field of EpochSummary and Frame is one; a new one must join the lists above.
    for (message, listed) in [
        (
            "EpochSummary",
            EPOCH_PER_AGENT
                .iter()
                .chain(EPOCH_PER_AGENT_SINCE_1_2)
                .chain(EPOCH_PER_AGENT_LIFETIME)
                .map(|f| f.name)
                .collect::<Vec<_>>(),
        ),
        ("Frame", FRAME_PER_AGENT.iter().map(|f| f.name).collect()),
    ] {
        let schema = repeated_fields(message);
        for field in &schema {
            assert!(
                listed.contains(&field.as_str()),
                "{message}.{field} is a per-agent field of the schema: add `{field}` to the \
                 per_agent! list of {message} in schemas/src/validate.rs"
            );
        }
        assert_eq!(
            schema.len(),
            listed.len(),
            "{message}: {listed:?} vs {schema:?}"
        );
    }
}
