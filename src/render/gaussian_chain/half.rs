//! The wide Gaussians at half the atlas's resolution ([`super::WideGaussians::Half`]): the last
//! Gaussian at full resolution (the irradiance, when the first is wide) averaged over 2×2 texels,
//! the wide Gaussians' blurs there with width sources averaged the same way, and each layer
//! brought back into the chain's full-resolution layer by bilinear interpolation, so that what
//! reads the chain sees one array at the atlas's resolution. The first blur at half resolution
//! leaves out the variance the resampling adds (gaussian_chain.wgsl's `downsample`), so a layer
//! brought back has its Gaussian's variance. The half-resolution layers are Rgba32Float (the
//! chain's are Rgba16Float): a quarter of the texels at twice the bytes, and no rounding added by
//! the resampling and the blurs there; only the layer brought back is rounded as the chain's are.

use super::{BlurPipelines, HalfLayers, Kernels, StepBinder, StepResolution, array_texture_of};
use crate::gpu::resources;

/// The timer's name of the downsampling (`DERMIS_TIME_STEPS=1`).
pub const DOWN_NAME: &str = "chain downsample";
/// The timer's name of the layers brought back to the atlas's resolution.
pub const UP_NAME: &str = "chain upsample";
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

/// The half-resolution layers' format.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// Variance, in half texels², that going down and back up adds along each axis: ¼ (one atlas
/// texel²; gaussian_chain.wgsl).
const RESAMPLING_VARIANCE: f32 = 0.25;

pub(super) struct HalfResolution {
    /// The first Gaussian at half resolution; every one after it is too.
    pub first: usize,
    /// Side of the half-resolution layers.
    size: u32,
    down: wgpu::ComputePipeline,
    up: wgpu::ComputePipeline,
    /// The blur kernels writing [`FORMAT`] (textures) or words (storage buffers).
    kernels: Kernels,
    /// The layers, width sources and temporary: kept alive for the bind groups.
    _store: Store,
    /// The last full-resolution Gaussian (or the irradiance) into half layer 0.
    down_source: wgpu::BindGroup,
    /// Stretch level `first + j` into half stretch layer j.
    down_stretch: Vec<wgpu::BindGroup>,
    /// u then v per half-resolution Gaussian.
    steps: Vec<wgpu::BindGroup>,
    /// Half layer j into the chain's layer `first + j`.
    ups: Vec<wgpu::BindGroup>,
}

/// Where the layers are ([`HalfLayers`]): only held, for the bind groups that use them.
#[allow(dead_code)]
enum Store {
    Textures(Vec<wgpu::Texture>),
    Words(Vec<wgpu::Buffer>),
}

/// What a storage choice builds: pipelines, kernels, bind groups and what they hold.
struct Built {
    down: wgpu::ComputePipeline,
    up: wgpu::ComputePipeline,
    kernels: Kernels,
    store: Store,
    down_source: wgpu::BindGroup,
    down_stretch: Vec<wgpu::BindGroup>,
    steps: Vec<wgpu::BindGroup>,
    ups: Vec<wgpu::BindGroup>,
}

impl HalfResolution {
    /// Gaussians `first..` of a `size`² atlas at half resolution, kept as `layers` says:
    /// `binder` makes the chain's step bind groups, `chain` the chain's own pipelines (the
    /// upsampling of the textures writes the chain's format), `source` the last full-resolution Gaussian (or the
    /// irradiance), `layers` and `stretch_levels` the chain's full-resolution layers and width
    /// sources of Gaussians `first..`. The step uniforms are the chain's slots of those Gaussians
    /// (written by the chain's configure with [`Self::step_resolution`]).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        binder: &StepBinder<'_>,
        storage: HalfLayers,
        first: usize,
        size: u32,
        chain: &BlurPipelines,
        source: &wgpu::TextureView,
        layers: &[wgpu::TextureView],
        stretch_levels: &[wgpu::TextureView],
    ) -> Self {
        let half = size / 2;
        let built = match storage {
            HalfLayers::Textures => {
                let up = chain.pipeline(device, "upsample");
                textures(
                    device,
                    binder,
                    first,
                    half,
                    up,
                    source,
                    layers,
                    stretch_levels,
                )
            }
            HalfLayers::Words => words(device, binder, first, half, source, layers, stretch_levels),
        };
        Self {
            first,
            size: half,
            down: built.down,
            up: built.up,
            kernels: built.kernels,
            _store: built.store,
            down_source: built.down_source,
            down_stretch: built.down_stretch,
            steps: built.steps,
            ups: built.ups,
        }
    }

    /// Side of the half-resolution layers, texels.
    pub fn side(&self) -> u32 {
        self.size
    }

    /// How many half-resolution layers (Gaussians [`Self::first`]..).
    pub fn layers(&self) -> u32 {
        self.ups.len() as u32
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
    /// choice per Gaussian.
    pub fn record_step(&self, pass: &mut wgpu::ComputePass<'_>, k: usize, per_texel: &[bool]) {
        pass.set_bind_group(0, &self.steps[k], &[]);
        self.kernels
            .dispatch(pass, self.size, per_texel[self.first + k / 2]);
    }

    /// Every half-resolution layer back into its full-resolution layer of the chain.
    pub fn record_up(&self, pass: &mut wgpu::ComputePass<'_>) {
        for bg in &self.ups {
            self.dispatch(pass, 2 * self.size, &self.up, bg);
        }
    }
}

/// The layers as Rgba32Float storage textures: the chain's kernels with that format, brought
/// back by `up` (the chain's upsampling).
#[allow(clippy::too_many_arguments)]
fn textures(
    device: &wgpu::Device,
    binder: &StepBinder<'_>,
    first: usize,
    half: u32,
    up: wgpu::ComputePipeline,
    source: &wgpu::TextureView,
    layers: &[wgpu::TextureView],
    stretch_levels: &[wgpu::TextureView],
) -> Built {
    let m = layers.len() as u32;
    let pipelines = BlurPipelines::new(device, FORMAT);
    let down = pipelines.pipeline(device, "downsample");
    let kernels = pipelines.kernels(device);
    let texture = |label, layers| array_texture_of(device, label, half, layers, FORMAT);
    let gaussians = texture("half-resolution gaussians", m);
    let gaussian_layers = resources::layer_views(&gaussians, "half-resolution gaussian");
    let stretch = texture("half-resolution stretch levels", m);
    let stretch_layers = resources::layer_views(&stretch, "half-resolution stretch level");
    let tmp = texture("half-resolution blur temporary", 1);
    let tmp_view = tmp.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2),
        ..Default::default()
    });
    // Steps into the half-resolution layers.
    let half_binder = StepBinder {
        device,
        layout: &pipelines.bind_group_layout,
        step_buffer: binder.step_buffer,
    };
    // The resampling reads no uniform and no width: slot 0 and the source stand in.
    let resample = |src, dst| half_binder.bind(0, src, src, dst);
    let down_source = resample(source, &gaussian_layers[0]);
    let down_stretch = stretch_levels
        .iter()
        .zip(&stretch_layers)
        .map(|(full, half)| resample(full, half))
        .collect();
    let mut steps = Vec::new();
    for j in 0..m as usize {
        // Gaussian first + j from first + j − 1 (its own layer holds the downsampled source
        // for the first: the u step reads it before the v step writes it).
        let src = &gaussian_layers[j.saturating_sub(1)];
        let slot = 2 * (first + j) as u64;
        let stretch = &stretch_layers[j];
        steps.push(half_binder.bind(slot, src, stretch, &tmp_view));
        steps.push(half_binder.bind(slot + 1, &tmp_view, stretch, &gaussian_layers[j]));
    }
    let ups = gaussian_layers
        .iter()
        .zip(layers)
        .map(|(half, full)| binder.bind(0, half, half, full))
        .collect();
    Built {
        down,
        up,
        kernels,
        store: Store::Textures(vec![gaussians, stretch, tmp]),
        down_source,
        down_stretch,
        steps,
        ups,
    }
}

/// The half-resolution kernels over storage buffers (half_words.wgsl).
pub(super) const WORDS_SHADER: &str = concat!(
    include_str!("../blur_kernel.wgsl"),
    "\n",
    include_str!("../gaussian_chain.wgsl"),
    "\n",
    include_str!("half_words.wgsl")
);

/// The layers as storage buffers, one per layer (a buffer is read-only or read-write for a whole
/// dispatch): half_words.wgsl's kernels.
fn words(
    device: &wgpu::Device,
    binder: &StepBinder<'_>,
    first: usize,
    half: u32,
    source: &wgpu::TextureView,
    layers: &[wgpu::TextureView],
    stretch_levels: &[wgpu::TextureView],
) -> Built {
    use resources::{compute_pipeline, storage_buffer_entry, uniform_entry};
    let m = layers.len();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("gaussian_chain (half-resolution words)"),
        source: wgpu::ShaderSource::Wgsl(WORDS_SHADER.into()),
    });
    let blur_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("blur step (words)"),
        entries: &[
            uniform_entry(0, wgpu::ShaderStages::COMPUTE),
            storage_buffer_entry(8, true),
            storage_buffer_entry(9, true),
            storage_buffer_entry(10, false),
        ],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("blur step (words)"),
        bind_group_layouts: &[Some(&blur_layout)],
        immediate_size: 0,
    });
    let constants = [("MAX_RADIUS", 256.0)];
    let kernels = Kernels {
        per_texel: compute_pipeline(
            device,
            "blur_words",
            Some(&layout),
            &module,
            "blur_words",
            &constants,
        ),
        tiled: compute_pipeline(
            device,
            "blur_words_tiled",
            Some(&layout),
            &module,
            "blur_words_tiled",
            &constants,
        ),
    };
    let down = compute_pipeline(
        device,
        "downsample_words",
        None,
        &module,
        "downsample_words",
        &constants,
    );
    let up = compute_pipeline(
        device,
        "upsample_words",
        None,
        &module,
        "upsample_words",
        &constants,
    );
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
    let group =
        |label, layout: &wgpu::BindGroupLayout, entries: &[(u32, wgpu::BindingResource<'_>)]| {
            let entries: Vec<wgpu::BindGroupEntry> = entries
                .iter()
                .map(|(binding, resource)| wgpu::BindGroupEntry {
                    binding: *binding,
                    resource: resource.clone(),
                })
                .collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout,
                entries: &entries,
            })
        };
    use wgpu::BindingResource as R;
    let down_layout = down.get_bind_group_layout(0);
    let resample_down = |src, dst: &wgpu::Buffer| {
        group(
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
        let src = &gaussians[j.saturating_sub(1)];
        let slot = 2 * (first + j) as u64;
        let step = |slot, src: &wgpu::Buffer, dst: &wgpu::Buffer| {
            group(
                "blur step (words)",
                &blur_layout,
                &[
                    (0, binder.uniform(slot)),
                    (8, src.as_entire_binding()),
                    (9, stretch[j].as_entire_binding()),
                    (10, dst.as_entire_binding()),
                ],
            )
        };
        steps.push(step(slot, src, &tmp));
        steps.push(step(slot + 1, &tmp, &gaussians[j]));
    }
    let up_layout = up.get_bind_group_layout(0);
    let ups = gaussians
        .iter()
        .zip(layers)
        .map(|(half, full)| {
            group(
                "upsample (words)",
                &up_layout,
                &[(8, half.as_entire_binding()), (3, R::TextureView(full))],
            )
        })
        .collect();
    let mut kept = gaussians;
    kept.extend(stretch);
    kept.push(tmp);
    Built {
        down,
        up,
        kernels,
        store: Store::Words(kept),
        down_source,
        down_stretch,
        steps,
        ups,
    }
}
