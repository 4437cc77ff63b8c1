//! The binary without a display: the explorer cannot open a window and says how
//! to run headless instead (here, where Cargo gives the binary's path).

#[test]
fn the_explorer_without_a_display_says_how_to_run_headless() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spgcrack"))
        .args(["explore", "tension_bar", "--paused"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot open the explorer window") && err.contains("spgcrack run"), "{err}");
}
