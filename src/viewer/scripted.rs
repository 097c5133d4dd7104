//! The scripted run (`dermis view --frames N --screenshot FILE`, and the hidden `--resize-at`):
//! frames counted, window resizes asked for and waited for, and at the end the last frame saved,
//! GPU errors reported, and the exit.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use winit::dpi::PhysicalSize;

use super::{Flow, Viewer};

/// How long a scripted run waits for a requested resize to arrive.
const RESIZE_WAIT: Duration = Duration::from_secs(10);

impl Viewer {
    /// Counts the frame for a scripted run: resizes where asked, and at the end saves the last
    /// frame and exits.
    pub(super) fn scripted_step(&mut self) -> Result<Flow> {
        let Some(frames) = self.frames else {
            return Ok(Flow::Continue);
        };
        if let Some((wanted, since, strict)) = self.resize_pending {
            let now = self.window.inner_size();
            if now == wanted
                && self.view_target.size == (self.session.view_size[0], self.session.view_size[1])
            {
                self.frames_after_resize += 1;
                if self.frames_after_resize >= 2 {
                    eprintln!(
                        "view: resized to {}×{} (3D view {}×{})",
                        now.width, now.height, self.view_target.size.0, self.view_target.size.1
                    );
                    self.resize_pending = None;
                }
            } else if since.elapsed() > RESIZE_WAIT && !strict {
                log::warn!(
                    "the window did not take the size {}×{}; going on at {}×{}",
                    wanted.width,
                    wanted.height,
                    now.width,
                    now.height
                );
                self.resize_pending = None;
            } else if since.elapsed() > RESIZE_WAIT {
                return Err(anyhow!(
                    "asked the window for {}×{} but it stayed {}×{} for {} s",
                    wanted.width,
                    wanted.height,
                    now.width,
                    now.height,
                    RESIZE_WAIT.as_secs()
                ));
            }
        }
        if let Some((at, size)) = self.resize_at
            && self.frames_done == at
        {
            let _ = self.window.request_inner_size(size);
            self.resize_pending = Some((size, Instant::now(), true));
            self.frames_after_resize = 0;
        }
        if self.frames_done < frames || self.resize_pending.is_some() || self.session.busy.is_some()
        {
            return Ok(Flow::Continue);
        }
        let errors = self.take_gpu_errors();
        if !errors.is_empty() {
            return Err(anyhow!(
                "GPU errors during the run:\n  {}",
                errors.join("\n  ")
            ));
        }
        if let Some(path) = self.screenshot.clone() {
            self.save_view(&path)
                .with_context(|| format!("writing --screenshot {}", path.display()))?;
            eprintln!(
                "view: rendered {} frames; wrote {} ({}×{})",
                self.frames_done,
                path.display(),
                self.view_target.size.0,
                self.view_target.size.1
            );
        } else {
            eprintln!("view: rendered {} frames", self.frames_done);
        }
        if !self.session.timings.is_empty() {
            let times: Vec<String> = self
                .session
                .timings
                .iter()
                .map(|(n, ms)| format!("{n} {ms:.2} ms"))
                .collect();
            eprintln!("view: GPU times of the last frame: {}", times.join(", "));
        }
        Ok(Flow::Exit)
    }

    /// Grows or shrinks the window so that the 3D view beside the panel gets `w`×`h` pixels
    /// (the window was opened with a guess of the panel's width).
    pub(super) fn fit_window_to_view(&mut self, w: u32, h: u32) {
        let [vw, vh] = self.session.view_size;
        if (vw, vh) == (w, h) {
            return;
        }
        let inner = self.window.inner_size();
        let size = PhysicalSize::new(
            (inner.width as i64 + w as i64 - vw as i64).max(1) as u32,
            (inner.height as i64 + h as i64 - vh as i64).max(1) as u32,
        );
        if let Some(now) = self.window.request_inner_size(size) {
            // Resized at once (some platforms): the Resized event follows.
            log::info!("window resized to {}×{}", now.width, now.height);
        }
        self.resize_pending = Some((size, Instant::now(), false));
        self.frames_after_resize = 0;
    }
}
