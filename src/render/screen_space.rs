//! Screen-space scattering (screen_space.wgsl), the second method: the composite pass writes the
//! light entering the skin as the camera sees it, and a chain of separable Gaussian blurs in
//! screen space, each as wide in pixels as its σ in mm at that pixel's depth and slope, turns it
//! into Σ wᵢ·Gaussianᵢ; the combine pass adds the light that is not blurred (specular,
//! transmitted) and multiplies by the exit factor. Jimenez, Sundstedt & Gutierrez (2009) with the
//! depth rule of Jimenez et al. (2015); the profile, lights and specular are texture space's own.

use super::gaussian_chain::BlurTaps;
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
/// The blend of the frame's profiles per pixel: eight 8-bit weights (composite.wgsl).
pub const PROFILES_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
/// Format of the layers the blurs read and write (each blurred Gaussian, the source, the
/// temporary): the light as f16 bits and the view depth as a 16-bit code, one load a tap
/// (screen_space.wgsl).
pub const LAYER_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Uint;
/// Format of the combined frame (and of a Gaussian unpacked for a debug view).
pub const COMBINED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

const STEP_STRIDE: u64 = 256;
const MAX_GAUSSIANS: usize = super::gaussian_chain::MAX_GAUSSIANS;

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct StepUniform {
    /// sigma mm, direction (0 x / 1 y), mm per pixel at unit view depth, mm per model unit
    params: [f32; 4],
    /// The view depth of depth code 1, the depth a code step stands for, the spacing of the
    /// taps over σ ([`crate::skin::kernel::tap_stride_factor`]; 0: unit taps), unused.
    depth: [f32; 4],
}

/// Depth codes of the packed layers past "no skin" (screen_space.wgsl's DEPTH_CODES, set from
/// here).
const DEPTH_CODES: f32 = 65534.0;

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
    blur: wgpu::ComputePipeline,
    pack_source: wgpu::ComputePipeline,
    show_layer: wgpu::ComputePipeline,
    combine: wgpu::ComputePipeline,
    blur_layout: wgpu::BindGroupLayout,
    pack_layout: wgpu::BindGroupLayout,
    show_layout: wgpu::BindGroupLayout,
    combine_layout: wgpu::BindGroupLayout,
    step_buffer: wgpu::Buffer,
    combine_buffer: wgpu::Buffer,
    sigmas_mm: Vec<f32>,
    /// Per Gaussian the spacing of its taps over σ (0: unit taps; [`crate::render::gaussian_chain::BlurTaps::Strided`]).
    stride_factors: Vec<f32>,
    /// Per profile, its weights per Gaussian and channel.
    weights: Vec<Vec<[f32; 3]>>,
    output: CombineOutput,
    /// (mm per pixel at unit depth, mm per unit, the depth codes' first depth and step) last
    /// written into the steps.
    view: std::cell::Cell<Option<[f32; 4]>>,
    /// The Gaussian a debug view shows ([`Self::show_layers`]), unpacked for the tone map.
    shown: std::cell::Cell<Option<usize>>,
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
    /// Gaussian i of the chain, one layer each (not weighted; light and view depth packed,
    /// [`LAYER_FORMAT`]).
    pub gaussians: wgpu::Texture,
    /// One view per Gaussian layer.
    pub gaussian_layers: Vec<wgpu::TextureView>,
    /// The blurs' source: the light entering the skin and the view depth, packed.
    pub source: wgpu::Texture,
    /// The Gaussian a debug view shows, unpacked ([`COMBINED_FORMAT`]).
    pub shown: wgpu::Texture,
    /// Its view.
    pub shown_view: wgpu::TextureView,
    /// The combine pass's output (linear HDR): the frame, or Σ wᵢ·Gaussianᵢ when measuring.
    pub combined: wgpu::Texture,
    /// Its view.
    pub combined_view: wgpu::TextureView,
    _tmp: wgpu::Texture,
    steps: Vec<wgpu::BindGroup>,
    pack_bg: wgpu::BindGroup,
    /// Per Gaussian, its layer unpacked into `shown`.
    show_bgs: Vec<wgpu::BindGroup>,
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
    /// the light entering the skin for i = 0); the blurs space their taps by their sources'
    /// widths where `blur_taps` says ([`BlurTaps::stride_tolerance`]), else take unit taps.
    pub fn new(ctx: &GpuContext, sigmas_mm: &[f32], blur_taps: BlurTaps) -> Self {
        let device = &ctx.device;
        let n = sigmas_mm.len().clamp(1, MAX_GAUSSIANS);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("screen_space"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let unfilterable = wgpu::TextureSampleType::Float { filterable: false };
        let uint = wgpu::TextureSampleType::Uint;
        let layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let blur_layout = layout(
            "screen-space blur",
            &[
                uniform_entry(0),
                texture_entry(1, uint, false),
                storage_entry(3, LAYER_FORMAT),
            ],
        );
        let pack_layout = layout(
            "screen-space source",
            &[
                uniform_entry(0),
                texture_entry(2, unfilterable, false),
                texture_entry(4, uint, false),
                storage_entry(5, LAYER_FORMAT),
            ],
        );
        let show_layout = layout(
            "screen-space shown Gaussian",
            &[
                texture_entry(1, uint, false),
                storage_entry(10, COMBINED_FORMAT),
            ],
        );
        let combine_layout = layout(
            "screen-space combine",
            &[
                texture_entry(4, uint, false),
                uniform_entry(6),
                texture_entry(7, uint, true),
                storage_entry(8, COMBINED_FORMAT),
                texture_entry(9, uint, false),
            ],
        );
        let pipeline = |label, layout: &wgpu::BindGroupLayout, entry| {
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            let constants = [("DEPTH_CODES", DEPTH_CODES as f64)];
            resources::compute_pipeline(device, label, Some(&pl), &shader, entry, &constants)
        };
        let blur = pipeline("screen-space blur", &blur_layout, "blur");
        let pack_source = pipeline("screen-space source", &pack_layout, "pack_source");
        let show_layer = pipeline("screen-space shown Gaussian", &show_layout, "show_layer");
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
            pack_source,
            show_layer,
            combine,
            blur_layout,
            pack_layout,
            show_layout,
            combine_layout,
            step_buffer,
            combine_buffer,
            sigmas_mm: sigmas_mm.iter().take(n).copied().collect(),
            stride_factors: crate::skin::kernel::chain_stride_factors(
                &sigmas_mm[..n],
                blur_taps.stride_tolerance(),
            ),
            weights: vec![vec![[0.0; 3]; n]],
            output: CombineOutput::Frame,
            view: std::cell::Cell::new(None),
            shown: std::cell::Cell::new(None),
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
    /// in mm, on a surface facing the camera at a view depth of one model unit; `depths` the
    /// nearest and farthest view depth of the model (its bounding sphere's), which the packed
    /// layers' depth codes span.
    pub fn set_view(
        &self,
        queue: &wgpu::Queue,
        mm_per_px_at_unit_depth: f32,
        mm_per_unit: f32,
        depths: [f32; 2],
    ) {
        let step = ((depths[1] - depths[0]) / DEPTH_CODES).max(f32::MIN_POSITIVE);
        let view = [mm_per_px_at_unit_depth, mm_per_unit, depths[0], step];
        if self.view.get() == Some(view) {
            return;
        }
        self.view.set(Some(view));
        // On the stack: a moving camera writes these every frame.
        let mut bytes = [0u8; 2 * MAX_GAUSSIANS * STEP_STRIDE as usize];
        for (i, (&sigma, &stride)) in self.sigmas_mm.iter().zip(&self.stride_factors).enumerate() {
            for dir in 0..2 {
                let u = StepUniform {
                    params: [sigma, dir as f32, view[0], view[1]],
                    depth: [view[2], view[3], stride, 0.0],
                };
                let at = (2 * i + dir) * STEP_STRIDE as usize;
                bytes[at..at + std::mem::size_of::<StepUniform>()]
                    .copy_from_slice(bytemuck::bytes_of(&u));
            }
        }
        queue.write_buffer(
            &self.step_buffer,
            0,
            &bytes[..2 * self.count() * STEP_STRIDE as usize],
        );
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
        let source = make("screen-space blur source", LAYER_FORMAT, 1, storage);
        let gaussians = make("screen-space gaussians", LAYER_FORMAT, n, storage);
        let tmp = make("screen-space blur temporary", LAYER_FORMAT, 1, storage);
        let shown = make("screen-space shown gaussian", COMBINED_FORMAT, 1, storage);
        // A render attachment too: blended surfaces are drawn over it.
        let combined = make(
            "screen-space combined",
            COMBINED_FORMAT,
            1,
            storage | U::RENDER_ATTACHMENT,
        );
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let gaussian_layers = resources::layer_views(&gaussians, "screen-space gaussian");
        let gaussians_array = resources::array_view(&gaussians);
        let (irradiance_view, surface_view) = (view(&irradiance), view(&surface));
        let (source_view, shown_view) = (view(&source), view(&shown));
        let (tmp_view, combined_view) = (view(&tmp), view(&combined));
        use wgpu::BindingResource as R;
        let step_uniform = |slot: usize| {
            R::Buffer(wgpu::BufferBinding {
                buffer: &self.step_buffer,
                offset: slot as u64 * STEP_STRIDE,
                size: wgpu::BufferSize::new(std::mem::size_of::<StepUniform>() as u64),
            })
        };
        let step = |slot: usize, src: &wgpu::TextureView, dst: &wgpu::TextureView| {
            resources::bind_group_at(
                device,
                "screen-space blur step",
                &self.blur_layout,
                &[
                    (0, step_uniform(slot)),
                    (1, R::TextureView(src)),
                    (3, R::TextureView(dst)),
                ],
            )
        };
        let mut steps = Vec::with_capacity(2 * n as usize);
        for i in 0..n as usize {
            let src = match i {
                0 => &source_view,
                _ => &gaussian_layers[i - 1],
            };
            steps.push(step(2 * i, src, &tmp_view));
            steps.push(step(2 * i + 1, &tmp_view, &gaussian_layers[i]));
        }
        let pack_bg = resources::bind_group_at(
            device,
            "screen-space source",
            &self.pack_layout,
            &[
                (0, step_uniform(0)),
                (2, R::TextureView(&irradiance_view)),
                (4, R::TextureView(&surface_view)),
                (5, R::TextureView(&source_view)),
            ],
        );
        let show_bgs = gaussian_layers
            .iter()
            .map(|layer| {
                resources::bind_group_at(
                    device,
                    "screen-space shown Gaussian",
                    &self.show_layout,
                    &[
                        (1, R::TextureView(layer)),
                        (10, R::TextureView(&shown_view)),
                    ],
                )
            })
            .collect();
        let combine_bg = resources::bind_group_at(
            device,
            "screen-space combine",
            &self.combine_layout,
            &[
                (4, R::TextureView(&surface_view)),
                (6, self.combine_buffer.as_entire_binding()),
                (7, R::TextureView(&gaussians_array)),
                (8, R::TextureView(&combined_view)),
                (9, R::TextureView(&profiles_view)),
            ],
        );
        Targets {
            size,
            irradiance,
            irradiance_view,
            surface,
            surface_view,
            profiles,
            profiles_view,
            gaussians,
            gaussian_layers,
            source,
            shown,
            shown_view,
            combined,
            combined_view,
            _tmp: tmp,
            steps,
            pack_bg,
            show_bgs,
            combine_bg,
        }
    }

    /// What the frames from now on show: a debug view of Gaussian n has layer n unpacked for
    /// the tone map ([`Targets::shown`]).
    pub fn show_layers(&self, view: super::DebugView) {
        self.shown.set(match view {
            super::DebugView::Gaussian(n) if (1..=self.count()).contains(&n) => Some(n - 1),
            _ => None,
        });
    }

    /// The blurs' packed source, the blur chain, then the combine, over `targets` (filled by the
    /// composite pass), as sections of the frame's compute pass; a Gaussian unpacked where a
    /// debug view shows it ([`Self::show_layers`]).
    pub fn record(&self, rec: &mut super::recorder::Recorder<'_>, targets: &Targets) {
        let groups = (targets.size.0.div_ceil(8), targets.size.1.div_ceil(8));
        let shown = self.shown.get();
        {
            let pass = rec.compute("screen-space blur");
            pass.set_pipeline(&self.pack_source);
            pass.set_bind_group(0, &targets.pack_bg, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
            pass.set_pipeline(&self.blur);
            for bg in &targets.steps {
                pass.set_bind_group(0, bg, &[]);
                pass.dispatch_workgroups(groups.0, groups.1, 1);
            }
            if let Some(bg) = shown.and_then(|i| targets.show_bgs.get(i)) {
                pass.set_pipeline(&self.show_layer);
                pass.set_bind_group(0, bg, &[]);
                pass.dispatch_workgroups(groups.0, groups.1, 1);
            }
        }
        let pass = rec.compute("screen-space combine");
        pass.set_pipeline(&self.combine);
        pass.set_bind_group(0, &targets.combine_bg, &[]);
        pass.dispatch_workgroups(groups.0, groups.1, 1);
    }

    /// The view depth per pixel (world units; minus it where the model is drawn without
    /// scattering, 0 where the background shows) of the last frame, read back from the packed
    /// surface (for measurements).
    pub fn view_depths(
        ctx: &GpuContext,
        targets: &Targets,
    ) -> Result<Vec<f32>, crate::gpu::GpuError> {
        let bytes = crate::gpu::readback::read_texture_bytes(ctx, &targets.surface)?;
        Ok(bytes
            .chunks_exact(16)
            .map(|t| f32::from_le_bytes([t[12], t[13], t[14], t[15]]))
            .collect())
    }
}

/// The nearest and farthest view depth of a sphere (`center`, `radius`, world units) seen by
/// `view` (world to view space), the nearest kept in front of the camera.
pub fn depth_range(view: glam::Mat4, center: glam::Vec3, radius: f32) -> [f32; 2] {
    let depth = -view.transform_point3(center).z;
    let far = (depth + radius).max(1e-6);
    [(depth - radius).clamp(1e-3 * far, far), far]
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
