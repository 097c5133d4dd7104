//! The geometry atlas, built once per mesh (a rigid head does not change): the mesh rasterised in
//! atlas-UV space into position, shading normal + specular intensity, albedo, the triangles' own
//! normals and stretch, then
//! dilated into a gutter around every chart. Every per-frame pass reads these in compute.

use super::gpu_mesh::{DepthMode, GpuMesh, color_target, mesh_pipeline};
use crate::gpu::GpuContext;
use wgpu::util::DeviceExt;

/// The WGSL of this pass.
pub const SHADER: &str = include_str!("atlas.wgsl");

/// Format of the atlas position texture: xyz model-space position, w > 0 inside a chart.
pub const POSITION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Format of the atlas normal, albedo (alpha: occlusion) and stretch textures.
pub const HALF_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The raster targets that are narrower than their dilated textures (albedo, the triangles'
/// normals, the stretch), and the dilated face normal.
pub const RASTER_ALBEDO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Format the raster pass writes the triangle normals in (unorm; the dilation turns them to snorm).
pub const RASTER_FACE_NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Format the raster pass writes the stretch (mm per texel along u and v) in.
pub const RASTER_STRETCH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg16Float;
/// Format of the atlas triangle-normal texture (model space, unit length).
pub const FACE_NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Snorm;

/// The dilated atlas textures the per-frame passes read.
pub struct GeometryAtlas {
    /// Side of the square atlas, texels.
    pub size: u32,
    /// xyz world position; w: 1 in a chart, 0.5 in the gutter, 0 outside.
    pub position: wgpu::Texture,
    /// xyz shading normal; w: relative specular intensity.
    pub normal: wgpu::Texture,
    /// rgb linear albedo; a: the texel's ambient occlusion (1 until the mesh has one).
    pub albedo: wgpu::Texture,
    /// x, y: mm of surface per texel along u and v.
    pub stretch: wgpu::Texture,
    /// xyz: the geometric normal, the plane of the triangle (rgba8snorm). A light below it is
    /// blocked by the surface itself, whatever the shading normal says.
    pub face_normal: wgpu::Texture,
    /// Gutter width in texels.
    pub gutter: u32,
    baker: Baker,
}

/// What a bake records, kept so that the atlas can be baked again into the same textures (when
/// the mesh's occlusion arrives) without touching the passes that read it.
struct Baker {
    surface_pipeline: wgpu::RenderPipeline,
    stretch_pipeline: wgpu::RenderPipeline,
    bake_bg: wgpu::BindGroup,
    dilate: wgpu::ComputePipeline,
    dilate_bg: wgpu::BindGroup,
    /// The raster targets' views, then the dilated textures' views.
    views: [wgpu::TextureView; 10],
}

fn target(
    device: &wgpu::Device,
    label: &str,
    size: u32,
    format: wgpu::TextureFormat,
    storage: bool,
) -> wgpu::Texture {
    let mut usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
    usage |= if storage {
        wgpu::TextureUsages::STORAGE_BINDING
    } else {
        wgpu::TextureUsages::RENDER_ATTACHMENT
    };
    crate::gpu::resources::texture_2d(device, label, (size, size), 1, format, usage)
}

fn view(t: &wgpu::Texture) -> wgpu::TextureView {
    t.create_view(&Default::default())
}

impl GeometryAtlas {
    /// Rasterise and dilate. `mm_per_unit` converts the stretch to mm.
    pub fn bake(ctx: &GpuContext, mesh: &GpuMesh, size: u32, mm_per_unit: f32) -> Self {
        let device = &ctx.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("atlas"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let raw_pos = target(
            device,
            "atlas raster position",
            size,
            POSITION_FORMAT,
            false,
        );
        let raw_normal = target(device, "atlas raster normal", size, HALF_FORMAT, false);
        let raw_albedo = target(
            device,
            "atlas raster albedo",
            size,
            RASTER_ALBEDO_FORMAT,
            false,
        );
        let raw_face_normal = target(
            device,
            "atlas raster face normal",
            size,
            RASTER_FACE_NORMAL_FORMAT,
            false,
        );
        let raw_stretch = target(
            device,
            "atlas raster stretch",
            size,
            RASTER_STRETCH_FORMAT,
            false,
        );

        let bake_uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("atlas bake"),
            contents: bytemuck::cast_slice(&[mm_per_unit, 0.0, 0.0, 0.0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bake_bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("atlas bake"),
            entries: &[crate::gpu::resources::uniform_entry(
                0,
                wgpu::ShaderStages::FRAGMENT,
            )],
        });
        let bake_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("atlas bake"),
            layout: &bake_bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: bake_uniform.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("atlas bake"),
            bind_group_layouts: &[Some(&bake_bgl), Some(&mesh.material_layout)],
            immediate_size: 0,
        });
        // Two raster pipelines over the same vertices: the five targets together would exceed the
        // 32 bytes per sample that every backend guarantees (the first three take exactly 32).
        let raster = |entry: &str, targets: &[Option<wgpu::ColorTargetState>]| {
            mesh_pipeline(
                device,
                "atlas bake",
                &layout,
                &shader,
                Some(entry),
                targets,
                DepthMode::None,
            )
        };
        let surface_pipeline = raster(
            "fs_main",
            &[
                color_target(POSITION_FORMAT),
                color_target(HALF_FORMAT),
                color_target(RASTER_ALBEDO_FORMAT),
            ],
        );
        let stretch_pipeline = raster(
            "fs_stretch",
            &[
                color_target(RASTER_STRETCH_FORMAT),
                color_target(RASTER_FACE_NORMAL_FORMAT),
            ],
        );

        let position = target(device, "atlas position", size, POSITION_FORMAT, true);
        let normal = target(device, "atlas normal", size, HALF_FORMAT, true);
        let albedo = target(device, "atlas albedo", size, HALF_FORMAT, true);
        let stretch = target(device, "atlas stretch", size, HALF_FORMAT, true);
        let face_normal = target(device, "atlas face normal", size, FACE_NORMAL_FORMAT, true);
        let gutter = (size / 128).clamp(4, 16);
        let constants = [("GUTTER", gutter as f64)];
        let dilate = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("atlas dilate"),
            layout: None,
            module: &shader,
            entry_point: Some("dilate"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            cache: None,
        });
        let views = [
            &raw_pos,
            &raw_normal,
            &raw_albedo,
            &raw_stretch,
            &position,
            &normal,
            &albedo,
            &stretch,
            &raw_face_normal,
            &face_normal,
        ]
        .map(view);
        let dilate_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("atlas dilate"),
            layout: &dilate.get_bind_group_layout(0),
            entries: &(1..=10u32)
                .map(|b| wgpu::BindGroupEntry {
                    binding: b,
                    resource: wgpu::BindingResource::TextureView(&views[b as usize - 1]),
                })
                .collect::<Vec<_>>(),
        });

        let atlas = Self {
            size,
            position,
            normal,
            albedo,
            stretch,
            face_normal,
            gutter,
            baker: Baker {
                surface_pipeline,
                stretch_pipeline,
                bake_bg,
                dilate,
                dilate_bg,
                views,
            },
        };
        atlas.rebake(ctx, mesh);
        atlas
    }

    /// Rasterise and dilate again into the same textures (the mesh's occlusion changed), now.
    pub fn rebake(&self, ctx: &GpuContext, mesh: &GpuMesh) {
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("atlas bake"),
            });
        self.record(
            &mut enc,
            mesh,
            &mut crate::gpu::timing::PassTimer::disabled(),
        );
        ctx.queue.submit([enc.finish()]);
    }

    /// Record the raster and the dilation into the same textures: every frame the mesh moved.
    pub fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        let b = &self.baker;
        {
            let att = |v| {
                Some(wgpu::RenderPassColorAttachment {
                    view: v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })
            };
            for (pipeline, views, name) in [
                (
                    &b.surface_pipeline,
                    &[&b.views[0], &b.views[1], &b.views[2]][..],
                    "atlas raster",
                ),
                (
                    &b.stretch_pipeline,
                    &[&b.views[3], &b.views[8]][..],
                    "atlas stretch",
                ),
            ] {
                let attachments: Vec<_> = views.iter().map(|v| att(v)).collect();
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(name),
                    color_attachments: &attachments,
                    depth_stencil_attachment: None,
                    timestamp_writes: timer.render_writes(name),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &b.bake_bg, &[]);
                mesh.draw(&mut pass, 1, true);
            }
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("atlas dilate"),
                timestamp_writes: timer.compute_writes("atlas dilate"),
            });
            pass.set_pipeline(&b.dilate);
            pass.set_bind_group(0, &b.dilate_bg, &[]);
            pass.dispatch_workgroups(self.size.div_ceil(8), self.size.div_ceil(8), 1);
        }
    }
}
