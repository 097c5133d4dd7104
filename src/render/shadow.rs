//! Shadow maps: one depth layer per shadow-casting directional or spot light, six per point
//! light, rendered from the light.
//!
//! A point light's shadow is six layers of the same array, one per face of a cube around the
//! light ([`CUBE_FACES`](crate::render::shadow::CUBE_FACES)), each a perspective frustum of a
//! little over 90° (three texels of margin on each side,
//! [`cube_face_scale`](crate::render::shadow::cube_face_scale)) so that the 4×4 filter near a
//! face's edge stays inside that
//! face. Six layers rather than a cube map: the depth comparison, the filter, the translucent
//! shadow map (entry UV and distance) and the bindings stay exactly those of the spot lights, the
//! layers are allocated by what the lights need ([`crate::render::MAX_SHADOW_LAYERS`] at most),
//! and faces that do not see the model are not drawn. common.wgsl picks the face by the largest
//! component of the direction from the light and projects with the same frame.

use super::gpu_mesh::{
    DepthMode, GpuMesh, begin_mesh_pass, cleared_color, color_target, depth_attachment,
    mesh_pipeline,
};
use super::shadow_compute::{self, LayerViews, ShadowCompute};
use crate::gpu::{GpuContext, resources};
use glam::{Mat4, Vec3};

/// The WGSL of this pass.
pub const SHADER: &str = include_str!("shadow.wgsl");

/// Whether [`super::ShadowMapMode::Auto`] rasterises the shadow maps in compute on GPUs (on CPU
/// adapters it never does: compute is lavapipe's slow path). Chosen by measurement: on the H200
/// the compute rasteriser (sixteen invocations a triangle) made the scan's 2048² layer in 0.40
/// ms (depth 0.195, entries 0.200) against the raster pipeline's 1.24 (0.483, 0.756), and a
/// point light's six in 2.43 against 7.32 ms (docs/PERFORMANCE.md, issue 17's fourth round; the
/// first version, one invocation a triangle, was the slower on the H100); since the sixth round
/// it keeps the entries in the depths' pass (0.22 ms the layer).
pub const COMPUTE_ON_GPUS: bool = true;

/// Whether `mode` rasterises the shadow maps in compute on an adapter of `device_type` whose
/// device has `features` (the compute rasteriser needs [`super::shadow_compute::FEATURES`];
/// without them the raster passes draw, whatever the mode).
pub fn in_compute(
    mode: super::ShadowMapMode,
    device_type: wgpu::DeviceType,
    features: wgpu::Features,
) -> bool {
    mode.chooses_compute(device_type, COMPUTE_ON_GPUS)
        && features.contains(super::shadow_compute::FEATURES)
}

/// The shadow maps' depth bias: constant (units of the depth format's resolution at the
/// triangle's largest depth) and slope scale. The raster pipelines take it as it is; the compute
/// rasteriser (shadow_compute.wgsl's BIAS_CONSTANT and BIAS_SLOPE) as pipeline constants.
pub const DEPTH_BIAS: wgpu::DepthBiasState = wgpu::DepthBiasState {
    constant: 2,
    slope_scale: 2.0,
    clamp: 0.0,
};

/// Format of the shadow maps' depth.
pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Translucent shadow map layer, 8 bytes a texel: the atlas UV where the light enters the surface
/// (pack2x16unorm; 0xffffffff where there is none) and the f32 bits of the entry's distance from
/// the light along the ray (model units). Integer, so that the bits pass through untouched.
pub const TSM_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;

/// shadow.wgsl's ShadowUniform: what a rasteriser of its module sees through (a light's view, or
/// the camera's for the visibility buffer rasterised in compute).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ViewUniform {
    view_proj: [f32; 16],
    model: [f32; 16],
    light: [f32; 4],
}

impl ViewUniform {
    /// World to clip `view_proj`, model to world `model`, and the light (shadow.wgsl's `light`).
    pub fn new(view_proj: Mat4, model: Mat4, light: [f32; 4]) -> Self {
        Self {
            view_proj: view_proj.to_cols_array(),
            model: model.to_cols_array(),
            light,
        }
    }
}

/// What the shadow pass needs of one light: its view-projection, and where it is for distances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowView {
    /// World to the light's clip space.
    pub view_proj: Mat4,
    /// The model's transform (model units to world), applied before `view_proj`.
    pub model: Mat4,
    /// xyz: unit direction toward a directional light, or a spot or point light's position; w: 0
    /// or 1.
    pub light: [f32; 4],
    /// Whether any of the model can be in this view (a point light's faces that miss the model's
    /// bounding sphere are not drawn: no point of the model ever looks them up).
    pub sees_model: bool,
}

/// The faces of a point light's cube, as (forward, right, up) of each face's view: +X, −X, +Y,
/// −Y, +Z, −Z. right = forward × up', up = right × forward, as a right-handed look-at makes them;
/// common.wgsl's `cube_face` holds the same table.
pub const CUBE_FACES: [[Vec3; 3]; 6] = [
    [Vec3::X, Vec3::Z, Vec3::Y],
    [Vec3::NEG_X, Vec3::NEG_Z, Vec3::Y],
    [Vec3::Y, Vec3::NEG_X, Vec3::NEG_Z],
    [Vec3::NEG_Y, Vec3::NEG_X, Vec3::Z],
    [Vec3::Z, Vec3::NEG_X, Vec3::Y],
    [Vec3::NEG_Z, Vec3::X, Vec3::Y],
];

/// tan of half a cube face's field of view for `size`² layers: a 90° face widened by three texels
/// on each side, so that every point lies at least three texels inside the face it is looked up
/// in (the filter reaches two).
pub fn cube_face_scale(size: u32) -> f32 {
    let size = size.max(8) as f32;
    size / (size - 6.0)
}

/// The face of a point light's cube that a direction from the light falls in (the index into
/// [`CUBE_FACES`]): the axis of its largest component, ties to the first.
pub fn cube_face_of(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 { 0 } else { 1 }
    } else if a.y >= a.z {
        if d.y >= 0.0 { 2 } else { 3 }
    } else if d.z >= 0.0 {
        4
    } else {
        5
    }
}

/// The view-projection of face `face` of a point light at `position`, depth from `near` to `far`.
pub fn cube_face_view_proj(position: Vec3, face: usize, near: f32, far: f32, size: u32) -> Mat4 {
    let [forward, _, up] = CUBE_FACES[face];
    let view = glam::camera::rh::view::look_at_mat4(position, position + forward, up);
    let fov = 2.0 * cube_face_scale(size).atan();
    glam::camera::rh::proj::directx::perspective(fov, 1.0, near, far) * view
}

/// Whether face `face` of a point light at `position` can see any of a sphere (centre, radius):
/// the sphere against the cone around the face's frustum (conservative: may say yes for a
/// sphere just outside a corner).
pub fn cube_face_sees(position: Vec3, face: usize, center: Vec3, radius: f32, size: u32) -> bool {
    let v = center - position;
    let dist = v.length();
    if dist <= radius {
        return true;
    }
    let forward = CUBE_FACES[face][0];
    let half_angle = (cube_face_scale(size) * std::f32::consts::SQRT_2).atan();
    let angle = (v.dot(forward) / dist).clamp(-1.0, 1.0).acos();
    angle <= half_angle + (radius / dist).asin()
}

/// Shadow maps and translucent shadow maps, one layer per shadow-casting light: drawn by the
/// raster pipeline, or rasterised in compute ([`super::shadow_compute`]), when it was built so.
pub struct ShadowPass {
    /// What draws the layers (only its pipelines are built).
    rasteriser: Rasteriser,
    /// The layers.
    layers: Layers,
    layout: wgpu::BindGroupLayout,
    /// A one-texel layer of the raster passes' kind, bound in its place when the layers are
    /// rasterised in compute, and a one-word buffer in place of the compute rasteriser's depth
    /// words when they are not (the passes that read shadows bind both kinds; common.wgsl reads
    /// the one the frame says).
    placeholder: wgpu::TextureView,
    placeholder_words: wgpu::Buffer,
    /// Side of each layer, texels.
    pub size: u32,
}

/// The raster pipeline's passes, or the compute rasteriser.
enum Rasteriser {
    Raster(RasterPipelines),
    Compute(ShadowCompute),
}

/// The raster passes: depth (both faces, no colour), then the translucent layer where the depth
/// is equal; the same two for alpha-masked materials (their holes let the light through).
struct RasterPipelines {
    depth: wgpu::RenderPipeline,
    entries: wgpu::RenderPipeline,
    masked_depth: wgpu::RenderPipeline,
    masked_entries: wgpu::RenderPipeline,
}

impl RasterPipelines {
    fn new(
        device: &wgpu::Device,
        layer_layout: &wgpu::BindGroupLayout,
        material_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(layer_layout)],
            immediate_size: 0,
        });
        // Depth first (both faces, no colour: the fastest raster there is), then the translucent
        // shadow layer shaded once per texel, where the depth is equal.
        let bias = DEPTH_BIAS;
        let depth = mesh_pipeline(
            device,
            "shadow depth",
            &layout,
            &shader,
            None,
            &[],
            DepthMode::Write {
                format: SHADOW_FORMAT,
                bias,
            },
        );
        let entries = mesh_pipeline(
            device,
            "translucent shadow",
            &layout,
            &shader,
            Some("fs_main"),
            &[color_target(TSM_FORMAT)],
            DepthMode::Equal {
                format: SHADOW_FORMAT,
                bias,
            },
        );
        let masked_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow (masked)"),
            bind_group_layouts: &[Some(layer_layout), Some(material_layout)],
            immediate_size: 0,
        });
        let masked_depth = mesh_pipeline(
            device,
            "shadow depth (masked)",
            &masked_layout,
            &shader,
            Some("fs_depth_mask"),
            &[],
            DepthMode::Write {
                format: SHADOW_FORMAT,
                bias,
            },
        );
        let masked_entries = mesh_pipeline(
            device,
            "translucent shadow (masked)",
            &masked_layout,
            &shader,
            Some("fs_main_masked"),
            &[color_target(TSM_FORMAT)],
            DepthMode::Equal {
                format: SHADOW_FORMAT,
                bias,
            },
        );
        Self {
            depth,
            entries,
            masked_depth,
            masked_entries,
        }
    }

    /// Every draw with `pipeline`, the alpha-masked ones with `masked` and their materials.
    fn draw(
        pass: &mut wgpu::RenderPass<'_>,
        mesh: &GpuMesh,
        pipeline: &wgpu::RenderPipeline,
        masked: &wgpu::RenderPipeline,
    ) {
        use super::gpu_mesh::DrawPass;
        pass.set_pipeline(pipeline);
        mesh.draw_where(pass, None, |d| d.pass != DrawPass::Masked);
        if mesh.has(DrawPass::Masked) {
            pass.set_pipeline(masked);
            mesh.draw_where(pass, Some(1), |d| d.pass == DrawPass::Masked);
        }
    }
}

/// The textures, views and uniforms of a number of layers.
struct Layers {
    /// The depth layers: [`SHADOW_FORMAT`] from the raster passes, [`shadow_compute::DEPTH_FORMAT`]
    /// from compute.
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    /// All depth layers as one array view.
    array_view: wgpu::TextureView,
    /// Translucent shadow maps, one layer per shadow-casting light.
    tsm: wgpu::Texture,
    tsm_layer_views: Vec<wgpu::TextureView>,
    /// All translucent layers as one array view.
    tsm_array_view: wgpu::TextureView,
    uniforms: Vec<wgpu::Buffer>,
    bind_groups: Vec<wgpu::BindGroup>,
}

impl Layers {
    fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        size: u32,
        layers: u32,
        compute: bool,
    ) -> Self {
        // COPY_SRC: tests read the layers back (tests/shadow_compute.rs).
        let usage = wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | if compute {
                wgpu::TextureUsages::STORAGE_BINDING
            } else {
                wgpu::TextureUsages::RENDER_ATTACHMENT
            };
        let format = if compute {
            shadow_compute::DEPTH_FORMAT
        } else {
            SHADOW_FORMAT
        };
        let texture =
            resources::texture_2d(device, "shadow maps", (size, size), layers, format, usage);
        let tsm = resources::texture_2d(
            device,
            "translucent shadow maps",
            (size, size),
            layers,
            TSM_FORMAT,
            usage,
        );
        let uniforms: Vec<wgpu::Buffer> = (0..layers)
            .map(|_| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("shadow view-proj"),
                    size: 144,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })
            .collect();
        let bind_groups = uniforms
            .iter()
            .map(|b| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow"),
                    layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: b.as_entire_binding(),
                    }],
                })
            })
            .collect();
        Layers {
            layer_views: resources::layer_views(&texture, "shadow layer"),
            array_view: resources::array_view(&texture),
            tsm_layer_views: resources::layer_views(&tsm, "translucent shadow layer"),
            tsm_array_view: resources::array_view(&tsm),
            texture,
            tsm,
            uniforms,
            bind_groups,
        }
    }

    /// Each layer's views and uniform, for the compute rasteriser's bind groups.
    fn compute_views(&self) -> Vec<LayerViews<'_>> {
        (0..self.layer_views.len())
            .map(|i| LayerViews {
                uniform: &self.uniforms[i],
                depth: &self.layer_views[i],
                tsm: &self.tsm_layer_views[i],
            })
            .collect()
    }
}

/// The near and far planes of a light's shadow projection around a bounding sphere (centre,
/// radius), in model units along the light's axis.
pub fn light_depth_range(
    light: &crate::scene::light::Light,
    center: Vec3,
    radius: f32,
) -> (f32, f32) {
    use crate::scene::light::LightKind;
    match &light.kind {
        LightKind::Directional { .. } => (0.5 * radius, 3.5 * radius),
        LightKind::Spot { position, .. } | LightKind::Point { position, .. } => {
            let dist = (center - *position).length();
            (
                (dist - radius * 1.5).max(dist * 0.01).max(1e-4),
                dist + radius * 1.5,
            )
        }
    }
}

/// The light's view-projection that covers a bounding sphere (centre, radius) of the model (for a
/// point light, its first cube face: [`cube_face_view_proj`] gives each).
pub fn light_view_proj(light: &crate::scene::light::Light, center: Vec3, radius: f32) -> Mat4 {
    use crate::scene::light::LightKind;
    let (near, far) = light_depth_range(light, center, radius);
    match &light.kind {
        LightKind::Directional { from } => {
            let from = from.normalize_or(Vec3::Z);
            let eye = center + from * (2.0 * radius);
            let up = if from.y.abs() > 0.99 {
                Vec3::Z
            } else {
                Vec3::Y
            };
            let view = glam::camera::rh::view::look_at_mat4(eye, center, up);
            let r = radius * 1.02;
            glam::camera::rh::proj::directx::orthographic(-r, r, -r, r, near, far) * view
        }
        LightKind::Spot {
            position,
            target,
            cone_deg,
        } => {
            let axis = (*target - *position).normalize_or(-Vec3::Z);
            let up = if axis.y.abs() > 0.99 {
                Vec3::Z
            } else {
                Vec3::Y
            };
            let view = glam::camera::rh::view::look_at_mat4(*position, *position + axis, up);
            let fov = (cone_deg.to_radians() * 1.1).clamp(0.05, 3.0);
            glam::camera::rh::proj::directx::perspective(fov, 1.0, near, far) * view
        }
        LightKind::Point { position, .. } => cube_face_view_proj(*position, 0, near, far, 2048),
    }
}

impl ShadowPass {
    /// `layers` layers of `size`² texels, for meshes whose materials are laid out as
    /// `material_layout` (alpha masks read them); rasterised in compute for `compute` (the mesh
    /// the layers will be drawn of).
    pub fn new(
        ctx: &GpuContext,
        material_layout: &wgpu::BindGroupLayout,
        size: u32,
        layers: u32,
        compute: Option<&GpuMesh>,
    ) -> Self {
        let device = &ctx.device;
        let layers = layers.max(1);
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[resources::uniform_entry(
                0,
                wgpu::ShaderStages::VERTEX_FRAGMENT,
            )],
        });
        let mut compute = compute.map(|m| (ShadowCompute::new(ctx, m, size, layers), m));
        let layers = Layers::new(device, &bgl, size, layers, compute.is_some());
        if let Some((c, mesh)) = &mut compute {
            c.bind_layers(device, mesh, &layers.compute_views());
        }
        // The raster kind of layer as a one-texel array, the compute kind as one word.
        let placeholder = resources::array_view(&resources::texture_2d(
            device,
            "shadow placeholder",
            (1, 1),
            1,
            SHADOW_FORMAT,
            wgpu::TextureUsages::TEXTURE_BINDING,
        ));
        let placeholder_words = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow words placeholder"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let rasteriser = match compute {
            Some((c, _)) => Rasteriser::Compute(c),
            None => Rasteriser::Raster(RasterPipelines::new(device, &bgl, material_layout)),
        };
        Self {
            rasteriser,
            layers,
            layout: bgl,
            placeholder,
            placeholder_words,
            size,
        }
    }

    /// Whether the layers are rasterised in compute.
    pub fn in_compute(&self) -> bool {
        matches!(self.rasteriser, Rasteriser::Compute(_))
    }

    /// The depths as the frame binds them: (the raster passes' depth array, the compute
    /// rasteriser's depth words, layer after layer); the one this pass does not make is a
    /// placeholder.
    pub fn depth_bindings(&self) -> (&wgpu::TextureView, &wgpu::Buffer) {
        match &self.rasteriser {
            Rasteriser::Compute(c) => (&self.placeholder, c.depth_words()),
            Rasteriser::Raster(_) => (&self.layers.array_view, &self.placeholder_words),
        }
    }

    /// The translucent entries as the frame binds them where the layers are rasterised in
    /// compute (the rasteriser's entry words, layer after layer); a placeholder for the raster
    /// passes, whose entries are in [`Self::tsm_array_view`].
    pub fn tsm_words(&self) -> &wgpu::Buffer {
        match &self.rasteriser {
            Rasteriser::Compute(c) => c.tsm_words(),
            Rasteriser::Raster(_) => &self.placeholder_words,
        }
    }

    /// Makes [`Self::texture`] and [`Self::tsm`] hold the depths and entries where the layers
    /// are rasterised in compute (the
    /// frame reads the depth words, and no pass writes the layers each frame); nothing for the
    /// raster passes, which draw into the layers.
    pub fn resolve_depths(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Rasteriser::Compute(c) = &self.rasteriser {
            c.resolve_depths(encoder);
        }
    }

    /// All translucent layers as one array view.
    pub fn tsm_array_view(&self) -> &wgpu::TextureView {
        &self.layers.tsm_array_view
    }

    /// The depth layers' texture (rasterised in compute: as [`Self::resolve_depths`] last left
    /// it).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.layers.texture
    }

    /// The translucent layers' texture.
    pub fn tsm(&self) -> &wgpu::Texture {
        &self.layers.tsm
    }

    /// Makes room for at least `layers` layers of `mesh` (the pipelines stay; the textures are
    /// made anew, empty, when they grow). Returns whether they did: then every bind group holding
    /// [`Self::depth_bindings`] or [`Self::tsm_array_view`] must be made again, and every layer
    /// drawn.
    pub fn ensure_layers(&mut self, device: &wgpu::Device, mesh: &GpuMesh, layers: u32) -> bool {
        if layers as usize <= self.layers() {
            return false;
        }
        self.layers = Layers::new(device, &self.layout, self.size, layers, self.in_compute());
        if let Rasteriser::Compute(c) = &mut self.rasteriser {
            c.bind_layers(device, mesh, &self.layers.compute_views());
        }
        true
    }

    /// How many layers there are.
    pub fn layers(&self) -> usize {
        self.layers.layer_views.len()
    }

    /// Upload the view of each shadow layer.
    pub fn update(&self, queue: &wgpu::Queue, views: &[ShadowView]) {
        for (buf, v) in self.layers.uniforms.iter().zip(views) {
            let uniform = ViewUniform::new(v.view_proj, v.model, v.light);
            queue.write_buffer(buf, 0, bytemuck::bytes_of(&uniform));
        }
    }

    /// Draws the layers that `redraw` marks (a layer whose light and mesh did not move keeps
    /// what it holds).
    pub fn record(&self, rec: &mut super::recorder::Recorder<'_>, mesh: &GpuMesh, redraw: &[bool]) {
        let l = &self.layers;
        let layers = || {
            redraw
                .iter()
                .enumerate()
                .take(l.layer_views.len())
                .filter(|(_, r)| **r)
                .map(|(i, _)| i)
        };
        let p = match &self.rasteriser {
            // The clears first: the layers then rasterise in the frame's open compute pass.
            Rasteriser::Compute(c) => {
                let encoder = rec.encoder();
                for i in layers() {
                    c.clear(encoder, i);
                }
                for i in layers() {
                    c.record(rec, mesh, i);
                }
                return;
            }
            Rasteriser::Raster(p) => p,
        };
        let (encoder, timer) = rec.encoder_and_timer();
        for i in layers() {
            // Every layer drawn is timed; the bench sums a frame's passes of one name.
            {
                let mut pass = begin_mesh_pass(
                    encoder,
                    "shadow depth",
                    &[],
                    depth_attachment(&l.layer_views[i], true, true),
                    timer.render_writes("shadow depth"),
                );
                pass.set_bind_group(0, &l.bind_groups[i], &[]);
                RasterPipelines::draw(&mut pass, mesh, &p.depth, &p.masked_depth);
            }
            // No entry: the UV word all ones.
            let no_entry = wgpu::Color {
                r: u32::MAX as f64,
                g: 0.0,
                b: 0.0,
                a: 0.0,
            };
            let mut pass = begin_mesh_pass(
                encoder,
                "translucent shadow",
                &[cleared_color(&l.tsm_layer_views[i], no_entry)],
                depth_attachment(&l.layer_views[i], false, true),
                timer.render_writes("shadow tsm"),
            );
            pass.set_bind_group(0, &l.bind_groups[i], &[]);
            RasterPipelines::draw(&mut pass, mesh, &p.entries, &p.masked_entries);
        }
    }
}
