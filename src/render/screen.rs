//! The screen passes of a frame, after the atlases: the composite (the raster pass, or compute
//! through the visibility buffer), screen-space scattering's blurs, the blended surfaces, and
//! the tone map with the debug views.

use super::recorder::Recorder;
use super::{
    AntiAliasing, Background, CameraView, DebugView, SkinRenderer, composite, gpu_mesh,
    screen_space, tonemap, visibility,
};
use crate::gpu::GpuContext;
use glam::Vec3;

impl SkinRenderer {
    /// The composite pass, and for screen-space scattering the blurs and the combine after it;
    /// against the host's `depth` when there is one, with dermis's background when `own_background`.
    pub(super) fn record_composite(
        &self,
        ctx: &GpuContext,
        rec: &mut Recorder<'_>,
        camera: &CameraView,
        depth: Option<&wgpu::TextureView>,
        own_background: bool,
    ) {
        let depth = match depth {
            Some(host) => composite::Depth::Host(host),
            None => composite::Depth::Own(&self.targets.depth_view),
        };
        let environment_background = own_background && self.shows_environment();
        match self.visibility_shading(depth, environment_background) {
            Some((pass, targets)) => {
                pass.set_background(&ctx.queue, self.settings.background, environment_background);
                let rasteriser = pass.rasteriser_for_frame(
                    &ctx.queue,
                    &depth,
                    camera.view_projection(),
                    self.transform,
                    self.world_sphere(),
                );
                self.visibility_rasteriser.set(Some(rasteriser));
                pass.record(
                    rec,
                    &self.frame_bg,
                    self.composite.layers(self.targets.screen_space.is_some()),
                    &self.mesh,
                    targets,
                    depth,
                    rasteriser,
                );
            }
            None => {
                self.visibility_rasteriser.set(None);
                let (encoder, timer) = rec.encoder_and_timer();
                self.composite.record(
                    encoder,
                    &self.frame_bg,
                    &self.mesh,
                    match &self.targets.screen_space {
                        Some((targets, ..)) => composite::Outputs::ScreenSpace { targets },
                        None => composite::Outputs::TextureSpace {
                            hdr: &self.targets.hdr_view,
                        },
                    },
                    depth,
                    self.settings.background,
                    environment_background,
                    timer,
                );
            }
        }
        if let Some((targets, ..)) = &self.targets.screen_space {
            self.screen_space.set_view(
                &ctx.queue,
                screen_space::mm_per_px_for(
                    camera.tan_half_fov_y(),
                    self.targets.size.1,
                    self.mm_per_world_unit(),
                ),
                self.mm_per_world_unit(),
                self.model_depths(camera),
            );
            self.screen_space.record(rec, targets);
        }
        let mut order = self.blended_scratch.borrow_mut();
        self.blended_order(camera, &mut order);
        let hdr = match &self.targets.screen_space {
            Some((targets, ..)) => &targets.combined_view,
            None => &self.targets.hdr_view,
        };
        if !order.1.is_empty() {
            let (encoder, timer) = rec.encoder_and_timer();
            self.composite.record_blended(
                encoder,
                &self.frame_bg,
                &self.mesh,
                hdr,
                depth,
                &order.1,
                timer,
            );
        }
    }

    /// The model's nearest and farthest view depth from `camera` (its bounding sphere's), which
    /// screen-space scattering's packed layers code depths over.
    pub(super) fn model_depths(&self, camera: &CameraView) -> [f32; 2] {
        let (center, radius) = self.world_sphere();
        screen_space::depth_range(camera.view, center, radius)
    }

    /// Whether the last frame's visibility buffer was rasterised in compute
    /// ([`super::RenderSettings::visibility`] asks for it on this adapter, the composite shaded
    /// in compute, and that frame allowed it: its own depth, no blended draws, the model beyond
    /// the near plane).
    pub fn visibility_in_compute(&self) -> bool {
        self.visibility_rasteriser.get() == Some(visibility::Rasteriser::Compute)
    }

    /// The last frame's visibility buffer (R32Uint: (draw + 1) << 24 | triangle, 0 where
    /// nothing), where the composite shades in compute; for tests.
    pub fn visibility_buffer(&self) -> Option<&wgpu::Texture> {
        self.targets.visibility.as_ref().map(|t| t.texture())
    }

    /// Whether the composite shades in compute through the visibility buffer (with the
    /// renderer's own depth): [`super::RenderSettings::composite`] asks for it on this adapter, and the
    /// device (primitive indices) and the mesh allow it (the pass is then built).
    pub fn composite_in_compute(&self) -> bool {
        self.visibility.is_some() && self.settings.composite.uses_compute(self.device_type)
    }

    /// The visibility buffer's pass and targets, when this frame's composite shades in compute:
    /// the setting asks for it on this adapter, the device and mesh allow it, and the
    /// environment is not shown behind the model against a host's depth (the pixels the host's
    /// own surfaces cover are not known to the visibility buffer: the raster composite's
    /// background pass tests the depth for them).
    fn visibility_shading(
        &self,
        depth: composite::Depth<'_>,
        environment_background: bool,
    ) -> Option<(&visibility::VisibilityPass, &visibility::Targets)> {
        let host = matches!(depth, composite::Depth::Host(_));
        if !self.composite_in_compute() || (host && environment_background) {
            return None;
        }
        Some((self.visibility.as_ref()?, self.targets.visibility.as_ref()?))
    }

    /// The blended draws into `order.1`, far to near from the camera by the centre of each
    /// primitive's bounds (ties in the model's order); `order.0` holds their depths (both
    /// reused from frame to frame: no allocation a frame).
    fn blended_order(&self, camera: &CameraView, order: &mut (Vec<(f32, usize)>, Vec<usize>)) {
        let (by_depth, draws) = order;
        by_depth.clear();
        by_depth.extend(
            self.mesh
                .draws
                .iter()
                .enumerate()
                .filter(|(_, d)| d.pass == gpu_mesh::DrawPass::Blended)
                .map(|(i, d)| {
                    let world = self.transform.transform_point3(Vec3::from(d.center));
                    (camera.view.transform_point3(world).z, i)
                }),
        );
        // View space looks down −z: the farthest has the most negative z.
        by_depth.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        draws.clear();
        draws.extend(by_depth.iter().map(|&(_, i)| i));
    }

    /// The tone map (and the debug views' display) into `color`: in compute into the renderer's
    /// own image with the compute composite, else the fragment pass.
    pub(super) fn record_tone_map(
        &self,
        ctx: &GpuContext,
        rec: &mut Recorder<'_>,
        view: DebugView,
        color: &wgpu::TextureView,
        background: Background,
    ) {
        let (source, mode) = self.view_source(view);
        let (load, overlay) = background.tone_map_load();
        let aa = match mode {
            tonemap::SourceMode::Screen => self.settings.anti_aliasing,
            _ => AntiAliasing::None,
        };
        // The final image in compute with the compute composite, into the renderer's own
        // image (through an 8-bit unorm image of its own, copied over) when every pixel is
        // written (not over a host's image).
        let compute = match &self.targets.output_storage {
            Some(output)
                if self.composite_in_compute()
                    && mode == tonemap::SourceMode::Screen
                    && !overlay
                    && color.texture() == &self.targets.output =>
            {
                Some(output)
            }
            _ => None,
        };
        self.tonemap.update(
            &ctx.queue,
            self.settings.exposure,
            mode,
            self.targets.size,
            overlay,
            aa,
            compute.is_some(),
        );
        match compute {
            Some((image, output)) => {
                self.tonemap
                    .record_compute(rec, &source, output, self.targets.size, aa);
                rec.encoder().copy_texture_to_texture(
                    image.as_image_copy(),
                    color.texture().as_image_copy(),
                    image.size(),
                );
            }
            None => {
                let (encoder, timer) = rec.encoder_and_timer();
                self.tonemap
                    .record(encoder, &source, color, load, aa, timer)
            }
        }
    }

    /// What the tone-map pass reads for a view, and how it shows it: the screen image for the
    /// screen-space views, an atlas texture for the others; with screen-space scattering, the
    /// combined frame and its own Gaussians.
    pub(super) fn view_source(&self, view: DebugView) -> (wgpu::BindGroup, tonemap::SourceMode) {
        let screen = match view {
            // Shares of the sky, shown as they are.
            DebugView::Occlusion => tonemap::SourceMode::ScreenLinear,
            _ => tonemap::SourceMode::Screen,
        };
        if let Some((_, sources)) = &self.targets.screen_space {
            match view {
                v if v.is_screen_space() => return (sources.combined.clone(), screen),
                DebugView::Irradiance => return (sources.irradiance.clone(), screen),
                DebugView::Gaussian(_) => return (sources.shown.clone(), screen),
                _ => {}
            }
        }
        match view {
            v if v.is_screen_space() => (self.targets.screen_source.clone(), screen),
            DebugView::Irradiance => (
                self.atlas_sources.irradiance.clone(),
                tonemap::SourceMode::AtlasHdr,
            ),
            DebugView::Gaussian(n) => (
                self.atlas_sources.gaussians[n - 1].clone(),
                tonemap::SourceMode::AtlasHdr,
            ),
            DebugView::Stretch => (
                self.atlas_sources.stretch.clone(),
                tonemap::SourceMode::Stretch {
                    scale: 0.5 / self.nominal_mm_per_texel.max(1e-6),
                },
            ),
            _ => (
                self.targets.screen_source.clone(),
                tonemap::SourceMode::Screen,
            ),
        }
    }
}
