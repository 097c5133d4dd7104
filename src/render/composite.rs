//! Final pass in screen space (composite.wgsl): scattered diffuse, post-scatter albedo, ρdt on the
//! way out, KSK specular; into a linear HDR target.

use super::gpu_mesh::{DepthMode, GpuMesh, color_target, mesh_pipeline};
use crate::gpu::GpuContext;

/// The WGSL of this pass: the shared declarations of common.wgsl, then composite.wgsl.
pub const SHADER: &str = concat!(
    include_str!("common.wgsl"),
    "\n",
    include_str!("composite.wgsl")
);

pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct CompositePass {
    depth_pipeline: wgpu::RenderPipeline,
    pipeline: wgpu::RenderPipeline,
    gaussians_bg: wgpu::BindGroup,
}

impl CompositePass {
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        mesh: &GpuMesh,
        gaussians: &wgpu::TextureView,
    ) -> Self {
        let device = &ctx.device;
        let source = SHADER;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("composite"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let gbgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gaussians"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let gaussians_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gaussians"),
            layout: &gbgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(gaussians),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("composite"),
            bind_group_layouts: &[Some(frame_layout), Some(&mesh.material_layout), Some(&gbgl)],
            immediate_size: 0,
        });
        // A depth pre-pass (cheap raster), then the shading once per pixel where the depth is equal:
        // the fragment shader is the expensive part, so no overdraw reaches it.
        let depth_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("depth prepass"),
            bind_group_layouts: &[Some(frame_layout)],
            immediate_size: 0,
        });
        let bias = wgpu::DepthBiasState::default();
        let depth_pipeline = mesh_pipeline(
            device,
            "depth prepass",
            &depth_layout,
            &shader,
            None,
            &[],
            DepthMode::Write {
                format: DEPTH_FORMAT,
                bias,
            },
        );
        let pipeline = mesh_pipeline(
            device,
            "composite",
            &layout,
            &shader,
            Some("fs_main"),
            &[color_target(HDR_FORMAT)],
            DepthMode::Equal {
                format: DEPTH_FORMAT,
                bias,
            },
        );
        Self {
            depth_pipeline,
            pipeline,
            gaussians_bg,
        }
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame_bg: &wgpu::BindGroup,
        mesh: &GpuMesh,
        hdr: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        background: [f32; 3],
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("depth prepass"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.render_writes("depth prepass"),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.depth_pipeline);
            pass.set_bind_group(0, frame_bg, &[]);
            mesh.draw_geometry(&mut pass);
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("composite"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: hdr,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: background[0] as f64,
                        g: background[1] as f64,
                        b: background[2] as f64,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timer.render_writes("composite"),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame_bg, &[]);
        pass.set_bind_group(2, &self.gaussians_bg, &[]);
        mesh.draw(&mut pass, 1, false);
    }
}
