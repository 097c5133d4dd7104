//! Measurement access: the scattering passes alone, read back as numbers (measure-profile,
//! the reference comparisons), apart from the frame.

use super::recorder::Recorder;
use super::{DebugView, RenderError, SkinRenderer, composite, screen_space};
use crate::gpu::{GpuContext, timing::PassTimer};
use crate::scene::camera::Camera;
use crate::scene::light::Light;

impl SkinRenderer {
    /// Run the scattering passes only and read back Σ wᵢ·Gaussianᵢ over the atlas (rgb, and the
    /// weight a), as f32 RGBA, row-major, `irradiance_size`² texels.
    pub fn diffuse_atlas(
        &mut self,
        ctx: &GpuContext,
        camera: &Camera,
        lights: &[Light],
    ) -> Result<Vec<f32>, RenderError> {
        let mut untimed = PassTimer::disabled();
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("diffuse atlas"),
            });
        let mut rec = Recorder::new(&mut enc, &mut untimed);
        self.record_lighting(ctx, &mut rec, camera, lights)?;
        self.chain.record(&mut rec);
        self.chain.record_weighted_sum(rec.encoder());
        drop(rec);
        ctx.queue.submit([enc.finish()]);
        let (data, _) = crate::gpu::readback::read_texture_f32(ctx, &self.chain.weighted)?;
        Ok(data)
    }

    /// Shadow maps and irradiance for `lights`, whatever the frame's cache holds (measurement).
    fn record_lighting(
        &mut self,
        ctx: &GpuContext,
        rec: &mut Recorder<'_>,
        camera: &Camera,
        lights: &[Light],
    ) -> Result<(), RenderError> {
        self.make_shadow_layers(ctx, lights)?;
        self.lighting_key = None;
        self.record_motion(rec);
        let frame = self.frame_uniform(&self.camera_view(camera), lights, DebugView::Final);
        self.write_frame(ctx, frame);
        self.record_shadows_and_irradiance(ctx, rec, lights);
        Ok(())
    }

    /// Screen-space scattering alone (the renderer's method must be [`super::ScatterMethod::ScreenSpace`]):
    /// Σ wᵢ·Gaussianᵢ per pixel — the scattered light entering the skin, before the exit factor —
    /// as f32 RGBA, row-major over the image, and the view depth per pixel (model units, 0 where
    /// there is no skin). With `impulse` = (pixel, value), the light entering the skin is `value`
    /// at that pixel and zero elsewhere (measure-profile's impulse response).
    pub fn screen_space_scattered(
        &mut self,
        ctx: &GpuContext,
        camera: &Camera,
        lights: &[Light],
        impulse: Option<([u32; 2], f32)>,
    ) -> Result<(Vec<f32>, Vec<f32>), RenderError> {
        let mut untimed = PassTimer::disabled();
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("screen-space scattered"),
            });
        let mut rec = Recorder::new(&mut enc, &mut untimed);
        self.record_lighting(ctx, &mut rec, camera, lights)?;
        let Some((targets, ..)) = &self.targets.screen_space else {
            return Err(RenderError::NeedsScreenSpace("screen_space_scattered"));
        };
        let outputs = composite::Outputs::ScreenSpace { targets };
        let (encoder, timer) = rec.encoder_and_timer();
        self.composite.record(
            encoder,
            &self.frame_bg,
            &self.mesh,
            outputs,
            composite::Depth::Own(&self.targets.depth_view),
            self.settings.background,
            self.shows_environment(),
            timer,
        );
        drop(rec);
        ctx.queue.submit([enc.finish()]);
        if let Some((pixel, value)) = impulse {
            // Queue writes land between the submission above and the one below.
            let (w, h) = targets.size;
            let mut texels = vec![half::f16::ZERO; (w * h * 4) as usize];
            if pixel[0] < w && pixel[1] < h {
                let k = ((pixel[1] * w + pixel[0]) * 4) as usize;
                texels[k..k + 3].fill(half::f16::from_f32(value));
            }
            for t in texels.iter_mut().skip(3).step_by(4) {
                *t = half::f16::ONE;
            }
            let bytes: Vec<u8> = texels.iter().flat_map(|t| t.to_le_bytes()).collect();
            ctx.queue.write_texture(
                targets.irradiance.as_image_copy(),
                &bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(w * 8),
                    rows_per_image: Some(h),
                },
                targets.irradiance.size(),
            );
        }
        self.screen_space.set_view(
            &ctx.queue,
            screen_space::mm_per_px_at_unit_depth(
                camera.fov_y_deg,
                targets.size.1,
                self.mm_per_world_unit(),
            ),
            self.mm_per_world_unit(),
            self.model_depths(&self.camera_view(camera)),
        );
        self.screen_space
            .set_output(&ctx.queue, screen_space::CombineOutput::Scattered);
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("screen-space blurs"),
            });
        self.screen_space
            .record(&mut Recorder::new(&mut enc, &mut untimed), targets);
        ctx.queue.submit([enc.finish()]);
        self.screen_space
            .set_output(&ctx.queue, screen_space::CombineOutput::Frame);
        let (scattered, _) = crate::gpu::readback::read_texture_f32(ctx, &targets.combined)?;
        let depth = screen_space::ScreenSpaceScattering::view_depths(ctx, targets)?;
        Ok((scattered, depth))
    }
}
