//! What the interactive viewer needs of the renderer beyond a headless frame: showing a second
//! view (a thumbnail of an intermediate) from the intermediates of the frame just rendered, and
//! the list of views this renderer can show.

use super::{DebugView, RenderError, SkinRenderer};
use crate::gpu::GpuContext;
use crate::gpu::timing::PassTimer;
use crate::scene::camera::Camera;
use crate::scene::light::Light;

impl SkinRenderer {
    /// The format of the images this renderer writes (what `target` views must have).
    pub fn output_format(&self) -> wgpu::TextureFormat {
        self.tonemap.format
    }

    /// Every view this renderer can show, in the order the viewer lists them: the final image,
    /// irradiance, stretch, each Gaussian of the profile, diffuse, specular, thickness, transmitted,
    /// occlusion.
    pub fn available_views(&self) -> Vec<DebugView> {
        let mut views = vec![DebugView::Final, DebugView::Irradiance, DebugView::Stretch];
        views.extend((1..=self.chain.count()).map(DebugView::Gaussian));
        views.extend([
            DebugView::Diffuse,
            DebugView::Specular,
            DebugView::Thickness,
            DebugView::Transmitted,
            DebugView::Occlusion,
        ]);
        views
    }

    /// Shows `view` into `target` (a `target_size` view of an [`Self::output_format`] texture)
    /// from what the last [`Self::encode_frame`] left in the atlases, in a submission of its own
    /// so that its uniforms do not clash with the frame's. Atlas views (irradiance, stretch,
    /// Gaussians) run only the display pass; screen views (final, diffuse, specular, thickness)
    /// also run the composite again with that output. Not timed: the pass timer keeps the frame's
    /// passes only.
    pub fn render_extra_view(
        &mut self,
        ctx: &GpuContext,
        camera: &Camera,
        lights: &[Light],
        view: DebugView,
        target: &wgpu::TextureView,
        target_size: (u32, u32),
    ) -> Result<(), RenderError> {
        if lights.len() > super::MAX_LIGHTS {
            return Err(RenderError::TooManyLights {
                given: lights.len(),
                max: super::MAX_LIGHTS,
            });
        }
        if let DebugView::Gaussian(n) = view
            && (n == 0 || n > self.chain.count())
        {
            return Err(RenderError::NoSuchGaussian {
                asked: n,
                count: self.chain.count(),
            });
        }
        let mut untimed = PassTimer::disabled();
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("extra view"),
            });
        // No push_debug_group: lavapipe crashes in vkCmdBeginDebugUtilsLabelEXT.
        if view.is_screen_space() {
            let camera = self.camera_view(camera);
            let frame = self.frame_uniform(&camera, lights, view);
            self.write_frame(ctx, frame);
            self.screen_space.show_layers(view);
            let mut rec = super::recorder::Recorder::new(&mut encoder, &mut untimed);
            self.record_composite(ctx, &mut rec, &camera, None, true);
        }
        let (source, mode) = self.view_source(view);
        // FXAA reads the source's texels at the target's pixels: only at the frame's own size
        // (thumbnails are smaller).
        let aa = match target_size == self.targets.size {
            true => self.settings.anti_aliasing,
            false => super::AntiAliasing::None,
        };
        self.tonemap.update(
            &ctx.queue,
            self.settings.exposure,
            mode,
            target_size,
            false,
            aa,
            false,
        );
        let load = wgpu::LoadOp::Clear(wgpu::Color::BLACK);
        self.tonemap
            .record(&mut encoder, &source, target, load, aa, &mut untimed);
        ctx.queue.submit([encoder.finish()]);
        Ok(())
    }
}
