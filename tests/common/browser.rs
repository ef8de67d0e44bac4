//! Debian's headless Chromium, driven over its DevTools pipe (`--remote-debugging-pipe`: the
//! DevTools protocol's JSON messages, each ended by a NUL byte, on file descriptors 3 and 4), so
//! the browser tests need no crate of their own: no WebSocket, no TLS, no browser download.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::os::fd::{FromRawFd, RawFd};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// How long one DevTools call may take before the test fails naming it.
const CALL_TIMEOUT: Duration = Duration::from_secs(60);

/// The system's Chromium, where it is installed.
pub fn chromium() -> Option<PathBuf> {
    [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .iter()
    .map(PathBuf::from)
    .find(|p| p.is_file())
}

/// Chromium, or `None` after saying plainly that `test` did not run; under CI (where `.ci/run`
/// installs it) a missing Chromium fails the test.
pub fn chromium_or_skip(test: &str) -> Option<PathBuf> {
    let found = chromium();
    if found.is_none() {
        if std::env::var_os("CI").is_some() {
            panic!("{test}: Chromium is not installed, and CI is set: this test must run there");
        }
        eprintln!("note: {test} did not run: Chromium (Debian's `chromium`) is not installed");
    }
    found
}

/// A pipe's two ends, moved to descriptors of 10 and up that close on exec, so that placing
/// them on 3 and 4 in the child never clobbers one with the other.
fn pipe() -> (RawFd, RawFd) {
    let mut fds = [0; 2];
    // SAFETY: `fds` is a valid array of two descriptors for pipe2 to fill.
    assert_eq!(unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) }, 0);
    let [read, write] = fds.map(|fd| {
        // SAFETY: `fd` was just opened by pipe2; the copy replaces it.
        let high = unsafe { libc::fcntl(fd, libc::F_DUPFD_CLOEXEC, 10) };
        assert!(high >= 10, "fcntl(F_DUPFD_CLOEXEC)");
        unsafe { libc::close(fd) };
        high
    });
    (read, write)
}

/// One headless Chromium with one page, its DevTools session and what the page reported.
pub struct Browser {
    child: Child,
    to_browser: File,
    from_browser: Receiver<Value>,
    session: String,
    next_id: u64,
    /// Console errors (the browser's own and `console.error`'s) and uncaught exceptions, in
    /// order.
    pub errors: Vec<String>,
    /// Event methods seen (e.g. `Page.loadEventFired`), in order.
    events: Vec<String>,
    _profile: tempfile::TempDir,
}

impl Browser {
    /// Starts `chromium` headless with a window of `size` and opens a blank page.
    pub fn start(chromium: &Path, size: (u32, u32)) -> Browser {
        Self::start_with(chromium, size, &[])
    }

    /// [`Browser::start`] with more command-line switches (`--disable-3d-apis`, say).
    pub fn start_with(chromium: &Path, size: (u32, u32), switches: &[&str]) -> Browser {
        let profile = tempfile::tempdir().unwrap();
        let (child_reads, we_write) = pipe();
        let (we_read, child_writes) = pipe();
        let mut command = Command::new(chromium);
        command
            .args([
                "--headless",
                "--remote-debugging-pipe",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--disable-quic",
                "--no-first-run",
                "--autoplay-policy=no-user-gesture-required",
            ])
            .args(switches)
            .arg(format!("--window-size={},{}", size.0, size.1))
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg("about:blank")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        // SAFETY: only async-signal-safe calls between fork and exec.
        unsafe {
            command.pre_exec(move || {
                if libc::dup2(child_reads, 3) < 0 || libc::dup2(child_writes, 4) < 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = command.spawn().expect("Chromium starts");
        // SAFETY: the child has its copies; these are ours alone.
        unsafe {
            libc::close(child_reads);
            libc::close(child_writes);
        }
        let (to_browser, from_pipe) =
            unsafe { (File::from_raw_fd(we_write), File::from_raw_fd(we_read)) };
        let (sender, from_browser) = channel();
        std::thread::spawn(move || {
            let mut reader = BufReader::new(from_pipe);
            let mut message = Vec::new();
            while reader.read_until(0, &mut message).is_ok_and(|n| n > 0) {
                message.pop_if(|b| *b == 0);
                let Ok(value) = serde_json::from_slice::<Value>(&message) else {
                    break;
                };
                if sender.send(value).is_err() {
                    break;
                }
                message.clear();
            }
        });
        let mut browser = Browser {
            child,
            to_browser,
            from_browser,
            session: String::new(),
            next_id: 0,
            errors: Vec::new(),
            events: Vec::new(),
            _profile: profile,
        };
        let target = browser.call("Target.createTarget", json!({ "url": "about:blank" }));
        let target_id = target["targetId"].clone();
        let attached = browser.call(
            "Target.attachToTarget",
            json!({ "targetId": target_id, "flatten": true }),
        );
        browser.session = attached["sessionId"].as_str().unwrap().to_string();
        for domain in ["Page.enable", "Runtime.enable", "Log.enable"] {
            browser.call(domain, json!({}));
        }
        browser
    }

    /// Sends `method` (to the page once attached) and waits for its result; a DevTools error
    /// or no answer in time fails the test naming the method.
    pub fn call(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let mut message = json!({ "id": id, "method": method, "params": params });
        if !self.session.is_empty() {
            message["sessionId"] = self.session.clone().into();
        }
        let mut bytes = serde_json::to_vec(&message).unwrap();
        bytes.push(0);
        self.to_browser.write_all(&bytes).unwrap();
        let deadline = Instant::now() + CALL_TIMEOUT;
        loop {
            let message = self.next_message(deadline, method);
            if message["id"] == id {
                if let Some(error) = message.get("error") {
                    panic!("DevTools {method}: {error}");
                }
                return message["result"].clone();
            }
        }
    }

    /// Waits until the page has fired `event` (or had fired it already).
    pub fn wait_for(&mut self, event: &str) {
        let deadline = Instant::now() + CALL_TIMEOUT;
        while !self.events.iter().any(|e| e == event) {
            self.next_message(deadline, event);
        }
    }

    /// The next message from the browser; events are noted (errors kept) on the way.
    fn next_message(&mut self, deadline: Instant, waiting_for: &str) -> Value {
        let left = deadline.saturating_duration_since(Instant::now());
        let message = match self.from_browser.recv_timeout(left) {
            Ok(message) => message,
            Err(RecvTimeoutError::Timeout) => panic!("Chromium did not answer {waiting_for}"),
            Err(RecvTimeoutError::Disconnected) => {
                panic!("Chromium closed its DevTools pipe while waiting for {waiting_for}")
            }
        };
        if let Some(method) = message["method"].as_str() {
            let params = &message["params"];
            match method {
                "Log.entryAdded" if params["entry"]["level"] == "error" => {
                    self.errors
                        .push(params["entry"]["text"].as_str().unwrap_or("?").to_string());
                }
                "Runtime.consoleAPICalled" if params["type"] == "error" => {
                    let text: Vec<String> = params["args"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .map(|arg| match &arg["value"] {
                            Value::String(text) => text.clone(),
                            Value::Null => arg["description"].as_str().unwrap_or("?").to_string(),
                            other => other.to_string(),
                        })
                        .collect();
                    self.errors.push(text.join(" "));
                }
                "Runtime.exceptionThrown" => {
                    let details = &params["exceptionDetails"];
                    let text = details["exception"]["description"]
                        .as_str()
                        .or(details["text"].as_str())
                        .unwrap_or("?");
                    self.errors.push(text.to_string());
                }
                _ => {}
            }
            self.events.push(method.to_string());
        }
        message
    }

    /// Opens `page` and waits for its load event.
    pub fn open(&mut self, page: &Path) {
        self.events.clear();
        let url = format!("file://{}", page.display());
        self.call("Page.navigate", json!({ "url": url }));
        self.wait_for("Page.loadEventFired");
    }

    /// The value `expression` (which may return a promise) comes to in the page.
    pub fn evaluate(&mut self, expression: &str) -> Value {
        let result = self.call(
            "Runtime.evaluate",
            json!({ "expression": expression, "awaitPromise": true, "returnByValue": true }),
        );
        if let Some(exception) = result.get("exceptionDetails") {
            panic!("the page's script failed: {exception}");
        }
        result["result"]["value"].clone()
    }

    /// The page as a PNG.
    pub fn screenshot(&mut self) -> Vec<u8> {
        use base64::Engine;
        let shot = self.call("Page.captureScreenshot", json!({ "format": "png" }));
        base64::engine::general_purpose::STANDARD
            .decode(shot["data"].as_str().unwrap())
            .unwrap()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
