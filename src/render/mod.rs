//! The skin renderer: texture-space diffusion (d'Eon & Luebke, GPU Gems 3 ch. 14).
//!
//! Built once per model: the geometry atlas (position, normal, albedo, stretch in UV space, dilated
//! into a gutter), the stretch chain, the lookup tables. Every frame, in this order:
//! shadow maps → irradiance (compute) → Gaussian chain (compute) → composite (screen) → tone map.
//!
//! The second method, screen-space scattering ([`ScatterMethod::ScreenSpace`]), keeps the shadow
//! maps and the irradiance atlas (for light through thin parts) and replaces the Gaussian chain:
//! shadow maps → irradiance → composite (writes the light entering the skin per pixel) →
//! screen-space blurs and combine (compute) → tone map.

pub mod atlas;
pub mod composite;
pub mod deform;
pub mod environment;
mod frame;
pub mod gaussian_chain;
pub mod gpu_mesh;
pub mod irradiance;
pub mod screen_space;
pub mod shadow;
pub mod tonemap;
mod viewer_api;

use crate::gpu::{GpuContext, GpuError, timing::PassTimer};
use crate::scene::camera::Camera;
use crate::scene::light::Light;
use crate::scene::mesh::Model;
use crate::skin::profile::Profile;
use frame::{FrameResources, FrameUniform, frame_bind_group, frame_layout, lighting_key};
use glam::Vec3;
use wgpu::util::DeviceExt;

pub const MAX_LIGHTS: usize = 4;

/// Every shader module dermis compiles, as compiled (name, WGSL), for validation on the CPU.
pub const SHADERS: [(&str, &str); 8] = [
    ("deform", deform::SHADER),
    ("atlas", atlas::SHADER),
    ("irradiance", irradiance::SHADER),
    ("gaussian_chain", gaussian_chain::SHADER),
    ("composite", composite::SHADER),
    ("shadow", shadow::SHADER),
    ("screen_space", screen_space::SHADER),
    ("tonemap", tonemap::SHADER),
];
pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// How the light is scattered under the skin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum ScatterMethod {
    /// Texture-space diffusion (d'Eon & Luebke): the Gaussian chain in the UV atlas.
    #[default]
    TextureSpace,
    /// Separable screen-space scattering (Jimenez et al.): the Gaussian chain over the image.
    ScreenSpace,
}

impl ScatterMethod {
    pub const ALL: [ScatterMethod; 2] = [ScatterMethod::TextureSpace, ScatterMethod::ScreenSpace];

    /// The name on the command line and in files: `tsd` or `ssss`.
    pub fn key(self) -> &'static str {
        match self {
            ScatterMethod::TextureSpace => "tsd",
            ScatterMethod::ScreenSpace => "ssss",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            ScatterMethod::TextureSpace => "texture-space diffusion",
            ScatterMethod::ScreenSpace => "screen-space scattering",
        }
    }
}

impl std::str::FromStr for ScatterMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "tsd" | "texture-space" => Ok(ScatterMethod::TextureSpace),
            "ssss" | "screen-space" => Ok(ScatterMethod::ScreenSpace),
            other => Err(format!(
                "unknown method '{other}'; use tsd (texture-space diffusion) or ssss (screen-space scattering)"
            )),
        }
    }
}

impl std::fmt::Display for ScatterMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// Which image a frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DebugView {
    #[default]
    Final,
    Irradiance,
    Stretch,
    /// Gaussian N, counted from 1 as in the method.
    Gaussian(usize),
    Diffuse,
    Specular,
    /// Thickness the light crossed (translucent shadow maps): grey level = mm / 10.
    Thickness,
    /// Only the light transmitted through thin parts (translucent shadow maps), linear HDR.
    Transmitted,
    /// The ambient occlusion of each point (the share of the sky it sees), grey.
    Occlusion,
}

impl DebugView {
    /// Views made by the screen pass (the others show an atlas texture).
    pub fn is_screen_space(self) -> bool {
        matches!(
            self,
            DebugView::Final
                | DebugView::Diffuse
                | DebugView::Specular
                | DebugView::Thickness
                | DebugView::Transmitted
                | DebugView::Occlusion
        )
    }
}

impl std::str::FromStr for DebugView {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim().to_ascii_lowercase();
        Ok(match s.as_str() {
            "final" | "none" => DebugView::Final,
            "irradiance" => DebugView::Irradiance,
            "stretch" => DebugView::Stretch,
            "diffuse" => DebugView::Diffuse,
            "specular" => DebugView::Specular,
            "thickness" => DebugView::Thickness,
            "transmitted" => DebugView::Transmitted,
            "occlusion" => DebugView::Occlusion,
            _ => match s.strip_prefix("gaussian:") {
                Some(n) => match n.parse::<usize>() {
                    Ok(n) if n >= 1 => DebugView::Gaussian(n),
                    _ => return Err(format!("'{s}': gaussian:N needs N = 1, 2, ...")),
                },
                None => {
                    return Err(format!(
                        "unknown debug view '{s}'; use irradiance, stretch, gaussian:N, diffuse, specular, thickness, transmitted or occlusion"
                    ));
                }
            },
        })
    }
}

impl std::fmt::Display for DebugView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DebugView::Final => write!(f, "final"),
            DebugView::Irradiance => write!(f, "irradiance"),
            DebugView::Stretch => write!(f, "stretch"),
            DebugView::Gaussian(n) => write!(f, "gaussian:{n}"),
            DebugView::Diffuse => write!(f, "diffuse"),
            DebugView::Specular => write!(f, "specular"),
            DebugView::Thickness => write!(f, "thickness"),
            DebugView::Transmitted => write!(f, "transmitted"),
            DebugView::Occlusion => write!(f, "occlusion"),
        }
    }
}

/// Everything about how to render that is not the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Side of the square irradiance atlas, texels.
    pub irradiance_size: u32,
    pub shadow_size: u32,
    /// Pre-scatter share of the albedo: irradiance × albedo^mix, exit × albedo^(1−mix).
    pub mix: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    /// Specular intensity ρs (scaled per texel by a specular map, normalised to its mean).
    pub rho_s: f32,
    pub sss: bool,
    pub stretch: bool,
    pub specular: bool,
    /// Translucent shadow maps: light through thin parts (ears, nostrils).
    pub tsm: bool,
    pub exposure: f32,
    pub mm_per_unit: f32,
    pub ambient_sky: [f32; 3],
    pub ambient_ground: [f32; 3],
    pub background: [f32; 3],
    /// Show the environment behind the model instead of `background` (when there is one).
    pub background_environment: bool,
    pub lut_size: u32,
    pub method: ScatterMethod,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 1920,
            height: 1080,
            irradiance_size: 2048,
            shadow_size: 2048,
            mix: 0.5,
            roughness: 0.3,
            rho_s: 0.18,
            sss: true,
            stretch: true,
            specular: true,
            tsm: true,
            exposure: 1.0,
            mm_per_unit: 1.0,
            ambient_sky: [0.10, 0.11, 0.13],
            ambient_ground: [0.05, 0.04, 0.035],
            background: [0.02, 0.02, 0.025],
            background_environment: false,
            lut_size: 256,
            method: ScatterMethod::TextureSpace,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("{0}")]
    Settings(String),
}

/// Targets that depend on the output size.
struct ScreenTargets {
    size: (u32, u32),
    hdr: wgpu::Texture,
    hdr_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    output: wgpu::Texture,
    output_view: wgpu::TextureView,
    screen_source: wgpu::BindGroup,
    /// Screen-space scattering's targets and what the tone map reads of them; only while that
    /// method is chosen.
    screen_space: Option<(screen_space::Targets, ScreenSpaceSources)>,
}

pub struct SkinRenderer {
    pub settings: RenderSettings,
    pub profile: Profile,
    mesh: gpu_mesh::GpuMesh,
    /// Skinning and morphing, where the model moves.
    deform: Option<deform::DeformPass>,
    /// A new pose was uploaded: the next frame deforms the mesh and redoes the atlas, the stretch
    /// maps and the shadows before lighting it.
    mesh_moved: bool,
    pub atlas: atlas::GeometryAtlas,
    frame_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    frame_bg: wgpu::BindGroup,
    shadow: shadow::ShadowPass,
    pub irradiance: irradiance::IrradiancePass,
    pub chain: gaussian_chain::GaussianChain,
    pub screen_space: screen_space::ScreenSpaceScattering,
    composite: composite::CompositePass,
    tonemap: tonemap::TonemapPass,
    frame_resources: FrameResources,
    /// The environment lighting the model, if any (else the hemisphere ambient of the settings).
    environment: Option<environment::EnvironmentState>,
    /// The model's geometry, for its occlusion (computed when an environment first lights it).
    geometry: Model,
    /// What each shadow layer was last drawn for (`None`: to be drawn).
    shadow_layers_drawn: std::cell::Cell<[Option<shadow::ShadowView>; MAX_LIGHTS]>,
    has_occlusion: bool,
    atlas_sources: AtlasSources,
    targets: ScreenTargets,
    pub timer: PassTimer,
    /// The frame uniform (camera parts zeroed) and method that the atlases were last lit with.
    lighting_key: Option<(FrameUniform, ScatterMethod)>,
    center: Vec3,
    radius: f32,
    /// Mean mm per atlas texel over the charts (used when stretch correction is off).
    pub nominal_mm_per_texel: f32,
    _luts: (wgpu::Texture, wgpu::Texture),
}

/// The tone map's sources for screen-space scattering's views.
struct ScreenSpaceSources {
    /// The frame (and the diffuse, specular, thickness, transmitted views).
    combined: wgpu::BindGroup,
    /// The light entering the skin, per pixel, before the blurs.
    irradiance: wgpu::BindGroup,
    gaussians: Vec<wgpu::BindGroup>,
}

struct AtlasSources {
    irradiance: wgpu::BindGroup,
    stretch: wgpu::BindGroup,
    gaussians: Vec<wgpu::BindGroup>,
}

/// Mean mm of surface per atlas texel: sqrt(surface area / atlas area covered), in mm.
pub fn mean_mm_per_texel(model: &Model, atlas_size: u32, mm_per_unit: f32) -> f32 {
    let (mut area3, mut area_uv) = (0.0f64, 0.0f64);
    for p in model.primitives.iter().filter(|p| p.has_uv) {
        for t in p.indices.chunks_exact(3) {
            let v = |i: u32| &p.vertices[i as usize];
            let (a, b, c) = (v(t[0]), v(t[1]), v(t[2]));
            let pa = Vec3::from(a.position);
            let e1 = Vec3::from(b.position) - pa;
            let e2 = Vec3::from(c.position) - pa;
            area3 += 0.5 * e1.cross(e2).length() as f64;
            let (u1, u2) = (
                [b.atlas_uv[0] - a.atlas_uv[0], b.atlas_uv[1] - a.atlas_uv[1]],
                [c.atlas_uv[0] - a.atlas_uv[0], c.atlas_uv[1] - a.atlas_uv[1]],
            );
            area_uv += 0.5 * (u1[0] * u2[1] - u1[1] * u2[0]).abs() as f64;
        }
    }
    if area_uv <= 0.0 {
        return 1.0;
    }
    let texels = area_uv * (atlas_size as f64).powi(2);
    ((area3 / texels).sqrt() * mm_per_unit as f64) as f32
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

impl ScreenTargets {
    fn new(
        ctx: &GpuContext,
        tonemap: &tonemap::TonemapPass,
        size: (u32, u32),
        screen_space: Option<&screen_space::ScreenSpaceScattering>,
    ) -> Self {
        let device = &ctx.device;
        let make = |label, format, usage| {
            crate::gpu::resources::texture_2d(device, label, size, 1, format, usage)
        };
        let rt = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let hdr = make(
            "hdr",
            composite::HDR_FORMAT,
            rt | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = make("depth", composite::DEPTH_FORMAT, rt);
        let output = make("output", tonemap.format, rt | wgpu::TextureUsages::COPY_SRC);
        let hdr_view = hdr.create_view(&Default::default());
        let screen_source = tonemap.source(ctx, &hdr_view);
        let screen_space = screen_space.map(|ss| {
            let t = ss.targets(ctx, size);
            let sources = ScreenSpaceSources {
                combined: tonemap.source(ctx, &t.combined_view),
                irradiance: tonemap.source(ctx, &t.irradiance_view),
                gaussians: t
                    .gaussian_layers
                    .iter()
                    .map(|v| tonemap.source(ctx, v))
                    .collect(),
            };
            (t, sources)
        });
        Self {
            size,
            depth_view: depth.create_view(&Default::default()),
            output_view: output.create_view(&Default::default()),
            hdr,
            hdr_view,
            output,
            screen_source,
            screen_space,
        }
    }
}

impl SkinRenderer {
    pub fn new(
        ctx: &GpuContext,
        model: &Model,
        profile: &Profile,
        settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        Self::with_output_format(ctx, model, profile, settings, OUTPUT_FORMAT)
    }

    pub fn with_output_format(
        ctx: &GpuContext,
        model: &Model,
        profile: &Profile,
        settings: RenderSettings,
        output_format: wgpu::TextureFormat,
    ) -> Result<Self, RenderError> {
        let max_dim = ctx.device.limits().max_texture_dimension_2d;
        if !(16..=max_dim).contains(&settings.irradiance_size) {
            return Err(RenderError::Settings(format!(
                "--irradiance-size {} is outside 16..={max_dim} (this adapter's texture limit)",
                settings.irradiance_size
            )));
        }
        if settings.width == 0
            || settings.height == 0
            || settings.width > max_dim
            || settings.height > max_dim
        {
            return Err(RenderError::Settings(format!(
                "image size {}x{} must be between 1 and {max_dim} on each side",
                settings.width, settings.height
            )));
        }
        if profile.gaussians.len() > gaussian_chain::MAX_GAUSSIANS {
            return Err(RenderError::Settings(format!(
                "profile '{}' has {} Gaussians; the GPU chain takes at most {}",
                profile.name,
                profile.gaussians.len(),
                gaussian_chain::MAX_GAUSSIANS
            )));
        }
        crate::gpu::limits::check_model_fits(model, &ctx.device.limits())
            .map_err(RenderError::Settings)?;
        ctx.checked("building the skin renderer", || {
            Self::build(ctx, model, profile, settings, output_format)
        })?
    }

    fn build(
        ctx: &GpuContext,
        model: &Model,
        profile: &Profile,
        settings: RenderSettings,
        output_format: wgpu::TextureFormat,
    ) -> Result<Self, RenderError> {
        let device = &ctx.device;
        let mesh = gpu_mesh::GpuMesh::new(ctx, model);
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
        let shadow = shadow::ShadowPass::new(ctx, settings.shadow_size, MAX_LIGHTS as u32);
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
        let sigmas: Vec<f32> = profile
            .variance_increments()
            .iter()
            .map(|dv| dv.max(0.0).sqrt() as f32)
            .collect();
        let chain = gaussian_chain::GaussianChain::new(ctx, &atlas, &irradiance.output, &sigmas);
        let screen_space = screen_space::ScreenSpaceScattering::new(ctx, &sigmas);
        let composite = composite::CompositePass::new(
            ctx,
            &frame_layout,
            &mesh,
            &chain.gaussians_array,
            &irradiance.output,
        );
        let tonemap = tonemap::TonemapPass::new(ctx, output_format);
        let atlas_sources = AtlasSources {
            irradiance: tonemap.source(ctx, &irradiance.output.create_view(&Default::default())),
            stretch: tonemap.source(ctx, &chain.stretch_layers[0]),
            gaussians: chain
                .gaussian_layers
                .iter()
                .map(|v| tonemap.source(ctx, v))
                .collect(),
        };
        let targets = ScreenTargets::new(
            ctx,
            &tonemap,
            (settings.width, settings.height),
            (settings.method == ScatterMethod::ScreenSpace).then_some(&screen_space),
        );
        let (min, max) = model_bounds(model);
        let center = (min + max) * 0.5;
        let radius = ((max - min).length() * 0.5).max(1e-6);
        let nominal_mm_per_texel =
            mean_mm_per_texel(model, settings.irradiance_size, settings.mm_per_unit);
        let mut renderer = Self {
            settings,
            profile: profile.clone(),
            mesh,
            deform,
            mesh_moved: false,
            atlas,
            frame_layout,
            frame_buffer,
            frame_bg,
            shadow,
            irradiance,
            chain,
            screen_space,
            composite,
            tonemap,
            frame_resources,
            environment: None,
            geometry: model.clone(),
            shadow_layers_drawn: Default::default(),
            has_occlusion: false,
            atlas_sources,
            targets,
            timer: PassTimer::new(ctx, 32),
            lighting_key: None,
            center,
            radius,
            nominal_mm_per_texel,
            _luts: (beckmann, rho_dt),
        };
        renderer.apply_settings(ctx);
        Ok(renderer)
    }

    /// Push settings that live in uniforms (stretch on/off, profile weights).
    /// Forget the cached lighting: the next frame redoes shadows, irradiance and the chain.
    pub fn invalidate_lighting(&mut self) {
        self.lighting_key = None;
        self.shadow_layers_drawn = Default::default();
    }

    /// Put the model in `pose` (from its rig: a clip's moment, morph weights): the next frame
    /// skins and morphs the mesh on the GPU and redoes everything made from it. False, and nothing
    /// done, if the model has nothing that moves.
    pub fn set_pose(&mut self, ctx: &GpuContext, pose: &crate::scene::animation::Pose) -> bool {
        let Some(deform) = &self.deform else {
            return false;
        };
        deform.set_pose(&ctx.queue, pose);
        self.mesh_moved = true;
        self.invalidate_lighting();
        true
    }

    /// The model's skins, morph targets and clips, if anything in it moves.
    pub fn rig(&self) -> Option<&crate::scene::animation::Rig> {
        self.deform.as_ref().map(|d| d.rig())
    }

    /// The drawn vertex buffer (after the last frame's deformation), for tests and tools.
    pub fn vertex_buffer(&self) -> &wgpu::Buffer {
        &self.mesh.vertices
    }

    pub fn apply_settings(&mut self, ctx: &GpuContext) {
        self.lighting_key = None;
        let weights: Vec<[f32; 3]> = self
            .profile
            .gaussians
            .iter()
            .map(|g| [g.weight[0] as f32, g.weight[1] as f32, g.weight[2] as f32])
            .collect();
        self.chain.configure(
            &ctx.queue,
            self.settings.stretch,
            self.nominal_mm_per_texel,
            &weights,
        );
        self.screen_space.configure(&ctx.queue, &weights);
        let screen_space = self.settings.method == ScatterMethod::ScreenSpace;
        if screen_space != self.targets.screen_space.is_some() {
            self.targets = self.screen_targets(ctx, self.targets.size);
        }
    }

    fn screen_targets(&self, ctx: &GpuContext, size: (u32, u32)) -> ScreenTargets {
        let screen_space =
            (self.settings.method == ScatterMethod::ScreenSpace).then_some(&self.screen_space);
        ScreenTargets::new(ctx, &self.tonemap, size, screen_space)
    }

    /// Resize the output (and the screen-size targets).
    pub fn resize(&mut self, ctx: &GpuContext, width: u32, height: u32) {
        let size = (width.max(1), height.max(1));
        if size != self.targets.size {
            self.settings.width = size.0;
            self.settings.height = size.1;
            self.targets = self.screen_targets(ctx, size);
        }
    }

    pub fn output_texture(&self) -> &wgpu::Texture {
        &self.targets.output
    }

    pub fn bounds(&self) -> (Vec3, f32) {
        (self.center, self.radius)
    }

    /// Shadow maps (depth and translucent layers) and the irradiance atlas for `lights`, with the
    /// frame uniform already written.
    fn record_shadows_and_irradiance(
        &self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        lights: &[Light],
        timer: &mut PassTimer,
    ) {
        let (views, count) = self.shadow_views(lights);
        // Layers whose light did not move since they were drawn keep their maps (an environment's
        // sources, a still key light beside a moving one).
        let mut drawn = self.shadow_layers_drawn.get();
        let mut redraw = [false; MAX_LIGHTS];
        for i in 0..count {
            redraw[i] = drawn[i] != Some(views[i]);
            drawn[i] = Some(views[i]);
        }
        self.shadow_layers_drawn.set(drawn);
        self.shadow.update(&ctx.queue, &views[..count]);
        self.shadow
            .record(encoder, &self.mesh, &redraw[..count], timer);
        self.irradiance.record(encoder, &self.frame_bg, timer);
    }

    /// Record one frame into `encoder`, ending in `target` (a view of an `output_format` texture).
    pub fn encode_frame(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        camera: &Camera,
        lights: &[Light],
        view: DebugView,
        target: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        if lights.len() > MAX_LIGHTS {
            return Err(RenderError::Settings(format!(
                "{} lights given; at most {MAX_LIGHTS}",
                lights.len()
            )));
        }
        if let DebugView::Gaussian(n) = view
            && (n == 0 || n > self.chain.count())
        {
            return Err(RenderError::Settings(format!(
                "--debug-view gaussian:{n}: the profile has Gaussians 1 to {}",
                self.chain.count()
            )));
        }
        let frame = self.frame_uniform(camera, lights, view);
        ctx.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        // The passes below borrow the renderer whole; the timer is set aside for the frame (no
        // step from here to the end can fail).
        let mut timer = std::mem::replace(&mut self.timer, PassTimer::disabled());
        timer.begin_frame();

        // Shadows, irradiance and the Gaussian chain depend on the lights and the settings, not on
        // the camera: a rigid head under unchanged lights reuses last frame's atlases.
        // (Screen-space scattering keeps the irradiance atlas for the light through thin parts.)
        self.record_motion(encoder, &mut timer);
        let method = self.settings.method;
        let key = lighting_key(&frame);
        let relight = self
            .lighting_key
            .is_none_or(|(k, m)| m != method || bytemuck::bytes_of(&k) != bytemuck::bytes_of(&key));
        if relight {
            self.record_shadows_and_irradiance(ctx, encoder, lights, &mut timer);
            if self.settings.sss && method == ScatterMethod::TextureSpace {
                self.chain.record(encoder, &mut timer);
            }
            self.lighting_key = Some((key, method));
        }
        self.record_composite(ctx, encoder, camera, &mut timer);

        let (source, mode) = self.view_source(view);
        self.tonemap
            .update(&ctx.queue, self.settings.exposure, mode, self.targets.size);
        self.tonemap.record(encoder, &source, target, &mut timer);
        timer.resolve(encoder);
        self.timer = timer;
        Ok(())
    }

    /// The composite pass, and for screen-space scattering the blurs and the combine after it.
    fn record_composite(
        &self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        camera: &Camera,
        timer: &mut PassTimer,
    ) {
        let outputs = match &self.targets.screen_space {
            Some((targets, ..)) => composite::Outputs::ScreenSpace { targets },
            None => composite::Outputs::TextureSpace {
                hdr: &self.targets.hdr_view,
            },
        };
        self.composite.record(
            encoder,
            &self.frame_bg,
            &self.mesh,
            outputs,
            &self.targets.depth_view,
            self.settings.background,
            self.shows_environment(),
            timer,
        );
        if let Some((targets, ..)) = &self.targets.screen_space {
            self.screen_space.set_view(
                &ctx.queue,
                screen_space::mm_per_px_at_unit_depth(
                    camera.fov_y_deg,
                    self.targets.size.1,
                    self.settings.mm_per_unit,
                ),
                self.settings.mm_per_unit,
            );
            self.screen_space.record(encoder, targets, timer);
        }
    }

    /// What the tone-map pass reads for a view, and how it shows it: the screen image for the
    /// screen-space views, an atlas texture for the others; with screen-space scattering, the
    /// combined frame and its own Gaussians.
    fn view_source(&self, view: DebugView) -> (wgpu::BindGroup, tonemap::SourceMode) {
        let screen = match view {
            // Shares of the sky, shown as they are.
            DebugView::Occlusion => tonemap::SourceMode::ScreenLinear,
            _ => tonemap::SourceMode::Screen,
        };
        if let Some((_, sources)) = &self.targets.screen_space {
            match view {
                v if v.is_screen_space() => return (sources.combined.clone(), screen),
                DebugView::Irradiance => return (sources.irradiance.clone(), screen),
                DebugView::Gaussian(n) => return (sources.gaussians[n - 1].clone(), screen),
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

    /// Render a frame into the renderer's own output texture and read it back as RGBA8 (sRGB).
    pub fn render_image(
        &mut self,
        ctx: &GpuContext,
        camera: &Camera,
        lights: &[Light],
        view: DebugView,
    ) -> Result<Vec<u8>, RenderError> {
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let target = self.targets.output_view.clone();
        ctx.checked("rendering a frame", || {
            self.encode_frame(ctx, &mut enc, camera, lights, view, &target)
        })??;
        let commands = ctx.checked("rendering a frame", || enc.finish())?;
        ctx.queue.submit([commands]);
        Ok(crate::gpu::read_texture_rgba8(ctx, &self.targets.output)?)
    }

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
        self.record_lighting(ctx, &mut enc, camera, lights, &mut untimed);
        self.chain.record(&mut enc, &mut untimed);
        self.chain.record_weighted_sum(&mut enc);
        ctx.queue.submit([enc.finish()]);
        let (data, _) = crate::gpu::readback::read_texture_f32(ctx, &self.chain.weighted)?;
        Ok(data)
    }

    /// If a new pose came since the last frame: skin and morph the mesh, then redo what is made
    /// from it (the atlas and the stretch maps; the shadows follow, the lighting being invalid).
    fn record_motion(&mut self, encoder: &mut wgpu::CommandEncoder, timer: &mut PassTimer) {
        if !self.mesh_moved {
            return;
        }
        if let Some(deform) = &self.deform {
            deform.record(encoder, timer);
        }
        self.atlas.record(encoder, &self.mesh, timer);
        self.chain.record_stretch(encoder, &self.atlas, timer);
        self.mesh_moved = false;
    }

    /// Shadow maps and irradiance for `lights`, whatever the frame's cache holds (measurement).
    fn record_lighting(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        camera: &Camera,
        lights: &[Light],
        timer: &mut PassTimer,
    ) {
        self.lighting_key = None;
        self.record_motion(encoder, timer);
        let frame = self.frame_uniform(camera, lights, DebugView::Final);
        ctx.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        self.record_shadows_and_irradiance(ctx, encoder, lights, timer);
    }

    /// Screen-space scattering alone (the renderer's method must be [`ScatterMethod::ScreenSpace`]):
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
        self.record_lighting(ctx, &mut enc, camera, lights, &mut untimed);
        let Some((targets, ..)) = &self.targets.screen_space else {
            return Err(RenderError::Settings(
                "screen_space_scattered needs the renderer built with method ssss".into(),
            ));
        };
        let outputs = composite::Outputs::ScreenSpace { targets };
        self.composite.record(
            &mut enc,
            &self.frame_bg,
            &self.mesh,
            outputs,
            &self.targets.depth_view,
            self.settings.background,
            self.shows_environment(),
            &mut untimed,
        );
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
                self.settings.mm_per_unit,
            ),
            self.settings.mm_per_unit,
        );
        self.screen_space
            .set_output(&ctx.queue, screen_space::CombineOutput::Scattered);
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("screen-space blurs"),
            });
        self.screen_space.record(&mut enc, targets, &mut untimed);
        ctx.queue.submit([enc.finish()]);
        self.screen_space
            .set_output(&ctx.queue, screen_space::CombineOutput::Frame);
        let (scattered, _) = crate::gpu::readback::read_texture_f32(ctx, &targets.combined)?;
        let (depth, _) = crate::gpu::readback::read_texture_f32(ctx, &targets.view_depth)?;
        Ok((scattered, depth))
    }

    pub fn frame_layout(&self) -> &wgpu::BindGroupLayout {
        &self.frame_layout
    }

    /// Light the model by an environment (its diffuse through the skin, its reflection in the
    /// specular, both occluded by the mesh), or by the settings' hemisphere ambient with `None`.
    /// The first environment computes the mesh's ambient occlusion (rays on the CPU, once per
    /// mesh and process) and bakes it into the atlas.
    pub fn set_environment(
        &mut self,
        ctx: &GpuContext,
        env: Option<environment::EnvironmentSettings>,
    ) {
        if env.is_some() && !self.has_occlusion {
            let occlusion = crate::ibl::occlusion::vertex_occlusion(&self.geometry);
            self.mesh.set_occlusion(&ctx.queue, Some(&occlusion));
            self.atlas.rebake(ctx, &self.mesh);
            self.has_occlusion = true;
        }
        self.environment = env.map(|e| environment::EnvironmentState::new(ctx, e));
        let views = match &self.environment {
            Some(e) => (&e.view, &e.panorama),
            None => (
                &self.frame_resources.no_environment.0,
                &self.frame_resources.no_environment.1,
            ),
        };
        self.frame_bg = frame_bind_group(
            &ctx.device,
            &self.frame_layout,
            &self.frame_buffer,
            &self.shadow,
            &self.frame_resources,
            views,
        );
        self.lighting_key = None;
    }

    /// The environment's rotation and intensity, without uploading it again.
    pub fn set_environment_transform(&mut self, rotate_deg: f32, intensity: f32) {
        if let Some(e) = &mut self.environment {
            e.settings.rotate_deg = rotate_deg;
            e.settings.intensity = intensity;
        }
    }

    /// Whether the environment is drawn behind the model.
    fn shows_environment(&self) -> bool {
        self.settings.background_environment && self.environment.is_some()
    }

    pub fn environment(&self) -> Option<&environment::EnvironmentSettings> {
        self.environment.as_ref().map(|e| &e.settings)
    }

    /// The last frame's linear HDR image (what the tone map read for the screen views): the
    /// composite's target, or with screen-space scattering the combine pass's.
    pub fn hdr_texture(&self) -> &wgpu::Texture {
        match &self.targets.screen_space {
            Some((targets, _)) => &targets.combined,
            None => &self.targets.hdr,
        }
    }
}

pub fn model_bounds(model: &Model) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for p in &model.primitives {
        for v in &p.vertices {
            let q = Vec3::from(v.position);
            min = min.min(q);
            max = max.max(q);
        }
    }
    if !min.is_finite() || !max.is_finite() {
        return (Vec3::splat(-1.0), Vec3::splat(1.0));
    }
    (min, max)
}
