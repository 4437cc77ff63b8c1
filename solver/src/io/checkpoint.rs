//! Checkpoint files: a [`Snapshot`] with what rebuilds its model (the scenario's
//! text, overrides applied) and a digest of the mesh it was taken on.
//!
//! Layout: the 8 magic bytes `SPGCKPT\n`, the format version (u32, little
//! endian), the payload's length (u64, little endian), the payload (postcard,
//! a documented and stable serde wire format), and the payload's CRC-32
//! (u32, little endian). Written to a temporary name and renamed.

use crate::simulation::Snapshot;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file's first bytes.
pub const MAGIC: &[u8; 8] = b"SPGCKPT\n";
/// The format this build writes and reads. Raise it whenever `Checkpoint` or
/// anything in it changes shape.
pub const FORMAT_VERSION: u32 = 8;

/// What a checkpoint file holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The program that wrote it (`spgcrack --version`).
    pub program: String,
    /// The scenario as TOML, overrides applied (`LoadedScenario::text`).
    pub scenario_text: String,
    /// Where the scenario came from (file path or `built-in NAME`).
    pub origin: String,
    /// Folder that relative mesh paths are resolved against.
    pub base_dir: Option<PathBuf>,
    /// [`crate::Model::mesh_digest`] of the mesh it was taken on.
    pub mesh_digest: u64,
    /// The simulation.
    pub snapshot: Snapshot,
}

/// Why a checkpoint file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct CheckpointError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong with it.
    pub reason: String,
}

/// Writes `c` to `path` (atomically); returns the file's size (B).
pub fn write(path: &Path, c: &Checkpoint) -> Result<u64, CheckpointError> {
    let fail = |reason: String| CheckpointError { path: path.to_path_buf(), reason };
    let bytes = encode(c).map_err(fail)?;
    super::write_atomic(path, &bytes).map_err(|e| fail(format!("cannot write: {e}")))?;
    Ok(bytes.len() as u64)
}

/// The bytes of a checkpoint file of `c` (what [`write`] writes, [`decode`] reads).
pub fn encode(c: &Checkpoint) -> Result<Vec<u8>, String> {
    let payload = postcard::to_allocvec(c).map_err(|e| format!("cannot encode: {e}"))?;
    let mut bytes = Vec::with_capacity(payload.len() + 24);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&payload);
    bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    Ok(bytes)
}

/// Reads a checkpoint file, refusing another format version, a truncated file
/// and one whose checksum does not match.
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let fail = |reason: String| CheckpointError { path: path.to_path_buf(), reason };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    decode(&bytes).map_err(fail)
}

/// [`read`] of bytes in memory (the browser's upload).
pub fn decode(bytes: &[u8]) -> Result<Checkpoint, String> {
    if bytes.len() < 20 || &bytes[..8] != MAGIC {
        return Err("not a spgcrack checkpoint (it does not start with SPGCKPT)".into());
    }
    let word = |at: usize| u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let version = word(8);
    if version != FORMAT_VERSION {
        return Err(format!(
            "checkpoint format version {version}; this spgcrack reads version {FORMAT_VERSION} only (resume it with the spgcrack that wrote it)"
        ));
    }
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[12..20]);
    let len = u64::from_le_bytes(len);
    let have = bytes.len() as u64 - 20;
    if have < len.saturating_add(4) {
        return Err(format!("truncated: {have} bytes after the header, {} expected", len.saturating_add(4)));
    }
    if have > len + 4 {
        return Err(format!("{} bytes of trailing data after the checksum", have - len - 4));
    }
    let payload = &bytes[20..20 + len as usize];
    let stored = word(20 + len as usize);
    let actual = crc32fast::hash(payload);
    if stored != actual {
        return Err(format!("corrupted: checksum {actual:08x}, the file says {stored:08x}"));
    }
    postcard::from_bytes(payload).map_err(|e| format!("corrupted: {e}"))
}
