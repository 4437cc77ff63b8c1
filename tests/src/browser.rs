//! Headless Chromium driven over the Chrome DevTools Protocol, for the browser
//! tests that press keys and move files: a browser process with its DevTools
//! socket, and a blocking client that sends commands and keeps the events.
//!
//! Protocol reference: <https://chromedevtools.github.io/devtools-protocol/>.

use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The flags of every headless Chromium of the tests: no sandbox (root in CI),
/// WebGL2 on SwiftShader, no network of its own, its log on stderr, 1280 x 800.
pub const CHROMIUM_FLAGS: [&str; 12] = [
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
];

/// A headless Chromium with remote debugging on an ephemeral port; killed on drop.
pub struct Browser {
    child: Child,
    /// The browser-wide DevTools WebSocket URL.
    pub ws_url: String,
}

impl Browser {
    /// Starts Debian's `chromium` with a fresh profile in `profile` (its log goes to
    /// `profile/chromium.log`) and waits for its DevTools port.
    pub fn launch(profile: &Path) -> Browser {
        let _ = std::fs::remove_dir_all(profile);
        std::fs::create_dir_all(profile).expect("profile folder");
        let log = std::fs::File::create(profile.join("chromium.log")).expect("log file");
        // A second download from the same page is held for the user's "Allow"
        // (Chromium's automatic-downloads setting): this user has allowed it.
        std::fs::create_dir_all(profile.join("Default")).expect("profile folder");
        let prefs = json!({
            "profile": { "default_content_setting_values": { "automatic_downloads": 1 } },
            "download": { "prompt_for_download": false },
        });
        std::fs::write(profile.join("Default/Preferences"), prefs.to_string()).expect("preferences");
        let child = Command::new("chromium")
            .args(CHROMIUM_FLAGS)
            .args([
                "--disable-renderer-backgrounding",
                "--disable-background-timer-throttling",
                "--remote-debugging-port=0",
            ])
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("chromium runs (Debian: apt-get install chromium)");
        let mut browser = Browser { child, ws_url: String::new() };
        // Chromium writes the port and the browser's path here once it listens.
        let port_file = profile.join("DevToolsActivePort");
        let start = Instant::now();
        loop {
            if let Ok(text) = std::fs::read_to_string(&port_file)
                && let Some((port, path)) = text.split_once('\n')
                && !path.trim().is_empty()
            {
                browser.ws_url = format!("ws://127.0.0.1:{}{}", port.trim(), path.trim());
                return browser;
            }
            assert!(start.elapsed() < Duration::from_secs(60), "chromium opened no DevTools port in 60 s");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Chromium's log so far.
    pub fn log(profile: &Path) -> String {
        std::fs::read_to_string(profile.join("chromium.log")).unwrap_or_default()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        // Debian's chromium is a wrapper script: end its children too.
        let _ = Command::new("pkill").args(["-KILL", "-P", &self.child.id().to_string()]).status();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A DevTools client on one WebSocket: commands by id, events kept until asked for.
pub struct Cdp {
    socket: tungstenite::WebSocket<TcpStream>,
    next_id: u64,
    events: Vec<Value>,
}

impl Cdp {
    /// Connects to a DevTools WebSocket URL (`ws://127.0.0.1:PORT/...`).
    pub fn connect(ws_url: &str) -> Cdp {
        let host = ws_url.trim_start_matches("ws://").split('/').next().expect("host:port");
        let stream = TcpStream::connect(host).expect("the DevTools socket");
        let (socket, _) = tungstenite::client(ws_url, stream).expect("the DevTools handshake");
        Cdp { socket, next_id: 1, events: Vec::new() }
    }

    /// Sends `method` with `params` (to the page `session`, or the browser when
    /// `None`) and returns its `result`; panics with the protocol's error message.
    pub fn call(&mut self, session: Option<&str>, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        let mut msg = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = session {
            msg["sessionId"] = s.into();
        }
        self.socket.send(tungstenite::Message::text(msg.to_string())).expect("a DevTools command sent");
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let m = self.receive(deadline).unwrap_or_else(|| panic!("no answer to {method} in 60 s"));
            if m["id"] == id {
                if let Some(e) = m.get("error") {
                    panic!("{method}: {e}");
                }
                return m["result"].clone();
            }
            self.events.push(m);
        }
    }

    /// Waits up to `timeout` for an event named `method` and returns its `params`.
    pub fn event(&mut self, method: &str, timeout: Duration) -> Option<Value> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(i) = self.events.iter().position(|e| e["method"] == method) {
                return Some(self.events.remove(i)["params"].clone());
            }
            let m = self.receive(deadline)?;
            self.events.push(m);
        }
    }

    /// The next message, or `None` at the deadline.
    fn receive(&mut self, deadline: Instant) -> Option<Value> {
        loop {
            let left = deadline.checked_duration_since(Instant::now())?;
            self.socket.get_ref().set_read_timeout(Some(left.max(Duration::from_millis(1)))).expect("a timeout");
            match self.socket.read() {
                Ok(tungstenite::Message::Text(t)) => return Some(serde_json::from_str(&t).expect("DevTools JSON")),
                Ok(_) => continue,
                Err(tungstenite::Error::Io(e))
                    if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) =>
                {
                    continue;
                }
                Err(e) => panic!("the DevTools socket: {e}"),
            }
        }
    }
}

/// A page: a DevTools session attached to one tab.
pub struct Page {
    /// The client.
    pub cdp: Cdp,
    /// The tab's session id.
    pub session: String,
}

impl Page {
    /// Opens `url` in a new tab of `browser`, with downloads allowed into `downloads`.
    pub fn open(browser: &Browser, url: &str, downloads: &Path) -> Page {
        let mut cdp = Cdp::connect(&browser.ws_url);
        cdp.call(
            None,
            "Browser.setDownloadBehavior",
            json!({ "behavior": "allow", "downloadPath": downloads, "eventsEnabled": true }),
        );
        let target = cdp.call(None, "Target.createTarget", json!({ "url": url }))["targetId"].clone();
        let attached = cdp.call(None, "Target.attachToTarget", json!({ "targetId": target, "flatten": true }));
        let session = attached["sessionId"].as_str().expect("a session id").to_string();
        let mut page = Page { cdp, session };
        page.call("Page.enable", json!({}));
        page.call("Runtime.enable", json!({}));
        page
    }

    /// A command to this page.
    pub fn call(&mut self, method: &str, params: Value) -> Value {
        let session = self.session.clone();
        self.cdp.call(Some(&session), method, params)
    }

    /// The value of a JavaScript expression.
    pub fn eval(&mut self, expression: &str) -> Value {
        let r = self.call("Runtime.evaluate", json!({ "expression": expression, "returnByValue": true }));
        r["result"]["value"].clone()
    }

    /// A PNG of the page as it is now, written to `path` (for a failing test's report).
    pub fn screenshot(&mut self, path: &Path) {
        let r = self.call("Page.captureScreenshot", json!({ "format": "png" }));
        let png = data_encoding::BASE64.decode(r["data"].as_str().unwrap_or("").as_bytes()).expect("base64 PNG");
        std::fs::write(path, png).expect("screenshot written");
    }

    /// Presses `key` (a lower-case letter) with Ctrl held, as a user does.
    pub fn ctrl_key(&mut self, key: char) {
        let upper = key.to_ascii_uppercase();
        for kind in ["keyDown", "keyUp"] {
            self.call(
                "Input.dispatchKeyEvent",
                json!({
                    "type": kind,
                    "modifiers": 2,
                    "key": key.to_string(),
                    "code": format!("Key{upper}"),
                    "windowsVirtualKeyCode": upper as u32,
                }),
            );
        }
    }

    /// Presses and releases `key`: a space, a period or a lower-case letter.
    pub fn key(&mut self, key: char) {
        let (code, vk) = match key {
            ' ' => ("Space".to_string(), 32),
            '.' => ("Period".to_string(), 190),
            _ => (format!("Key{}", key.to_ascii_uppercase()), key.to_ascii_uppercase() as u32),
        };
        for kind in ["keyDown", "keyUp"] {
            let mut e = json!({ "type": kind, "key": key.to_string(), "code": code, "windowsVirtualKeyCode": vk });
            if kind == "keyDown" {
                e["text"] = key.to_string().into();
            }
            self.call("Input.dispatchKeyEvent", e);
        }
    }

    /// A left click at `(x, y)` CSS pixels.
    pub fn click(&mut self, x: f64, y: f64) {
        for kind in ["mousePressed", "mouseReleased"] {
            self.call(
                "Input.dispatchMouseEvent",
                json!({ "type": kind, "x": x, "y": y, "button": "left", "clickCount": 1 }),
            );
        }
    }
}

/// Serves `root` on an ephemeral loopback port until the process ends; returns the port.
pub fn serve(root: PathBuf) -> u16 {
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

/// Waits up to `timeout` for a file named `name` in `dir` (Chromium writes a
/// download to a temporary name and renames it when complete).
pub fn downloaded(dir: &Path, name: &str, timeout: Duration) -> Option<PathBuf> {
    let path = dir.join(name);
    let start = Instant::now();
    while start.elapsed() < timeout {
        if path.is_file() {
            return Some(path);
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    None
}
