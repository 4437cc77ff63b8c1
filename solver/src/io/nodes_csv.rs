//! Node lists as CSV: `x[,y[,z]]` rows, a header line allowed, `#` comments
//! (the input of `spgcrack shape-functions`).

use super::MeshFileError;
use std::path::Path;

/// Most nodes a node list may have: a meshfree approximation uses tens.
pub const MAX_CSV_NODES: usize = 100_000;

/// Parses node positions from CSV text; `path` names the file in errors.
pub fn read_nodes_csv(text: &str, path: &Path) -> Result<Vec<[f64; 3]>, MeshFileError> {
    let mut nodes = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let err = |reason: String| MeshFileError::new(path, Some(i + 1), reason);
        let f: Vec<&str> = t.split(',').map(str::trim).collect();
        let parsed: Result<Vec<f64>, _> = f.iter().map(|v| v.parse::<f64>()).collect();
        match parsed {
            Ok(v) if (1..=3).contains(&v.len()) && v.iter().any(|x| !x.is_finite()) => {
                return Err(err(format!("coordinates must be finite numbers, found '{t}'")));
            }
            Ok(v) if (1..=3).contains(&v.len()) => {
                if nodes.len() == MAX_CSV_NODES {
                    return Err(err(format!("more than {MAX_CSV_NODES} nodes")));
                }
                nodes.push([0, 1, 2].map(|k| v.get(k).copied().unwrap_or(0.0)));
            }
            _ if i == 0 => continue, // header
            _ => return Err(err(format!("expected 'x[,y[,z]]' numbers, found '{t}'"))),
        }
    }
    if nodes.is_empty() {
        return Err(MeshFileError::new(path, None, "no nodes"));
    }
    Ok(nodes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_header_comments_and_refusals() {
        let p = Path::new("n.csv");
        let n = read_nodes_csv("x,y,z\n# a comment\n0,0,0\n1,2\n3\n", p).expect("parses");
        assert_eq!(n, vec![[0.0; 3], [1.0, 2.0, 0.0], [3.0, 0.0, 0.0]]);
        assert_eq!(read_nodes_csv("x\n0,0,inf\n", p).expect_err("refused").line, Some(2));
        assert!(read_nodes_csv("x,y,z\n0,a,0\n", p).expect_err("refused").to_string().starts_with("n.csv:2: expected"));
        assert!(read_nodes_csv("# nothing\n", p).expect_err("refused").reason.contains("no nodes"));
    }
}
