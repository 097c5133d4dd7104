//! Building a [`SkinRenderer`]: every pass, target and table made once for its model and settings
//! (checked by [`SkinRenderer::with_output_format`] before this runs).

use super::frame::{FrameResources, FrameUniform, frame_bind_group, frame_layout};
use super::targets::{AtlasSources, ScreenTargets};
use super::*;
use wgpu::util::DeviceExt;

impl SkinRenderer {
    pub(super) fn build(
        ctx: &GpuContext,
        model: &Model,
        profile: &Profile,
        distinct: &[Profile],
        settings: RenderSettings,
        output_format: wgpu::TextureFormat,
        encode_srgb: bool,
    ) -> Result<Self, RenderError> {
        let device = &ctx.device;
        let profiles = profiles::on_shared_gaussians(distinct);
        let mesh = gpu_mesh::GpuMesh::new(ctx, model, distinct, settings.anisotropy);
        let deform = deform::DeformPass::new(ctx, model, &mesh);
        let atlas =
            atlas::GeometryAtlas::bake(ctx, &mesh, settings.irradiance_size, settings.mm_per_unit);
        let frame_layout = frame_layout(device);
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let shadow = shadow::ShadowPass::new(
            ctx,
            &mesh.material_layout,
            settings.shadow_size,
            MAX_LIGHTS as u32,
            shadow::in_compute(
                settings.shadow_maps,
                ctx.info.device_type,
                ctx.device.features(),
            )
            .then_some(&mesh),
        );
        let beckmann = lut_texture(
            ctx,
            &crate::skin::lut::bake_beckmann(settings.lut_size, settings.lut_size),
            "beckmann",
        );
        let rho_dt = lut_texture(
            ctx,
            &crate::skin::lut::bake_rho_dt(settings.lut_size, settings.lut_size),
            "rho_dt",
        );
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let linear = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("atlas"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let frame_resources = FrameResources {
            shadow_sampler,
            linear,
            env_sampler: environment::sampler(ctx),
            beckmann: beckmann.create_view(&Default::default()),
            rho_dt: rho_dt.create_view(&Default::default()),
            no_environment: environment::placeholder_views(ctx),
        };
        let frame_bg = frame_bind_group(
            device,
            &frame_layout,
            &frame_buffer,
            &shadow,
            &frame_resources,
            (
                &frame_resources.no_environment.0,
                &frame_resources.no_environment.1,
            ),
        );
        let irradiance = irradiance::IrradiancePass::new(ctx, &frame_layout, &atlas);
        irradiance.set_impulse(&ctx.queue, None);
        let sigmas: Vec<f32> = profiles[0]
            .0
            .variance_increments()
            .iter()
            .map(|dv| dv.max(0.0).sqrt() as f32)
            .collect();
        let nominal_mm_per_texel =
            mean_mm_per_texel(model, settings.irradiance_size, settings.mm_per_unit);
        let chain = gaussian_chain::GaussianChain::new(
            ctx,
            &atlas,
            &irradiance.output,
            &sigmas,
            settings.blur_taps,
            settings.wide_gaussians,
            nominal_mm_per_texel,
        );
        let screen_space =
            screen_space::ScreenSpaceScattering::new(ctx, &sigmas, settings.blur_taps);
        let composite = composite::CompositePass::new(
            ctx,
            &frame_layout,
            &mesh,
            &chain.gaussians_array,
            chain.half_gaussians_array(),
            &irradiance.output,
        );
        // Built only where the setting shades in compute on this adapter (update_settings builds
        // it when the setting changes to that later).
        let visibility = (settings.composite.uses_compute(ctx.info.device_type)
            && visibility::VisibilityPass::can_draw(ctx, &mesh))
        .then(|| {
            visibility::VisibilityPass::new(
                ctx,
                &frame_layout,
                &composite.gaussians_layout,
                &mesh,
                visibility_raster::in_compute(
                    settings.visibility,
                    ctx.info.device_type,
                    ctx.device.features(),
                ),
            )
        });
        let tonemap = tonemap::TonemapPass::new(ctx, output_format, encode_srgb);
        let atlas_sources = AtlasSources {
            irradiance: tonemap.source(ctx, &irradiance.output.create_view(&Default::default())),
            stretch: tonemap.source(ctx, &chain.stretch_layers[0]),
            gaussians: chain
                .layer_views()
                .map(|v| tonemap.source(ctx, v))
                .collect(),
        };
        let targets = ScreenTargets::new(
            ctx,
            &tonemap,
            (settings.width, settings.height),
            (settings.method == ScatterMethod::ScreenSpace).then_some(&screen_space),
            visibility.as_ref().map(|v| (v, &mesh)),
        );
        let (min, max) = model_bounds(model);
        let center = (min + max) * 0.5;
        let radius = ((max - min).length() * 0.5).max(1e-6);
        let mut renderer = Self {
            settings,
            profile: profile.clone(),
            profiles,
            mesh,
            deform,
            mesh_moved: false,
            atlas,
            frame_layout,
            frame_buffer,
            frame_written: Default::default(),
            frame_bg,
            shadow,
            irradiance,
            chain,
            screen_space,
            composite,
            visibility,
            visibility_rasteriser: Default::default(),
            device_type: ctx.info.device_type,
            tonemap,
            frame_resources,
            environment: None,
            geometry: model.clone(),
            shadow_layers_drawn: Default::default(),
            blended_scratch: Default::default(),
            has_occlusion: false,
            atlas_sources,
            targets,
            timer: PassTimer::new(ctx, 32),
            lighting_key: None,
            center,
            radius,
            transform: Mat4::IDENTITY,
            scale: 1.0,
            nominal_mm_per_texel,
            _luts: (beckmann, rho_dt),
        };
        renderer.apply_settings(ctx);
        Ok(renderer)
    }
}

fn lut_texture(ctx: &GpuContext, table: &crate::skin::lut::Table, label: &str) -> wgpu::Texture {
    ctx.device.create_texture_with_data(
        &ctx.queue,
        &wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: table.width,
                height: table.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytemuck::cast_slice(&table.data),
    )
}
