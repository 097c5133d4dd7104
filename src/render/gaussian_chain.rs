//! The Gaussian chain: Gaussian i is Gaussian i−1 blurred by the variance increment
//! vᵢ − vᵢ₋₁ (G(a) ∗ G(b) = G(a + b)), separably along u then v, in compute, with a width per
//! texel from the stretch map. The stretch maps are blurred by the same chain once per mesh.

use super::atlas::{GeometryAtlas, HALF_FORMAT};
use crate::gpu::timing::PassTimer;
use crate::gpu::{GpuContext, resources};

/// The WGSL of this pass: the blur kernel shared with screen space, then gaussian_chain.wgsl.
pub const SHADER: &str = concat!(
    include_str!("blur_kernel.wgsl"),
    "\n",
    include_str!("gaussian_chain.wgsl")
);

/// Most Gaussians a profile may have on the GPU.
pub const MAX_GAUSSIANS: usize = 8;
/// Uniform entries sit at this stride (the minimum uniform offset alignment).
const STEP_STRIDE: u64 = 256;

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct StepUniform {
    /// sigma mm, direction (0 u / 1 v), use stretch, nominal mm per texel
    params: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct WeightsUniform {
    w: [[f32; 4]; MAX_GAUSSIANS],
    count: [u32; 4],
}

struct Step {
    bind_group: wgpu::BindGroup,
}

/// How a blur step reads its taps: one texel per invocation loading every tap from the texture
/// (`blur`), runs of 256 texels per workgroup read once into workgroup memory (`blur_tiled`), or
/// per step by its width (the default): [`super::RenderSettings::blur_taps`]. The kernels give
/// the same result. The `dermis` command reads `DERMIS_BLUR=texel|tiled|auto|auto:R` into it,
/// for benchmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlurTaps {
    /// Every tap loaded from the texture by each invocation.
    PerTexel,
    /// Runs of texels read once into workgroup memory.
    Tiled,
    /// Per step: per texel where the step's nominal radius (4σ at the atlas's mean texel size)
    /// is at most `texel_radius` texels, tiled where it is wider (on the H100 the per-texel
    /// kernel is the faster for narrow blurs, the tiled one for wide ones; 8 measured best of
    /// 8, 16, 32 on the H100: docs/PERFORMANCE.md).
    Auto {
        /// The widest nominal radius, in texels, blurred per texel.
        texel_radius: u32,
    },
}

impl Default for BlurTaps {
    fn default() -> Self {
        BlurTaps::Auto {
            texel_radius: Self::AUTO_TEXEL_RADIUS,
        }
    }
}

impl BlurTaps {
    /// Texels per workgroup along the blur (blur_tiled's TILE).
    const TILE: u32 = 256;
    /// [`BlurTaps::Auto`]'s default widest per-texel radius.
    pub const AUTO_TEXEL_RADIUS: u32 = 8;

    /// `DERMIS_BLUR=texel|tiled|auto|auto:R` (R: the widest per-texel radius), else the default
    /// (the command line's switch; the library itself reads no environment).
    pub fn from_env() -> Self {
        match std::env::var("DERMIS_BLUR").as_deref() {
            Ok("texel") => BlurTaps::PerTexel,
            Ok("tiled") => BlurTaps::Tiled,
            Ok(v) if v.starts_with("auto:") => match v[5..].parse() {
                Ok(texel_radius) => BlurTaps::Auto { texel_radius },
                Err(_) => BlurTaps::default(),
            },
            _ => BlurTaps::default(),
        }
    }

    /// Whether a step of nominal radius `radius` texels is blurred per texel.
    fn per_texel(self, radius: f32) -> bool {
        match self {
            BlurTaps::PerTexel => true,
            BlurTaps::Tiled => false,
            BlurTaps::Auto { texel_radius } => radius <= texel_radius as f32,
        }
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
    /// Per Gaussian: whether its steps are blurred per texel ([`BlurTaps::per_texel`] at the
    /// nominal texel size [`Self::configure`] was given).
    per_texel: Vec<bool>,
    sum: wgpu::ComputePipeline,
    /// All Gaussians, one layer each, rgb premultiplied by the weight in a.
    pub gaussians: wgpu::Texture,
    /// One view per Gaussian layer (debug views).
    pub gaussian_layers: Vec<wgpu::TextureView>,
    /// All Gaussian layers as one array view (the composite reads it).
    pub gaussians_array: wgpu::TextureView,
    /// The stretch map blurred per Gaussian (layer i is the width source of Gaussian i).
    pub stretch_levels: wgpu::Texture,
    /// One view per stretch level.
    pub stretch_layers: Vec<wgpu::TextureView>,
    _tmp: wgpu::Texture,
    steps: Vec<Step>,
    step_buffer: wgpu::Buffer,
    sigmas_mm: Vec<f32>,
    weights: wgpu::Buffer,
    /// Σ wᵢ·Gaussianᵢ over the atlas, written by `record_weighted_sum` (measurements).
    pub weighted: wgpu::Texture,
    sum_bind_group: wgpu::BindGroup,
    size: u32,
}

fn array_texture(device: &wgpu::Device, label: &str, size: u32, layers: u32) -> wgpu::Texture {
    resources::texture_2d(
        device,
        label,
        (size, size),
        layers,
        HALF_FORMAT,
        wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
    )
}

impl GaussianChain {
    /// `sigmas_mm[i]`: standard deviation of the increment that makes Gaussian i from i−1
    /// (from the irradiance for i = 0).
    pub fn new(
        ctx: &GpuContext,
        atlas: &GeometryAtlas,
        irradiance: &wgpu::Texture,
        sigmas_mm: &[f32],
        taps: BlurTaps,
    ) -> Self {
        let device = &ctx.device;
        let n = sigmas_mm.len().clamp(1, MAX_GAUSSIANS) as u32;
        let size = atlas.size;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gaussian_chain"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let max_radius = [("MAX_RADIUS", 256.0)];
        use crate::gpu::resources::texture_entry;
        let compute = wgpu::ShaderStages::COMPUTE;
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blur step"),
            entries: &[
                crate::gpu::resources::uniform_entry(0, compute),
                texture_entry(
                    1,
                    compute,
                    wgpu::TextureSampleType::Float { filterable: false },
                    false,
                ),
                texture_entry(
                    2,
                    compute,
                    wgpu::TextureSampleType::Float { filterable: false },
                    false,
                ),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: compute,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba16Float,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let blur_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blur step"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let kernel = |entry| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&blur_layout),
                module: &shader,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &max_radius,
                    ..Default::default()
                },
                cache: None,
            })
        };
        let kernels = Kernels {
            per_texel: kernel("blur"),
            tiled: kernel("blur_tiled"),
        };
        let sum = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("gaussian weighted sum"),
            layout: None,
            module: &shader,
            entry_point: Some("weighted_sum"),
            compilation_options: Default::default(),
            cache: None,
        });
        let gaussians = array_texture(device, "gaussians", size, n);
        let gaussian_layers = resources::layer_views(&gaussians, "gaussian");
        let gaussians_array = resources::array_view(&gaussians);
        let stretch_levels = array_texture(device, "stretch levels", size, n);
        let stretch_layers = resources::layer_views(&stretch_levels, "stretch level");
        let tmp = array_texture(device, "blur temporary", size, 1);
        let tmp_view = tmp.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2),
            ..Default::default()
        });
        let irradiance_view = irradiance.create_view(&Default::default());

        // Uniform slots: 2 per Gaussian (u, v), then 2 per stretch level 1..n.
        let slots = 4 * n as u64;
        let step_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("blur steps"),
            size: slots * STEP_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let make = |slot: u64,
                    src: &wgpu::TextureView,
                    stretch: &wgpu::TextureView,
                    dst: &wgpu::TextureView| Step {
            bind_group: device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("blur step"),
                layout: &bgl,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &step_buffer,
                            offset: slot * STEP_STRIDE,
                            size: wgpu::BufferSize::new(16),
                        }),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(src),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(stretch),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(dst),
                    },
                ],
            }),
        };
        let mut steps = Vec::new();
        for i in 0..n as usize {
            let src = if i == 0 {
                &irradiance_view
            } else {
                &gaussian_layers[i - 1]
            };
            steps.push(make(2 * i as u64, src, &stretch_layers[i], &tmp_view));
            steps.push(make(
                2 * i as u64 + 1,
                &tmp_view,
                &stretch_layers[i],
                &gaussian_layers[i],
            ));
        }
        // Stretch levels: level i = level i−1 blurred by increment i (its own widths).
        for i in 1..n as usize {
            let base = 2 * n as u64 + 2 * i as u64;
            steps.push(make(
                base,
                &stretch_layers[i - 1],
                &stretch_layers[i - 1],
                &tmp_view,
            ));
            steps.push(make(
                base + 1,
                &tmp_view,
                &stretch_layers[i - 1],
                &stretch_layers[i],
            ));
        }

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
        let sum_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("weighted sum"),
            layout: &sum.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: weights.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&gaussians_array),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: wgpu::BindingResource::TextureView(&weighted_view),
                },
            ],
        });

        let chain = Self {
            kernels,
            taps,
            per_texel: vec![taps.per_texel(0.0); n as usize],
            sum,
            gaussians,
            gaussian_layers,
            gaussians_array,
            stretch_levels,
            stretch_layers,
            _tmp: tmp,
            steps,
            step_buffer,
            sigmas_mm: sigmas_mm.iter().take(n as usize).copied().collect(),
            weights,
            weighted,
            sum_bind_group,
            size,
        };
        for i in 1..n as usize {
            let base = 2 * n as usize + 2 * i;
            chain.write_step(&ctx.queue, base, chain.sigmas_mm[i], 0, true, 1.0);
            chain.write_step(&ctx.queue, base + 1, chain.sigmas_mm[i], 1, true, 1.0);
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
        let (n, size) = (self.count(), self.size);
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
        // Stretch steps follow the 2n Gaussian steps, two per level 1..n (level i is blurred as
        // Gaussian i was).
        for i in 1..n {
            let first = 2 * n + 2 * (i - 1);
            for s in [first, first + 1] {
                pass.set_bind_group(0, &self.steps[s].bind_group, &[]);
                self.kernels.dispatch(&mut pass, size, self.per_texel[i]);
            }
        }
    }

    /// How many Gaussians the chain blurs.
    pub fn count(&self) -> usize {
        self.gaussian_layers.len()
    }

    fn write_step(
        &self,
        queue: &wgpu::Queue,
        slot: usize,
        sigma: f32,
        dir: u32,
        stretch: bool,
        nominal: f32,
    ) {
        let u = StepUniform {
            params: [sigma, dir as f32, stretch as u32 as f32, nominal],
        };
        queue.write_buffer(
            &self.step_buffer,
            slot as u64 * STEP_STRIDE,
            bytemuck::bytes_of(&u),
        );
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
        // The kernel per Gaussian, by its step's nominal radius in texels.
        let per_texel: Vec<bool> = self
            .sigmas_mm
            .iter()
            .map(|s| {
                self.taps
                    .per_texel(4.0 * s / nominal_mm_per_texel.max(1e-6))
            })
            .collect();
        self.per_texel = per_texel;
        for (i, &s) in self.sigmas_mm.iter().enumerate() {
            self.write_step(queue, 2 * i, s, 0, use_stretch, nominal_mm_per_texel);
            self.write_step(queue, 2 * i + 1, s, 1, use_stretch, nominal_mm_per_texel);
        }
        let mut w = WeightsUniform {
            w: [[0.0; 4]; MAX_GAUSSIANS],
            count: [self.count() as u32, 0, 0, 0],
        };
        for (dst, src) in w.w.iter_mut().zip(weights) {
            *dst = [src[0], src[1], src[2], 0.0];
        }
        queue.write_buffer(&self.weights, 0, bytemuck::bytes_of(&w));
    }

    /// Records the blurs of every Gaussian (after the irradiance pass): one pass, or one per step
    /// where the timer times steps apart.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        let steps = &self.steps[..2 * self.count()];
        if timer.times_steps() {
            for (k, s) in steps.iter().enumerate() {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(STEP_NAMES[k]),
                    timestamp_writes: timer.compute_writes(STEP_NAMES[k]),
                });
                pass.set_bind_group(0, &s.bind_group, &[]);
                self.kernels
                    .dispatch(&mut pass, self.size, self.per_texel[k / 2]);
            }
            return;
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("gaussian chain"),
            timestamp_writes: timer.compute_writes("gaussian chain"),
        });
        for (k, s) in steps.iter().enumerate() {
            pass.set_bind_group(0, &s.bind_group, &[]);
            self.kernels
                .dispatch(&mut pass, self.size, self.per_texel[k / 2]);
        }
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
