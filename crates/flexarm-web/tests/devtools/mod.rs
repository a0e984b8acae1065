//! A headless Chromium driven over the Chrome DevTools Protocol, the few
//! commands the page tests need: open a page, evaluate a script (awaiting
//! its promise), click an element with real mouse events at its centre,
//! wait for a condition, take a screenshot. One WebSocket to the browser
//! (tokio-tungstenite), the page's session attached "flat" on it.
//!
//! Debian's chromium (`apt-get install chromium`, as `.ci/run` does). A
//! crate such as chromiumoxide would bring the whole generated protocol
//! for these five commands; this is the protocol's own JSON.

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

pub const CHROMIUM: &str = "/usr/bin/chromium";

/// Whether the test can run: Chromium is there, or (where
/// FLEXARM_REQUIRE_BROWSER is set, as `.ci/run` sets it) a failure saying so.
pub fn available() -> bool {
    if std::path::Path::new(CHROMIUM).exists() {
        return true;
    }
    assert!(
        std::env::var_os("FLEXARM_REQUIRE_BROWSER").is_none(),
        "{CHROMIUM} is missing: apt-get install chromium"
    );
    eprintln!("skipped: no {CHROMIUM} (.ci/run installs it)");
    false
}

/// A browser with one page.
pub struct Browser {
    child: Child,
    socket: WebSocketStream<MaybeTlsStream<TcpStream>>,
    session: String,
    next_id: u64,
    profile: std::path::PathBuf,
}

impl Browser {
    /// Chromium started headless with a fresh profile in `profile`, a page open at `url`.
    pub async fn open(url: &str, profile: &std::path::Path, width: u32, height: u32) -> Browser {
        let mut child = Command::new(CHROMIUM)
            .args([
                "--headless=new",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-dev-shm-usage",
                "--hide-scrollbars",
                "--remote-debugging-port=0",
                &format!("--window-size={width},{height}"),
                &format!("--user-data-dir={}", profile.display()),
                "about:blank",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("chromium starts");
        let stderr = child.stderr.take().unwrap();
        // Chromium prints where its DevTools listen; wait for it (bounded by its lines).
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("DevTools listening on ") {
                    let _ = tx.send(url.trim().to_string());
                }
            }
        });
        let browser_url = rx
            .recv_timeout(Duration::from_secs(60))
            .expect("chromium's DevTools address within a minute");
        let (socket, _) = tokio_tungstenite::connect_async(browser_url.as_str())
            .await
            .expect("DevTools connection");
        let mut browser = Browser {
            child,
            socket,
            session: String::new(),
            next_id: 0,
            profile: profile.to_path_buf(),
        };
        let target = browser
            .command("Target.createTarget", json!({ "url": "about:blank" }))
            .await;
        let attached = browser
            .command(
                "Target.attachToTarget",
                json!({ "targetId": target["targetId"], "flatten": true }),
            )
            .await;
        browser.session = attached["sessionId"].as_str().unwrap().to_string();
        browser.command("Page.enable", json!({})).await;
        browser.command("Page.navigate", json!({ "url": url })).await;
        browser
    }

    /// One protocol command (on the page's session once attached); its result.
    pub async fn command(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let mut message = json!({ "id": id, "method": method, "params": params });
        if !self.session.is_empty() {
            message["sessionId"] = json!(self.session);
        }
        self.socket
            .send(Message::Text(message.to_string().into()))
            .await
            .unwrap();
        loop {
            let reply = tokio::time::timeout(Duration::from_secs(120), self.socket.next())
                .await
                .unwrap_or_else(|_| panic!("{method}: no answer in two minutes"))
                .expect("the DevTools connection stays open")
                .unwrap();
            let Message::Text(text) = reply else { continue };
            let reply: Value = serde_json::from_str(&text).unwrap();
            if reply["id"] == id {
                assert!(reply["error"].is_null(), "{method}: {reply}");
                return reply["result"].clone();
            }
        }
    }

    /// `expression` evaluated in the page (a promise awaited); its value as JSON.
    pub async fn eval(&mut self, expression: &str) -> Value {
        let result = self
            .command(
                "Runtime.evaluate",
                json!({ "expression": expression, "awaitPromise": true, "returnByValue": true }),
            )
            .await;
        assert!(
            result["exceptionDetails"].is_null(),
            "{expression}: {}",
            result["exceptionDetails"]
        );
        result["result"]["value"].clone()
    }

    /// Waits until `condition` (a script) is true, polling every 50 ms for at
    /// most `limit`; a condition that throws (the page still loading) is false.
    pub async fn wait_for(&mut self, condition: &str, limit: Duration) {
        let start = Instant::now();
        while start.elapsed() < limit {
            let test =
                format!("(() => {{ try {{ return !!({condition}); }} catch (e) {{ return false; }} }})()");
            if self.eval(&test).await == json!(true) {
                return;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let status = self
            .eval("document.querySelector('#error') && document.querySelector('#error').textContent")
            .await;
        panic!("not true within {limit:?}: {condition} (the page's error line: {status})");
    }

    /// A left click with the mouse at the centre of the element `selector`
    /// names, scrolled into view first.
    pub async fn click(&mut self, selector: &str) {
        let script = format!(
            "(() => {{ const e = document.querySelector({selector:?}); if (!e) return null; \
             e.scrollIntoView({{block: 'center'}}); const r = e.getBoundingClientRect(); \
             return [r.left + r.width / 2, r.top + r.height / 2]; }})()"
        );
        let at = self.eval(&script).await;
        assert!(at.is_array(), "no element {selector} to click");
        for kind in ["mousePressed", "mouseReleased"] {
            self.command(
                "Input.dispatchMouseEvent",
                json!({ "type": kind, "x": at[0], "y": at[1], "button": "left", "clickCount": 1 }),
            )
            .await;
        }
    }

    /// The page as PNG bytes.
    pub async fn screenshot(&mut self) -> Vec<u8> {
        let shot = self
            .command(
                "Page.captureScreenshot",
                json!({ "format": "png", "captureBeyondViewport": true }),
            )
            .await;
        use base64::Engine;
        base64::engine::general_purpose::STANDARD
            .decode(shot["data"].as_str().unwrap())
            .expect("DevTools sends base64")
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}
