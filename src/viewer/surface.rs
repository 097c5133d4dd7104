//! The window's surface and the device behind it: a GPU for the window (falling back to OpenGL),
//! the surface configured for the window's size and the vsync setting, a frame acquired from it
//! (or the reason there is none), and the viewer's handler for uncaught GPU errors.

use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, anyhow};
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use super::Viewer;
use crate::gpu::{AdapterChoice, GpuContext, GpuError};

impl Viewer {
    pub(super) fn configure_surface(&mut self) {
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return;
        }
        self.surface_config.width = size.width;
        self.surface_config.height = size.height;
        self.surface_config.present_mode = present_mode(self.session.panel.vsync);
        self.surface
            .configure(&self.ctx.device, &self.surface_config);
        self.surface_needs_configure = false;
    }

    pub(super) fn recreate_surface(&mut self) -> Result<()> {
        self.surface = self
            .ctx
            .instance
            .create_surface(self.window.clone())
            .context("the window's surface was lost and could not be made again")?;
        self.configure_surface();
        Ok(())
    }

    pub(super) fn acquire(&mut self) -> Result<Option<wgpu::SurfaceTexture>> {
        if self.surface_config.width == 0 || self.surface_config.height == 0 {
            return Ok(None);
        }
        Ok(match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
                // Reconfiguring now would panic while `t` is alive: next frame.
                self.surface_needs_configure = true;
                Some(t)
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => None,
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.configure_surface();
                None
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                log::warn!("the window's surface was lost; making it again");
                self.recreate_surface()?;
                None
            }
            // A lost device gives no frames either: the next frame replaces it.
            wgpu::CurrentSurfaceTexture::Validation if self.ctx.faults.lost().is_some() => None,
            wgpu::CurrentSurfaceTexture::Validation => {
                self.session.error(
                    "the window's surface could not give a frame (validation error); reconfiguring",
                );
                self.surface_needs_configure = true;
                None
            }
        })
    }
}

/// A device for the window: the primary backends, else OpenGL (unless WGPU_BACKEND picks one).
pub(super) fn open_gpu(
    event_loop: &ActiveEventLoop,
    window: &Arc<Window>,
    choice: &AdapterChoice,
) -> Result<(GpuContext, wgpu::Surface<'static>)> {
    let display = || Box::new(event_loop.owned_display_handle());
    let instance =
        wgpu::Instance::new(crate::gpu::instance_descriptor().with_display_handle(display()));
    let surface = instance
        .create_surface(window.clone())
        .context("cannot make a GPU surface for the window")?;
    match GpuContext::with_instance(instance, choice, Some(&surface)) {
        Ok(ctx) => Ok((ctx, surface)),
        Err(GpuError::NoAdapter { .. })
            if std::env::var("WGPU_BACKEND").map_or(true, |v| v.is_empty()) =>
        {
            drop(surface);
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env()
                .with_display_handle(display());
            desc.backends = wgpu::Backends::GL;
            let gl = wgpu::Instance::new(desc);
            let surface = gl
                .create_surface(window.clone())
                .context("cannot make a GL surface for the window")?;
            let ctx = GpuContext::with_instance(gl, choice, Some(&surface))?;
            Ok((ctx, surface))
        }
        Err(e) => Err(e.into()),
    }
}

/// The viewer's handler for GPU errors no scope catches: collected for the panel (a scripted run
/// fails on them) in place of the handler `gpu::faults` installs; its device-lost callback stays.
pub(super) fn collect_uncaptured_errors(ctx: &GpuContext, errors: &Arc<Mutex<Vec<String>>>) {
    let errors = errors.clone();
    ctx.device
        .on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            log::error!("GPU error: {e}");
            if let Ok(mut list) = errors.lock() {
                list.push(e.to_string());
            }
        }));
}

/// The window on `ctx`'s device: `surface` configured for it (unless the window has no size yet)
/// and egui's renderer for the surface's format. At start, and on a new device after a loss.
pub(super) fn attach_window(
    ctx: &GpuContext,
    surface: &wgpu::Surface<'_>,
    window: &Window,
    vsync: bool,
) -> Result<(wgpu::SurfaceConfiguration, egui_wgpu::Renderer)> {
    let caps = surface.get_capabilities(&ctx.adapter);
    let format = pick_surface_format(&caps.formats).ok_or_else(|| {
        anyhow!(
            "the adapter {} cannot present to this window (no surface formats)",
            ctx.describe()
        )
    })?;
    let inner = window.inner_size();
    let mut surface_config = surface
        .get_default_config(&ctx.adapter, inner.width.max(1), inner.height.max(1))
        .ok_or_else(|| {
            anyhow!(
                "the adapter {} cannot present to this window",
                ctx.describe()
            )
        })?;
    surface_config.format = format;
    surface_config.present_mode = present_mode(vsync);
    if inner.width > 0 && inner.height > 0 {
        surface.configure(&ctx.device, &surface_config);
    }
    let egui_renderer =
        egui_wgpu::Renderer::new(&ctx.device, format, egui_wgpu::RendererOptions::default());
    Ok((surface_config, egui_renderer))
}

/// An 8-bit format for egui, which prefers one without sRGB encoding (it blends in gamma space).
pub fn pick_surface_format(formats: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
    use wgpu::TextureFormat as F;
    formats
        .iter()
        .copied()
        .find(|f| matches!(f, F::Bgra8Unorm | F::Rgba8Unorm))
        .or_else(|| {
            formats
                .iter()
                .copied()
                .find(|f| matches!(f, F::Bgra8UnormSrgb | F::Rgba8UnormSrgb))
        })
        .or_else(|| formats.first().copied())
}

pub(super) fn present_mode(vsync: bool) -> wgpu::PresentMode {
    if vsync {
        wgpu::PresentMode::AutoVsync
    } else {
        wgpu::PresentMode::AutoNoVsync
    }
}
