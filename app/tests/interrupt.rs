//! Ctrl-C, SIGTERM or SIGHUP during a headless recorded run: the run stops at
//! the next frame, and the history, the summary (saying `interrupted`) and the
//! recording (under its final name, a complete Rerun file) are all there.

#[test]
fn ctrl_c_closes_history_summary_and_recording() {
    interrupt_with("INT");
}

#[test]
fn sigterm_closes_the_outputs_as_ctrl_c_does() {
    interrupt_with("TERM");
}

#[test]
fn sighup_closes_the_outputs_as_ctrl_c_does() {
    interrupt_with("HUP");
}

fn interrupt_with(signal: &str) {
    let dir = std::env::temp_dir().join(format!("spgcrack_interrupt_{signal}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let rrd = dir.join("run.rrd");
    let out = dir.join("run");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_spgcrack"))
        .args(["run", "notched_plate", "--quiet", "--vtk-every", "0", "--out"])
        .arg(&out)
        .arg("--rerun-save")
        .arg(&rrd)
        .spawn()
        .expect("starts");
    // Wait until a few frames are written (past the cheap first steps), then interrupt.
    let start = std::time::Instant::now();
    loop {
        let rows = std::fs::read_to_string(out.join("history.csv.tmp"))
            .or_else(|_| std::fs::read_to_string(out.join("history.csv")))
            .map_or(0, |s| s.lines().count());
        if rows > 5 || start.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let kill = std::process::Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("kill");
    assert!(kill.success());
    let status = child.wait().expect("exits");
    assert!(!status.success(), "an interrupted run is not a success");
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary written");
    assert!(summary.contains("\"status\": \"interrupted at t ="), "{summary}");
    let history = std::fs::read_to_string(out.join("history.csv")).expect("history written");
    assert!(history.lines().count() > 2);
    let bytes = std::fs::read(&rrd).expect("the recording has its final name");
    assert!(bytes.len() > 1000 && bytes.starts_with(b"RRF2"), "{} bytes", bytes.len());
    assert!(!dir.join("run.rrd.partial").exists());
    assert!(!out.join("history.csv.tmp").exists(), "no temporary file left after SIG{signal}");
    let _ = std::fs::remove_dir_all(&dir);
}
