//! LS-DYNA keyword files: `*NODE`, `*ELEMENT_SOLID`, `*SET_NODE_LIST` (and `_TITLE`).
//! Fields may be comma-separated (free format) or in the fixed columns of the
//! manual (I8 ids, E16 coordinates, I10 set members). Other keywords are skipped.

use super::raw_mesh::{MeshFileError, RawMesh, parse_id, parse_real};
use crate::mesh::Mesh;
use std::path::Path;

enum Block {
    Skip,
    Node,
    Solid,
    SetTitle,
    SetHeader { title: Option<String> },
    SetMembers { name: String },
}

/// Splits a card into fields: by commas when it has any, otherwise by the fixed
/// `widths` (the last width repeats), falling back to white space when a fixed
/// field does not parse.
fn fields(line: &str, widths: &[usize]) -> Vec<String> {
    if line.contains(',') {
        return line.split(',').map(|f| f.trim().to_string()).filter(|f| !f.is_empty()).collect();
    }
    let mut out = Vec::new();
    let mut pos = 0;
    let chars: Vec<char> = line.chars().collect();
    let mut w = 0;
    while pos < chars.len() {
        let width = widths[w.min(widths.len() - 1)];
        let end = (pos + width).min(chars.len());
        out.push(chars[pos..end].iter().collect::<String>().trim().to_string());
        pos = end;
        w += 1;
    }
    let fixed_ok = out.iter().all(|f| f.is_empty() || f.replace(['d', 'D'], "e").parse::<f64>().is_ok());
    if fixed_ok {
        while out.last().is_some_and(|f| f.is_empty()) {
            out.pop();
        }
        out
    } else {
        line.split_whitespace().map(str::to_string).collect()
    }
}

/// Parses a `.k` text; `path` is used in error messages.
pub fn read_kfile(text: &str, path: &Path) -> Result<Mesh, MeshFileError> {
    let mut raw = RawMesh::default();
    let mut block = Block::Skip;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let err = |r: String| MeshFileError::new(path, Some(n), r);
        if line.trim().is_empty() || line.starts_with('$') {
            continue;
        }
        if let Some(kw) = line.trim().strip_prefix('*') {
            let kw = kw.trim().to_ascii_uppercase();
            block = match kw.as_str() {
                "NODE" => Block::Node,
                "ELEMENT_SOLID" => Block::Solid,
                "SET_NODE_LIST" | "SET_NODE" => Block::SetHeader { title: None },
                "SET_NODE_LIST_TITLE" | "SET_NODE_TITLE" => Block::SetTitle,
                "INCLUDE" => {
                    return Err(err("*INCLUDE is not supported: paste the included file in".into()));
                }
                k if k.starts_with("ELEMENT_SOLID_") => {
                    return Err(err(format!("*{k} is not supported: use plain *ELEMENT_SOLID with 8 nodes")));
                }
                _ => Block::Skip,
            };
            continue;
        }
        match &mut block {
            Block::Skip => {}
            Block::Node => {
                let f = fields(line, &[8, 16, 16, 16, 8, 8]);
                if f.len() < 4 {
                    return Err(err(format!("*NODE card needs 'nid x y z', found {} fields", f.len())));
                }
                let id = parse_id(&f[0], "node id").map_err(err)?;
                let mut x = [0.0; 3];
                for c in 0..3 {
                    x[c] = parse_real(&f[c + 1], "node coordinate").map_err(err)?;
                }
                raw.nodes.push((id, x, n));
            }
            Block::Solid => {
                let f = fields(line, &[8]);
                if f.len() != 10 {
                    return Err(err(format!(
                        "*ELEMENT_SOLID card needs 'eid pid n1 .. n8' (10 fields), found {}",
                        f.len()
                    )));
                }
                let id = parse_id(&f[0], "element id").map_err(err)?;
                let mut conn = [0u64; 8];
                for a in 0..8 {
                    conn[a] = parse_id(&f[a + 2], "element node").map_err(err)?;
                }
                raw.elements.push((id, conn, n));
            }
            Block::SetTitle => block = Block::SetHeader { title: Some(line.trim().to_string()) },
            Block::SetHeader { title } => {
                let f = fields(line, &[10]);
                let sid = f.first().ok_or_else(|| err("set card needs a set id".into()))?;
                let sid = parse_id(sid, "set id").map_err(err)?;
                let name = title.take().unwrap_or_else(|| sid.to_string());
                raw.node_sets.entry(name.clone()).or_default();
                block = Block::SetMembers { name };
            }
            Block::SetMembers { name } => {
                let set = raw.node_sets.entry(name.clone()).or_default();
                for f in fields(line, &[10]) {
                    let id = parse_id(&f, "set member").map_err(err)?;
                    if id != 0 {
                        set.ids.push((id, n));
                    }
                }
            }
        }
    }
    raw.finish(path)
}
