//! The committed layout (`contrib/foxglove/redrock.json`) against the output's contract: it
//! names only topics and fields the writer produces, in the rerun replay's colours, and its
//! panel tree is whole.

use std::collections::BTreeSet;

use prost_types::{FileDescriptorSet, field_descriptor_proto::Type};
use serde_json::Value;

use super::{STATS_DESCRIPTOR, STATS_SCHEMA, topics};
use crate::display::ACTIVITIES;

fn layout() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../contrib/foxglove/redrock.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("the layout is committed"))
        .expect("the layout is JSON")
}

/// Whether `path` (`a.b`) names a numeric field of message `name` in the stats descriptor.
fn numeric_field(fds: &FileDescriptorSet, name: &str, path: &str) -> bool {
    let message = fds
        .file
        .iter()
        .flat_map(|f| {
            f.message_type
                .iter()
                .map(move |m| (format!("{}.{}", f.package(), m.name()), m))
        })
        .find(|(full, _)| full == name)
        .map(|(_, m)| m);
    let Some(message) = message else {
        return false;
    };
    let (head, rest) = path
        .split_once('.')
        .map_or((path, None), |(h, r)| (h, Some(r)));
    let Some(field) = message.field.iter().find(|f| f.name() == head) else {
        return false;
    };
    match (field.r#type(), rest) {
        (Type::Message, Some(rest)) => {
            numeric_field(fds, field.type_name().trim_start_matches('.'), rest)
        }
        (Type::Double | Type::Float | Type::Uint32 | Type::Int32 | Type::Uint64, None) => true,
        _ => false,
    }
}

fn panel_ids(node: &Value, out: &mut Vec<String>) {
    match node {
        Value::String(id) => out.push(id.clone()),
        Value::Object(o) => {
            for key in ["first", "second"] {
                panel_ids(&o[key], out);
            }
        }
        other => panic!("not a layout node: {other}"),
    }
}

#[test]
fn the_layout_names_what_the_writer_writes() {
    let layout = layout();
    let configs = layout["configById"].as_object().expect("configById");
    let fds: FileDescriptorSet =
        prost::Message::decode(STATS_DESCRIPTOR).expect("the stats descriptor decodes");
    let written: BTreeSet<&str> = [topics::WORLD, topics::AGENTS, topics::LINKS]
        .into_iter()
        .chain(topics::ROCKS)
        .collect();
    // The 3D panel shows every scene topic, and nothing else.
    let scene = &configs["3D!redrock-swarm"];
    let shown: BTreeSet<&str> = scene["topics"]
        .as_object()
        .expect("3D topics")
        .iter()
        .filter(|(_, v)| v["visible"] == Value::Bool(true))
        .map(|(k, _)| k.as_str())
        .collect();
    assert_eq!(shown, written);
    assert_eq!(scene["followTf"], super::frames::WORLD);
    // Every plotted path is a numeric field of /stats; the activity plot uses the palette.
    let mut plotted = 0;
    for (id, config) in configs.iter().filter(|(id, _)| id.starts_with("Plot!")) {
        for p in config["paths"].as_array().expect("paths") {
            let value = p["value"].as_str().expect("path value");
            let field = value
                .strip_prefix(&format!("{}.", topics::STATS))
                .unwrap_or_else(|| panic!("{id}: {value} is not on {}", topics::STATS));
            assert!(numeric_field(&fds, STATS_SCHEMA, field), "{id}: {value}");
            plotted += 1;
        }
    }
    assert!(plotted >= 10, "{plotted} series");
    let activity = configs["Plot!redrock-activity"]["paths"]
        .as_array()
        .expect("paths");
    assert_eq!(activity.len(), ACTIVITIES.len());
    for (p, (name, rgb)) in activity.iter().zip(ACTIVITIES) {
        assert_eq!(p["label"], name);
        let hex = format!("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
        assert_eq!(p["color"], hex.as_str(), "{name}");
    }
    assert_eq!(
        configs["RosOut!redrock-events"]["topicToRender"],
        topics::EVENTS
    );
    // The panel tree holds every configured panel but the tabs' contents, and only those.
    let mut ids = Vec::new();
    panel_ids(&layout["layout"], &mut ids);
    for tab in configs["Tab!redrock-series"]["tabs"]
        .as_array()
        .expect("tabs")
    {
        panel_ids(&tab["layout"], &mut ids);
    }
    let ids: BTreeSet<String> = ids.into_iter().collect();
    let configured: BTreeSet<String> = configs.keys().cloned().collect();
    assert_eq!(ids, configured);
}
