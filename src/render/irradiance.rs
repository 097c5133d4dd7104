//! Irradiance map: per atlas texel, every frame, in compute (see irradiance.wgsl).

use super::atlas::{GeometryAtlas, HALF_FORMAT};
use crate::gpu::GpuContext;

/// The WGSL of this pass: the shared declarations of common.wgsl (with the ordered bits it reads
/// the compute shadow maps' distances by), then irradiance.wgsl.
pub const SHADER: &str = concat!(
    include_str!("ordered_bits.wgsl"),
    "\n",
    include_str!("common.wgsl"),
    "\n",
    include_str!("irradiance.wgsl")
);

/// The irradiance pass (compute): per atlas texel, the light entering the skin.
pub struct IrradiancePass {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    impulse: wgpu::Buffer,
    /// The irradiance atlas: rgb premultiplied by the texel's weight in a.
    pub output: wgpu::Texture,
    size: u32,
}

impl IrradiancePass {
    /// The pipeline over `atlas`, reading the frame bind group of `frame_layout`.
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        atlas: &GeometryAtlas,
    ) -> Self {
        let device = &ctx.device;
        let source = SHADER;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("irradiance"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let output = crate::gpu::resources::texture_2d(
            device,
            "irradiance",
            (atlas.size, atlas.size),
            1,
            HALF_FORMAT,
            wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        use crate::gpu::resources::{storage_entry, texture_entry, uniform_entry};
        let compute = wgpu::ShaderStages::COMPUTE;
        let tex = |binding| {
            let unfilterable = wgpu::TextureSampleType::Float { filterable: false };
            texture_entry(binding, compute, unfilterable, false)
        };
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("irradiance"),
            entries: &[
                tex(0),
                tex(1),
                tex(2),
                storage_entry(3, compute, HALF_FORMAT),
                uniform_entry(4, compute),
                tex(5),
            ],
        });
        let impulse = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("impulse"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let v = |t: &wgpu::Texture| t.create_view(&Default::default());
        let (vp, vn, va, vo, vf) = (
            v(&atlas.position),
            v(&atlas.normal),
            v(&atlas.albedo),
            v(&output),
            v(&atlas.face_normal),
        );
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("irradiance"),
            layout: &bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&vp),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&vn),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&va),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&vo),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: impulse.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&vf),
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("irradiance"),
            bind_group_layouts: &[Some(frame_layout), Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("irradiance"),
            layout: Some(&layout),
            module: &shader,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Self {
            pipeline,
            bind_group,
            impulse,
            output,
            size: atlas.size,
        }
    }

    /// Replace lighting by unit energy in one texel (`value` = 1 / texel area in mm²), or turn
    /// that off with `None`.
    pub fn set_impulse(&self, queue: &wgpu::Queue, impulse: Option<([u32; 2], f32)>) {
        let data = match impulse {
            Some((t, value)) => [t[0] as f32, t[1] as f32, value, 1.0],
            None => [0.0; 4],
        };
        queue.write_buffer(&self.impulse, 0, bytemuck::cast_slice(&data));
    }

    /// Records the pass (a section of the frame's compute pass, timed as "irradiance").
    pub fn record(&self, rec: &mut super::recorder::Recorder<'_>, frame_bg: &wgpu::BindGroup) {
        let pass = rec.compute("irradiance");
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame_bg, &[]);
        pass.set_bind_group(1, &self.bind_group, &[]);
        pass.dispatch_workgroups(self.size.div_ceil(8), self.size.div_ceil(8), 1);
    }
}
