//! Abaqus / CalculiX input files: `*NODE`, `*ELEMENT, TYPE=C3D8*`, `*NSET`, `*ELSET`
//! (with `GENERATE`). Other keywords and their data lines are skipped.

use super::raw_mesh::{MeshFileError, RawMesh, parse_id, parse_real};
use crate::mesh::Mesh;
use std::path::Path;

enum Block {
    Skip,
    Node { nset: Option<String> },
    Element { elset: Option<String>, pending: Vec<u64>, first_line: usize },
    Set { name: String, generate: bool, nodes: bool },
}

/// Parses an `.inp` text; `path` is used in error messages.
pub fn read_inp(text: &str, path: &Path) -> Result<Mesh, MeshFileError> {
    let mut raw = RawMesh::default();
    let mut block = Block::Skip;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let err = |r: String| MeshFileError::new(path, Some(n), r);
        let t = line.trim();
        if t.is_empty() || t.starts_with("**") {
            continue;
        }
        if let Some(kw) = t.strip_prefix('*') {
            if let Block::Element { pending, .. } = &block
                && !pending.is_empty()
            {
                return Err(err(format!("element data ended after {} of 9 values", pending.len())));
            }
            block = keyword(kw).map_err(err)?;
            // A set exists from its header on, even with no members (an empty
            // set is refused by name where a boundary uses it).
            if let Block::Set { name, nodes, .. } = &block {
                let sets = if *nodes { &mut raw.node_sets } else { &mut raw.element_sets };
                sets.entry(name.clone()).or_default();
            }
            continue;
        }
        let fields: Vec<&str> = t.split(',').map(str::trim).filter(|f| !f.is_empty()).collect();
        match &mut block {
            Block::Skip => {}
            Block::Node { nset } => {
                if !(3..=4).contains(&fields.len()) {
                    return Err(err(format!("*NODE line needs 'id, x, y, z', found {} values", fields.len())));
                }
                let id = parse_id(fields[0], "node id").map_err(err)?;
                let mut x = [0.0; 3];
                for c in 0..fields.len() - 1 {
                    x[c] = parse_real(fields[c + 1], "node coordinate").map_err(err)?;
                }
                raw.nodes.push((id, x, n));
                if let Some(s) = nset {
                    raw.node_sets.entry(s.clone()).or_default().ids.push((id, n));
                }
            }
            Block::Element { elset, pending, first_line } => {
                if pending.is_empty() {
                    *first_line = n;
                }
                for f in &fields {
                    pending.push(parse_id(f, "element field").map_err(err)?);
                }
                if pending.len() > 9 {
                    return Err(err(format!(
                        "element {} has {} nodes: C3D8 elements have 8",
                        pending[0],
                        pending.len() - 1
                    )));
                }
                if pending.len() == 9 && !t.ends_with(',') {
                    let id = pending[0];
                    let mut conn = [0u64; 8];
                    conn.copy_from_slice(&pending[1..9]);
                    raw.elements.push((id, conn, *first_line));
                    if let Some(s) = elset {
                        raw.element_sets.entry(s.clone()).or_default().ids.push((id, n));
                    }
                    pending.clear();
                }
            }
            Block::Set { name, generate, nodes } => {
                let set = if *nodes { &mut raw.node_sets } else { &mut raw.element_sets };
                let set = set.entry(name.clone()).or_default();
                if *generate {
                    if !(2..=3).contains(&fields.len()) {
                        return Err(err("GENERATE line needs 'first, last[, step]'".into()));
                    }
                    let a = parse_id(fields[0], "GENERATE first").map_err(err)?;
                    let b = parse_id(fields[1], "GENERATE last").map_err(err)?;
                    let s = if fields.len() == 3 { parse_id(fields[2], "GENERATE step").map_err(err)? } else { 1 };
                    if s == 0 || b < a {
                        return Err(err(format!("GENERATE {a}, {b}, {s}: need first <= last and step >= 1")));
                    }
                    let count = (b - a) / s + 1;
                    if count > crate::mesh::MAX_GENERATED_ELEMENTS as u64 {
                        return Err(err(format!(
                            "GENERATE {a}, {b}, {s}: {count} members, at most {}",
                            crate::mesh::MAX_GENERATED_ELEMENTS
                        )));
                    }
                    set.ids.extend((a..=b).step_by(s as usize).map(|id| (id, n)));
                } else {
                    for f in &fields {
                        set.ids.push((
                            parse_id(f, "set member (set names inside sets are not supported)").map_err(err)?,
                            n,
                        ));
                    }
                }
            }
        }
    }
    if let Block::Element { pending, first_line, .. } = &block
        && !pending.is_empty()
    {
        return Err(MeshFileError::new(path, Some(*first_line), "element data ended early: need id and 8 nodes"));
    }
    raw.finish(path)
}

/// Reads a keyword line (without its `*`) into the block it opens.
fn keyword(kw: &str) -> Result<Block, String> {
    let mut parts = kw.split(',').map(str::trim);
    let name = parts.next().unwrap_or("").to_ascii_uppercase();
    let mut params = std::collections::HashMap::new();
    for p in parts.filter(|p| !p.is_empty()) {
        let (k, v) = p.split_once('=').unwrap_or((p, ""));
        params.insert(k.trim().to_ascii_uppercase(), v.trim().to_string());
    }
    let get = |k: &str| params.get(k).cloned().filter(|v| !v.is_empty());
    Ok(match name.as_str() {
        "NODE" => Block::Node { nset: get("NSET") },
        "ELEMENT" => {
            let ty = get("TYPE").ok_or("*ELEMENT without TYPE=")?;
            if !ty.to_ascii_uppercase().starts_with("C3D8") {
                return Err(format!(
                    "unsupported element type '{ty}': only 8-node hexahedra (C3D8, C3D8R, ...) are supported"
                ));
            }
            Block::Element { elset: get("ELSET"), pending: Vec::new(), first_line: 0 }
        }
        "NSET" | "ELSET" => {
            let key = if name == "NSET" { "NSET" } else { "ELSET" };
            let set = get(key).ok_or_else(|| format!("*{name} without {key}="))?;
            Block::Set { name: set, generate: params.contains_key("GENERATE"), nodes: name == "NSET" }
        }
        "INCLUDE" => return Err("*INCLUDE is not supported: paste the included file in".into()),
        _ => Block::Skip,
    })
}
