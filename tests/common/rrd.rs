//! Reading `.rrd` recordings back with rerun's own decoder, for the tests that check what a
//! replay wrote.

use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

/// Rows per (entity, timeline) of the recording store of an `.rrd` ("static" for static).
pub fn rows(rrd: &Path) -> BTreeMap<(String, String), usize> {
    let file = std::fs::File::open(rrd).unwrap();
    let mut out = BTreeMap::new();
    let mut recordings = 0;
    for msg in DecoderApp::decode_lazy(BufReader::new(file)) {
        match msg.expect("the .rrd decodes") {
            LogMsg::SetStoreInfo(info) => {
                if info.info.store_id.kind() == rerun::StoreKind::Recording {
                    recordings += 1;
                }
            }
            LogMsg::ArrowMsg(store, arrow) => {
                if store.kind() != rerun::StoreKind::Recording {
                    continue; // the blueprint
                }
                let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
                let entity = chunk.entity_path().to_string();
                if chunk.is_static() {
                    *out.entry((entity.clone(), "static".to_owned()))
                        .or_default() += chunk.num_rows();
                }
                for timeline in chunk.timelines().keys() {
                    *out.entry((entity.clone(), timeline.as_str().to_owned()))
                        .or_default() += chunk.num_rows();
                }
            }
            LogMsg::BlueprintActivationCommand(_) => {}
        }
    }
    assert_eq!(recordings, 1, "one recording in {}", rrd.display());
    out
}

/// Rows of `entity` (with or without its leading `/`) on `timeline`.
pub fn count(rows: &BTreeMap<(String, String), usize>, entity: &str, timeline: &str) -> usize {
    rows.get(&(format!("/{entity}"), timeline.to_owned()))
        .or_else(|| rows.get(&(entity.to_owned(), timeline.to_owned())))
        .copied()
        .unwrap_or(0)
}
