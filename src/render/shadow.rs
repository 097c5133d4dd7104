//! Shadow maps: one depth layer per shadow-casting light, rendered from the light.

use super::gpu_mesh::{GpuMesh, vertex_layout};
use crate::gpu::GpuContext;
use glam::{Mat4, Vec3};

/// The WGSL of this pass.
pub const SHADER: &str = include_str!("shadow.wgsl");

pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    pub texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    pub array_view: wgpu::TextureView,
    uniforms: Vec<wgpu::Buffer>,
    bind_groups: Vec<wgpu::BindGroup>,
    pub size: u32,
}

/// The light's view-projection that covers a bounding sphere (centre, radius) of the model.
pub fn light_view_proj(light: &crate::scene::light::Light, center: Vec3, radius: f32) -> Mat4 {
    use crate::scene::light::LightKind;
    match &light.kind {
        LightKind::Directional { from } => {
            let from = from.normalize_or(Vec3::Z);
            let eye = center + from * (2.0 * radius);
            let up = if from.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
            let view = glam::camera::rh::view::look_at_mat4(eye, center, up);
            let r = radius * 1.02;
            glam::camera::rh::proj::directx::orthographic(-r, r, -r, r, 0.5 * radius, 3.5 * radius) * view
        }
        LightKind::Spot { position, target, cone_deg } => {
            let axis = (*target - *position).normalize_or(-Vec3::Z);
            let up = if axis.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
            let view = glam::camera::rh::view::look_at_mat4(*position, *position + axis, up);
            let dist = (center - *position).length();
            let near = (dist - radius * 1.5).max(dist * 0.01).max(1e-4);
            let far = dist + radius * 1.5;
            let fov = (cone_deg.to_radians() * 1.1).clamp(0.05, 3.0);
            glam::camera::rh::proj::directx::perspective(fov, 1.0, near, far) * view
        }
    }
}

impl ShadowPass {
    pub fn new(ctx: &GpuContext, size: u32, layers: u32) -> Self {
        let device = &ctx.device;
        let layers = layers.max(1);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: layers },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHADOW_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let layer_views = (0..layers)
            .map(|i| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("shadow layer"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: i,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("shadow"), source: wgpu::ShaderSource::Wgsl(SHADER.into()) });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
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
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(vertex_layout())],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: SHADOW_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState { constant: 2, slope_scale: 2.0, clamp: 0.0 },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        let uniforms: Vec<wgpu::Buffer> = (0..layers)
            .map(|_| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("shadow view-proj"),
                    size: 64,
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
                    entries: &[wgpu::BindGroupEntry { binding: 0, resource: b.as_entire_binding() }],
                })
            })
            .collect();
        Self { pipeline, texture, layer_views, array_view, uniforms, bind_groups, size }
    }

    pub fn layers(&self) -> usize {
        self.layer_views.len()
    }

    /// Upload the view-projection of each shadow layer.
    pub fn update(&self, queue: &wgpu::Queue, matrices: &[Mat4]) {
        for (buf, m) in self.uniforms.iter().zip(matrices) {
            queue.write_buffer(buf, 0, bytemuck::bytes_of(&m.to_cols_array()));
        }
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        layers: usize,
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        for i in 0..layers.min(self.layer_views.len()) {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.layer_views[i],
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: if i == 0 { timer.render_writes("shadow") } else { None },
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_groups[i], &[]);
            mesh.draw_geometry(&mut pass);
        }
    }
}
