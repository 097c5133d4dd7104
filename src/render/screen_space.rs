//! Screen-space scattering (screen_space.wgsl), the second method: the composite pass writes the
//! light entering the skin as the camera sees it, and a chain of separable Gaussian blurs in
//! screen space, each as wide in pixels as its σ in mm at that pixel's depth and slope, turns it
//! into Σ wᵢ·Gaussianᵢ; the combine pass adds the light that is not blurred (specular,
//! transmitted) and multiplies by the exit factor. Jimenez, Sundstedt & Gutierrez (2009) with the
//! depth rule of Jimenez et al. (2015); the profile, lights and specular are texture space's own.

use crate::gpu::{GpuContext, resources};

/// The WGSL of this pass: the blur kernel shared with texture space, then screen_space.wgsl.
pub const SHADER: &str = concat!(
    include_str!("blur_kernel.wgsl"),
    "\n",
    include_str!("screen_space.wgsl")
);

/// Format of the light entering the skin per pixel.
pub const IRRADIANCE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The unblurred light and the exit factor as f16 pairs, and the view depth as f32 bits (the
/// blurs compare depths to a fraction of a millimetre): composite.wgsl's pack_screen_surface.
pub const SURFACE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// The view depth alone, for the blurs (4 bytes a tap instead of the packed 16).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The blend of the frame's profiles per pixel: eight 8-bit weights (composite.wgsl).
pub const PROFILES_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
/// Format of each blurred Gaussian layer.
pub const GAUSSIAN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

const STEP_STRIDE: u64 = 256;
const MAX_GAUSSIANS: usize = super::gaussian_chain::MAX_GAUSSIANS;

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct StepUniform {
    /// sigma mm, direction (0 x / 1 y), mm per pixel at unit view depth, mm per model unit
    params: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct CombineUniform {
    /// profiles[k][i]: profile k's weight of Gaussian i per channel.
    profiles: [[[f32; 4]; MAX_GAUSSIANS]; MAX_PROFILES],
    /// Gaussian count, output (0 the frame, 1 Σ wᵢ·Gaussianᵢ alone), profile count
    count: [u32; 4],
}
const MAX_PROFILES: usize = crate::scene::materials::MAX_PROFILES;

/// What the combine pass writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CombineOutput {
    /// Direct light + Σ wᵢ·Gaussianᵢ × exit factor: the frame.
    Frame,
    /// Σ wᵢ·Gaussianᵢ alone: the scattered light entering the skin (what the reference and
    /// measure-profile compare).
    Scattered,
}

/// The pipelines and the per-Gaussian widths; built once per renderer.
pub struct ScreenSpaceScattering {
    /// The blur over the skin's pixels only (the frame's).
    blur: wgpu::ComputePipeline,
    /// The blur writing every pixel (WHOLE_LAYERS: for the debug views of the Gaussians).
    blur_whole: wgpu::ComputePipeline,
    extract_depth: wgpu::ComputePipeline,
    combine: wgpu::ComputePipeline,
    blur_layout: wgpu::BindGroupLayout,
    depth_layout: wgpu::BindGroupLayout,
    combine_layout: wgpu::BindGroupLayout,
    step_buffer: wgpu::Buffer,
    combine_buffer: wgpu::Buffer,
    sigmas_mm: Vec<f32>,
    /// Per profile, its weights per Gaussian and channel.
    weights: Vec<Vec<[f32; 3]>>,
    output: CombineOutput,
    /// (mm per pixel at unit depth, mm per unit) last written into the steps.
    view: std::cell::Cell<Option<[f32; 2]>>,
    /// Whether the blurs write every pixel, not only the skin's ([`Self::show_layers`]).
    whole_layers: std::cell::Cell<bool>,
}

/// Everything that has the size of the screen.
pub struct Targets {
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// The light entering the skin per pixel, to be blurred.
    pub irradiance: wgpu::Texture,
    /// Its view.
    pub irradiance_view: wgpu::TextureView,
    /// composite.wgsl's packed surface: unblurred light, exit factor, view depth.
    pub surface: wgpu::Texture,
    /// Its view.
    pub surface_view: wgpu::TextureView,
    /// The blend of the frame's profiles per pixel ([`PROFILES_FORMAT`]).
    pub profiles: wgpu::Texture,
    /// Its view.
    pub profiles_view: wgpu::TextureView,
    /// View depth per pixel (model units, 0 off the skin), unpacked from `surface` each frame.
    pub view_depth: wgpu::Texture,
    /// Gaussian i of the chain, one layer each (not weighted).
    pub gaussians: wgpu::Texture,
    /// One view per Gaussian layer.
    pub gaussian_layers: Vec<wgpu::TextureView>,
    /// The combine pass's output (linear HDR): the frame, or Σ wᵢ·Gaussianᵢ when measuring.
    pub combined: wgpu::Texture,
    /// Its view.
    pub combined_view: wgpu::TextureView,
    _tmp: wgpu::Texture,
    steps: Vec<wgpu::BindGroup>,
    depth_bg: wgpu::BindGroup,
    combine_bg: wgpu::BindGroup,
}

const COMPUTE: wgpu::ShaderStages = wgpu::ShaderStages::COMPUTE;

fn texture_entry(
    binding: u32,
    sample: wgpu::TextureSampleType,
    array: bool,
) -> wgpu::BindGroupLayoutEntry {
    resources::texture_entry(binding, COMPUTE, sample, array)
}

fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    resources::uniform_entry(binding, COMPUTE)
}

fn storage_entry(binding: u32, format: wgpu::TextureFormat) -> wgpu::BindGroupLayoutEntry {
    resources::storage_entry(binding, COMPUTE, format)
}

impl ScreenSpaceScattering {
    /// `sigmas_mm[i]`: standard deviation of the increment that makes Gaussian i from i−1 (from
    /// the light entering the skin for i = 0).
    pub fn new(ctx: &GpuContext, sigmas_mm: &[f32]) -> Self {
        let device = &ctx.device;
        let n = sigmas_mm.len().clamp(1, MAX_GAUSSIANS);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("screen_space"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let unfilterable = wgpu::TextureSampleType::Float { filterable: false };
        let blur_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("screen-space blur"),
            entries: &[
                uniform_entry(0),
                texture_entry(1, unfilterable, false),
                texture_entry(2, unfilterable, false),
                storage_entry(3, GAUSSIAN_FORMAT),
            ],
        });
        let depth_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("screen-space view depth"),
            entries: &[
                texture_entry(4, wgpu::TextureSampleType::Uint, false),
                storage_entry(5, DEPTH_FORMAT),
            ],
        });
        let combine_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("screen-space combine"),
            entries: &[
                texture_entry(4, wgpu::TextureSampleType::Uint, false),
                uniform_entry(6),
                texture_entry(7, unfilterable, true),
                storage_entry(8, GAUSSIAN_FORMAT),
                texture_entry(9, wgpu::TextureSampleType::Uint, false),
            ],
        });
        let pipeline_with = |label, layout: &wgpu::BindGroupLayout, entry, constants| {
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            resources::compute_pipeline(device, label, Some(&pl), &shader, entry, constants)
        };
        let pipeline = |label, layout, entry| pipeline_with(label, layout, entry, &[]);
        let blur = pipeline("screen-space blur", &blur_layout, "blur");
        let blur_whole = pipeline_with(
            "screen-space blur (every pixel)",
            &blur_layout,
            "blur",
            &[("WHOLE_LAYERS", 1.0)],
        );
        let extract_depth = pipeline("screen-space view depth", &depth_layout, "extract_depth");
        let combine = pipeline("screen-space combine", &combine_layout, "combine");
        let step_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("screen-space steps"),
            size: 2 * n as u64 * STEP_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let combine_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("screen-space combine"),
            size: std::mem::size_of::<CombineUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            blur,
            blur_whole,
            extract_depth,
            combine,
            blur_layout,
            depth_layout,
            combine_layout,
            step_buffer,
            combine_buffer,
            sigmas_mm: sigmas_mm.iter().take(n).copied().collect(),
            weights: vec![vec![[0.0; 3]; n]],
            output: CombineOutput::Frame,
            view: std::cell::Cell::new(None),
            whole_layers: std::cell::Cell::new(false),
        }
    }

    /// How many Gaussians are blurred.
    pub fn count(&self) -> usize {
        self.sigmas_mm.len()
    }

    /// Each profile's weights per Gaussian and channel (the renderer's own first; at most
    /// [`crate::scene::materials::MAX_PROFILES`]).
    pub fn configure(&mut self, queue: &wgpu::Queue, profiles: &[Vec<[f32; 3]>]) {
        self.weights = profiles.iter().take(MAX_PROFILES).cloned().collect();
        self.write_combine(queue);
    }

    /// What the combine pass writes from now on.
    pub fn set_output(&mut self, queue: &wgpu::Queue, output: CombineOutput) {
        self.output = output;
        self.write_combine(queue);
    }

    fn write_combine(&self, queue: &wgpu::Queue) {
        let output = self.output;
        let mut u = CombineUniform {
            profiles: [[[0.0; 4]; MAX_GAUSSIANS]; MAX_PROFILES],
            count: [
                self.count() as u32,
                (output == CombineOutput::Scattered) as u32,
                self.weights.len() as u32,
                0,
            ],
        };
        for (profile, weights) in u.profiles.iter_mut().zip(&self.weights) {
            for (dst, w) in profile.iter_mut().zip(weights) {
                *dst = [w[0], w[1], w[2], 0.0];
            }
        }
        queue.write_buffer(&self.combine_buffer, 0, bytemuck::bytes_of(&u));
    }

    /// The widths of the blurs follow the camera: `mm_per_px_at_unit_depth` is the size of a pixel,
    /// in mm, on a surface facing the camera at a view depth of one model unit.
    pub fn set_view(&self, queue: &wgpu::Queue, mm_per_px_at_unit_depth: f32, mm_per_unit: f32) {
        let view = [mm_per_px_at_unit_depth, mm_per_unit];
        if self.view.get() == Some(view) {
            return;
        }
        self.view.set(Some(view));
        let mut bytes = vec![0u8; (2 * self.count()) * STEP_STRIDE as usize];
        for (i, &sigma) in self.sigmas_mm.iter().enumerate() {
            for dir in 0..2 {
                let u = StepUniform {
                    params: [sigma, dir as f32, view[0], view[1]],
                };
                let at = (2 * i + dir) * STEP_STRIDE as usize;
                bytes[at..at + 16].copy_from_slice(bytemuck::bytes_of(&u));
            }
        }
        queue.write_buffer(&self.step_buffer, 0, &bytes);
    }

    /// The screen-size textures and the bind groups over them.
    pub fn targets(&self, ctx: &GpuContext, size: (u32, u32)) -> Targets {
        let device = &ctx.device;
        let make = |label, format, layers, usage| {
            resources::texture_2d(device, label, size, layers, format, usage)
        };
        use wgpu::TextureUsages as U;
        // Storage: the visibility buffer's compute shading writes the first three.
        let attachment = U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::STORAGE_BINDING;
        let irradiance = make(
            "screen-space irradiance",
            IRRADIANCE_FORMAT,
            1,
            attachment | U::COPY_DST | U::COPY_SRC,
        );
        let surface = make(
            "screen-space surface",
            SURFACE_FORMAT,
            1,
            attachment | U::COPY_SRC,
        );
        let profiles = make(
            "screen-space profiles",
            PROFILES_FORMAT,
            1,
            attachment | U::COPY_SRC,
        );
        let profiles_view = profiles.create_view(&Default::default());
        let n = self.count() as u32;
        let storage = U::STORAGE_BINDING | U::TEXTURE_BINDING | U::COPY_SRC;
        let view_depth = make("view depth", DEPTH_FORMAT, 1, storage);
        let gaussians = make("screen-space gaussians", GAUSSIAN_FORMAT, n, storage);
        let tmp = make("screen-space blur temporary", GAUSSIAN_FORMAT, 1, storage);
        // A render attachment too: blended surfaces are drawn over it.
        let combined = make(
            "screen-space combined",
            GAUSSIAN_FORMAT,
            1,
            storage | U::RENDER_ATTACHMENT,
        );
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let gaussian_layers = resources::layer_views(&gaussians, "screen-space gaussian");
        let gaussians_array = resources::array_view(&gaussians);
        let (irradiance_view, surface_view) = (view(&irradiance), view(&surface));
        let view_depth_view = view(&view_depth);
        let (tmp_view, combined_view) = (view(&tmp), view(&combined));
        let step = |slot: usize, src: &wgpu::TextureView, dst: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("screen-space blur step"),
                layout: &self.blur_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &self.step_buffer,
                            offset: slot as u64 * STEP_STRIDE,
                            size: wgpu::BufferSize::new(16),
                        }),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(src),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(&view_depth_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(dst),
                    },
                ],
            })
        };
        let mut steps = Vec::with_capacity(2 * n as usize);
        for i in 0..n as usize {
            let src = if i == 0 {
                &irradiance_view
            } else {
                &gaussian_layers[i - 1]
            };
            steps.push(step(2 * i, src, &tmp_view));
            steps.push(step(2 * i + 1, &tmp_view, &gaussian_layers[i]));
        }
        let combine_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("screen-space combine"),
            layout: &self.combine_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&surface_view),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: self.combine_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: wgpu::BindingResource::TextureView(&gaussians_array),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: wgpu::BindingResource::TextureView(&combined_view),
                },
                wgpu::BindGroupEntry {
                    binding: 9,
                    resource: wgpu::BindingResource::TextureView(&profiles_view),
                },
            ],
        });
        let depth_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("screen-space view depth"),
            layout: &self.depth_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&surface_view),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&view_depth_view),
                },
            ],
        });
        Targets {
            size,
            irradiance,
            irradiance_view,
            surface,
            surface_view,
            profiles,
            profiles_view,
            view_depth,
            gaussians,
            gaussian_layers,
            combined,
            combined_view,
            _tmp: tmp,
            steps,
            depth_bg,
            combine_bg,
        }
    }

    /// What the frames from now on show: a debug view of the Gaussians has the blurs write
    /// every pixel of the layers; any other view, the skin's only (nothing else reads the rest).
    pub fn show_layers(&self, view: super::DebugView) {
        self.whole_layers
            .set(matches!(view, super::DebugView::Gaussian(_)));
    }

    /// The view depth, the blur chain, then the combine pass, over `targets` (filled by the
    /// composite pass). The Gaussian layers are written over the skin only, unless a debug view
    /// shows them ([`Self::show_layers`]).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &Targets,
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        let groups = (targets.size.0.div_ceil(8), targets.size.1.div_ceil(8));
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("screen-space blur"),
                timestamp_writes: timer.compute_writes("screen-space blur"),
            });
            pass.set_pipeline(&self.extract_depth);
            pass.set_bind_group(0, &targets.depth_bg, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
            pass.set_pipeline(match self.whole_layers.get() {
                true => &self.blur_whole,
                false => &self.blur,
            });
            for bg in &targets.steps {
                pass.set_bind_group(0, bg, &[]);
                pass.dispatch_workgroups(groups.0, groups.1, 1);
            }
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("screen-space combine"),
            timestamp_writes: timer.compute_writes("screen-space combine"),
        });
        pass.set_pipeline(&self.combine);
        pass.set_bind_group(0, &targets.combine_bg, &[]);
        pass.dispatch_workgroups(groups.0, groups.1, 1);
    }
}

/// mm of a surface facing the camera per pixel, at a view depth of one model unit.
pub fn mm_per_px_at_unit_depth(fov_y_deg: f32, height: u32, mm_per_unit: f32) -> f32 {
    mm_per_px_for((0.5 * fov_y_deg.to_radians()).tan(), height, mm_per_unit)
}

/// The same from a projection's tan(fov_y / 2), at a view depth of one world unit.
pub fn mm_per_px_for(tan_half_fov_y: f32, height: u32, mm_per_unit: f32) -> f32 {
    2.0 * tan_half_fov_y / height.max(1) as f32 * mm_per_unit
}

/// The clear value of the packed surface target (an integer format takes the clear colour's
/// components as integers): the background as the unblurred light, no exit factor, no skin.
pub fn packed_background(background: [f32; 3]) -> [f64; 4] {
    let pair = |a: f32, b: f32| {
        (half::f16::from_f32(a).to_bits() as u32
            | ((half::f16::from_f32(b).to_bits() as u32) << 16)) as f64
    };
    [
        pair(background[0], background[1]),
        pair(background[2], 0.0),
        0.0,
        0.0,
    ]
}
