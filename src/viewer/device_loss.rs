//! A lost GPU device in the viewer (a driver reset, the GPU removed, out of memory). The loss is
//! noticed at the start of a frame (`gpu::faults` records wgpu's device-lost callback); then
//! everything the viewer held on the old device goes (the surface's swapchain, the skin renderer
//! with its atlases and timers, egui's renderer, the view's and thumbnails' textures), a new
//! device is asked of the same wgpu instance, and the frame goes on with the same model, profile,
//! settings, camera and lights. Where no new device comes after a few tries, the viewer exits with
//! the reason.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};

use super::Viewer;
use super::surface::{attach_window, collect_uncaptured_errors};
use super::thumbnails::ImageTarget;
use crate::render::SkinRenderer;

/// How many times a new device is asked for before the viewer gives up...
const ATTEMPTS: u32 = 4;
/// ...and how long it waits between two tries (a driver reset takes a moment).
const RETRY_DELAY: Duration = Duration::from_secs(1);
/// A device lost again this soon after the last loss counts as the same trouble...
const RELOST_WINDOW: Duration = Duration::from_secs(10);
/// ...and after this many such losses in a row the viewer gives up.
const MAX_LOSSES_IN_A_ROW: u32 = 3;

/// The device losses of a run, to stop where each new device is lost again at once.
#[derive(Debug, Default)]
pub(super) struct LossHistory {
    in_a_row: u32,
    last: Option<Instant>,
}

impl LossHistory {
    /// Records a loss at `now`; how many losses in a row it makes (each within
    /// [`RELOST_WINDOW`] of the one before).
    fn record(&mut self, now: Instant) -> u32 {
        let close = self
            .last
            .is_some_and(|t| now.saturating_duration_since(t) < RELOST_WINDOW);
        self.in_a_row = if close { self.in_a_row + 1 } else { 1 };
        self.last = Some(now);
        self.in_a_row
    }
}

impl Viewer {
    /// Replaces the GPU device where it was lost; an error where no new one could be made.
    pub(super) fn replace_device_if_lost(&mut self) -> Result<()> {
        let Some(reason) = self.ctx.device_lost() else {
            return Ok(());
        };
        let losses = self.device_losses.record(Instant::now());
        if losses > MAX_LOSSES_IN_A_ROW {
            return Err(anyhow!(
                "the GPU device was lost {losses} times in a row, each within {} s of the last \
                 (last: {reason}); giving up",
                RELOST_WINDOW.as_secs()
            ));
        }
        log::warn!(
            "the GPU device ({}) was lost: {reason}; making a new one",
            self.ctx.describe()
        );
        let t0 = Instant::now();
        retry(ATTEMPTS, RETRY_DELAY, |_| self.recreate_device()).with_context(|| {
            format!(
                "the GPU device was lost ({reason}) and no new one could be made \
                 ({ATTEMPTS} tries, {} s apart)",
                RETRY_DELAY.as_secs()
            )
        })?;
        log::warn!(
            "GPU device recreated on {} in {:.2} s; going on",
            self.ctx.describe(),
            t0.elapsed().as_secs_f32()
        );
        // The pause is no frame time.
        self.last_frame = None;
        // Short: it is also shown under the 3D view. The panel names the adapter.
        self.session.info("GPU device lost and recreated");
        Ok(())
    }

    /// One try at a new device: a new surface for the window, a device from the same instance
    /// able to present to it, and on it egui's renderer and the skin renderer for the current
    /// model, profile and settings. The viewer's state on the old device is dropped first.
    fn recreate_device(&mut self) -> Result<()> {
        // Nothing of the old device is drawn again: thumbnails and timings go now (the renderer,
        // egui's renderer and the view's texture as soon as their successors exist).
        self.thumbs.clear();
        self.session.thumbnails.clear();
        self.session.timings.clear();
        // The old surface's swapchain belongs to the old device, and a window takes one swapchain
        // at a time: the old surface is dropped (unconfigured) before the new one is configured.
        self.surface = self
            .ctx
            .instance
            .create_surface(self.window.clone())
            .context("cannot make a new GPU surface for the window")?;
        let ctx = self.ctx.reopen(&self.adapter_choice, Some(&self.surface))?;
        collect_uncaptured_errors(&ctx, &self.gpu_errors);
        let (surface_config, mut egui_renderer) =
            attach_window(&ctx, &self.surface, &self.window, self.session.panel.vsync)?;
        let mut renderer = SkinRenderer::new(
            &ctx,
            &self.model,
            &self.profile,
            self.renderer.settings().clone(),
        )
        .context("building the skin renderer on the new device")?;
        renderer.set_environment(&ctx, self.environment.clone());
        let view_target = ImageTarget::new(
            &ctx,
            &mut egui_renderer,
            renderer.output_format(),
            self.view_target.size,
            "3d view",
        );
        upload_font_atlas(&self.egui_ctx, &ctx, &mut egui_renderer);

        self.egui_state
            .set_max_texture_side(ctx.device.limits().max_texture_dimension_2d as usize);
        self.surface_config = surface_config;
        self.surface_needs_configure = false;
        self.egui_renderer = egui_renderer;
        self.view_target = view_target;
        self.session.view_texture = Some((
            self.view_target.egui_id,
            [self.view_target.size.0, self.view_target.size.1],
        ));
        self.ctx = ctx;
        self.use_renderer(renderer);
        self.session.adapter = self.ctx.describe();
        self.last_timing = Instant::now();
        Ok(())
    }

    /// `--lose-device-at-frame`: destroys the device as a driver reset would lose it, and waits
    /// for the GPU to finish (wgpu reports a destroyed device once its queue is empty).
    pub(super) fn lose_device(&self) {
        eprintln!(
            "view: destroying the GPU device after frame {} (--lose-device-at-frame)",
            self.frames_done
        );
        self.ctx.device.destroy();
        // The loss itself is what this returns; the next frame sees it.
        let _ = self.ctx.wait_idle();
    }
}

/// egui keeps its font atlas on the CPU and sends the GPU only what changed: a new egui renderer
/// gets the whole atlas once (without it the panel has no text, and egui-wgpu panics on the next
/// partial update). Nothing before egui's first frame, which sends the atlas whole anyway.
fn upload_font_atlas(
    egui_ctx: &egui::Context,
    ctx: &crate::gpu::GpuContext,
    egui_renderer: &mut egui_wgpu::Renderer,
) {
    let font = egui::TextureId::default();
    let made = egui_ctx
        .tex_manager()
        .read()
        .meta(font)
        .is_some_and(|m| m.size != [0, 0]);
    if !made {
        return;
    }
    let atlas = egui_ctx.fonts(|f| f.image());
    let delta =
        egui::epaint::ImageDelta::full(atlas, egui::epaint::TextureAtlas::texture_options());
    egui_renderer.update_texture(&ctx.device, &ctx.queue, font, &delta);
}

/// Runs `attempt` (given its number, from 1) until it succeeds, at most `times` times with
/// `delay` between tries; the last error where none succeeded.
fn retry<T>(times: u32, delay: Duration, mut attempt: impl FnMut(u32) -> Result<T>) -> Result<T> {
    let mut n = 1;
    loop {
        match attempt(n) {
            Ok(v) => return Ok(v),
            Err(e) if n >= times => return Err(e),
            Err(e) => {
                log::warn!(
                    "try {n} of {times} failed: {e:#}; trying again in {:.1} s",
                    delay.as_secs_f32()
                );
                std::thread::sleep(delay);
                n += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retry_stops_at_the_first_success_or_after_the_last_try() {
        let mut tries = Vec::new();
        let got = retry(4, Duration::ZERO, |n| {
            tries.push(n);
            if n < 3 {
                Err(anyhow!("no adapter"))
            } else {
                Ok(n)
            }
        });
        assert_eq!(got.unwrap(), 3);
        assert_eq!(tries, [1, 2, 3]);

        let mut count = 0;
        let err = retry(4, Duration::ZERO, |n| -> Result<()> {
            count += 1;
            Err(anyhow!("no adapter (try {n})"))
        })
        .unwrap_err();
        assert_eq!(count, 4);
        assert_eq!(err.to_string(), "no adapter (try 4)");
    }

    #[test]
    fn losses_close_together_count_in_a_row() {
        let mut h = LossHistory::default();
        let t0 = Instant::now();
        assert_eq!(h.record(t0), 1);
        assert_eq!(h.record(t0 + Duration::from_secs(1)), 2);
        assert_eq!(h.record(t0 + Duration::from_secs(2)), 3);
        // A loss long after the last one starts again.
        assert_eq!(h.record(t0 + Duration::from_secs(2) + RELOST_WINDOW), 1);
    }
}
