//! Open-source hygiene: the licence texts, `CITATION.cff`, the changelog, the
//! third-party licences of what the binary links, and `--version`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root").to_owned()
}

fn read(name: &str) -> String {
    std::fs::read_to_string(root().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The workspace's `[workspace.package]` table.
fn package() -> toml::Value {
    let manifest: toml::Value = toml::from_str(&read("Cargo.toml")).expect("Cargo.toml");
    manifest["workspace"]["package"].clone()
}

/// The crate version all packages share.
fn version() -> String {
    package()["version"].as_str().expect("version").to_owned()
}

#[test]
fn licence_texts_are_the_standard_ones() {
    let mit = read("LICENSE-MIT");
    assert!(mit.starts_with("MIT License"), "LICENSE-MIT starts with its title");
    assert!(mit.contains("Permission is hereby granted, free of charge"));
    assert!(mit.contains("THE SOFTWARE IS PROVIDED \"AS IS\""));
    let apache = read("LICENSE-APACHE");
    assert!(apache.contains("Apache License\n                        Version 2.0, January 2004"));
    assert!(apache.contains("END OF TERMS AND CONDITIONS"));
    // The 201-line text as the Apache Software Foundation publishes it.
    assert_eq!(apache.lines().count(), 201);
    assert_eq!(package()["license"].as_str(), Some("MIT OR Apache-2.0"));
    // No placeholder metadata: no invented repository or homepage.
    let text = read("Cargo.toml");
    for placeholder in ["example.invalid", "example.com", "TODO"] {
        assert!(!text.contains(placeholder), "Cargo.toml holds the placeholder {placeholder}");
    }
    let readme = read("README.md");
    assert!(readme.contains("LICENSE-MIT") && readme.contains("LICENSE-APACHE"), "README has a licence section");
}

#[test]
fn citation_file_is_valid_cff_with_the_paper_as_reference() {
    let docs = yaml_rust2::YamlLoader::load_from_str(&read("CITATION.cff")).expect("CITATION.cff parses as YAML");
    assert_eq!(docs.len(), 1);
    let cff = &docs[0];
    // CFF 1.2 requires cff-version, message, title and authors.
    assert_eq!(cff["cff-version"].as_str(), Some("1.2.0"));
    assert!(cff["message"].as_str().is_some_and(|m| !m.trim().is_empty()));
    assert!(cff["title"].as_str().is_some_and(|t| t.starts_with("spgcrack")));
    let authors = cff["authors"].as_vec().expect("authors is a list");
    assert!(!authors.is_empty());
    for a in authors {
        assert!(a["name"].as_str().is_some() || a["family-names"].as_str().is_some(), "author {a:?} has a name");
    }
    assert_eq!(cff["version"].as_str(), Some(version().as_str()), "CITATION.cff's version is the crate's");
    let date = cff["date-released"].as_str().expect("date-released");
    assert!(date.len() == 10 && date.as_bytes()[4] == b'-' && date.as_bytes()[7] == b'-', "date {date} is YYYY-MM-DD");
    let refs = cff["references"].as_vec().expect("references is a list");
    let paper = refs
        .iter()
        .find(|r| r["doi"].as_str() == Some("10.1016/j.cagd.2019.101795"))
        .expect("the paper (Ren, Wu and Lyu 2019) is a reference");
    assert_eq!(paper["type"].as_str(), Some("article"));
    for key in ["title", "journal"] {
        assert!(paper[key].as_str().is_some(), "reference has {key}");
    }
    let names: Vec<&str> =
        paper["authors"].as_vec().expect("authors").iter().filter_map(|a| a["family-names"].as_str()).collect();
    assert_eq!(names, ["Ren", "Wu", "Lyu"]);
}

#[test]
fn changelog_has_this_version_and_marks_result_changes() {
    let log = read("CHANGELOG.md");
    let version = version();
    assert!(log.contains("## [Unreleased]"));
    assert!(log.contains(&format!("## [{version}] - ")), "CHANGELOG.md has a section for {version}");
    assert!(log.contains("## [0.1.0] - "), "the first version is in the changelog");
    assert!(log.contains("**[results]**"), "changes of numerical results are marked");
    assert!(log.contains("### Changed defaults"));
}

#[test]
fn version_names_the_crate_version_and_the_commit() {
    use clap::Parser;
    let err = spgcrack::cli::Cli::try_parse_from(["spgcrack", "--version"]).expect_err("--version prints and stops");
    assert_eq!(err.kind(), clap::error::ErrorKind::DisplayVersion);
    let text = err.to_string();
    let version = version();
    assert!(text.starts_with(&format!("spgcrack {version} (")), "{text}");
    // The commit the binary was built from, when the source tree is a git checkout.
    let head = std::process::Command::new("git").args(["rev-parse", "--short=12", "HEAD"]).current_dir(root()).output();
    if let Ok(out) = head
        && out.status.success()
        && std::env::var("SPGCRACK_GIT_COMMIT").is_err()
    {
        let commit = String::from_utf8_lossy(&out.stdout).trim().to_owned();
        assert_eq!(text.trim_end(), format!("spgcrack {version} ({commit})"));
    }
}

// ---- third-party licences ---------------------------------------------------

/// Licences a crate linked into the binary may carry (one of an `OR`, all of an
/// `AND`): permissive ones, and MPL-2.0 (file-level copyleft, which distributing
/// a binary with the unchanged sources available satisfies).
const ALLOWED: &[&str] = &[
    "MIT",
    "MIT-0",
    "Apache-2.0",
    "Apache-2.0 WITH LLVM-exception",
    "BSD-2-Clause",
    "BSD-3-Clause",
    "0BSD",
    "ISC",
    "Zlib",
    "Unlicense",
    "BSL-1.0",
    "CC0-1.0",
    "Unicode-3.0",
    "CDLA-Permissive-2.0",
    "OFL-1.1",
    "Ubuntu-font-1.0",
    "MPL-2.0",
];

/// Whether an SPDX licence expression (with the old `/` for `OR`) is satisfied
/// by the allowed licences.
fn allowed(expr: &str) -> bool {
    let spaced = expr.replace('/', " OR ").replace('(', " ( ").replace(')', " ) ");
    let tokens: Vec<&str> = spaced.split_whitespace().collect();
    let mut pos = 0;
    let ok = or_expr(&tokens, &mut pos);
    assert_eq!(pos, tokens.len(), "licence expression {expr:?} parsed to its end");
    ok
}

fn or_expr(t: &[&str], pos: &mut usize) -> bool {
    let mut ok = and_expr(t, pos);
    while t.get(*pos) == Some(&"OR") {
        *pos += 1;
        ok |= and_expr(t, pos);
    }
    ok
}

fn and_expr(t: &[&str], pos: &mut usize) -> bool {
    let mut ok = atom(t, pos);
    while t.get(*pos) == Some(&"AND") {
        *pos += 1;
        ok &= atom(t, pos);
    }
    ok
}

fn atom(t: &[&str], pos: &mut usize) -> bool {
    if t.get(*pos) == Some(&"(") {
        *pos += 1;
        let ok = or_expr(t, pos);
        assert_eq!(t.get(*pos), Some(&")"), "unbalanced licence expression");
        *pos += 1;
        return ok;
    }
    let mut id = t.get(*pos).expect("licence identifier").to_string();
    *pos += 1;
    if t.get(*pos) == Some(&"WITH") {
        id = format!("{id} WITH {}", t.get(*pos + 1).expect("exception"));
        *pos += 2;
    }
    ALLOWED.contains(&id.as_str())
}

#[test]
fn licence_expressions_evaluate_as_spdx_says() {
    assert!(allowed("MIT OR Apache-2.0"));
    assert!(allowed("Apache-2.0 OR GPL-2.0-only"));
    assert!(!allowed("GPL-2.0-only"));
    assert!(!allowed("MIT AND GPL-3.0-or-later"));
    assert!(allowed("(MIT OR Apache-2.0) AND Unicode-3.0"));
    assert!(!allowed("(MIT OR GPL-3.0) AND AGPL-3.0"));
    assert!(allowed("MIT/Apache-2.0"));
    assert!(allowed("Apache-2.0 WITH LLVM-exception OR GPL-2.0"));
    assert!(!allowed("GPL-2.0 WITH Classpath-exception-2.0"));
}

/// The crates linked into the `spgcrack` binary on this platform (normal
/// dependencies, not build scripts or tests), with their licence expressions.
fn linked_crates() -> BTreeMap<(String, String), String> {
    let out = std::process::Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--locked", "--filter-platform", "x86_64-unknown-linux-gnu"])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("cargo metadata JSON");
    let packages: BTreeMap<&str, &serde_json::Value> =
        meta["packages"].as_array().expect("packages").iter().map(|p| (p["id"].as_str().expect("id"), p)).collect();
    let nodes: BTreeMap<&str, &serde_json::Value> = meta["resolve"]["nodes"]
        .as_array()
        .expect("resolve")
        .iter()
        .map(|n| (n["id"].as_str().expect("id"), n))
        .collect();
    let root_id = packages.iter().find(|(_, p)| p["name"] == "spgcrack").map(|(id, _)| *id).expect("spgcrack");
    let mut seen = BTreeSet::new();
    let mut stack = vec![root_id];
    while let Some(id) = stack.pop() {
        if !seen.insert(id) {
            continue;
        }
        for dep in nodes[id]["deps"].as_array().expect("deps") {
            let normal = dep["dep_kinds"].as_array().expect("dep_kinds").iter().any(|k| k["kind"].is_null());
            if normal {
                stack.push(dep["pkg"].as_str().expect("pkg"));
            }
        }
    }
    seen.iter()
        .map(|id| packages[id])
        .filter(|p| p["source"].is_string()) // our own crates have no source
        .map(|p| {
            let licence = p["license"].as_str().map(str::to_owned).unwrap_or_else(|| {
                panic!("{} {} declares no SPDX licence (only a file): review it by hand", p["name"], p["version"])
            });
            (
                (p["name"].as_str().expect("name").to_owned(), p["version"].as_str().expect("version").to_owned()),
                licence,
            )
        })
        .collect()
}

const THIRD_PARTY: &str = "docs/THIRD_PARTY_LICENSES.md";

fn third_party_document(crates: &BTreeMap<(String, String), String>) -> String {
    let mut by_licence: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for ((name, version), licence) in crates {
        by_licence.entry(licence).or_default().push(format!("{name} {version}"));
    }
    let mut doc = String::from(
        "# Third-party licences\n\n\
         What the `spgcrack` binary bundles besides its own code (MIT OR Apache-2.0).\n\n\
         ## Assets\n\n\
         | Asset | Origin | Licence |\n|---|---|---|\n\
         | `assets/fonts/DejaVuSans.ttf` (plot labels) | DejaVu fonts | Bitstream Vera Fonts licence with the DejaVu changes in the public domain: `assets/fonts/DejaVuSans-LICENSE.txt` |\n\
         | `assets/colormaps/viridis.csv` | matplotlib's viridis (van der Walt, Smith, Firing), 9 stops | CC0-1.0 |\n\
         | `assets/colormaps/turbo.csv` | Google's Turbo (Mikhailov 2019), 17 stops of its polynomial fit | Apache-2.0 |\n\n\
         ## Rust crates\n\n\
         The crates linked into the native binary (x86_64 Linux, default features),\n\
         grouped by the licence expression each declares. The test\n\
         `tests/tests/open_source.rs` checks that every expression is satisfied by\n\
         a permissive licence (or MPL-2.0) and that this list is current;\n\
         `UPDATE_LICENSES=1 cargo test -p tests --test open_source` rewrites it.\n\n",
    );
    doc.push_str(&format!("{} crates.\n", crates.len()));
    for (licence, names) in &by_licence {
        doc.push_str(&format!("\n### {licence} ({})\n\n{}\n", names.len(), names.join(", ")));
    }
    doc
}

#[test]
fn linked_crates_have_allowed_licences_and_are_listed() {
    let crates = linked_crates();
    assert!(crates.len() > 100, "the graphics stack and Rerun bring hundreds of crates, found {}", crates.len());
    let refused: Vec<String> =
        crates.iter().filter(|(_, l)| !allowed(l)).map(|((n, v), l)| format!("{n} {v}: {l}")).collect();
    assert!(refused.is_empty(), "crates whose licence is not allowed:\n{}", refused.join("\n"));
    let expected = third_party_document(&crates);
    let path = root().join(THIRD_PARTY);
    if std::env::var_os("UPDATE_LICENSES").is_some() {
        std::fs::write(&path, &expected).expect("write the third-party list");
    }
    let current = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        current == expected,
        "{THIRD_PARTY} is out of date with Cargo.lock: run UPDATE_LICENSES=1 cargo test -p tests --test open_source"
    );
}
