//! The wide Gaussians at half the atlas's resolution ([`super::WideGaussians::Half`]): the last
//! Gaussian at full resolution (the irradiance, when the first is wide) averaged over 2×2 texels,
//! the wide Gaussians' blurs there with width sources averaged the same way, in storage buffers
//! (`vec4<f32>` a texel, row by row: half_words.wgsl). The v step of each Gaussian also
//! publishes its layer, rounded to Rgba16Float, into a filterable half-resolution array: what
//! reads the chain samples that with the atlas's UVs, as it samples the full-resolution layers
//! (no layer is brought back to the atlas's resolution). The first blur at half resolution
//! leaves out the variance the resampling adds (gaussian_chain.wgsl's `downsample`: the 2×2 mean,
//! and the interpolation at the atlas texels' centres), so a layer read there has its Gaussian's
//! variance. The words are f32: a quarter of the texels at twice the bytes, and no rounding
//! added by the resampling and the blurs there; only the published layer is rounded as the
//! chain's are.

use super::{Kernels, StepBinder, StepResolution, array_texture_of};
use crate::gpu::resources;

/// The timer's name of the downsampling (`DERMIS_TIME_STEPS=1`).
pub const DOWN_NAME: &str = "chain downsample";
/// The timer's names of the half-resolution steps (u then v per Gaussian).
pub const STEP_NAMES: [&str; 2 * super::MAX_GAUSSIANS] = [
    "chain 1 u (half)",
    "chain 1 v (half)",
    "chain 2 u (half)",
    "chain 2 v (half)",
    "chain 3 u (half)",
    "chain 3 v (half)",
    "chain 4 u (half)",
    "chain 4 v (half)",
    "chain 5 u (half)",
    "chain 5 v (half)",
    "chain 6 u (half)",
    "chain 6 v (half)",
    "chain 7 u (half)",
    "chain 7 v (half)",
    "chain 8 u (half)",
    "chain 8 v (half)",
];

/// A texel of the half-resolution words (`vec4<f32>`), as the format of the same bytes.
pub const WORD_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// The published half-resolution layers' format (the chain's).
pub const FORMAT: wgpu::TextureFormat = super::HALF_FORMAT;

/// Variance, in half texels², that going down and back up adds along each axis: ¼ (one atlas
/// texel²; gaussian_chain.wgsl).
const RESAMPLING_VARIANCE: f32 = 0.25;

pub(super) struct HalfResolution {
    /// The first Gaussian at half resolution; every one after it is too.
    pub first: usize,
    /// Side of the half-resolution layers.
    size: u32,
    down: wgpu::ComputePipeline,
    /// The blur kernels over words.
    kernels: Kernels,
    /// The layers as words, their width sources and the temporary: kept for the bind groups.
    _words: Vec<wgpu::Buffer>,
    /// The published layers (Rgba16Float, one a half-resolution Gaussian).
    pub published: wgpu::Texture,
    /// One view per published layer (the debug views).
    pub published_layers: Vec<wgpu::TextureView>,
    /// All published layers as one array view (the composite and the weighted sum read it).
    pub published_array: wgpu::TextureView,
    /// The last full-resolution Gaussian (or the irradiance) into half layer 0.
    down_source: wgpu::BindGroup,
    /// Stretch level `first + j` into half stretch layer j.
    down_stretch: Vec<wgpu::BindGroup>,
    /// u then v per half-resolution Gaussian.
    steps: Vec<wgpu::BindGroup>,
}

/// The half-resolution kernels over storage buffers (half_words.wgsl).
pub(super) const WORDS_SHADER: &str = concat!(
    include_str!("../blur_kernel.wgsl"),
    "\n",
    include_str!("../gaussian_chain.wgsl"),
    "\n",
    include_str!("half_words.wgsl")
);

impl HalfResolution {
    /// Gaussians `first..first + count` of a `size`² atlas at half resolution: `binder` holds the
    /// chain's step uniforms (the slots of those Gaussians, written by the chain's configure
    /// with [`Self::step_resolution`]), `source` is the last full-resolution Gaussian (or the
    /// irradiance), `stretch_levels` the chain's width sources of Gaussians `first..`.
    pub fn new(
        device: &wgpu::Device,
        binder: &StepBinder<'_>,
        first: usize,
        size: u32,
        source: &wgpu::TextureView,
        stretch_levels: &[wgpu::TextureView],
    ) -> Self {
        use resources::{bind_group_at, compute_pipeline, storage_buffer_entry, uniform_entry};
        use wgpu::BindingResource as R;
        let half = size / 2;
        let m = stretch_levels.len();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gaussian_chain (half-resolution words)"),
            source: wgpu::ShaderSource::Wgsl(WORDS_SHADER.into()),
        });
        let compute = wgpu::ShaderStages::COMPUTE;
        let blur_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blur step (words)"),
            entries: &[
                uniform_entry(0, compute),
                storage_buffer_entry(8, true),
                storage_buffer_entry(9, true),
                storage_buffer_entry(10, false),
                resources::storage_entry(11, compute, FORMAT),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blur step (words)"),
            bind_group_layouts: &[Some(&blur_layout)],
            immediate_size: 0,
        });
        let constants = [("MAX_RADIUS", 256.0)];
        let pipeline =
            |entry, layout| compute_pipeline(device, entry, layout, &module, entry, &constants);
        let per_texel = pipeline("blur_words", Some(&layout));
        let tiled = pipeline("blur_words_tiled", Some(&layout));
        let down = pipeline("downsample_words", None);

        let buffer = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: half as u64 * half as u64 * 16,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        let gaussians: Vec<wgpu::Buffer> = (0..m)
            .map(|_| buffer("half-resolution gaussian words"))
            .collect();
        let stretch: Vec<wgpu::Buffer> = (0..m)
            .map(|_| buffer("half-resolution stretch words"))
            .collect();
        let tmp = buffer("half-resolution blur temporary words");
        let published =
            array_texture_of(device, "half-resolution gaussians", half, m as u32, FORMAT);
        let published_layers = resources::layer_views(&published, "half-resolution gaussian");
        let published_array = resources::array_view(&published);

        let down_layout = down.get_bind_group_layout(0);
        let resample_down = |src, dst: &wgpu::Buffer| {
            bind_group_at(
                device,
                "downsample (words)",
                &down_layout,
                &[(1, R::TextureView(src)), (10, dst.as_entire_binding())],
            )
        };
        let down_source = resample_down(source, &gaussians[0]);
        let down_stretch = stretch_levels
            .iter()
            .zip(&stretch)
            .map(|(full, half)| resample_down(full, half))
            .collect();
        let mut steps = Vec::new();
        for j in 0..m {
            // Gaussian first + j from first + j − 1 (its own layer holds the downsampled source
            // for the first: the u step reads it before the v step writes it). The u step binds
            // the published layer too (the layout has it) but does not write it.
            let src = &gaussians[j.saturating_sub(1)];
            let slot = 2 * (first + j) as u64;
            let step = |slot, src: &wgpu::Buffer, dst: &wgpu::Buffer| {
                bind_group_at(
                    device,
                    "blur step (words)",
                    &blur_layout,
                    &[
                        (0, binder.uniform(slot)),
                        (8, src.as_entire_binding()),
                        (9, stretch[j].as_entire_binding()),
                        (10, dst.as_entire_binding()),
                        (11, R::TextureView(&published_layers[j])),
                    ],
                )
            };
            steps.push(step(slot, src, &tmp));
            steps.push(step(slot + 1, &tmp, &gaussians[j]));
        }
        let mut words = gaussians;
        words.extend(stretch);
        words.push(tmp);
        Self {
            first,
            size: half,
            down,
            kernels: Kernels { per_texel, tiled },
            _words: words,
            published,
            published_layers,
            published_array,
            down_source,
            down_stretch,
            steps,
        }
    }

    /// How Gaussian `i` of the chain is blurred: at full resolution before [`Self::first`], at
    /// half after it, the first half-resolution one leaving out the resampling's variance.
    pub fn step_resolution(&self, i: usize) -> StepResolution {
        if i < self.first {
            return StepResolution::FULL;
        }
        StepResolution {
            scale: 0.5,
            variance_left_out: if i == self.first {
                RESAMPLING_VARIANCE
            } else {
                0.0
            },
            published: true,
            last: i + 1 == self.first + self.steps.len() / 2,
        }
    }

    /// How many half-resolution blur steps there are (u and v per Gaussian).
    pub fn steps(&self) -> usize {
        self.steps.len()
    }

    fn dispatch(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        size: u32,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
    ) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), 1);
    }

    /// The width sources of the half-resolution Gaussians from the chain's stretch levels
    /// (after those are made).
    pub fn record_stretch(&self, pass: &mut wgpu::ComputePass<'_>) {
        for bg in &self.down_stretch {
            self.dispatch(pass, self.size, &self.down, bg);
        }
    }

    /// The last full-resolution Gaussian down to half resolution.
    pub fn record_down(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.dispatch(pass, self.size, &self.down, &self.down_source);
    }

    /// Half-resolution step `k` (u then v per Gaussian); `per_texel` is the chain's kernel
    /// choice per Gaussian, `columns` has every v step blurred per texel
    /// ([`super::BlurTaps::Columns`]).
    pub fn record_step(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        k: usize,
        per_texel: &[bool],
        columns: bool,
    ) {
        pass.set_bind_group(0, &self.steps[k], &[]);
        let per_texel = per_texel[self.first + k / 2] || (columns && k % 2 == 1);
        self.kernels.dispatch(pass, self.size, per_texel);
    }
}
