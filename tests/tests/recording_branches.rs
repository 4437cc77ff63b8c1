//! Recordings of resumed runs (issue 18, part 4): a resume writes a recording
//! the Rerun viewer opens beside the parent's: the same application id, a
//! recording id of its own, the same `sim_time` timeline, continuing from the
//! checkpoint's time with the parent's values.

use re_chunk::{Chunk, TimelineName};
use tests::{cli, temp_dir};

/// The store (application and recording id) and chunks of a recording file.
fn read(path: &std::path::Path) -> (re_log_types::StoreId, Vec<Chunk>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("the recording exists"));
    let decoder = re_log_encoding::Decoder::<re_log_types::LogMsg>::decode_eager(file).expect("an rrd file");
    let (mut store, mut chunks) = (None, Vec::new());
    for msg in decoder {
        if let re_log_types::LogMsg::ArrowMsg(id, arrow) = msg.expect("decodes") {
            store.get_or_insert(id);
            chunks.push(Chunk::from_arrow_msg(&arrow).expect("a chunk"));
        }
    }
    (store.expect("some data"), chunks)
}

/// `(sim_time in ns, value)` of the scalar series `entity`, time-ordered.
fn series(chunks: &[Chunk], entity: &str) -> Vec<(i64, f64)> {
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let mut out = Vec::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == entity) {
        let Some(times) = c.timelines().get(&TimelineName::from("sim_time")) else { continue };
        let values: Vec<f64> = c.iter_slices::<f64>(scalars).map(|s| s[0]).collect();
        out.extend(times.times_raw().iter().copied().zip(values));
    }
    out.sort_by_key(|p| p.0);
    out
}

#[test]
fn a_resumed_run_records_a_branch_beside_its_parent() {
    let dir = temp_dir("recording-branches");
    let (parent, branch) = (dir.join("parent.rrd"), dir.join("branch.rrd"));
    let out = dir.join("run");
    let (p, o) = (parent.to_str().expect("utf8"), out.to_str().expect("utf8"));
    cli(&[
        "run",
        "tension_bar",
        "--end-time",
        "2e-3",
        "--quiet",
        "--vtk-every",
        "0",
        "--out",
        o,
        "--checkpoint-every",
        "1e-3",
        "--rerun-save",
        p,
    ])
    .expect("runs");
    let ckpt = std::fs::read_dir(out.join("checkpoints")).expect("folder").next().expect("one").expect("entry").path();
    let at = solver::io::checkpoint::read(&ckpt).expect("reads").snapshot.time();
    let (b, c) = (branch.to_str().expect("utf8"), ckpt.to_str().expect("utf8"));
    let resumed = dir.join("resumed");
    let r = resumed.to_str().expect("utf8");
    cli(&["resume", c, "--quiet", "--vtk-every", "0", "--out", r, "--rerun-save", b]).expect("resumes");

    let ((parent_id, parent_chunks), (branch_id, branch_chunks)) = (read(&parent), read(&branch));
    assert_eq!(parent_id.application_id(), branch_id.application_id(), "one application: the viewer groups them");
    assert_ne!(parent_id.recording_id(), branch_id.recording_id(), "a recording per branch");
    let entity = "/plots/reaction_force/xmax";
    let (ps, bs) = (series(&parent_chunks, entity), series(&branch_chunks, entity));
    assert!(!ps.is_empty() && !bs.is_empty(), "{entity} in both: {} and {} points", ps.len(), bs.len());
    let start = (at * 1e9).round() as i64;
    assert!(
        bs.first().is_some_and(|p| (p.0 - start).abs() <= 1),
        "the branch starts at the checkpoint: {:?} vs {start} ns",
        bs.first()
    );
    // From the checkpoint on, the same times and values as the parent's.
    let tail: Vec<_> = ps.iter().filter(|p| p.0 >= bs[0].0).copied().collect();
    assert_eq!(tail, bs);
    let _ = std::fs::remove_dir_all(&dir);
}
