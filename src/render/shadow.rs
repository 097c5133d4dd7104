//! Shadow maps: one depth layer per shadow-casting light, rendered from the light.

use super::gpu_mesh::{
    DepthMode, GpuMesh, begin_mesh_pass, cleared_color, color_target, depth_attachment,
    mesh_pipeline,
};
use crate::gpu::{GpuContext, resources};
use glam::{Mat4, Vec3};

/// The WGSL of this pass.
pub const SHADER: &str = include_str!("shadow.wgsl");

/// Format of the shadow maps' depth.
pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Translucent shadow map layer, 8 bytes a texel: the atlas UV where the light enters the surface
/// (pack2x16unorm; 0xffffffff where there is none) and the f32 bits of the entry's distance from
/// the light along the ray (model units). Integer, so that the bits pass through untouched.
pub const TSM_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;

/// What the shadow pass needs of one light: its view-projection, and where it is for distances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowView {
    /// World to the light's clip space.
    pub view_proj: Mat4,
    /// The model's transform (model units to world), applied before `view_proj`.
    pub model: Mat4,
    /// xyz: unit direction toward a directional light, or a spot light's position; w: 0 or 1.
    pub light: [f32; 4],
}

/// Shadow maps and translucent shadow maps, one layer per shadow-casting light.
pub struct ShadowPass {
    depth_pipeline: wgpu::RenderPipeline,
    pipeline: wgpu::RenderPipeline,
    /// The depth layers.
    pub texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    /// All depth layers as one array view.
    pub array_view: wgpu::TextureView,
    /// Translucent shadow maps, one layer per shadow-casting light.
    pub tsm: wgpu::Texture,
    tsm_layer_views: Vec<wgpu::TextureView>,
    /// All translucent layers as one array view.
    pub tsm_array_view: wgpu::TextureView,
    uniforms: Vec<wgpu::Buffer>,
    bind_groups: Vec<wgpu::BindGroup>,
    /// Side of each layer, texels.
    pub size: u32,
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
        LightKind::Spot { position, .. } => {
            let dist = (center - *position).length();
            (
                (dist - radius * 1.5).max(dist * 0.01).max(1e-4),
                dist + radius * 1.5,
            )
        }
    }
}

/// The light's view-projection that covers a bounding sphere (centre, radius) of the model.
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
    }
}

impl ShadowPass {
    /// `layers` layers of `size`² texels.
    pub fn new(ctx: &GpuContext, size: u32, layers: u32) -> Self {
        let device = &ctx.device;
        let layers = layers.max(1);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let texture = resources::texture_2d(
            device,
            "shadow maps",
            (size, size),
            layers,
            SHADOW_FORMAT,
            usage,
        );
        let tsm = resources::texture_2d(
            device,
            "translucent shadow maps",
            (size, size),
            layers,
            TSM_FORMAT,
            usage,
        );
        let (layer_views, array_view) = (
            resources::layer_views(&texture, "shadow layer"),
            resources::array_view(&texture),
        );
        let (tsm_layer_views, tsm_array_view) = (
            resources::layer_views(&tsm, "translucent shadow layer"),
            resources::array_view(&tsm),
        );
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        // Depth first (both faces, no colour: the fastest raster there is), then the translucent
        // shadow layer shaded once per texel, where the depth is equal.
        let bias = wgpu::DepthBiasState {
            constant: 2,
            slope_scale: 2.0,
            clamp: 0.0,
        };
        let depth_pipeline = mesh_pipeline(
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
        let pipeline = mesh_pipeline(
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
                    layout: &bgl,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: b.as_entire_binding(),
                    }],
                })
            })
            .collect();
        Self {
            depth_pipeline,
            pipeline,
            texture,
            layer_views,
            array_view,
            tsm,
            tsm_layer_views,
            tsm_array_view,
            uniforms,
            bind_groups,
            size,
        }
    }

    /// How many layers there are.
    pub fn layers(&self) -> usize {
        self.layer_views.len()
    }

    /// Upload the view of each shadow layer.
    pub fn update(&self, queue: &wgpu::Queue, views: &[ShadowView]) {
        for (buf, v) in self.uniforms.iter().zip(views) {
            let mut data = [0.0f32; 36];
            data[..16].copy_from_slice(&v.view_proj.to_cols_array());
            data[16..32].copy_from_slice(&v.model.to_cols_array());
            data[32..].copy_from_slice(&v.light);
            queue.write_buffer(buf, 0, bytemuck::cast_slice(&data));
        }
    }

    /// Draws the layers that `redraw` marks (a layer whose light and mesh did not move keeps
    /// what it holds).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        redraw: &[bool],
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        for (i, _) in redraw
            .iter()
            .enumerate()
            .take(self.layer_views.len())
            .filter(|(_, r)| **r)
        {
            // Every layer drawn is timed; the bench sums a frame's passes of one name.
            {
                let mut pass = begin_mesh_pass(
                    encoder,
                    "shadow depth",
                    &[],
                    depth_attachment(&self.layer_views[i], true, true),
                    timer.render_writes("shadow depth"),
                );
                pass.set_pipeline(&self.depth_pipeline);
                pass.set_bind_group(0, &self.bind_groups[i], &[]);
                mesh.draw_geometry(&mut pass);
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
                &[cleared_color(&self.tsm_layer_views[i], no_entry)],
                depth_attachment(&self.layer_views[i], false, true),
                timer.render_writes("shadow tsm"),
            );
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_groups[i], &[]);
            mesh.draw_geometry(&mut pass);
        }
    }
}
