//! An X display for the viewer's window tests: `$DISPLAY`, or an Xvfb started for the test.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// An X display for a window test: `$DISPLAY`, else an Xvfb started for the test. The window
/// tests take turns (two Xvfb started at once could pick the same display number, and two
/// viewers on lavapipe share the CPU): the turn ends after the Xvfb is stopped.
pub struct Display {
    pub name: String,
    pub xvfb: Option<Child>,
    _turn: MutexGuard<'static, ()>,
}

static WINDOW_TESTS: Mutex<()> = Mutex::new(());

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(child) = &mut self.xvfb {
            // SIGTERM lets Xvfb remove its lock file and socket; SIGKILL would leave them.
            let _ = Command::new("kill").arg(child.id().to_string()).status();
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(5) {
                if let Ok(Some(_)) = child.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn find_in_path(program: &str) -> Option<PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|d| Path::new(d).join(program))
        .find(|p| p.is_file())
}

fn display() -> Option<Display> {
    // A test that failed in its turn leaves the lock poisoned; the next one goes on.
    let turn = WINDOW_TESTS.lock().unwrap_or_else(|p| p.into_inner());
    if let Ok(name) = std::env::var("DISPLAY")
        && !name.is_empty()
    {
        return Some(Display {
            name,
            xvfb: None,
            _turn: turn,
        });
    }
    let xvfb = find_in_path("Xvfb")?;
    // A display number that no server holds.
    let n = (120..200).find(|n| {
        !Path::new(&format!("/tmp/.X{n}-lock")).exists()
            && !Path::new(&format!("/tmp/.X11-unix/X{n}")).exists()
    })?;
    let child = Command::new(xvfb)
        .args([
            format!(":{n}").as_str(),
            "-screen",
            "0",
            "1280x1024x24",
            "-nolisten",
            "tcp",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let display = Display {
        name: format!(":{n}"),
        xvfb: Some(child),
        _turn: turn,
    };
    let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
    let t0 = Instant::now();
    while !socket.exists() {
        if t0.elapsed() > Duration::from_secs(20) {
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Some(display)
}

/// The display for a window test; `None` where the test is to be skipped
/// (`DERMIS_SKIP_WINDOW_TESTS=1` and no display).
pub fn display_or_skip() -> Option<Display> {
    if let Some(d) = display() {
        return Some(d);
    }
    if std::env::var("DERMIS_SKIP_WINDOW_TESTS").is_ok_and(|v| v == "1") {
        eprintln!("skipped: no DISPLAY and no Xvfb (DERMIS_SKIP_WINDOW_TESTS=1)");
        return None;
    }
    panic!(
        "the viewer's window tests need an X display: set DISPLAY, or install Xvfb \
         (`apt-get install xvfb`, as .ci/run does); DERMIS_SKIP_WINDOW_TESTS=1 skips them"
    );
}
