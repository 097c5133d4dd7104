//! The Gaussian chain: Gaussian i is Gaussian i−1 blurred by the variance increment
//! vᵢ − vᵢ₋₁ (G(a) ∗ G(b) = G(a + b)), separably along u then v, in compute, with a width per
//! texel from the stretch map. The stretch maps are blurred by the same chain once per mesh.

mod choices;
mod half;
mod linear;

pub use choices::{BlurTaps, WideGaussians};

use super::atlas::{GeometryAtlas, HALF_FORMAT};
use crate::gpu::timing::PassTimer;
use crate::gpu::{GpuContext, resources};
use crate::skin::kernel;

/// The WGSL of this pass: the blur kernel shared with screen space, then gaussian_chain.wgsl.
pub const SHADER: &str = concat!(
    include_str!("blur_kernel.wgsl"),
    "\n",
    include_str!("gaussian_chain.wgsl")
);

/// The WGSL of the half-resolution steps over storage buffers ([`WideGaussians::Half`]): this
/// pass's, then gaussian_chain/half_words.wgsl.
pub const HALF_WORDS_SHADER: &str = half::WORDS_SHADER;

/// The format of the half-resolution Gaussians' published layers ([`WideGaussians::Half`]),
/// which the frame samples.
pub const HALF_RESOLUTION_FORMAT: wgpu::TextureFormat = half::FORMAT;
/// The half-resolution Gaussians' texels as the chain blurs them (`vec4<f32>` words), as the
/// format of the same bytes.
pub const HALF_WORD_FORMAT: wgpu::TextureFormat = half::WORD_FORMAT;

/// Most Gaussians a profile may have on the GPU.
pub const MAX_GAUSSIANS: usize = 8;
/// Uniform entries sit at this stride (the minimum uniform offset alignment).
const STEP_STRIDE: u64 = 256;

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct StepUniform {
    /// sigma mm, direction (0 u / 1 v), use stretch, nominal mm per texel
    params: [f32; 4],
    /// The layer's texels per atlas texel along a side, the variance (the layer's texels²) the
    /// step leaves out (resampling adds it), the layer's side in texels, 1 where the step
    /// publishes its layer (the v step of a half-resolution Gaussian).
    resolution: [f32; 4],
    /// The spacing of the taps over σ ([`crate::skin::kernel::tap_stride_factor`]; 0: unit
    /// taps), 1 where the step keeps no words (a half-resolution v step that only publishes),
    /// unused.
    taps: [f32; 4],
}

/// Where a step blurs: at the atlas's resolution, or at half of it ([`half`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct StepResolution {
    /// The layer's texels per atlas texel along a side.
    scale: f32,
    /// Variance, in the layer's texels², the step leaves out.
    variance_left_out: f32,
    /// Whether the Gaussian's v step publishes its layer (half resolution: [`half`]).
    published: bool,
    /// Whether the Gaussian is the chain's last at half resolution: its v step only publishes
    /// (no later step reads its words).
    last: bool,
}

impl StepResolution {
    const FULL: Self = Self {
        scale: 1.0,
        variance_left_out: 0.0,
        published: false,
        last: false,
    };
}

/// What one Gaussian's two steps (u, then v) are told.
struct GaussianSteps {
    /// The Gaussian's σ (its variance increment's root), mm.
    sigma: f32,
    /// Whether the stretch maps scale σ per texel.
    stretch: bool,
    /// mm per atlas texel where they do not.
    nominal_mm_per_texel: f32,
    resolution: StepResolution,
    /// The spacing of the taps over σ (0: unit taps; [`kernel::chain_stride_factors`]).
    stride_factor: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct WeightsUniform {
    w: [[f32; 4]; MAX_GAUSSIANS],
    count: [u32; 4],
}

/// Makes the bind groups of blur steps (and of the resampling, which uses the same layout).
struct StepBinder<'a> {
    device: &'a wgpu::Device,
    layout: &'a wgpu::BindGroupLayout,
    step_buffer: &'a wgpu::Buffer,
}

impl<'a> StepBinder<'a> {
    /// The step uniform of `slot`.
    fn uniform(&self, slot: u64) -> wgpu::BindingResource<'a> {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: self.step_buffer,
            offset: slot * STEP_STRIDE,
            size: wgpu::BufferSize::new(std::mem::size_of::<StepUniform>() as u64),
        })
    }

    /// A step that reads `src` and the widths of `stretch`, writes `dst`, with the uniform of
    /// `slot`.
    fn bind(
        &self,
        slot: u64,
        src: &wgpu::TextureView,
        stretch: &wgpu::TextureView,
        dst: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        resources::bind_group_in_order(
            self.device,
            "blur step",
            self.layout,
            [
                self.uniform(slot),
                wgpu::BindingResource::TextureView(src),
                wgpu::BindingResource::TextureView(stretch),
                wgpu::BindingResource::TextureView(dst),
            ],
        )
    }
}

/// The two blur kernels as pipelines of one layout.
struct Kernels {
    per_texel: wgpu::ComputePipeline,
    tiled: wgpu::ComputePipeline,
}

impl Kernels {
    /// One step over a `size`² atlas with the kernel `per_texel` says (the blur direction comes
    /// from the step's uniform; the atlas is square, so both directions dispatch alike).
    fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, size: u32, per_texel: bool) {
        if per_texel {
            pass.set_pipeline(&self.per_texel);
            pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), 1);
        } else {
            pass.set_pipeline(&self.tiled);
            pass.dispatch_workgroups(size.div_ceil(BlurTaps::TILE), size, 1);
        }
    }
}

/// The chain's module and its blur steps' layout (Rgba16Float layers).
struct BlurPipelines {
    module: wgpu::ShaderModule,
    bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
}

impl BlurPipelines {
    fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gaussian_chain"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        use crate::gpu::resources::{storage_entry, texture_entry, uniform_entry};
        let compute = wgpu::ShaderStages::COMPUTE;
        let unfiltered = wgpu::TextureSampleType::Float { filterable: false };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blur step"),
            entries: &[
                uniform_entry(0, compute),
                texture_entry(1, compute, unfiltered, false),
                texture_entry(2, compute, unfiltered, false),
                storage_entry(3, compute, HALF_FORMAT),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blur step"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        Self {
            module,
            bind_group_layout,
            layout,
        }
    }

    /// The pipeline of entry point `entry` (blur or blur_tiled).
    fn pipeline(&self, device: &wgpu::Device, entry: &str) -> wgpu::ComputePipeline {
        resources::compute_pipeline(
            device,
            entry,
            Some(&self.layout),
            &self.module,
            entry,
            &[("MAX_RADIUS", 256.0)],
        )
    }

    fn kernels(&self, device: &wgpu::Device) -> Kernels {
        Kernels {
            per_texel: self.pipeline(device, "blur"),
            tiled: self.pipeline(device, "blur_tiled"),
        }
    }
}

/// The timer's names of the chain's steps when they are timed apart (u then v per Gaussian).
const STEP_NAMES: [&str; 2 * MAX_GAUSSIANS] = [
    "chain 1 u",
    "chain 1 v",
    "chain 2 u",
    "chain 2 v",
    "chain 3 u",
    "chain 3 v",
    "chain 4 u",
    "chain 4 v",
    "chain 5 u",
    "chain 5 v",
    "chain 6 u",
    "chain 6 v",
    "chain 7 u",
    "chain 7 v",
    "chain 8 u",
    "chain 8 v",
];

/// The Gaussian chain in the atlas (compute): each Gaussian blurred from the previous one by the
/// variance increment, separably, with the stretch map correcting the widths per texel.
pub struct GaussianChain {
    kernels: Kernels,
    taps: BlurTaps,
    /// The per-texel steps at the atlas's resolution by bilinear pairs ([`BlurTaps::Linear`]).
    linear: Option<linear::LinearSteps>,
    /// Per Gaussian: whether its steps are blurred per texel ([`BlurTaps::per_texel`] at the
    /// nominal texel size [`Self::configure`] was given, in the texels it is blurred in).
    per_texel: Vec<bool>,
    /// The wide Gaussians at half resolution, when the setting and the atlas have some.
    half: Option<half::HalfResolution>,
    sum: wgpu::ComputePipeline,
    /// How many Gaussians the chain blurs.
    count: usize,
    /// The Gaussians blurred at the atlas's resolution, one layer each (those before
    /// [`Self::first_half_resolution`]; one unused layer where every Gaussian is at half
    /// resolution), rgb premultiplied by the weight in a.
    pub gaussians: wgpu::Texture,
    /// One view per full-resolution Gaussian layer.
    gaussian_layers: Vec<wgpu::TextureView>,
    /// The full-resolution layers as one array view (the composite reads it).
    pub gaussians_array: wgpu::TextureView,
    /// The stretch map blurred per Gaussian (layer i is the width source of Gaussian i).
    pub stretch_levels: wgpu::Texture,
    /// One view per stretch level.
    pub stretch_layers: Vec<wgpu::TextureView>,
    _tmp: wgpu::Texture,
    /// The full-resolution Gaussians' steps, u then v each.
    steps: Vec<wgpu::BindGroup>,
    /// The stretch levels' steps, u then v per level 1..n.
    stretch_steps: Vec<wgpu::BindGroup>,
    /// Keeps the linear sampler the weighted sum (and the bilinear pairs) hold.
    _sampler: wgpu::Sampler,
    step_buffer: wgpu::Buffer,
    sigmas_mm: Vec<f32>,
    weights: wgpu::Buffer,
    /// Σ wᵢ·Gaussianᵢ over the atlas, written by `record_weighted_sum` (measurements).
    pub weighted: wgpu::Texture,
    sum_bind_group: wgpu::BindGroup,
    size: u32,
}

/// One dispatch of the chain: step k at the atlas's resolution, the downsampling,
/// half-resolution step k.
#[derive(Clone, Copy, Debug)]
enum ChainStep {
    Full(usize),
    Down,
    Half(usize),
}

fn array_texture(device: &wgpu::Device, label: &str, size: u32, layers: u32) -> wgpu::Texture {
    array_texture_of(device, label, size, layers, HALF_FORMAT)
}

fn array_texture_of(
    device: &wgpu::Device,
    label: &str,
    size: u32,
    layers: u32,
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    resources::texture_2d(
        device,
        label,
        (size, size),
        layers,
        format,
        wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
    )
}

impl GaussianChain {
    /// `sigmas_mm[i]`: standard deviation of the increment that makes Gaussian i from i−1
    /// (from the irradiance for i = 0); the kernels and the wide Gaussians as the settings say.
    pub fn new(
        ctx: &GpuContext,
        atlas: &GeometryAtlas,
        irradiance: &wgpu::Texture,
        sigmas_mm: &[f32],
        taps: BlurTaps,
        wide: WideGaussians,
        nominal_mm_per_texel: f32,
    ) -> Self {
        let device = &ctx.device;
        let n = sigmas_mm.len().clamp(1, MAX_GAUSSIANS);
        let size = atlas.size;
        let sigmas_mm = &sigmas_mm[..n];
        let first_half = wide.first_half(sigmas_mm, size, nominal_mm_per_texel);
        // Gaussians 0..full at the atlas's resolution, the rest at half.
        let full = first_half.unwrap_or(n);
        let blur = BlurPipelines::new(device);
        let kernels = blur.kernels(device);
        let shader = &blur.module;
        let sum = resources::compute_pipeline(
            device,
            "gaussian weighted sum",
            None,
            shader,
            "weighted_sum",
            &[],
        );
        let gaussians = array_texture(device, "gaussians", size, full.max(1) as u32);
        let gaussian_layers = resources::layer_views(&gaussians, "gaussian");
        let gaussians_array = resources::array_view(&gaussians);
        let stretch_levels = array_texture(device, "stretch levels", size, n as u32);
        let stretch_layers = resources::layer_views(&stretch_levels, "stretch level");
        let tmp = array_texture(device, "blur temporary", size, 1);
        let tmp_view = tmp.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2),
            ..Default::default()
        });
        let irradiance_view = irradiance.create_view(&Default::default());
        // Clamping, bilinear: the bilinear pairs' taps and the half-resolution layers read at
        // the atlas's texels by the weighted sum.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("gaussian chain"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });

        // Uniform slots: 2 per Gaussian (u, v), then 2 per stretch level 1..n.
        let slots = 4 * n as u64;
        let step_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("blur steps"),
            size: slots * STEP_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let binder = StepBinder {
            device,
            layout: &blur.bind_group_layout,
            step_buffer: &step_buffer,
        };
        // The Gaussians' steps at the atlas's resolution: slot, source, width source, layer.
        let mut full_steps: Vec<linear::StepViews<'_>> = Vec::new();
        for i in 0..full {
            let src = if i == 0 {
                &irradiance_view
            } else {
                &gaussian_layers[i - 1]
            };
            full_steps.push((2 * i as u64, src, &stretch_layers[i], &tmp_view));
            full_steps.push((
                2 * i as u64 + 1,
                &tmp_view,
                &stretch_layers[i],
                &gaussian_layers[i],
            ));
        }
        let steps: Vec<wgpu::BindGroup> = full_steps
            .iter()
            .map(|&(slot, src, stretch, dst)| binder.bind(slot, src, stretch, dst))
            .collect();
        let linear = taps
            .linear()
            .then(|| linear::LinearSteps::new(device, shader, &binder, &sampler, &full_steps));
        // Stretch levels: level i = level i−1 blurred by increment i (its own widths).
        let mut stretch_steps = Vec::new();
        for i in 1..n {
            let base = 2 * n as u64 + 2 * i as u64;
            stretch_steps.push(binder.bind(
                base,
                &stretch_layers[i - 1],
                &stretch_layers[i - 1],
                &tmp_view,
            ));
            stretch_steps.push(binder.bind(
                base + 1,
                &tmp_view,
                &stretch_layers[i - 1],
                &stretch_layers[i],
            ));
        }

        let half = first_half.map(|first| {
            let source = match first {
                0 => &irradiance_view,
                i => &gaussian_layers[i - 1],
            };
            half::HalfResolution::new(
                device,
                &binder,
                first,
                size,
                source,
                &stretch_layers[first..],
            )
        });
        let weights = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("gaussian weights"),
            size: std::mem::size_of::<WeightsUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let weighted = resources::texture_2d(
            device,
            "weighted sum",
            (size, size),
            1,
            wgpu::TextureFormat::Rgba32Float,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        let weighted_view = weighted.create_view(&Default::default());
        // Without half-resolution Gaussians the sum reads none: the full layers stand in.
        let half_array = half
            .as_ref()
            .map_or(&gaussians_array, |h| &h.published_array);
        use wgpu::BindingResource as R;
        let sum_bind_group = resources::bind_group_at(
            device,
            "weighted sum",
            &sum.get_bind_group_layout(0),
            &[
                (4, weights.as_entire_binding()),
                (5, R::TextureView(&gaussians_array)),
                (6, R::TextureView(&weighted_view)),
                (7, R::Sampler(&sampler)),
                (12, R::TextureView(half_array)),
            ],
        );

        let chain = Self {
            kernels,
            taps,
            linear,
            per_texel: vec![taps.per_texel(0.0); n],
            half,
            sum,
            count: n,
            gaussians,
            gaussian_layers,
            gaussians_array,
            stretch_levels,
            stretch_layers,
            _tmp: tmp,
            steps,
            stretch_steps,
            _sampler: sampler,
            step_buffer,
            sigmas_mm: sigmas_mm.to_vec(),
            weights,
            weighted,
            sum_bind_group,
            size,
        };
        for i in 1..n {
            let base = 2 * n + 2 * i;
            let steps = GaussianSteps {
                sigma: chain.sigmas_mm[i],
                stretch: true,
                nominal_mm_per_texel: 1.0,
                resolution: StepResolution::FULL,
                stride_factor: 0.0,
            };
            chain.write_steps(&ctx.queue, base, &steps);
        }
        // The stretch chain runs now, and again whenever the mesh moves.
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("stretch chain"),
        });
        chain.record_stretch(&mut enc, atlas, &mut PassTimer::disabled());
        ctx.queue.submit([enc.finish()]);
        chain
    }

    /// The stretch levels from the atlas's stretch map: level 0 is the map, level i the map
    /// blurred like the irradiance up to Gaussian i (the width source of Gaussian i).
    pub fn record_stretch(
        &self,
        enc: &mut wgpu::CommandEncoder,
        atlas: &GeometryAtlas,
        timer: &mut PassTimer,
    ) {
        let size = self.size;
        enc.copy_texture_to_texture(
            atlas.stretch.as_image_copy(),
            wgpu::TexelCopyTextureInfo {
                texture: &self.stretch_levels,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: 1,
            },
        );
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("stretch chain"),
            timestamp_writes: timer.compute_writes("stretch chain"),
        });
        // Two steps per level 1..n (level i is blurred as Gaussian i is at full resolution).
        for (k, bind_group) in self.stretch_steps.iter().enumerate() {
            pass.set_bind_group(0, bind_group, &[]);
            self.kernels
                .dispatch(&mut pass, size, self.per_texel[1 + k / 2]);
        }
        // The width sources of the half-resolution Gaussians.
        if let Some(half) = &self.half {
            half.record_stretch(&mut pass);
        }
    }

    /// How many Gaussians the chain blurs.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Gaussian i's layer as the frame reads it, one view per Gaussian in order: the
    /// full-resolution layers, then the half-resolution ones published (debug views).
    pub fn layer_views(&self) -> impl Iterator<Item = &wgpu::TextureView> {
        let full = self.half.as_ref().map_or(self.count, |h| h.first);
        self.gaussian_layers[..full]
            .iter()
            .chain(self.half.iter().flat_map(|h| &h.published_layers))
    }

    /// The half-resolution Gaussians' published layers as one array view (Gaussians
    /// [`Self::first_half_resolution`].., [`HALF_RESOLUTION_FORMAT`], half the atlas's side),
    /// if the chain has any.
    pub fn half_gaussians_array(&self) -> Option<&wgpu::TextureView> {
        self.half.as_ref().map(|h| &h.published_array)
    }

    /// The half-resolution Gaussians' published layers (one a Gaussian from
    /// [`Self::first_half_resolution`] on), if any.
    pub fn half_gaussians(&self) -> Option<&wgpu::Texture> {
        self.half.as_ref().map(|h| &h.published)
    }

    /// Writes the uniforms of one Gaussian's two steps (u at `first_slot`, v after it).
    fn write_steps(&self, queue: &wgpu::Queue, first_slot: usize, gaussian: &GaussianSteps) {
        let r = gaussian.resolution;
        let side = (self.size as f32 * r.scale).round();
        for dir in 0..2u32 {
            let publishes = r.published && dir == 1;
            let words_unread = r.last && dir == 1;
            let u = StepUniform {
                params: [
                    gaussian.sigma,
                    dir as f32,
                    gaussian.stretch as u32 as f32,
                    gaussian.nominal_mm_per_texel,
                ],
                resolution: [r.scale, r.variance_left_out, side, publishes as u32 as f32],
                taps: [gaussian.stride_factor, words_unread as u32 as f32, 0.0, 0.0],
            };
            queue.write_buffer(
                &self.step_buffer,
                (first_slot as u64 + dir as u64) * STEP_STRIDE,
                bytemuck::bytes_of(&u),
            );
        }
    }

    /// Per-setting uniforms: stretch correction on or off, the nominal texel size used when off,
    /// and the profile's weights for the atlas-space sum.
    pub fn configure(
        &mut self,
        queue: &wgpu::Queue,
        use_stretch: bool,
        nominal_mm_per_texel: f32,
        weights: &[[f32; 3]],
    ) {
        // Per Gaussian where it is blurred, and the kernel by its step's nominal radius in the
        // texels it is blurred in.
        let resolutions: Vec<StepResolution> = (0..self.count())
            .map(|i| match &self.half {
                Some(half) => half.step_resolution(i),
                None => StepResolution::FULL,
            })
            .collect();
        // Per Gaussian the spacing of its taps over σ: the half-resolution blurs space them by
        // their sources' widths where the setting says (the Gaussian before: the increments so
        // far), the others take unit taps.
        let chain_factors =
            kernel::chain_stride_factors(&self.sigmas_mm, self.taps.stride_tolerance());
        let stride_factors: Vec<f32> = resolutions
            .iter()
            .zip(chain_factors)
            .map(|(r, f)| if r.published { f } else { 0.0 })
            .collect();
        // The kernel by the step's nominal radius, in taps, in the texels it is blurred in.
        let per_texel: Vec<bool> = self
            .sigmas_mm
            .iter()
            .zip(&resolutions)
            .zip(&stride_factors)
            .map(|((s, r), &f)| {
                let radius = choices::nominal_radius(s * r.scale, nominal_mm_per_texel);
                let stride = kernel::stride_at(radius as f64 / 4.0, f as f64);
                self.taps.per_texel(radius / stride as f32)
            })
            .collect();
        self.per_texel = per_texel;
        for (i, ((&s, &r), &f)) in self
            .sigmas_mm
            .iter()
            .zip(&resolutions)
            .zip(&stride_factors)
            .enumerate()
        {
            let steps = GaussianSteps {
                sigma: s,
                stretch: use_stretch,
                nominal_mm_per_texel,
                resolution: r,
                stride_factor: f,
            };
            self.write_steps(queue, 2 * i, &steps);
        }
        let mut w = WeightsUniform {
            w: [[0.0; 4]; MAX_GAUSSIANS],
            count: [
                self.count() as u32,
                self.first_half_resolution().unwrap_or(self.count()) as u32,
                0,
                0,
            ],
        };
        for (dst, src) in w.w.iter_mut().zip(weights) {
            *dst = [src[0], src[1], src[2], 0.0];
        }
        queue.write_buffer(&self.weights, 0, bytemuck::bytes_of(&w));
    }

    /// Records the blurs of every Gaussian (after the irradiance pass): one section of the
    /// frame's compute pass, or one per step where the timer times steps apart; timed, in a
    /// pass of its own (its floors are lone passes': [`super::recorder::Recorder::compute_apart`]).
    pub fn record(&self, rec: &mut super::recorder::Recorder<'_>) {
        if rec.timer().times_steps() {
            for step in self.chain_steps() {
                let name = self.step_name(step);
                self.record_step(rec.compute_apart(name), step);
            }
            return;
        }
        let pass = rec.compute_apart("gaussian chain");
        for step in self.chain_steps() {
            self.record_step(pass, step);
        }
    }

    /// The chain's dispatches in order: the steps at the atlas's resolution up to the first
    /// Gaussian at half resolution, then (if any) the downsampling and the half-resolution
    /// steps.
    fn chain_steps(&self) -> impl Iterator<Item = ChainStep> + '_ {
        let full = self.half.as_ref().map_or(self.count(), |h| h.first);
        (0..2 * full)
            .map(ChainStep::Full)
            .chain(self.half.iter().flat_map(|h| {
                std::iter::once(ChainStep::Down).chain((0..h.steps()).map(ChainStep::Half))
            }))
    }

    /// The timer's name of a step timed apart (`DERMIS_TIME_STEPS=1`).
    fn step_name(&self, step: ChainStep) -> &'static str {
        let first = self.half.as_ref().map_or(0, |h| h.first);
        match step {
            ChainStep::Full(k) => STEP_NAMES[k],
            ChainStep::Down => half::DOWN_NAME,
            ChainStep::Half(k) => half::STEP_NAMES[2 * first + k],
        }
    }

    fn record_step(&self, pass: &mut wgpu::ComputePass<'_>, step: ChainStep) {
        match (step, &self.half) {
            (ChainStep::Full(k), _) => match &self.linear {
                Some(linear) if self.per_texel[k / 2] => linear.dispatch(pass, k, self.size),
                _ => {
                    pass.set_bind_group(0, &self.steps[k], &[]);
                    self.kernels
                        .dispatch(pass, self.size, self.per_texel[k / 2]);
                }
            },
            (ChainStep::Down, Some(half)) => half.record_down(pass),
            (ChainStep::Half(k), Some(half)) => {
                half.record_step(pass, k, &self.per_texel, self.taps.columns_per_texel())
            }
            (_, None) => unreachable!("a half-resolution step without half-resolution layers"),
        }
    }

    /// The first Gaussian blurred at half resolution, if any ([`WideGaussians`]).
    pub fn first_half_resolution(&self) -> Option<usize> {
        self.half.as_ref().map(|h| h.first)
    }

    /// Σ wᵢ·Gaussianᵢ in atlas space into `weighted` (Rgba32Float), for measurement.
    pub fn record_weighted_sum(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("weighted sum"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.sum);
        pass.set_bind_group(0, &self.sum_bind_group, &[]);
        pass.dispatch_workgroups(self.size.div_ceil(8), self.size.div_ceil(8), 1);
    }
}
