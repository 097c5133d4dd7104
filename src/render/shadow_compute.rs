//! The shadow maps and translucent shadow maps rasterised in compute (shadow_compute.wgsl): the
//! layers [`super::shadow::ShadowPass`] draws, made without the raster pipeline. On the lent
//! H100s a raster pass fills at most 13.9 Gpix/s depth-only and 7 Gpix/s with a colour target,
//! so the two raster passes of a 2048² layer cost 0.3 + 0.6 ms whatever the mesh; a head's
//! tens of thousands of small triangles rasterise in compute in a fraction of that
//! (docs/PERFORMANCE.md). [`super::ShadowMapMode`] chooses.
//!
//! The depth layer is [`DEPTH_FORMAT`] (compute cannot write a depth format), which the passes
//! that read shadows filter by hand (common.wgsl's `shadow_visibility`: the same 4×4 bilinear
//! comparisons as the raster layers' comparison sampler).

use super::gpu_mesh::{DrawPass, GpuMesh};
use crate::gpu::GpuContext;
use crate::gpu::timing::PassTimer;

/// The WGSL of this pass: shadow.wgsl (the light's uniform, the material's mask), then
/// shadow_compute.wgsl.
pub const SHADER: &str = concat!(
    include_str!("shadow.wgsl"),
    "\n",
    include_str!("shadow_compute.wgsl")
);

/// Format of the depth layers the compute rasteriser writes.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// Triangles a workgroup takes (shadow_compute.wgsl's TRIANGLES_PER_GROUP).
const TRIANGLES_PER_GROUP: u32 = 4;
/// Workgroups along x of one dispatch at most (the rest go along y: a draw's u32 index count
/// never needs more than 65,535² workgroups).
const MAX_GROUPS_X: u32 = 65_535;

/// shadow_compute.wgsl's DrawInfo.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawInfo {
    first_index: u32,
    triangles: u32,
    base_vertex: i32,
    masked: u32,
    entries: u32,
    groups_x: u32,
    pad: [u32; 2],
}

/// One draw's dispatch: its material, its DrawInfo offsets (depth, entries) and workgroups.
struct Dispatch {
    material: usize,
    offsets: [u32; 2],
    groups: (u32, u32),
}

/// The compute rasteriser's pipelines and per-layer bind groups, built once for a mesh.
pub struct ShadowCompute {
    rasterise: wgpu::ComputePipeline,
    resolve: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    draw_bg: wgpu::BindGroup,
    /// Per texel of the layer being drawn, the nearest depth kept (shared by the layers, which are
    /// drawn one after another).
    depth_words: wgpu::Buffer,
    dispatches: Vec<Dispatch>,
    layer_bgs: Vec<wgpu::BindGroup>,
    size: u32,
}

/// What one layer's bind group is made of.
pub struct LayerViews<'a> {
    /// The layer's light uniform (shadow.wgsl's ShadowUniform).
    pub uniform: &'a wgpu::Buffer,
    /// The depth layer ([`DEPTH_FORMAT`]), as a 2D view.
    pub depth: &'a wgpu::TextureView,
    /// The translucent layer, as a 2D view.
    pub tsm: &'a wgpu::TextureView,
}

impl ShadowCompute {
    /// The pipelines for `mesh`'s draws into `size`² layers.
    pub fn new(ctx: &GpuContext, mesh: &GpuMesh, size: u32) -> Self {
        let device = &ctx.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow (compute)"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        use crate::gpu::resources::{storage_entry, uniform_entry};
        let compute = wgpu::ShaderStages::COMPUTE;
        let buffer = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: compute,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow (compute)"),
            entries: &[
                uniform_entry(0, compute),
                buffer(1, false),
                storage_entry(2, compute, DEPTH_FORMAT),
                storage_entry(3, compute, super::shadow::TSM_FORMAT),
                buffer(4, true),
                buffer(5, true),
            ],
        });
        let info_size = std::mem::size_of::<DrawInfo>() as u64;
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow draw (compute)"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: compute,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(info_size),
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow (compute)"),
            bind_group_layouts: &[
                Some(&layout),
                Some(&mesh.material_layout),
                Some(&draw_layout),
            ],
            immediate_size: 0,
        });
        let pipeline = |label, entry, layout: &wgpu::PipelineLayout| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                module: &shader,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let rasterise = pipeline(
            "shadow rasterise (compute)",
            "cs_rasterise",
            &pipeline_layout,
        );
        // The resolve reads and writes group 0 only.
        let resolve_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow resolve (compute)"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let resolve = pipeline("shadow resolve (compute)", "cs_resolve", &resolve_layout);

        // Two DrawInfo entries a draw (depth, then entries), each at the uniform alignment.
        let stride =
            info_size.next_multiple_of(device.limits().min_uniform_buffer_offset_alignment as u64);
        let mut bytes = Vec::new();
        let mut dispatches = Vec::new();
        for d in mesh.draws.iter().filter(|d| d.index_count >= 3) {
            let groups = (d.index_count / 3).div_ceil(TRIANGLES_PER_GROUP);
            let groups_x = groups.min(MAX_GROUPS_X);
            let mut offsets = [0; 2];
            for (entries, offset) in offsets.iter_mut().enumerate() {
                *offset = bytes.len() as u32;
                let info = DrawInfo {
                    first_index: d.first_index,
                    triangles: d.index_count / 3,
                    base_vertex: d.base_vertex,
                    masked: (d.pass == DrawPass::Masked) as u32,
                    entries: entries as u32,
                    groups_x,
                    pad: [0; 2],
                };
                bytes.extend_from_slice(bytemuck::bytes_of(&info));
                bytes.resize(bytes.len().next_multiple_of(stride as usize), 0);
            }
            dispatches.push(Dispatch {
                material: d.material,
                offsets,
                groups: (groups_x, groups.div_ceil(groups_x)),
            });
        }
        if bytes.is_empty() {
            bytes.resize(stride as usize, 0);
        }
        use wgpu::util::DeviceExt;
        let draw_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("shadow draws (compute)"),
            contents: &bytes,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let draw_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow draw (compute)"),
            layout: &draw_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &draw_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(info_size),
                }),
            }],
        });
        let depth_words = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow depth words"),
            size: size as u64 * size as u64 * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            rasterise,
            resolve,
            layout,
            draw_bg,
            depth_words,
            dispatches,
            layer_bgs: Vec::new(),
            size,
        }
    }

    /// The layers' bind groups over `layers` (again whenever the layers are made anew).
    pub fn bind_layers(&mut self, device: &wgpu::Device, mesh: &GpuMesh, layers: &[LayerViews]) {
        use wgpu::BindingResource as R;
        self.layer_bgs = layers
            .iter()
            .map(|l| {
                let resources = [
                    l.uniform.as_entire_binding(),
                    self.depth_words.as_entire_binding(),
                    R::TextureView(l.depth),
                    R::TextureView(l.tsm),
                    mesh.vertices.as_entire_binding(),
                    mesh.indices.as_entire_binding(),
                ];
                crate::gpu::resources::bind_group_in_order(
                    device,
                    "shadow layer (compute)",
                    &self.layout,
                    resources,
                )
            })
            .collect();
    }

    /// Rasterises layer `layer`: the depths (timed as "shadow depth", with the resolve that
    /// writes the layers), then the translucent entries ("shadow tsm").
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        layer: usize,
        timer: &mut PassTimer,
    ) {
        encoder.clear_buffer(&self.depth_words, 0, None);
        let bg = &self.layer_bgs[layer];
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("shadow depth (compute)"),
                timestamp_writes: timer.compute_writes("shadow depth"),
            });
            pass.set_bind_group(0, bg, &[]);
            self.dispatch(&mut pass, mesh, 0);
            pass.set_pipeline(&self.resolve);
            let groups = self.size.div_ceil(8);
            pass.dispatch_workgroups(groups, groups, 1);
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("translucent shadow (compute)"),
            timestamp_writes: timer.compute_writes("shadow tsm"),
        });
        pass.set_bind_group(0, bg, &[]);
        self.dispatch(&mut pass, mesh, 1);
    }

    /// Every draw's rasterising dispatch, with DrawInfo entry `which` (0 depth, 1 entries).
    fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, mesh: &GpuMesh, which: usize) {
        pass.set_pipeline(&self.rasterise);
        for d in &self.dispatches {
            pass.set_bind_group(1, &mesh.materials[d.material], &[]);
            pass.set_bind_group(2, &self.draw_bg, &[d.offsets[which]]);
            pass.dispatch_workgroups(d.groups.0, d.groups.1, 1);
        }
    }
}
