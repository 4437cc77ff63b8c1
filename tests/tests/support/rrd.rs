//! Reading Rerun recordings back with Rerun's own decoder (`re_log_encoding`,
//! what the `rerun` crate's rrd support is built on), for the tests that
//! include this file.

use re_chunk::Chunk;
use re_chunk::external::arrow::array::{Array, ArrayData};
use std::collections::BTreeMap;

/// Every chunk of a recording file.
pub fn chunks(path: &std::path::Path) -> Vec<Chunk> {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("the recording exists"));
    let decoder = re_log_encoding::Decoder::<re_log_types::LogMsg>::decode_eager(file).expect("an rrd file");
    let mut out = Vec::new();
    for msg in decoder {
        if let re_log_types::LogMsg::ArrowMsg(_, arrow) = msg.expect("decodes") {
            out.push(Chunk::from_arrow_msg(&arrow).expect("a chunk"));
        }
    }
    out
}

/// Per `(entity, component)`, each value logged (its arrow data, compared
/// element by element) at its `sim_time` in nanoseconds (`None` for static
/// data).
pub type Contents = BTreeMap<(String, String), Vec<(Option<i64>, ArrayData)>>;

/// What a recording holds, whatever its chunking and row ids: per entity and
/// component, each logged value at its `sim_time`, in time order.
#[allow(dead_code)] // Not every test that includes this file compares recordings.
pub fn contents(chunks: &[Chunk]) -> Contents {
    let mut out = Contents::new();
    let timeline = re_chunk::TimelineName::from("sim_time");
    for c in chunks {
        let times = c.timelines().get(&timeline).map(|t| t.times_raw().to_vec());
        for (id, column) in c.components().iter() {
            let list = &column.list_array;
            let rows = out.entry((c.entity_path().to_string(), id.to_string())).or_default();
            for row in 0..list.len() {
                let time = times.as_ref().map(|t| t[row]);
                rows.push((time, list.value(row).to_data()));
            }
        }
    }
    // Chunks of one entity need not come in time order.
    for rows in out.values_mut() {
        rows.sort_by_key(|r| r.0);
    }
    out
}
