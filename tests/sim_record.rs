//! End-to-end: `redrock sim run` writes a complete, self-describing MCAP that the typed
//! reader reads back channel by channel, deterministically.

use crate::common;

use std::collections::BTreeMap;

use common::{files, run_args, s, sim, sim_with, tmp};
use redrock_schemas::{Record, RunReader, TopicSet, proto, topics};

fn read_all(path: &std::path::Path) -> Vec<redrock_schemas::LogMessage> {
    RunReader::open(path, TopicSet::ALL)
        .unwrap()
        .map(|m| m.expect("complete file reads without error"))
        .collect()
}

#[test]
fn frames_run_has_every_channel_consistent() {
    let dir = tmp();
    let out = dir.path().join("run.mcap");
    let o = sim(&run_args(s(&out), &["--iterations", "300"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let line = stdout.trim();
    assert!(line.starts_with(s(&out)), "{line}");
    assert!(
        line.contains(" rrvg=") && line.contains(" iterations=300 ") && line.contains(" wall="),
        "{line}"
    );
    assert_eq!(files(dir.path()), vec![out.clone()], "no .partial left");

    let msgs = read_all(&out);
    let times: Vec<u64> = msgs.iter().map(|m| m.log_time_nanos).collect();
    assert!(
        times.windows(2).all(|w| w[0] <= w[1]),
        "log_time never decreases"
    );
    let mut by_topic: BTreeMap<&str, usize> = BTreeMap::new();
    for m in &msgs {
        *by_topic.entry(m.topic()).or_default() += 1;
    }
    assert_eq!(by_topic[topics::RUN], 1);
    assert_eq!(by_topic[topics::WORLD], 1);
    assert_eq!(by_topic[topics::FRAMES], 300);
    assert_eq!(by_topic[topics::EPOCHS], 1);
    assert!(by_topic[topics::EVENTS] > 0);

    let Record::Run(run) = &msgs[0].record else {
        panic!("/run first")
    };
    assert_eq!(run.schema_version, Some(redrock_schemas::SCHEMA_VERSION));
    assert_eq!(run.method(), proto::Method::Heuristic);
    assert_eq!(
        (run.group_type.as_str(), run.structure, run.seed),
        ("Q", 7, 1)
    );
    assert_eq!(run.record_level(), proto::RecordLevel::Frames);
    assert_eq!(run.agent_count, 100);
    assert_eq!(run.iterations_per_epoch, 300);
    let types = &run.agent_types;
    let count = |t: proto::AgentType| types.iter().filter(|&&x| x == t as i32).count();
    assert_eq!(
        (
            count(proto::AgentType::Detector),
            count(proto::AgentType::Evaluator),
            count(proto::AgentType::Communicator)
        ),
        (60, 20, 20)
    );
    let cfg: toml::Table = toml::from_str(&run.config_toml).unwrap();
    assert_eq!(cfg["simulation"]["iterations"].as_integer(), Some(300));

    let world = msgs
        .iter()
        .find_map(|m| {
            if let Record::World(w) = &m.record {
                Some(w)
            } else {
                None
            }
        })
        .unwrap();
    // The calibrated defaults (docs/calibration-2.md): 7 071 valued rocks, the lander at the
    // corner of the base.
    assert_eq!(world.valued_rock_cells.len(), 7071);
    assert_eq!(world.rock_count, 40_000);
    assert_eq!(world.centroids.len(), 4);
    assert_eq!(
        (
            world.lander_x_voxels,
            world.lander_y_voxels,
            world.lander_z_voxels
        ),
        (0, 0, 0)
    );
    assert!(world.valued_rock_cells.windows(2).all(|w| w[0] < w[1]));

    let frames: Vec<&proto::Frame> = msgs
        .iter()
        .filter_map(|m| {
            if let Record::Frame(f) = &m.record {
                Some(f)
            } else {
                None
            }
        })
        .collect();
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.iteration as usize, k);
        for col in [
            &f.x_voxels,
            &f.y_voxels,
            &f.z_voxels,
            &f.energy_deciunits,
            &f.fov_voxels,
        ] {
            assert_eq!(col.len(), 100);
        }
        assert_eq!(f.activity.len(), 100);
        assert!(
            f.x_voxels
                .iter()
                .chain(&f.y_voxels)
                .chain(&f.z_voxels)
                .all(|&c| c < 200)
        );
        assert!(f.activity.iter().all(|&a| (0..=5).contains(&a)));
        // Heuristic explorers keep the configured FOV: at the calibrated (2) defaults the
        // networks' initial FOV, 9.
        assert!(f.fov_voxels.iter().all(|&v| v == 9));
    }
    let epoch = msgs
        .iter()
        .find_map(|m| {
            if let Record::Epoch(e) = &m.record {
                Some(e)
            } else {
                None
            }
        })
        .unwrap();
    assert!(epoch.test);
    assert_eq!(epoch.iterations, 300);
    assert_eq!(
        epoch.rrvg,
        frames.last().unwrap().rrvg,
        "summary and last frame agree"
    );
    for a in 0..100 {
        let total = epoch.iterations_detect[a]
            + epoch.iterations_evaluate[a]
            + epoch.iterations_move[a]
            + epoch.iterations_communicate[a]
            + epoch.iterations_recharge[a]
            + epoch.iterations_idle[a];
        assert_eq!(total, 300, "agent {a}");
        // Frames count the same activities the summary does.
        let detect = frames
            .iter()
            .filter(|f| f.activity[a] == proto::Activity::Detect as i32)
            .count();
        assert_eq!(detect as u32, epoch.iterations_detect[a]);
    }
    let line_rrvg: u32 = line
        .split(" rrvg=")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(line_rrvg, epoch.rrvg);

    let events: Vec<&proto::Event> = msgs
        .iter()
        .filter_map(|m| {
            if let Record::Event(e) = &m.record {
                Some(e)
            } else {
                None
            }
        })
        .collect();
    let deliveries = events
        .iter()
        .filter(|e| e.kind() == proto::EventKind::Delivery)
        .count();
    let evaluations = events
        .iter()
        .filter(|e| e.kind() == proto::EventKind::Evaluation)
        .count();
    assert_eq!(deliveries as u32, epoch.rrvg);
    assert_eq!(deliveries as u32, epoch.rocks_delivered.iter().sum::<u32>());
    assert_eq!(
        evaluations as u32,
        epoch.rocks_evaluated.iter().sum::<u32>()
    );
    let valued: std::collections::HashSet<u32> = world.valued_rock_cells.iter().copied().collect();
    for e in events
        .iter()
        .filter(|e| e.kind() == proto::EventKind::Delivery)
    {
        assert!(
            valued.contains(&(e.rock_x_voxels + 200 * e.rock_y_voxels)),
            "delivered rock is valued"
        );
        assert!(e.detector < 100 && e.evaluator < 100 && e.agent < 100);
    }
    // Chain credit: one unit per delivered rock, split in thirds.
    let credit: f64 = epoch.credit.iter().sum();
    assert!((credit - f64::from(epoch.rrvg)).abs() < 1e-6);
}

#[test]
fn config_is_attached_and_in_metadata() {
    let dir = tmp();
    let out = dir.path().join("run.mcap");
    assert!(
        sim(&run_args(
            s(&out),
            &["--iterations", "20", "--record", "summary"]
        ))
        .status
        .success()
    );
    let bytes = std::fs::read(&out).unwrap();
    let mut attachment = None;
    let mut metadata = None;
    for rec in mcap::read::LinearReader::new(&bytes).unwrap() {
        match rec.unwrap() {
            mcap::records::Record::Attachment { header, data, .. } => {
                attachment = Some((header.name, String::from_utf8(data.into_owned()).unwrap()));
            }
            mcap::records::Record::Metadata(m) => metadata = Some(m),
            _ => {}
        }
    }
    let (name, text) = attachment.expect("config attachment");
    assert_eq!(name, "config.toml");
    let printed = sim(&["config", "--set", "simulation.iterations=20"]);
    assert_eq!(
        text,
        String::from_utf8(printed.stdout).unwrap(),
        "attachment = effective config"
    );
    let m = metadata.expect("run metadata");
    assert_eq!(m.name, "redrock.run");
    assert_eq!(m.metadata["schema_version"], "1.4");
    assert_eq!(m.metadata["group_type"], "Q");
    // Channels embed protobuf schemas.
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    assert_eq!(summary.channels.len(), 7);
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("schema");
        assert_eq!(schema.encoding, "protobuf");
        assert_eq!(ch.message_encoding, "protobuf");
        assert!(schema.name.starts_with("redrock.v1."));
        assert!(!schema.data.is_empty());
    }
}

#[test]
fn record_levels_and_stride() {
    let dir = tmp();
    let count = |path: &std::path::Path| {
        let mut c = BTreeMap::new();
        for m in read_all(path) {
            *c.entry(m.topic()).or_insert(0usize) += 1;
        }
        c
    };
    let summary = dir.path().join("summary.mcap");
    assert!(
        sim(&run_args(
            s(&summary),
            &["--iterations", "100", "--record", "summary"]
        ))
        .status
        .success()
    );
    let c = count(&summary);
    assert!(
        !c.contains_key(topics::FRAMES) && !c.contains_key(topics::EVENTS),
        "{c:?}"
    );
    assert_eq!(c[topics::EPOCHS], 1);
    let events = dir.path().join("events.mcap");
    assert!(
        sim(&run_args(
            s(&events),
            &["--iterations", "100", "--record", "events"]
        ))
        .status
        .success()
    );
    let c = count(&events);
    assert!(!c.contains_key(topics::FRAMES), "{c:?}");
    // 100 iterations of a heuristic group: detections at least (the events level's point).
    assert!(
        c.get(topics::EVENTS).is_some_and(|&n| n > 0),
        "--record events writes /events: {c:?}"
    );
    assert_eq!(c[topics::EPOCHS], 1);
    let strided = dir.path().join("strided.mcap");
    assert!(
        sim(&run_args(
            s(&strided),
            &["--iterations", "100", "--frame-stride", "10"]
        ))
        .status
        .success()
    );
    assert_eq!(count(&strided)[topics::FRAMES], 10);
}

#[test]
fn same_seed_same_bytes_other_seed_other_run() {
    let dir = tmp();
    let a = dir.path().join("a.mcap");
    let b = dir.path().join("b.mcap");
    let c = dir.path().join("c.mcap");
    for (out, seed) in [(&a, "5"), (&b, "5"), (&c, "6")] {
        let mut argv = run_args(s(out), &["--iterations", "200"]);
        argv[8] = seed;
        assert!(sim(&argv).status.success());
    }
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "byte-identical"
    );
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
    let world = |p: &std::path::Path| {
        read_all(p)
            .into_iter()
            .find_map(|m| {
                if let Record::World(w) = m.record {
                    Some(w)
                } else {
                    None
                }
            })
            .unwrap()
    };
    assert_ne!(
        world(&a).valued_rock_cells,
        world(&c).valued_rock_cells,
        "different world"
    );
    assert_ne!(world(&a).centroids, world(&c).centroids);
}

#[test]
fn groups_and_config_commands() {
    let o = sim(&["groups"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 28, "header + 27 group types");
    let q = lines.iter().find(|l| l.starts_with("Q ")).unwrap();
    assert!(q.contains("60") && q.contains("20"), "{q}");
    let i = lines.iter().find(|l| l.starts_with("I ")).unwrap();
    assert!(
        i.contains("specialized") && i.contains("non-spec."),
        "I differs by rule: {i}"
    );

    let o = sim_with(
        "config --set agents.comm_range_voxels=42 --set credit.mode=group",
        &[],
    );
    assert!(o.status.success());
    let cfg: toml::Table = toml::from_str(&String::from_utf8(o.stdout).unwrap()).unwrap();
    assert_eq!(cfg["agents"]["comm_range_voxels"].as_float(), Some(42.0));
    assert_eq!(cfg["credit"]["mode"].as_str(), Some("group"));
    assert_eq!(cfg["simulation"]["iterations"].as_integer(), Some(2500));

    let dir = tmp();
    let file = dir.path().join("c.toml");
    std::fs::write(&file, "[agents]\nexplorers = 10\n").unwrap();
    let o = sim(&["config", "--config", s(&file)]);
    let cfg: toml::Table = toml::from_str(&String::from_utf8(o.stdout).unwrap()).unwrap();
    assert_eq!(cfg["agents"]["explorers"].as_integer(), Some(10));
    assert_eq!(cfg["agents"]["battery_units"].as_float(), Some(1000.0));
}
