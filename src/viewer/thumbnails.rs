//! The textures the renderer draws into and the panel shows ([`ImageTarget`]: the 3D view and one
//! per thumbnail), and the thumbnails of the intermediates: made while the panel shows them, sized
//! like the 3D view, refreshed after each frame from what it left in the atlases.

use super::Viewer;
use super::panel;
use crate::gpu::GpuContext;
use crate::render::DebugView;
use crate::scene::light::Light;

/// A texture the renderer draws into and egui shows: an sRGB view to render, a plain view for
/// egui (whose shader expects gamma-encoded texels).
pub(super) struct ImageTarget {
    pub(super) texture: wgpu::Texture,
    pub(super) render_view: wgpu::TextureView,
    pub(super) egui_id: egui::TextureId,
    pub(super) size: (u32, u32),
}

impl ImageTarget {
    pub(super) fn new(
        ctx: &GpuContext,
        egui: &mut egui_wgpu::Renderer,
        format: wgpu::TextureFormat,
        size: (u32, u32),
        label: &str,
    ) -> Self {
        let (texture, render_view, egui_view) = Self::textures(ctx, format, size, label);
        let egui_id =
            egui.register_native_texture(&ctx.device, &egui_view, wgpu::FilterMode::Linear);
        Self {
            texture,
            render_view,
            egui_id,
            size,
        }
    }

    fn textures(
        ctx: &GpuContext,
        format: wgpu::TextureFormat,
        size: (u32, u32),
        label: &str,
    ) -> (wgpu::Texture, wgpu::TextureView, wgpu::TextureView) {
        let plain = format.remove_srgb_suffix();
        let view_formats: &[wgpu::TextureFormat] = if plain != format { &[plain] } else { &[] };
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size.0.max(1),
                height: size.1.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats,
        });
        let render_view = texture.create_view(&Default::default());
        let egui_view = texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(plain),
            ..Default::default()
        });
        (texture, render_view, egui_view)
    }

    pub(super) fn resize(
        &mut self,
        ctx: &GpuContext,
        egui: &mut egui_wgpu::Renderer,
        size: (u32, u32),
        label: &str,
    ) {
        let size = (size.0.max(1), size.1.max(1));
        if size == self.size {
            return;
        }
        let (texture, render_view, egui_view) =
            Self::textures(ctx, self.texture.format(), size, label);
        egui.update_egui_texture_from_wgpu_texture(
            &ctx.device,
            &egui_view,
            wgpu::FilterMode::Linear,
            self.egui_id,
        );
        self.texture = texture;
        self.render_view = render_view;
        self.size = size;
    }

    pub(super) fn free(self, egui: &mut egui_wgpu::Renderer) {
        egui.free_texture(&self.egui_id);
    }
}

impl Viewer {
    /// Thumbnails exist, one per view, while the panel shows them.
    pub(super) fn sync_thumbnails(&mut self) {
        let want = self.session.panel.thumbnails && self.session.panel.show_panel;
        if !want {
            self.free_thumbs();
            return;
        }
        let views = self.session.views.clone();
        if self.thumbs.len() == views.len()
            && self.thumbs.iter().zip(&views).all(|((a, _), b)| a == b)
        {
            return;
        }
        self.free_thumbs();
        let size = self.thumb_size();
        let format = self.renderer.output_format();
        for v in views {
            let t = ImageTarget::new(
                &self.ctx,
                &mut self.egui_renderer,
                format,
                size,
                "thumbnail",
            );
            self.thumbs.push((v, t));
        }
        self.thumbs_new = true;
    }

    pub(super) fn thumb_size(&self) -> (u32, u32) {
        let (w, h) = self.view_target.size;
        let tw = panel::THUMB_WIDTH;
        (
            tw,
            ((tw as f32 * h as f32 / w.max(1) as f32).round() as u32).clamp(16, 4 * tw),
        )
    }

    /// Thumbnails follow the 3D view's shape.
    pub(super) fn thumbs_sized(&mut self) {
        let size = self.thumb_size();
        for (_, t) in &mut self.thumbs {
            t.resize(&self.ctx, &mut self.egui_renderer, size, "thumbnail");
        }
        self.thumbs_new = !self.thumbs.is_empty();
    }

    pub(super) fn free_thumbs(&mut self) {
        for (_, t) in self.thumbs.drain(..) {
            t.free(&mut self.egui_renderer);
        }
    }

    /// Every atlas thumbnail each frame (one cheap pass each); the screen-space ones, which need
    /// the composite again, one a frame in turn.
    pub(super) fn refresh_thumbnails(
        &mut self,
        camera: &crate::scene::camera::Camera,
        lights: &[Light],
    ) {
        if self.thumbs.is_empty() {
            return;
        }
        let screen: Vec<usize> = (0..self.thumbs.len())
            .filter(|&i| is_screen_view(self.thumbs[i].0))
            .collect();
        let turn = if screen.is_empty() {
            None
        } else {
            Some(screen[self.thumb_turn % screen.len()])
        };
        self.thumb_turn = self.thumb_turn.wrapping_add(1);
        let all = std::mem::take(&mut self.thumbs_new);
        for i in 0..self.thumbs.len() {
            let (view, target) = &self.thumbs[i];
            if is_screen_view(*view) && Some(i) != turn && !all {
                continue;
            }
            if let Err(e) = self.renderer.render_extra_view(
                &self.ctx,
                camera,
                lights,
                *view,
                &target.render_view,
                target.size,
            ) {
                self.session.error(format!("thumbnail {view}: {e}"));
                self.session.panel.thumbnails = false;
                break;
            }
        }
    }
}

pub(super) fn is_screen_view(v: DebugView) -> bool {
    v.is_screen_space()
}
