//! The composite through a visibility buffer (visibility.wgsl): a thin raster pass writes the
//! depth and, per pixel, which triangle of which draw is seen (one u32); compute then shades each
//! pixel with the composite's own shading, rebuilding what the rasteriser interpolated from the
//! triangle's vertices and the pixel's ray. On cards whose fragment stage is the slow path (the
//! lent H100s fill about 7 Gpix/s through fragment shaders against 2.9 TB/s for compute), the
//! shading moves to where the card is fast; [`super::CompositeMode`] chooses, by measurement
//! (docs/PERFORMANCE.md).
//!
//! Needs [`wgpu::Features::PRIMITIVE_INDEX`] (Vulkan: `geometryShader`); without it, or for a
//! draw of more than 2²⁴ triangles, the raster composite runs.

use super::composite::{DEPTH_FORMAT, Depth, HDR_FORMAT, Outputs, composite_wgsl};
use super::gpu_mesh::{
    DepthMode, DrawPass, GpuMesh, begin_mesh_pass, cleared_color, culled_mesh_pipeline,
    depth_attachment,
};
use super::recorder::Recorder;
use super::screen_space;
use super::visibility_raster::{RasterTargets, VisibilityRaster};
use crate::gpu::GpuContext;

/// The WGSL: the composite's module (`composite_wgsl!` of composite.rs) and visibility.wgsl, which reads the
/// material maps itself; `primitive_index` enabled.
pub const SHADER: &str =
    composite_wgsl!("enable primitive_index;\n"; include_str!("visibility.wgsl"));

/// Format of the visibility buffer: (draw + 1) << 24 | triangle, 0 where nothing is drawn.
pub const VISIBILITY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

/// Triangles a draw may have for its index to fit the visibility value.
pub const MAX_TRIANGLES_PER_DRAW: u32 = 1 << 24;
/// Draws a mesh may have (the value's top byte, 0 kept for "nothing").
pub const MAX_DRAWS: usize = 255;

/// visibility.wgsl's DrawInfo.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawInfo {
    first_index: u32,
    base_vertex: i32,
    id: u32,
    background: u32,
    background_color: [f32; 4],
}

/// The visibility raster and the compute shading, built once for a mesh's draws.
pub struct VisibilityPass {
    /// Both faces, front faces only, alpha-masked (as the depth pre-pass).
    raster: [wgpu::RenderPipeline; 3],
    texture_space: wgpu::ComputePipeline,
    screen_space: wgpu::ComputePipeline,
    texture_space_layout: wgpu::BindGroupLayout,
    screen_space_layout: wgpu::BindGroupLayout,
    /// The draws' DrawInfo at `stride` bytes each (the first holds the frame's background).
    draw_buffer: wgpu::Buffer,
    /// What the first DrawInfo holds (a frame with the same background writes nothing).
    first_written: crate::gpu::resources::LastWritten<DrawInfo>,
    stride: u64,
    raster_draw_bg: wgpu::BindGroup,
    /// The opaque draws in the depth pre-pass's order, with the pipeline (index into `raster`)
    /// that draws each.
    draws: Vec<(usize, usize)>,
    first: DrawInfo,
    /// The visibility buffer rasterised in compute, where the setting asks for it.
    compute_raster: Option<VisibilityRaster>,
}

/// What makes a frame's visibility buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rasteriser {
    /// The thin raster pass (which also writes the depth).
    Pipeline,
    /// The compute rasteriser ([`super::visibility_raster`]).
    Compute,
}

/// The visibility buffer and the compute shading's bind group over one set of screen targets.
pub struct Targets {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    bind_group: wgpu::BindGroup,
    size: (u32, u32),
    screen_space: bool,
    /// The compute rasteriser's buffers over this visibility buffer, where it is built.
    raster: Option<RasterTargets>,
}

impl VisibilityPass {
    /// Whether the visibility buffer can draw `mesh` on `ctx`'s device.
    pub fn can_draw(ctx: &GpuContext, mesh: &GpuMesh) -> bool {
        ctx.device
            .features()
            .contains(wgpu::Features::PRIMITIVE_INDEX)
            && mesh.draws.len() <= MAX_DRAWS
            && mesh
                .draws
                .iter()
                .all(|d| d.index_count / 3 <= MAX_TRIANGLES_PER_DRAW)
    }

    /// The pipelines for `mesh` (see [`VisibilityPass::can_draw`]); `gaussians_layout` is the
    /// composite's group 2 (the chain's layers, or the irradiance atlas as one layer);
    /// `compute_raster`: the compute rasteriser built beside the raster pass.
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        gaussians_layout: &wgpu::BindGroupLayout,
        mesh: &GpuMesh,
        compute_raster: bool,
    ) -> Self {
        let device = &ctx.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("visibility"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let uniform = |visibility| {
            crate::gpu::resources::dynamic_uniform_entry(
                0,
                visibility,
                std::mem::size_of::<DrawInfo>() as u64,
            )
        };
        let raster_draw_layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("visibility draw"),
                entries: &[uniform(wgpu::ShaderStages::FRAGMENT)],
            });
        let compute = wgpu::ShaderStages::COMPUTE;
        let storage_buffer = |binding| crate::gpu::resources::storage_buffer_entry(binding, true);
        let storage_texture =
            |binding, format| crate::gpu::resources::storage_entry(binding, compute, format);
        let mut shared = vec![
            uniform(compute),
            crate::gpu::resources::texture_entry(1, compute, wgpu::TextureSampleType::Uint, false),
            storage_buffer(2),
            storage_buffer(3),
            storage_buffer(4),
        ];
        let texture_space_layout = {
            let mut e = shared.clone();
            e.push(storage_texture(5, HDR_FORMAT));
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("visibility shading (texture space)"),
                entries: &e,
            })
        };
        shared.extend([
            storage_texture(6, screen_space::IRRADIANCE_FORMAT),
            storage_texture(7, screen_space::SURFACE_FORMAT),
            storage_texture(8, screen_space::PROFILES_FORMAT),
        ]);
        let screen_space_layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("visibility shading (screen space)"),
                entries: &shared,
            });
        let raster_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("visibility raster"),
            bind_group_layouts: &[
                Some(frame_layout),
                Some(&mesh.material_layout),
                None,
                Some(&raster_draw_layout),
            ],
            immediate_size: 0,
        });
        let write = DepthMode::Write {
            format: DEPTH_FORMAT,
            bias: Default::default(),
        };
        let target = [Some(wgpu::ColorTargetState {
            format: VISIBILITY_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let raster_pipeline = |cull, entry| {
            culled_mesh_pipeline(
                device,
                "visibility",
                &raster_layout,
                &shader,
                Some(entry),
                &[],
                &target,
                write,
                cull,
            )
        };
        let raster = [
            raster_pipeline(None, "fs_visibility"),
            raster_pipeline(Some(wgpu::Face::Back), "fs_visibility"),
            raster_pipeline(None, "fs_visibility_masked"),
        ];
        let compute_pipeline = |label, layout: &wgpu::BindGroupLayout, entry, screen: bool| {
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[
                    Some(frame_layout),
                    Some(&mesh.material_layout),
                    Some(gaussians_layout),
                    Some(layout),
                ],
                immediate_size: 0,
            });
            let constants: &[(&str, f64)] = if screen {
                &[("SCREEN_SPACE", 1.0)]
            } else {
                &[]
            };
            crate::gpu::resources::compute_pipeline(
                device,
                label,
                Some(&pipeline_layout),
                &shader,
                entry,
                constants,
            )
        };
        let texture_space = compute_pipeline(
            "composite (visibility, texture space)",
            &texture_space_layout,
            "cs_texture_space",
            false,
        );
        let screen_space = compute_pipeline(
            "composite (visibility, screen space)",
            &screen_space_layout,
            "cs_screen_space",
            true,
        );
        // The opaque draws in the depth pre-pass's order (its ties are won by the first drawn).
        let mut draws = Vec::new();
        for (pipeline, which) in [DrawPass::Opaque, DrawPass::OpaqueCulled, DrawPass::Masked]
            .into_iter()
            .enumerate()
        {
            draws.extend(
                (0..mesh.draws.len())
                    .filter(|&i| mesh.draws[i].pass == which)
                    .map(|i| (pipeline, i)),
            );
        }
        let stride = (std::mem::size_of::<DrawInfo>() as u64)
            .next_multiple_of(device.limits().min_uniform_buffer_offset_alignment as u64);
        // Entry k: the k-th opaque draw; a mesh without opaque draws still gets one entry (and
        // one dispatch), for the background, with an id no pixel carries.
        let info = |k: usize| match draws.get(k) {
            Some(&(_, i)) => DrawInfo {
                first_index: mesh.draws[i].first_index,
                base_vertex: mesh.draws[i].base_vertex,
                id: i as u32,
                background: 0,
                background_color: [0.0; 4],
            },
            None => DrawInfo {
                id: u32::MAX - 1,
                ..bytemuck::Zeroable::zeroed()
            },
        };
        let entries = draws.len().max(1);
        let mut bytes = vec![0u8; stride as usize * entries];
        for k in 0..entries {
            let at = k * stride as usize;
            bytes[at..at + std::mem::size_of::<DrawInfo>()]
                .copy_from_slice(bytemuck::bytes_of(&info(k)));
        }
        use wgpu::util::DeviceExt;
        let draw_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("visibility draws"),
            contents: &bytes,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let raster_draw_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("visibility draw"),
            layout: &raster_draw_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: draw_binding(&draw_buffer),
            }],
        });
        let first = info(0);
        // The raster pipelines' second culls back faces.
        let compute_raster = compute_raster
            .then(|| VisibilityRaster::new(device, mesh, draws.iter().map(|&(p, i)| (i, p == 1))));
        Self {
            raster,
            texture_space,
            screen_space,
            texture_space_layout,
            screen_space_layout,
            draw_buffer,
            first_written: Default::default(),
            stride,
            raster_draw_bg,
            draws,
            first,
            compute_raster,
        }
    }

    /// The visibility buffer of `size` and the shading's bind group over `outputs`.
    pub fn targets(
        &self,
        ctx: &GpuContext,
        mesh: &GpuMesh,
        size: (u32, u32),
        outputs: Outputs<'_>,
    ) -> Targets {
        let device = &ctx.device;
        let texture = crate::gpu::resources::texture_2d(
            device,
            "visibility",
            size,
            1,
            VISIBILITY_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC
                | match self.compute_raster {
                    Some(_) => wgpu::TextureUsages::STORAGE_BINDING,
                    None => wgpu::TextureUsages::empty(),
                },
        );
        let view = texture.create_view(&Default::default());
        let raster = self
            .compute_raster
            .as_ref()
            .map(|c| c.targets(device, mesh, &view, size));
        use wgpu::BindingResource as R;
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: draw_binding(&self.draw_buffer),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: R::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: mesh.vertices.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: mesh.indices.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: mesh.occlusion.as_entire_binding(),
            },
        ];
        let (layout, screen_space) = match outputs {
            Outputs::TextureSpace { hdr } => {
                entries.push(wgpu::BindGroupEntry {
                    binding: 5,
                    resource: R::TextureView(hdr),
                });
                (&self.texture_space_layout, false)
            }
            Outputs::ScreenSpace { targets: t } => {
                for (binding, v) in [
                    (6, &t.irradiance_view),
                    (7, &t.surface_view),
                    (8, &t.profiles_view),
                ] {
                    entries.push(wgpu::BindGroupEntry {
                        binding,
                        resource: R::TextureView(v),
                    });
                }
                (&self.screen_space_layout, true)
            }
        };
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("visibility shading"),
            layout,
            entries: &entries,
        });
        Targets {
            texture,
            view,
            bind_group,
            size,
            screen_space,
            raster,
        }
    }

    /// Write the frame's background (`environment`: the environment instead of the colour) into
    /// the first draw's DrawInfo, which shades the pixels no triangle covers.
    pub fn set_background(&self, queue: &wgpu::Queue, background: [f32; 3], environment: bool) {
        let first = DrawInfo {
            background: 1,
            background_color: [
                background[0],
                background[1],
                background[2],
                environment as u32 as f32,
            ],
            ..self.first
        };
        self.first_written.write(queue, &self.draw_buffer, first);
    }

    /// What makes this frame's visibility buffer: the compute rasteriser where it is built and
    /// the frame allows it ([`VisibilityRaster::can_draw_frame`] against `depth`, of the model in
    /// the world sphere `sphere` seen through `view_proj`), with the camera and the model's
    /// transform `model` written for it; else the raster pass.
    pub fn rasteriser_for_frame(
        &self,
        queue: &wgpu::Queue,
        depth: &Depth<'_>,
        view_proj: glam::Mat4,
        model: glam::Mat4,
        sphere: (glam::Vec3, f32),
    ) -> Rasteriser {
        let host = matches!(depth, Depth::Host(_));
        match &self.compute_raster {
            Some(c) if c.can_draw_frame(host, view_proj, sphere.0, sphere.1) => {
                c.set_view(queue, view_proj, model);
                Rasteriser::Compute
            }
            _ => Rasteriser::Pipeline,
        }
    }

    /// The visibility buffer of `targets` made by `rasteriser` (the raster pass against `depth`,
    /// whose depth it writes; see [`Self::rasteriser_for_frame`]), then the shading of every
    /// pixel in compute, one dispatch per opaque draw; `layers` is the composite's group 2 (as
    /// [`VisibilityPass::new`]'s layout).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        rec: &mut Recorder<'_>,
        frame_bg: &wgpu::BindGroup,
        layers: &wgpu::BindGroup,
        mesh: &GpuMesh,
        targets: &Targets,
        depth: Depth<'_>,
        rasteriser: Rasteriser,
    ) {
        let (depth, host_depth) = depth.view();
        let compute = match (rasteriser, &self.compute_raster, &targets.raster) {
            (Rasteriser::Compute, Some(c), Some(t)) => Some((c, t)),
            _ => None,
        };
        if let Some((c, t)) = compute {
            c.record(rec, mesh, t);
        } else {
            let (encoder, timer) = rec.encoder_and_timer();
            let mut pass = begin_mesh_pass(
                encoder,
                "visibility",
                &[cleared_color(&targets.view, wgpu::Color::TRANSPARENT)],
                depth_attachment(depth, !host_depth, true),
                timer.render_writes("visibility"),
            );
            pass.set_bind_group(0, frame_bg, &[]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, mesh.occlusion.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            let mut current = usize::MAX;
            for (k, &(pipeline, i)) in self.draws.iter().enumerate() {
                if pipeline != current {
                    pass.set_pipeline(&self.raster[pipeline]);
                    current = pipeline;
                }
                let d = &mesh.draws[i];
                pass.set_bind_group(1, &mesh.materials[d.material], &[]);
                pass.set_bind_group(3, &self.raster_draw_bg, &[self.offset(k)]);
                pass.draw_indexed(
                    d.first_index..d.first_index + d.index_count,
                    d.base_vertex,
                    0..1,
                );
            }
        }
        let pass = rec.compute("composite");
        pass.set_pipeline(match targets.screen_space {
            true => &self.screen_space,
            false => &self.texture_space,
        });
        pass.set_bind_group(0, frame_bg, &[]);
        pass.set_bind_group(2, layers, &[]);
        let groups = (targets.size.0.div_ceil(8), targets.size.1.div_ceil(8));
        for k in 0..self.draws.len().max(1) {
            let material = self
                .draws
                .get(k)
                .map_or(0, |&(_, i)| mesh.draws[i].material);
            pass.set_bind_group(1, &mesh.materials[material], &[]);
            pass.set_bind_group(3, &targets.bind_group, &[self.offset(k)]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        }
    }

    fn offset(&self, k: usize) -> u32 {
        (k as u64 * self.stride) as u32
    }
}

/// One DrawInfo of the draw buffer (the dynamic offset picks which).
fn draw_binding(buffer: &wgpu::Buffer) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer,
        offset: 0,
        size: wgpu::BufferSize::new(std::mem::size_of::<DrawInfo>() as u64),
    })
}

impl Targets {
    /// The visibility buffer ([`VISIBILITY_FORMAT`]; readable by copies, for tests).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.texture
    }
}
