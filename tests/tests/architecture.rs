//! Architecture invariants that a test can check.

/// `solver` depends on no GUI, rendering or Rerun crate (ARCHITECTURE.md).
#[test]
fn solver_depends_on_no_gui_rendering_or_rerun_crate() {
    let out = std::process::Command::new(env!("CARGO"))
        .args(["tree", "--offline", "-p", "solver", "-e", "normal,build", "--prefix", "none", "--format", "{p}"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("cargo tree runs");
    assert!(out.status.success(), "cargo tree failed: {}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.lines().any(|l| l.starts_with("solver ")), "unexpected output: {tree}");
    for banned in ["egui", "eframe", "wgpu", "winit", "rerun", "re_", "glow", "epaint"] {
        let hit: Vec<&str> = tree.lines().filter(|l| l.starts_with(banned)).collect();
        assert!(hit.is_empty(), "solver pulls in {hit:?}");
    }
}
