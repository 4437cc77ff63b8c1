//! The browser build end to end: `web/build.sh` builds the bundle, a small HTTP
//! server serves `web/` on 127.0.0.1, headless Chromium (Debian's `chromium`,
//! which `.ci/run` installs) opens it, and the explorer must have started: the
//! canvas is drawn (not blank), the page's status line names the default scenario
//! with a simulated time above zero, and nothing panicked.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("repo root").to_path_buf()
}

/// Serves `root` on an ephemeral loopback port until the process ends; returns the port.
fn serve(root: PathBuf) -> u16 {
    let listener = TcpListener::bind("127.0.0.1:0").expect("a loopback port");
    let port = listener.local_addr().expect("address").port();
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let root = root.clone();
            std::thread::spawn(move || {
                // A connection the browser opens and never uses must not hold a thread forever.
                let _ = stream.set_read_timeout(Some(Duration::from_secs(30)));
                let mut reader = BufReader::new(&stream);
                let mut line = String::new();
                if reader.read_line(&mut line).is_err() {
                    return;
                }
                // Drain the headers.
                let mut h = String::new();
                while reader.read_line(&mut h).is_ok_and(|n| n > 2) {
                    h.clear();
                }
                let path = line.split_whitespace().nth(1).unwrap_or("/").split('?').next().unwrap_or("/");
                let rel = if path == "/" { "index.html" } else { path.trim_start_matches('/') };
                let file = root.join(rel);
                let mut s = &stream;
                match (rel.contains(".."), std::fs::read(&file)) {
                    (false, Ok(body)) => {
                        let mime = match file.extension().and_then(|e| e.to_str()) {
                            Some("html") => "text/html; charset=utf-8",
                            Some("js") => "text/javascript",
                            Some("wasm") => "application/wasm",
                            _ => "application/octet-stream",
                        };
                        let _ = write!(
                            s,
                            "HTTP/1.1 200 OK\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                            body.len()
                        );
                        let _ = s.write_all(&body);
                    }
                    _ => {
                        let _ = write!(s, "HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
                    }
                }
                // Close gracefully: end our side, then read what the client still
                // sends until it closes; dropping a socket with unread input resets
                // it, and a reset can cut off the end of a response.
                let _ = s.flush();
                let _ = stream.shutdown(std::net::Shutdown::Write);
                let mut rest = Vec::new();
                let _ = std::io::Read::read_to_end(&mut reader, &mut rest);
            });
        }
    });
    port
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
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,800",
        ])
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

#[test]
fn the_explorer_runs_in_headless_chromium() {
    let build = Command::new(repo().join("web/build.sh")).output().expect("web/build.sh runs");
    let said = String::from_utf8_lossy(&build.stderr);
    assert!(build.status.success(), "web/build.sh failed:\n{said}");
    let wasm = repo().join("web/pkg/spgcrack_bg.wasm");
    let size = std::fs::metadata(&wasm).expect("the wasm module").len();
    println!("wasm module: {} KiB", size / 1024);
    let port = serve(repo().join("web"));
    let url = format!("http://127.0.0.1:{port}/");
    let dir = tests::temp_dir("web_browser");

    // The page after a few seconds of (virtual) time: its DOM, with the status line.
    let dom = chromium(&["--virtual-time-budget=3000", "--dump-dom", &url], &dir.join("profile-dom"));
    let html = String::from_utf8_lossy(&dom.stdout);
    let log = String::from_utf8_lossy(&dom.stderr);
    assert!(!log.contains("panicked"), "a panic in the page:\n{log}");
    let status = html
        .split("<div id=\"status\"")
        .nth(1)
        .and_then(|s| s.split_once('>'))
        .map(|(_, rest)| rest.split("</div>").next().unwrap_or("").to_string())
        .unwrap_or_default();
    println!("status line: {status}");
    assert!(status.starts_with("Offset double-notched plate t = "), "no status line in:\n{html}\n{log}");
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
}
