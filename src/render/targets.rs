//! The targets that depend on the output size (the HDR image, depth, the output, screen-space
//! scattering's), and what the tone map reads of them and of the atlases.

use super::{composite, gpu_mesh::GpuMesh, screen_space, tonemap, visibility};
use crate::gpu::GpuContext;

/// Targets that depend on the output size.
pub(super) struct ScreenTargets {
    pub(super) size: (u32, u32),
    pub(super) hdr: wgpu::Texture,
    pub(super) hdr_view: wgpu::TextureView,
    pub(super) depth: wgpu::Texture,
    pub(super) depth_view: wgpu::TextureView,
    pub(super) output: wgpu::Texture,
    pub(super) output_view: wgpu::TextureView,
    /// The tone map's compute path: its Rgba8Unorm image (copied into `output`) and the bind
    /// group that writes it, where the output's format allows.
    pub(super) output_storage: Option<(wgpu::Texture, wgpu::BindGroup)>,
    pub(super) screen_source: wgpu::BindGroup,
    /// Screen-space scattering's targets and what the tone map reads of them; only while that
    /// method is chosen.
    pub(super) screen_space: Option<(screen_space::Targets, ScreenSpaceSources)>,
    /// The visibility buffer and its shading's bind group over these targets, where the
    /// renderer has a visibility pass.
    pub(super) visibility: Option<visibility::Targets>,
}

/// The tone map's sources for screen-space scattering's views.
pub(super) struct ScreenSpaceSources {
    /// The frame (and the diffuse, specular, thickness, transmitted views).
    pub(super) combined: wgpu::BindGroup,
    /// The light entering the skin, per pixel, before the blurs.
    pub(super) irradiance: wgpu::BindGroup,
    /// The Gaussian a debug view shows, unpacked.
    pub(super) shown: wgpu::BindGroup,
}

pub(super) struct AtlasSources {
    pub(super) irradiance: wgpu::BindGroup,
    pub(super) stretch: wgpu::BindGroup,
    pub(super) gaussians: Vec<wgpu::BindGroup>,
}

impl ScreenTargets {
    pub(super) fn new(
        ctx: &GpuContext,
        tonemap: &tonemap::TonemapPass,
        size: (u32, u32),
        screen_space: Option<&screen_space::ScreenSpaceScattering>,
        visibility: Option<(&visibility::VisibilityPass, &GpuMesh)>,
    ) -> Self {
        let device = &ctx.device;
        let make = |label, format, usage| {
            crate::gpu::resources::texture_2d(device, label, size, 1, format, usage)
        };
        let rt = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let hdr = make(
            "hdr",
            composite::HDR_FORMAT,
            // Storage: the visibility buffer's compute shading writes it.
            rt | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::STORAGE_BINDING,
        );
        let depth = make(
            "depth",
            composite::DEPTH_FORMAT,
            rt | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        // The tone map's compute path (with the visibility buffer's composite) writes an
        // Rgba8Unorm image of its own, copied into the output (formats that differ only in
        // sRGB-ness copy as they are).
        let computed = visibility.is_some() && tonemap::TonemapPass::computes_into(tonemap.format);
        let output = make(
            "output",
            tonemap.format,
            rt | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
        );
        let output_storage = computed.then(|| {
            let image = make(
                "output (compute)",
                tonemap::STORAGE_FORMAT,
                wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            );
            let bind_group = tonemap.output(ctx, &image.create_view(&Default::default()));
            (image, bind_group)
        });
        let hdr_view = hdr.create_view(&Default::default());
        let screen_source = tonemap.source(ctx, &hdr_view);
        let screen_space = screen_space.map(|ss| {
            let t = ss.targets(ctx, size);
            let sources = ScreenSpaceSources {
                combined: tonemap.source(ctx, &t.combined_view),
                irradiance: tonemap.source(ctx, &t.irradiance_view),
                shown: tonemap.source(ctx, &t.shown_view),
            };
            (t, sources)
        });
        let visibility = visibility.map(|(pass, mesh)| {
            let outputs = match &screen_space {
                Some((targets, _)) => composite::Outputs::ScreenSpace { targets },
                None => composite::Outputs::TextureSpace { hdr: &hdr_view },
            };
            pass.targets(ctx, mesh, size, outputs)
        });
        Self {
            size,
            visibility,
            depth_view: depth.create_view(&Default::default()),
            depth,
            output_view: output.create_view(&Default::default()),
            output_storage,
            hdr,
            hdr_view,
            output,
            screen_source,
            screen_space,
        }
    }
}
