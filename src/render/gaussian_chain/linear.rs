//! The per-texel steps at the atlas's resolution reading taps j and j + 1 as one bilinear sample
//! ([`super::BlurTaps::Linear`], gaussian_chain.wgsl's `blur_linear`): their own layout (the
//! source filterable, a clamping linear sampler) and one bind group per step.

use super::{HALF_FORMAT, StepBinder};
use crate::gpu::resources::{sampler_entry, storage_entry, texture_entry, uniform_entry};

/// What one step reads and writes: its uniform slot, the source, the width source, the layer.
pub(super) type StepViews<'a> = (
    u64,
    &'a wgpu::TextureView,
    &'a wgpu::TextureView,
    &'a wgpu::TextureView,
);

pub(super) struct LinearSteps {
    pipeline: wgpu::ComputePipeline,
    /// The chain's steps at the atlas's resolution, in its order (u then v per Gaussian).
    bind_groups: Vec<wgpu::BindGroup>,
}

impl LinearSteps {
    /// `module` is the chain's (Rgba16Float) module, `binder` its step binder (the uniform
    /// slots), `sampler` its clamping bilinear sampler, `steps` its steps at the atlas's
    /// resolution.
    pub fn new(
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        binder: &StepBinder<'_>,
        sampler: &wgpu::Sampler,
        steps: &[StepViews<'_>],
    ) -> Self {
        let compute = wgpu::ShaderStages::COMPUTE;
        let float = |filterable| wgpu::TextureSampleType::Float { filterable };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blur step (bilinear pairs)"),
            entries: &[
                uniform_entry(0, compute),
                texture_entry(1, compute, float(true), false),
                texture_entry(2, compute, float(false), false),
                storage_entry(3, compute, HALF_FORMAT),
                sampler_entry(7, compute, wgpu::SamplerBindingType::Filtering),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blur step (bilinear pairs)"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = crate::gpu::resources::compute_pipeline(
            device,
            "blur_linear",
            Some(&pipeline_layout),
            module,
            "blur_linear",
            &[("MAX_RADIUS", 256.0)],
        );
        let bind_groups = steps
            .iter()
            .map(|&(slot, src, stretch, dst)| {
                let view = wgpu::BindingResource::TextureView;
                crate::gpu::resources::bind_group_at(
                    device,
                    "blur step (bilinear pairs)",
                    &layout,
                    &[
                        (0, binder.uniform(slot)),
                        (1, view(src)),
                        (2, view(stretch)),
                        (3, view(dst)),
                        (7, wgpu::BindingResource::Sampler(sampler)),
                    ],
                )
            })
            .collect();
        Self {
            pipeline,
            bind_groups,
        }
    }

    /// Step `k` of the chain at the atlas's resolution over a `size`² atlas.
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, k: usize, size: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_groups[k], &[]);
        pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), 1);
    }
}
