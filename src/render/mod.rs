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

/// Anti-aliasing of the final image (FXAA in the tone map).
pub mod antialias;
/// The geometry atlas: the mesh rasterised into its UV layout (position, normal, albedo, stretch).
pub mod atlas;
mod build;
/// The screen pass that shades the model from the atlases.
pub mod composite;
/// Skinning and morphing in compute.
pub mod deform;
/// An environment on the GPU: its prefiltered panorama and harmonics.
pub mod environment;
mod error;
mod frame;
/// The Gaussian chain of texture-space diffusion, and the stretch chain.
pub mod gaussian_chain;
/// Meshes and materials on the GPU.
pub mod gpu_mesh;
mod host;
/// The light entering the skin per atlas texel.
pub mod irradiance;
mod measure;
mod profiles;
pub mod raster_compute;
pub mod recorder;
mod screen;
/// Screen-space scattering (separable, Jimenez et al.).
pub mod screen_space;
mod settings;
/// Shadow maps and translucent shadow maps.
pub mod shadow;
pub mod shadow_compute;
mod targets;
/// Tone mapping, output encodings and the debug views' display.
pub mod tonemap;
mod viewer_api;
pub mod visibility;
pub mod visibility_raster;

pub use crate::scene::camera::CameraView;
pub use antialias::AntiAliasing;
pub use error::RenderError;
pub use host::{Background, Target};
pub use settings::{CompositeMode, PassMode, ShadowMapMode, VisibilityMode};
pub use settings::{DebugView, DualLobe, RenderSettings, ScatterMethod, SettingsChange};

use crate::gpu::{GpuContext, timing::PassTimer};
use crate::scene::camera::Camera;
use crate::scene::light::Light;
use crate::scene::mesh::Model;
use crate::skin::profile::Profile;
use frame::{FrameResources, FrameUniform, lighting_key};
use glam::{Mat4, Vec3};
use targets::{AtlasSources, ScreenTargets};

/// Most lights a frame takes (the host's and the environment's sources together).
pub const MAX_LIGHTS: usize = 4;
/// Most shadow-map layers a frame takes: a directional or spot light that casts shadows takes one,
/// a point light six ([`crate::scene::light::POINT_SHADOW_LAYERS`]), so two point lights and two
/// other lights fit, three point lights with shadows do not. Layers are allocated as the lights
/// need them (four at first); each holds a `shadow_size`² depth (4 bytes a texel) and translucent
/// shadow map (8 bytes): 48 MiB at 2048², 768 MiB for all sixteen.
pub const MAX_SHADOW_LAYERS: usize = 16;

/// Every shader module dermis compiles, as compiled (name, WGSL), for validation on the CPU.
pub const SHADERS: [(&str, &str); 13] = [
    ("deform", deform::SHADER),
    ("atlas", atlas::SHADER),
    ("irradiance", irradiance::SHADER),
    ("gaussian_chain", gaussian_chain::SHADER),
    (
        "gaussian_chain (half-resolution words)",
        gaussian_chain::HALF_WORDS_SHADER,
    ),
    ("ceilings", crate::measure::ceilings::SHADER),
    ("composite", composite::SHADER),
    ("visibility", visibility::SHADER),
    ("shadow", shadow::SHADER),
    ("shadow_compute", shadow_compute::SHADER),
    ("visibility_raster", visibility_raster::SHADER),
    ("screen_space", screen_space::SHADER),
    ("tonemap", tonemap::SHADER),
];
/// The default output format.
pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// One instance of a model with its skin: everything built once for its mesh (atlas, stretch
/// maps, tables) and per frame (shadows, irradiance, the chain, the composite, the tone map).
/// See the crate documentation and docs/LIBRARY.md.
pub struct SkinRenderer {
    settings: RenderSettings,
    profile: Profile,
    /// Every profile of the frame (the renderer's own first, then the materials'), each on the
    /// chain's Gaussians (the own profile's variances), and the energy-weighted error per channel
    /// of putting it there.
    profiles: Vec<(Profile, [f64; 3])>,
    mesh: gpu_mesh::GpuMesh,
    /// Skinning and morphing, where the model moves.
    deform: Option<deform::DeformPass>,
    /// A new pose was uploaded: the next frame deforms the mesh and redoes the atlas, the stretch
    /// maps and the shadows before lighting it.
    mesh_moved: bool,
    atlas: atlas::GeometryAtlas,
    frame_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    /// What `frame_buffer` holds (every write of it goes through this: [`Self::write_frame`]).
    frame_written: crate::gpu::resources::LastWritten<frame::FrameUniform>,
    frame_bg: wgpu::BindGroup,
    shadow: shadow::ShadowPass,
    irradiance: irradiance::IrradiancePass,
    chain: gaussian_chain::GaussianChain,
    screen_space: screen_space::ScreenSpaceScattering,
    composite: composite::CompositePass,
    /// The composite through a visibility buffer, where the device and mesh allow it and the
    /// composite setting has asked for it on this adapter.
    visibility: Option<visibility::VisibilityPass>,
    /// What made the last frame's visibility buffer (`None`: the raster composite ran).
    visibility_rasteriser: std::cell::Cell<Option<visibility::Rasteriser>>,
    /// The adapter's kind ([`CompositeMode::Auto`] chooses by it).
    device_type: wgpu::DeviceType,
    tonemap: tonemap::TonemapPass,
    frame_resources: FrameResources,
    /// The environment lighting the model, if any (else the hemisphere ambient of the settings).
    environment: Option<environment::EnvironmentState>,
    /// The model's geometry, for its occlusion (computed when an environment first lights it).
    geometry: Model,
    /// What each shadow layer was last drawn for (`None`: to be drawn).
    shadow_layers_drawn: std::cell::Cell<[Option<shadow::ShadowView>; MAX_SHADOW_LAYERS]>,
    /// The blended draws' order, kept from frame to frame (screen.rs' blended_order).
    blended_scratch: std::cell::RefCell<(Vec<(f32, usize)>, Vec<usize>)>,
    has_occlusion: bool,
    atlas_sources: AtlasSources,
    targets: ScreenTargets,
    timer: PassTimer,
    /// The frame uniform (camera parts zeroed) and method that the atlases were last lit with.
    lighting_key: Option<(FrameUniform, ScatterMethod)>,
    /// The model's bounding sphere, model units.
    center: Vec3,
    radius: f32,
    /// The instance: model units to world ([`Self::set_transform`]), and its uniform scale.
    transform: Mat4,
    scale: f32,
    /// Mean mm per atlas texel over the charts (used when stretch correction is off).
    nominal_mm_per_texel: f32,
    _luts: (wgpu::Texture, wgpu::Texture),
}

/// Mean mm of surface per atlas texel: sqrt(surface area / atlas area covered), in mm.
pub fn mean_mm_per_texel(model: &Model, atlas_size: u32, mm_per_unit: f32) -> f32 {
    let (mut area3, mut area_uv) = (0.0f64, 0.0f64);
    for p in model.primitives.iter().filter(|p| model.scatters(p)) {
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

impl SkinRenderer {
    /// A renderer for `model` scattered with `profile`, writing [`OUTPUT_FORMAT`].
    pub fn new(
        ctx: &GpuContext,
        model: &Model,
        profile: &Profile,
        settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        Self::with_output_format(ctx, model, profile, settings, OUTPUT_FORMAT)
    }

    /// A renderer writing `output_format` (checked: sRGB, unorm or float colour formats).
    pub fn with_output_format(
        ctx: &GpuContext,
        model: &Model,
        profile: &Profile,
        settings: RenderSettings,
        output_format: wgpu::TextureFormat,
    ) -> Result<Self, RenderError> {
        let max_dim = ctx.device.limits().max_texture_dimension_2d;
        settings.check(max_dim)?;
        if profile.gaussians.len() > gaussian_chain::MAX_GAUSSIANS {
            return Err(RenderError::ProfileTooLong {
                name: profile.name.clone(),
                count: profile.gaussians.len(),
                max: gaussian_chain::MAX_GAUSSIANS,
            });
        }
        crate::gpu::limits::check_model_fits(model, &ctx.device.limits())
            .map_err(RenderError::ModelTooLarge)?;
        // The frame's profiles, the renderer's own first (a model asking for too many is refused
        // here, before anything is built).
        let distinct = crate::scene::materials::distinct_profiles(model, Some(profile))?;
        let encode_srgb =
            tonemap::output_encoding(&ctx.adapter, output_format).map_err(RenderError::Target)?;
        ctx.checked("building the skin renderer", || {
            Self::build(
                ctx,
                model,
                profile,
                &distinct,
                settings,
                output_format,
                encode_srgb,
            )
        })?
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

    /// Push what the settings hold into the passes' uniforms (stretch on/off, profile weights,
    /// the method's targets) and relight. [`Self::update_settings`] calls it.
    pub(crate) fn apply_settings(&mut self, ctx: &GpuContext) {
        self.lighting_key = None;
        let weights: Vec<[f32; 3]> = self.profiles[0]
            .0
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
        let profiles: Vec<Vec<[f32; 3]>> = self
            .profiles
            .iter()
            .map(|(p, _)| {
                p.gaussians
                    .iter()
                    .map(|g| g.weight.map(|w| w as f32))
                    .collect()
            })
            .collect();
        self.screen_space.configure(&ctx.queue, &profiles);
        let screen_space = self.settings.method == ScatterMethod::ScreenSpace;
        let build_visibility = self.visibility.is_none()
            && self.settings.composite.uses_compute(self.device_type)
            && visibility::VisibilityPass::can_draw(ctx, &self.mesh);
        if build_visibility {
            self.visibility = Some(visibility::VisibilityPass::new(
                ctx,
                &self.frame_layout,
                &self.composite.gaussians_layout,
                &self.mesh,
                visibility_raster::in_compute(
                    self.settings.visibility,
                    self.device_type,
                    ctx.device.features(),
                ),
            ));
        }
        if build_visibility || screen_space != self.targets.screen_space.is_some() {
            self.targets = self.screen_targets(ctx, self.targets.size);
        }
    }

    fn screen_targets(&self, ctx: &GpuContext, size: (u32, u32)) -> ScreenTargets {
        let screen_space =
            (self.settings.method == ScatterMethod::ScreenSpace).then_some(&self.screen_space);
        let visibility = self.visibility.as_ref().map(|v| (v, &self.mesh));
        ScreenTargets::new(ctx, &self.tonemap, size, screen_space, visibility)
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

    /// The renderer's own output image (what [`Self::render_image`] reads back).
    pub fn output_texture(&self) -> &wgpu::Texture {
        &self.targets.output
    }

    /// The model's bounding sphere (centre, radius), model units.
    pub fn bounds(&self) -> (Vec3, f32) {
        (self.center, self.radius)
    }

    /// The shadow and translucent shadow maps (their layers, as the last frame left them).
    pub fn shadow_maps(&self) -> &shadow::ShadowPass {
        &self.shadow
    }

    /// Whether the shadow maps are rasterised in compute ([`RenderSettings::shadow_maps`] asks
    /// for it on this adapter).
    pub fn shadow_maps_in_compute(&self) -> bool {
        self.shadow.in_compute()
    }

    /// Shadow maps (depth and translucent layers) and the irradiance atlas for `lights`, with the
    /// frame uniform already written.
    fn record_shadows_and_irradiance(
        &self,
        ctx: &GpuContext,
        rec: &mut recorder::Recorder<'_>,
        lights: &[Light],
    ) {
        let (views, count) = self.shadow_views(lights);
        // Layers whose light did not move since they were drawn keep their maps (an environment's
        // sources, a still key light beside a moving one).
        let mut drawn = self.shadow_layers_drawn.get();
        let mut redraw = [false; MAX_SHADOW_LAYERS];
        for i in 0..count {
            redraw[i] = views[i].sees_model && drawn[i] != Some(views[i]);
            drawn[i] = Some(views[i]);
        }
        self.shadow_layers_drawn.set(drawn);
        self.shadow.update(&ctx.queue, &views[..count]);
        self.shadow.record(rec, &self.mesh, &redraw[..count]);
        self.irradiance.record(rec, &self.frame_bg);
    }

    /// Record one frame into `encoder`, ending in `target` (a view of an `output_format` texture),
    /// seen by dermis's orbit [`Camera`]: [`Self::draw`] with the whole image.
    pub fn encode_frame(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        camera: &Camera,
        lights: &[Light],
        view: DebugView,
        target: &wgpu::TextureView,
    ) -> Result<(), RenderError> {
        let camera = self.camera_view(camera);
        self.draw(ctx, encoder, &camera, lights, view, Target::image(target))
    }

    /// dermis's [`Camera`] as matrices for this renderer's image.
    pub fn camera_view(&self, camera: &Camera) -> CameraView {
        camera.matrices(self.settings.width as f32 / self.settings.height as f32)
    }

    /// Record one frame into `encoder`: the model (at [`Self::set_transform`]) seen through
    /// `camera`, lit by `lights` (world space, at most [`MAX_LIGHTS`]) and the environment, into
    /// `target`. Shadows, irradiance and the Gaussian chain are redone only when the lights, the
    /// transform, the pose or the settings changed.
    pub fn draw(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        camera: &CameraView,
        lights: &[Light],
        view: DebugView,
        target: Target<'_>,
    ) -> Result<(), RenderError> {
        if lights.len() > MAX_LIGHTS {
            return Err(RenderError::TooManyLights {
                given: lights.len(),
                max: MAX_LIGHTS,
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
        camera.check().map_err(RenderError::Camera)?;
        target.check(self.tonemap.format, self.targets.size)?;
        self.make_shadow_layers(ctx, lights)?;
        let frame = self.frame_uniform(camera, lights, view);
        self.write_frame(ctx, frame);
        // The passes below borrow the renderer whole; the timer is set aside for the frame (no
        // step from here to the end can fail).
        let mut timer = std::mem::replace(&mut self.timer, PassTimer::disabled());
        timer.begin_frame();
        // The frame's compute work goes into as few compute passes as it allows (recorder.rs).
        let mut rec = recorder::Recorder::new(encoder, &mut timer);

        // Shadows, irradiance and the Gaussian chain depend on the lights, the instance and the
        // settings, not on the camera: a still head under unchanged lights reuses last frame's
        // atlases. (Screen-space scattering keeps the irradiance atlas for the light through thin
        // parts.)
        self.record_motion(&mut rec);
        let method = self.settings.method;
        let key = lighting_key(&frame);
        let relight = self
            .lighting_key
            .is_none_or(|(k, m)| m != method || bytemuck::bytes_of(&k) != bytemuck::bytes_of(&key));
        if relight {
            self.record_shadows_and_irradiance(ctx, &mut rec, lights);
            if self.settings.sss && method == ScatterMethod::TextureSpace {
                self.chain.record(&mut rec);
            }
            self.lighting_key = Some((key, method));
        }
        let own_background = target.background == Background::Own;
        self.screen_space.show_layers(view);
        self.record_composite(ctx, &mut rec, camera, target.depth, own_background);

        if let Some(color) = target.color {
            self.record_tone_map(ctx, &mut rec, view, color, target.background);
        }
        drop(rec);
        timer.resolve(encoder);
        self.timer = timer;
        Ok(())
    }

    /// Millimetres of skin per world unit: the model's scale over the instance's.
    fn mm_per_world_unit(&self) -> f32 {
        self.settings.mm_per_unit / self.scale
    }

    /// Place the model in the world: `transform` takes model units to world units (a rotation, a
    /// positive uniform scale and a translation; anything else is refused). Moving an instance
    /// relights it (the lights are the world's) but does not redo its atlas or stretch maps.
    pub fn set_transform(&mut self, transform: Mat4) -> Result<(), RenderError> {
        self.scale = host::uniform_scale(&transform)?;
        self.transform = transform;
        Ok(())
    }

    /// The instance's transform (model units to world).
    pub fn transform(&self) -> Mat4 {
        self.transform
    }

    /// The diffusion profile the renderer scatters with.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Every profile a frame scatters with (the renderer's own first, then its materials'), as
    /// put on the chain's Gaussians, with the energy-weighted error of that per channel.
    pub fn profiles(&self) -> &[(Profile, [f64; 3])] {
        &self.profiles
    }

    /// The per-pass GPU timer (timestamp queries; disabled where the adapter has none): what the
    /// last frames cost, read with [`PassTimer::read_frame`].
    pub fn timer(&mut self) -> &mut PassTimer {
        &mut self.timer
    }

    /// The geometry atlas (positions, normals, albedo, stretch per texel), for measurements.
    pub fn atlas(&self) -> &atlas::GeometryAtlas {
        &self.atlas
    }

    /// The irradiance pass and its atlas (the light entering the skin), for measurements.
    pub fn irradiance(&self) -> &irradiance::IrradiancePass {
        &self.irradiance
    }

    /// The Gaussian chain (its textures), for measurements.
    pub fn chain(&self) -> &gaussian_chain::GaussianChain {
        &self.chain
    }

    /// The number of Gaussians the chain blurs (the profile's).
    pub fn gaussian_count(&self) -> usize {
        self.chain.count()
    }

    /// Mean mm of surface per atlas texel over the charts (what the blurs use without the
    /// stretch correction).
    pub fn nominal_mm_per_texel(&self) -> f32 {
        self.nominal_mm_per_texel
    }

    /// The depth the last frame was drawn against when the target brought none (`Depth32Float`).
    pub fn depth_texture(&self) -> &wgpu::Texture {
        &self.targets.depth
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

    /// If a new pose came since the last frame: skin and morph the mesh, then redo what is made
    /// from it (the atlas and the stretch maps; the shadows follow, the lighting being invalid).
    fn record_motion(&mut self, rec: &mut recorder::Recorder<'_>) {
        if !self.mesh_moved {
            return;
        }
        let (encoder, timer) = rec.encoder_and_timer();
        if let Some(deform) = &self.deform {
            deform.record(encoder, timer);
        }
        self.atlas.record(encoder, &self.mesh, timer);
        self.chain.record_stretch(encoder, &self.atlas, timer);
        self.mesh_moved = false;
    }

    /// The frame bind group's layout (group 0 of every pass).
    pub fn frame_layout(&self) -> &wgpu::BindGroupLayout {
        &self.frame_layout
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

/// The axis-aligned bounds of `model`, model units (−1..1 if it has no finite vertex).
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
