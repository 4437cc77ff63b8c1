//! Mesh import: an Abaqus `.inp` and an LS-DYNA `.k` of the same mesh give the same
//! model, and every malformed file of a table gets its own clear error.

use solver::io::{read_inp, read_kfile};
use solver::mesh::{BlockParams, Mesh};
use std::fmt::Write as _;
use std::path::Path;

fn block() -> Mesh {
    BlockParams { size: [2.0, 1.0, 1.0], cells: [2, 1, 1], origin: [0.0; 3] }.build()
}

/// The block as `.inp`, ids offset by 100 (nodes) and 10 (elements), with a set
/// by GENERATE, one given by list, and an element written over two lines.
fn inp_text(m: &Mesh) -> String {
    let mut s = String::from("** test mesh\n*HEADING\nblock\n*NODE, NSET=ALLN\n");
    for (i, p) in m.nodes.iter().enumerate() {
        let _ = writeln!(s, "{}, {:e}, {:e}, {:e}", i + 101, p[0], p[1], p[2]);
    }
    s.push_str("*ELEMENT, TYPE=C3D8R, ELSET=SOLID\n");
    for (e, c) in m.elements.iter().enumerate() {
        let ids: Vec<String> = c.iter().map(|n| (n + 101).to_string()).collect();
        if e == 0 {
            let _ = writeln!(s, "{}, {},\n{}", e + 11, ids[..4].join(", "), ids[4..].join(", "));
        } else {
            let _ = writeln!(s, "{}, {}", e + 11, ids.join(", "));
        }
    }
    let xmin: Vec<String> = m.node_sets["xmin"].iter().map(|n| (n + 101).to_string()).collect();
    let _ = writeln!(s, "*NSET, NSET=xmin\n{},", xmin.join(", "));
    let first = 101;
    let last = 100 + m.nodes.len();
    let _ = writeln!(s, "*NSET, NSET=every_other, GENERATE\n{first}, {last}, 2");
    s.push_str("*MATERIAL, NAME=STEEL\n*ELASTIC\n200e9, 0.3\n");
    s
}

/// The same block as `.k`: nodes in fixed columns, elements free format.
fn k_text(m: &Mesh) -> String {
    let mut s = String::from("*KEYWORD\n$ test mesh\n*NODE\n");
    for (i, p) in m.nodes.iter().enumerate() {
        let _ = writeln!(s, "{:8}{:16.9e}{:16.9e}{:16.9e}{:8}{:8}", i + 101, p[0], p[1], p[2], 0, 0);
    }
    s.push_str("*ELEMENT_SOLID\n");
    for (e, c) in m.elements.iter().enumerate() {
        let ids: Vec<String> = c.iter().map(|n| (n + 101).to_string()).collect();
        let _ = writeln!(s, "{}, 1, {}", e + 11, ids.join(", "));
    }
    let xmin: Vec<String> = m.node_sets["xmin"].iter().map(|n| format!("{:10}", n + 101)).collect();
    s.push_str("*SET_NODE_LIST_TITLE\nxmin\n         1       0.0       0.0       0.0       0.0\n");
    for chunk in xmin.chunks(8) {
        let _ = writeln!(s, "{}", chunk.concat());
    }
    let every: Vec<String> = (101..=100 + m.nodes.len()).step_by(2).map(|n| n.to_string()).collect();
    s.push_str("*SET_NODE_LIST\n2\n");
    let _ = writeln!(s, "{}", every.join(", "));
    s.push_str("*END\n");
    s
}

#[test]
fn inp_and_k_of_the_same_mesh_give_the_same_model() {
    let m = block();
    let a = read_inp(&inp_text(&m), Path::new("block.inp")).expect("valid .inp");
    let b = read_kfile(&k_text(&m), Path::new("block.k")).expect("valid .k");
    assert_eq!(a.elements, m.elements);
    assert_eq!(b.elements, m.elements);
    for (p, q) in a.nodes.iter().zip(&b.nodes) {
        for c in 0..3 {
            assert!((p[c] - q[c]).abs() < 1e-9, "{p:?} vs {q:?}");
        }
    }
    assert_eq!(a.nodes.len(), m.nodes.len());
    assert_eq!(a.node_sets["xmin"], m.node_sets["xmin"]);
    assert_eq!(b.node_sets["xmin"], m.node_sets["xmin"]);
    let every: Vec<u32> = (0..m.nodes.len() as u32).step_by(2).collect();
    assert_eq!(a.node_sets["every_other"], every);
    assert_eq!(b.node_sets["2"], every);
    assert_eq!(a.element_sets["SOLID"], vec![0, 1]);
}

const NODES: &str = "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n";

#[test]
fn each_malformed_inp_gets_its_own_clear_error() {
    // (file text, expected line, expected words in the message)
    let cases: &[(String, Option<usize>, &str)] = &[
        (format!("{NODES}*ELEMENT, TYPE=C3D8\n1, 1,2,3,4,5,6,7,99\n"), Some(11), "unknown node 99"),
        (format!("{NODES}*ELEMENT, TYPE=C3D8\n1, 5,6,7,8,1,2,3,4\n"), Some(11), "inverted"),
        (format!("{NODES}*ELEMENT, TYPE=C3D8\n1, 1,2,3,4,5,6,7,5\n"), Some(11), "appears twice"),
        (format!("{NODES}*ELEMENT, TYPE=C3D8\n1, 1,2,3,4,5,6,7\n*NSET, NSET=A\n1\n"), Some(12), "ended after 8 of 9"),
        (format!("{NODES}*ELEMENT, TYPE=C3D4\n1, 1,2,3,4\n"), Some(10), "unsupported element type 'C3D4'"),
        ("*NODE\n1, 0.0, abc, 0.0\n".to_string(), Some(2), "expected a number, found 'abc'"),
        (
            "*NODE\n1, 0.0, 0.0, 0.0\n1, 1.0, 0.0, 0.0\n*ELEMENT, TYPE=C3D8\n".to_string(),
            Some(3),
            "node 1 is defined twice",
        ),
        (NODES.to_string(), None, "no hexahedral elements"),
        (
            format!("{NODES}*ELEMENT, TYPE=C3D8\n1, 1,2,3,4,5,6,7,8\n*NSET, NSET=A\n1, 42\n"),
            Some(13),
            "set A: unknown node 42",
        ),
        (format!("{NODES}*NSET, NSET=B, GENERATE\n5, 1\n"), Some(11), "need first <= last"),
        ("*NODE\n1, 0.0\n".to_string(), Some(2), "needs 'id, x, y, z'"),
    ];
    let mut seen = std::collections::HashSet::new();
    for (text, line, words) in cases {
        let err = read_inp(text, Path::new("bad.inp")).expect_err(words);
        let msg = err.to_string();
        assert!(msg.contains(words), "expected '{words}' in: {msg}");
        assert_eq!(err.line, *line, "line of: {msg}");
        assert!(msg.starts_with("bad.inp"), "the file is named: {msg}");
        assert!(seen.insert(msg.clone()), "two cases give the same message: {msg}");
    }
}

#[test]
fn each_malformed_k_gets_its_own_clear_error() {
    let nodes = "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,0,0,1\n6,1,0,1\n7,1,1,1\n8,0,1,1\n";
    let cases: &[(String, Option<usize>, &str)] = &[
        (format!("{nodes}*ELEMENT_SOLID\n1,1,1,2,3,4,5,6,7\n"), Some(11), "10 fields"),
        (format!("{nodes}*ELEMENT_SOLID\n1,1,1,2,3,4,5,6,7,77\n"), Some(11), "unknown node 77"),
        (
            format!("{nodes}*ELEMENT_SOLID\n1,1,1,2,3,4,5,6,7,8\n*SET_NODE_LIST\n3\n1,2,55\n"),
            Some(14),
            "set 3: unknown node 55",
        ),
        (format!("{nodes}*ELEMENT_SOLID_TET4TOTET10\n"), Some(10), "not supported"),
        ("*NODE\n1, 0.0, x, 0.0\n".to_string(), Some(2), "expected a number, found 'x'"),
        (format!("{nodes}*ELEMENT_SOLID\n1,1,1,2,3,4,8,7,6,5\n"), Some(11), "inverted"),
    ];
    for (text, line, words) in cases {
        let err = read_kfile(text, Path::new("bad.k")).expect_err(words);
        let msg = err.to_string();
        assert!(msg.contains(words), "expected '{words}' in: {msg}");
        assert_eq!(err.line, *line, "line of: {msg}");
    }
}

#[test]
fn a_scenario_runs_on_an_imported_mesh() {
    let dir = tests::temp_dir("mesh-file");
    std::fs::write(dir.join("bar.inp"), inp_text(&block())).expect("write");
    let scenario = format!(
        "name = \"imported\"\nunits = \"SI\"\n[mesh]\ngenerator = \"file\"\npath = \"bar.inp\"\n{}\n{}\n[time]\nend_time = 1e-4\n",
        tests::material_toml(0.3, 0.0),
        tests::bc("xmin", "[\"x\", \"y\", \"z\"]", None, 0.0)
    );
    std::fs::write(dir.join("s.toml"), scenario).expect("write");
    let loaded = solver::scenario::load(dir.join("s.toml").to_str().expect("utf8"), &[]).expect("valid");
    let sim = tests::simulation(&loaded, Some(1));
    assert_eq!(sim.model.mesh.elements.len(), 2);
    // Total mass: density times volume 2 m^3.
    assert!((sim.model.total_mass() - 2.0 * 7800.0).abs() < 1e-9);
}
