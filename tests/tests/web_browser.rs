//! The browser build end to end: `web/build.sh` builds the bundle, a small HTTP
//! server serves `web/` on 127.0.0.1, headless Chromium (Debian's `chromium`,
//! which `.ci/run` installs) opens it, and the explorer must have started: the
//! canvas is drawn (not blank), the page's status line names the default scenario
//! with a simulated time above zero, and nothing panicked. Then, driven over
//! the DevTools protocol as a user with a keyboard: Ctrl+S downloads a
//! checkpoint, Ctrl+O opens it again, and the desktop build resumes both
//! downloads to the very bits of its own run (saved before the first
//! enrichment: the particles' shape functions still differ in the last bits).

use serde_json::json;
use solver::io::checkpoint;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use tests::browser::{Browser, Page, downloaded, serve};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("repo root").to_path_buf()
}

/// Runs headless Chromium; a run that has not ended after `WATCHDOG` is killed
/// and tried again with a fresh profile, up to three times. Under
/// `--virtual-time-budget` Chromium sometimes never finishes a run of this page
/// (seen here about once in six runs, with any HTTP server); the next run does.
fn chromium(args: &[&str], profile: &Path) -> std::process::Output {
    for attempt in 0..3 {
        let dir = profile.with_extension(format!("try{attempt}"));
        if let Some(out) = chromium_once(args, &dir) {
            return out;
        }
        eprintln!("chromium did not finish within {WATCHDOG:?} (attempt {}): retrying", attempt + 1);
    }
    panic!("chromium hung three times on {args:?}");
}

const WATCHDOG: Duration = Duration::from_secs(60);

fn chromium_once(args: &[&str], profile: &Path) -> Option<std::process::Output> {
    let child = Command::new("chromium")
        .args(tests::browser::CHROMIUM_FLAGS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("chromium runs (Debian: apt-get install chromium)");
    let id = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(WATCHDOG) {
        Ok(out) => Some(out.expect("chromium's output")),
        Err(_) => {
            // Debian's chromium is a wrapper script: kill its whole process group.
            let _ = Command::new("pkill").args(["-KILL", "-P", &id.to_string()]).status();
            let _ = Command::new("kill").args(["-KILL", &id.to_string()]).status();
            None
        }
    }
}

/// Builds the bundle with `web/build.sh` once for this file's tests (two builds
/// at once would race on `web/pkg`) and serves `web/`; the port.
fn bundle() -> u16 {
    static PORT: OnceLock<u16> = OnceLock::new();
    *PORT.get_or_init(|| {
        let build = Command::new(repo().join("web/build.sh")).output().expect("web/build.sh runs");
        let said = String::from_utf8_lossy(&build.stderr);
        assert!(build.status.success(), "web/build.sh failed:\n{said}");
        let wasm = repo().join("web/pkg/spgcrack_bg.wasm");
        let size = std::fs::metadata(&wasm).expect("the wasm module").len();
        println!("wasm module: {} KiB", size / 1024);
        serve(repo().join("web"))
    })
}

#[test]
fn the_explorer_runs_in_headless_chromium() {
    let port = bundle();
    let url = format!("http://127.0.0.1:{port}/");
    let dir = tests::temp_dir("web_browser");

    // The page after a few seconds of (virtual) time: its DOM, with the status line.
    let (status, _) = page_text(&url, &dir.join("profile-dom"));
    println!("status line: {status}");
    assert!(status.starts_with("Offset double-notched plate t = "), "no status line: {status:?}");
    let t: f64 = status
        .trim_start_matches("Offset double-notched plate t = ")
        .split(' ')
        .next()
        .and_then(|v| v.parse().ok())
        .expect("a time in the status line");
    assert!(t > 0.0, "the solver ran: {status}");

    // The picture: the canvas is drawn, not a blank page.
    let shot = dir.join("page.png");
    let out = chromium(
        &["--virtual-time-budget=3000", &format!("--screenshot={}", shot.display()), &url],
        &dir.join("profile-shot"),
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    let img = image::open(&shot).expect("a screenshot").to_rgb8();
    let lum: Vec<f64> =
        img.pixels().map(|p| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64).collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let sd = (lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64).sqrt();
    // The 3D view's light background next to egui's dark panels: a blank or
    // single-colour page has no spread.
    let bright = lum.iter().filter(|&&l| l > 180.0).count() as f64 / lum.len() as f64;
    let dark = lum.iter().filter(|&&l| l < 60.0).count() as f64 / lum.len() as f64;
    println!("screenshot: mean {mean:.1}, sd {sd:.1}, bright {bright:.2}, dark {dark:.2}");
    assert!(sd > 30.0 && bright > 0.1 && dark > 0.1, "the page looks blank: sd {sd:.1}, bright {bright}, dark {dark}");

    // The address chooses the scenario, its overrides and a paused start, as
    // `spgcrack explore` does: the bars at mesh.k = 2 stay at t = 0.
    let bars = format!("{url}?scenario=jointed_bars&set=mesh.k%3D2&paused");
    let (status, _) = page_text(&bars, &dir.join("profile-bars"));
    println!("bars, paused: {status}");
    assert!(status.starts_with("Two jointed bars t = 0.000 ms"), "status line: {status}");
    // A bad address says what is wrong, in the page.
    let (status, loading) = page_text(&format!("{url}?scenario=nope"), &dir.join("profile-bad"));
    println!("bad address: {loading}");
    assert!(status.is_empty(), "no explorer started: {status}");
    assert!(loading.contains("scenario=nope: no built-in scenario of that name"), "the page says: {loading}");
    // An override the scenario refuses: the solver's message, plain.
    let (status, loading) = page_text(&format!("{url}?set=mesh.k=abc"), &dir.join("profile-bad-set"));
    println!("bad override: {loading}");
    assert!(status.is_empty(), "no explorer started: {status}");
    assert!(
        loading.starts_with("spgcrack could not start: built-in notched_plate: --set mesh.k=abc: unknown field `k`"),
        "the page says: {loading}"
    );
}

/// The page at `url` after 3 s of virtual time: the text of its `#status` and `#loading`.
fn page_text(url: &str, profile: &Path) -> (String, String) {
    let dom = chromium(&["--virtual-time-budget=3000", "--dump-dom", url], profile);
    let (html, log) = (String::from_utf8_lossy(&dom.stdout), String::from_utf8_lossy(&dom.stderr));
    assert!(!log.contains("panicked"), "a panic in the page:\n{log}");
    let text = |id: &str| {
        html.split(&format!("<div id=\"{id}\""))
            .nth(1)
            .and_then(|s| s.split_once('>'))
            .map(|(_, rest)| rest.split("</div>").next().unwrap_or("").to_string())
            .unwrap_or_default()
    };
    (text("status"), text("loading"))
}

/// The simulated time (ms) in the page's status line, once it satisfies `ok`.
fn time_when(page: &mut Page, ok: impl Fn(f64) -> bool, what: &str, profile: &Path) -> f64 {
    let start = Instant::now();
    let mut status = String::new();
    while start.elapsed() < Duration::from_secs(240) {
        status = page.eval("document.getElementById('status').textContent").as_str().unwrap_or("").to_string();
        let t = status.split(" t = ").nth(1).and_then(|r| r.split(' ').next()).and_then(|v| v.parse::<f64>().ok());
        if let Some(t) = t.filter(|&t| ok(t)) {
            println!("{what}: {status} ({:.0} s)", start.elapsed().as_secs_f64());
            return t;
        }
        // Often: before the first enrichment the plate runs about 80 ms a second here.
        std::thread::sleep(Duration::from_millis(20));
    }
    let shot = profile.with_extension("png");
    page.screenshot(&shot);
    panic!("{what}: not reached in 240 s; status \"{status}\", page in {}\n{}", shot.display(), Browser::log(profile));
}

/// Space, then the time the run stopped at (ms): it stays there for 2 s.
fn pause(page: &mut Page, profile: &Path) -> f64 {
    page.key(' ');
    std::thread::sleep(Duration::from_millis(500));
    let paused = time_when(page, |_| true, "pausing", profile);
    std::thread::sleep(Duration::from_secs(2));
    time_when(page, |t| t == paused, "still paused", profile)
}

/// `.` twice, a step each, from the paused time `from` (ms): the time it stops
/// at (ms), after it, and it stays there for 2 s.
fn step_on(page: &mut Page, from: f64, what: &str, profile: &Path) -> f64 {
    page.key('.');
    let once = time_when(page, |t| t > from, what, profile);
    page.key('.');
    let twice = time_when(page, |t| t > once, "a second step", profile);
    std::thread::sleep(Duration::from_secs(2));
    time_when(page, |t| t == twice, "still paused after the steps", profile)
}

/// `spgcrack resume` of `ckpt` to the scenario's end on this machine: the state digest.
fn resumed_digest(ckpt: &Path, out: &Path) -> String {
    let (c, o) = (ckpt.to_str().expect("utf8"), out.to_str().expect("utf8"));
    tests::cli(&["resume", c, "--vtk-every", "0", "--quiet", "--out", o]).expect("resumes");
    summary_digest(out)
}

fn summary_digest(out: &Path) -> String {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    s["run"]["state_digest"].as_str().expect("a digest").to_string()
}

#[test]
fn a_checkpoint_saved_in_the_browser_opens_again_and_resumes_on_the_desktop_bit_for_bit() {
    let port = bundle();
    let dir = tests::temp_dir("web_checkpoint");
    let downloads = dir.join("downloads");
    std::fs::create_dir_all(&downloads).expect("downloads folder");
    let profile = dir.join("profile");
    let browser = Browser::launch(&profile);
    let mut page = Page::open(&browser, &format!("http://127.0.0.1:{port}/?paused"), &downloads);
    page.call("Page.setInterceptFileChooserDialog", json!({ "enabled": true }));

    // Before the plate's first enrichment (28.0 ms): the shape functions of
    // the particles still take `exp` from the platform's libm, which differs
    // between the desktop and wasm32 (ARCHITECTURE.md). Everything up to there
    // is the same bits on both.
    // Every save is of a paused run, so its time is known, and early: the
    // run goes fast before the first enrichment (up to 20 steps of about
    // 0.7 ms a frame) and a key takes a frame or two, so a run paused with
    // Space can be past it (from 19.4 ms it paused at 28.0 ms, enriched). So
    // the page starts paused (`?paused`) and goes on by single steps (`.`).
    time_when(&mut page, |t| t == 0.0, "paused at the start", &profile);
    std::thread::sleep(Duration::from_secs(2));
    time_when(&mut page, |t| t == 0.0, "still at the start", &profile);
    page.click(900.0, 300.0); // the 3D view: the canvas takes the keyboard
    let paused = step_on(&mut page, 0.0, "stepping from the start", &profile);
    page.ctrl_key('s');
    let saved =
        downloaded(&downloads, "spgcrack.ckpt", Duration::from_secs(60)).expect("Ctrl+S downloads a checkpoint");
    // Out of the way: Chromium writes the next download of that name over it.
    let first = dir.join("first.ckpt");
    std::fs::rename(&saved, &first).expect("moved");
    let c1 = checkpoint::read(&first).expect("the download is a checkpoint this build reads");
    let t1 = c1.snapshot.time();
    println!(
        "first checkpoint: {} bytes at {:.3} ms, step {}, {} cracks",
        std::fs::metadata(&first).expect("size").len(),
        t1 * 1e3,
        c1.snapshot.state.step,
        c1.snapshot.state.cracks.len()
    );
    let ms = |t: f64| format!("{:.3}", t * 1e3);
    assert_eq!(ms(t1), format!("{paused:.3}"), "the checkpoint is the paused state");
    assert!(c1.snapshot.state.enrichment.first_time.is_none(), "saved before the first enrichment, at {t1} s");

    // `.` steps on and stays paused; Ctrl+O with that file then goes back to
    // the checkpoint's time and stays there, paused; `.` steps it on.
    step_on(&mut page, t1 * 1e3, "stepping on", &profile);
    page.ctrl_key('o');
    let chooser =
        page.cdp.event("Page.fileChooserOpened", Duration::from_secs(30)).expect("Ctrl+O opens a file chooser");
    page.call("DOM.setFileInputFiles", json!({ "files": [first], "backendNodeId": chooser["backendNodeId"] }));
    time_when(&mut page, |t| format!("{t:.3}") == ms(t1), "reopened at the checkpoint's time", &profile);
    page.click(900.0, 300.0);
    let paused = step_on(&mut page, t1 * 1e3, "the reopened run steps on", &profile);
    page.ctrl_key('s');
    let second = downloaded(&downloads, "spgcrack.ckpt", Duration::from_secs(60)).expect("a second download");
    let c2 = checkpoint::read(&second).expect("a checkpoint");
    let t2 = c2.snapshot.time();
    assert_eq!(ms(t2), format!("{paused:.3}"), "the second checkpoint is the paused state");
    assert!(c2.snapshot.state.enrichment.first_time.is_none(), "saved before the first enrichment, at {t2} s");
    println!("second checkpoint at {:.3} ms", t2 * 1e3);
    assert!(t2 > t1, "the reopened run went on: {t2} s after {t1} s");
    // Space runs the reopened run on, and pauses it.
    page.key(' ');
    time_when(&mut page, |t| t > t2 * 1e3, "Space runs on", &profile);
    pause(&mut page, &profile);
    let log = Browser::log(&profile);
    assert!(!log.contains("panicked"), "a panic in the page:\n{log}");
    drop(browser);

    // The desktop build takes both browser checkpoints to the end and lands on
    // the bits of its own run from t = 0: the browser computed the same numbers.
    let whole = dir.join("whole");
    tests::cli(&["run", "notched_plate", "--vtk-every", "0", "--quiet", "--out", whole.to_str().expect("utf8")])
        .expect("runs");
    let digest = summary_digest(&whole);
    assert_eq!(resumed_digest(&first, &dir.join("resumed1")), digest, "the first browser checkpoint, resumed");
    assert_eq!(resumed_digest(&second, &dir.join("resumed2")), digest, "the reopened run's checkpoint, resumed");
}
