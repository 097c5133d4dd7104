//! The compute rasteriser (raster_compute.wgsl) that the shadow maps ([`super::shadow_compute`])
//! and the visibility buffer ([`super::visibility_raster`]) share: a mesh's triangles rasterised
//! by compute dispatches, the nearest depth per texel kept by atomics, then an entry written
//! where a triangle's depth won. On the lent H100s a raster pass costs 0.2–1.3 ms whatever it
//! draws (a colour target fills about 7 Gpix/s); a head's tens of thousands of small triangles
//! rasterise in compute at the compute rate.
//!
//! Group 0 of the pipelines: the view's uniform (shadow.wgsl's ShadowUniform), the depth words,
//! the targets of the including pass (bindings 2, 3 and on past 5), the mesh's vertices and indices;
//! group 1 the material's mask ([`GpuMesh::masks`]); group 2 the draw (a dynamic offset).

use super::gpu_mesh::{DrawPass, GpuMesh};

/// Triangles a workgroup takes (raster_compute.wgsl's TRIANGLES_PER_GROUP).
const TRIANGLES_PER_GROUP: u32 = 4;
/// Workgroups along x of one dispatch at most (the rest go along y: a draw's u32 index count
/// never needs more than 65,535² workgroups).
const MAX_GROUPS_X: u32 = 65_535;

/// raster_compute.wgsl's DrawInfo.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawInfo {
    first_index: u32,
    triangles: u32,
    base_vertex: i32,
    masked: u32,
    groups_x: u32,
    cull: u32,
    id: u32,
}

/// One draw's dispatch: its material, its DrawInfo offset and workgroups.
struct Dispatch {
    material: usize,
    offset: u32,
    groups: (u32, u32),
}

/// The rasteriser's pipelines (its rasterising entry and the including pass's `cs_resolve`) and
/// the draws' dispatches, built once for a mesh.
pub struct ComputeRasteriser {
    rasterise: wgpu::ComputePipeline,
    resolve: wgpu::ComputePipeline,
    /// Group 0 (see the module's documentation).
    pub layout: wgpu::BindGroupLayout,
    draw_bg: wgpu::BindGroup,
    dispatches: Vec<Dispatch>,
}

/// A buffer of one u32 a texel for `texels` texels, cleared by each recording.
pub fn texel_words(device: &wgpu::Device, label: &str, texels: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: texels.max(1) * 4,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl ComputeRasteriser {
    /// The pipelines of `source` (shadow.wgsl, raster_compute.wgsl and the pass's file) for `mesh`'s draws
    /// `draws` (indices into `mesh.draws`, with whether each culls its back faces), with group
    /// 0's bindings 2, 3 (and any past 5) as `targets` gives them, and the module's pipeline-overridable
    /// `constants`.
    pub fn new(
        device: &wgpu::Device,
        label: &str,
        source: &str,
        mesh: &GpuMesh,
        draws: impl IntoIterator<Item = (usize, bool)>,
        targets: &[wgpu::BindGroupLayoutEntry],
        constants: &[(&str, f64)],
    ) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        use crate::gpu::resources::{storage_buffer_entry, uniform_entry};
        let compute = wgpu::ShaderStages::COMPUTE;
        let mut entries = vec![
            uniform_entry(0, compute),
            storage_buffer_entry(1, false),
            storage_buffer_entry(4, true),
            storage_buffer_entry(5, true),
        ];
        entries.extend_from_slice(targets);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        });
        let info_size = std::mem::size_of::<DrawInfo>() as u64;
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &[crate::gpu::resources::dynamic_uniform_entry(
                0, compute, info_size,
            )],
        });
        let pipeline = |entry, groups: &[Option<&wgpu::BindGroupLayout>]| {
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: groups,
                immediate_size: 0,
            });
            crate::gpu::resources::compute_pipeline(
                device,
                label,
                Some(&pipeline_layout),
                &shader,
                entry,
                constants,
            )
        };
        let rasterise = pipeline(
            "cs_rasterise",
            &[Some(&layout), Some(&mesh.mask_layout), Some(&draw_layout)],
        );
        // The resolve reads and writes group 0 only.
        let resolve = pipeline("cs_resolve", &[Some(&layout)]);

        // Two DrawInfo entries a draw (depth, then entries), each at the uniform alignment.
        let stride =
            info_size.next_multiple_of(device.limits().min_uniform_buffer_offset_alignment as u64);
        let mut bytes = Vec::new();
        let mut dispatches = Vec::new();
        for (i, cull) in draws {
            let d = &mesh.draws[i];
            if d.index_count < 3 {
                continue;
            }
            let groups = (d.index_count / 3).div_ceil(TRIANGLES_PER_GROUP);
            let groups_x = groups.min(MAX_GROUPS_X);
            let offset = bytes.len() as u32;
            let info = DrawInfo {
                first_index: d.first_index,
                triangles: d.index_count / 3,
                base_vertex: d.base_vertex,
                masked: (d.pass == DrawPass::Masked) as u32,
                groups_x,
                cull: cull as u32,
                id: i as u32,
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&info));
            bytes.resize(bytes.len().next_multiple_of(stride as usize), 0);
            dispatches.push(Dispatch {
                material: d.material,
                offset,
                groups: (groups_x, groups.div_ceil(groups_x)),
            });
        }
        if bytes.is_empty() {
            bytes.resize(stride as usize, 0);
        }
        use wgpu::util::DeviceExt;
        let draw_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &bytes,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let draw_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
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
        Self {
            rasterise,
            resolve,
            layout,
            draw_bg,
            dispatches,
        }
    }

    /// Group 0 over the view's `uniform`, the `depth_words` ([`texel_words`] of the target), the
    /// pass's targets (binding, resource) and `mesh`'s buffers.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        label: &str,
        uniform: &wgpu::Buffer,
        depth_words: wgpu::BufferBinding<'_>,
        targets: &[(u32, wgpu::BindingResource<'_>)],
        mesh: &GpuMesh,
    ) -> wgpu::BindGroup {
        let mut entries = vec![
            (0, uniform.as_entire_binding()),
            (1, wgpu::BindingResource::Buffer(depth_words)),
            (4, mesh.vertices.as_entire_binding()),
            (5, mesh.indices.as_entire_binding()),
        ];
        entries.extend_from_slice(targets);
        crate::gpu::resources::bind_group_at(device, label, &self.layout, &entries)
    }

    /// Every draw's rasterising dispatch (group 0 set by the caller).
    pub fn rasterise(&self, pass: &mut wgpu::ComputePass<'_>, mesh: &GpuMesh) {
        pass.set_pipeline(&self.rasterise);
        for d in &self.dispatches {
            pass.set_bind_group(1, &mesh.masks[d.material], &[]);
            pass.set_bind_group(2, &self.draw_bg, &[d.offset]);
            pass.dispatch_workgroups(d.groups.0, d.groups.1, 1);
        }
    }

    /// The pass's `cs_resolve` over a target of `size` texels (group 0 set by the caller).
    pub fn resolve(&self, pass: &mut wgpu::ComputePass<'_>, size: (u32, u32)) {
        pass.set_pipeline(&self.resolve);
        pass.dispatch_workgroups(size.0.div_ceil(8), size.1.div_ceil(8), 1);
    }
}
