//! Tone mapping (ACES filmic, Narkowicz fit) and the debug views of intermediate textures, with
//! the final image's anti-aliasing (FXAA, [`crate::render::antialias`]) done in the same pass.

use super::antialias::AntiAliasing;
use crate::gpu::GpuContext;
use crate::gpu::resources::{sampler_entry, texture_entry, uniform_entry};

/// The WGSL of this pass: the tone map, then FXAA (fxaa.wgsl, which uses the tone map's bindings).
pub const SHADER: &str = concat!(include_str!("tonemap.wgsl"), include_str!("fxaa.wgsl"));

/// The tone map's uniform.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TonemapUniform {
    /// exposure, mode, scale, letterbox
    pub params: [f32; 4],
    /// xy: target size; z: 1 = apply the sRGB curve; w: 1 = over a host's image.
    pub size: [f32; 4],
    /// Anti-aliasing of the screen mode: x = 1 for FXAA, y and z its edge thresholds (relative,
    /// absolute), w its sub-pixel share.
    pub aa: [f32; 4],
}

const _: () = assert!(std::mem::size_of::<TonemapUniform>() == 48);

/// How a source is shown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SourceMode {
    /// Linear HDR screen image: exposure, ACES, sRGB.
    Screen,
    /// An atlas texture holding premultiplied rgb over a (irradiance, Gaussians), letterboxed.
    AtlasHdr,
    /// The stretch map in false colour, scaled by `scale`.
    Stretch {
        /// Multiplies the mm per texel.
        scale: f32,
    },
    /// A scalar in red, scaled.
    Scalar {
        /// Multiplies the value.
        scale: f32,
    },
    /// A screen image of values in [0, 1], shown without exposure or tone mapping.
    ScreenLinear,
}

/// The tone map and the debug views' display pass (a full-screen triangle).
pub struct TonemapPass {
    /// Without FXAA compiled in, and with it.
    pipeline: wgpu::RenderPipeline,
    pipeline_fxaa: wgpu::RenderPipeline,
    /// The screen mode in compute into a [`STORAGE_FORMAT`] image, without FXAA and with it.
    compute: wgpu::ComputePipeline,
    compute_fxaa: wgpu::ComputePipeline,
    output_layout: wgpu::BindGroupLayout,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    /// What `uniform` holds (a frame with the same settings writes nothing).
    uniform_written: crate::gpu::resources::LastWritten<TonemapUniform>,
    sampler: wgpu::Sampler,
    /// The format it writes.
    pub format: wgpu::TextureFormat,
    /// The shader applies the sRGB curve (a unorm target without sRGB).
    encode_srgb: bool,
}

/// How the tone map writes into `format`: `Ok(true)` when the shader must apply the sRGB curve
/// (8- to 16-bit unorm formats without sRGB), `Ok(false)` when the format applies it (sRGB
/// formats) or holds linear values (float formats); `Err` for formats that cannot hold a colour
/// image or that `adapter` cannot render into.
pub fn output_encoding(
    adapter: &wgpu::Adapter,
    format: wgpu::TextureFormat,
) -> Result<bool, String> {
    use wgpu::TextureFormat as F;
    let encode = match format {
        f if f.is_srgb() => false,
        F::Rgba8Unorm | F::Bgra8Unorm | F::Rgb10a2Unorm | F::Rgba16Unorm => true,
        F::Rgba16Float | F::Rgba32Float | F::Rg11b10Ufloat => false,
        other => {
            return Err(format!(
                "{other:?} cannot take a colour image; use an sRGB format (Rgba8UnormSrgb, \
                 Bgra8UnormSrgb), an 8- to 16-bit unorm RGBA format (the tone map applies the sRGB \
                 curve) or a float format (linear values)"
            ));
        }
    };
    let usages = adapter.get_texture_format_features(format).allowed_usages;
    if !usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT) {
        return Err(format!("this adapter cannot render into {format:?}"));
    }
    Ok(encode)
}

impl TonemapPass {
    /// A tone map into `format`, which [`output_encoding`] accepted (`encode_srgb` is its answer).
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat, encode_srgb: bool) -> Self {
        let device = &ctx.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("tonemap"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap"),
            entries: &[
                uniform_entry(0, stages),
                texture_entry(
                    1,
                    stages,
                    wgpu::TextureSampleType::Float { filterable: true },
                    false,
                ),
                sampler_entry(2, stages, wgpu::SamplerBindingType::Filtering),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tonemap"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        // Two pipelines of one module for each path: FXAA compiled in, or out (`WITH_FXAA`).
        let fxaa_constants = |fxaa: bool| [("WITH_FXAA", if fxaa { 1.0 } else { 0.0 })];
        let make = |label: &str, fxaa: bool| {
            let constants = fxaa_constants(fxaa);
            let options = wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pl),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_main"),
                    compilation_options: options,
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let pipeline = make("tonemap", false);
        let pipeline_fxaa = make("tonemap + fxaa", true);
        let output_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap output (compute)"),
            entries: &[crate::gpu::resources::storage_entry(
                0,
                wgpu::ShaderStages::COMPUTE,
                STORAGE_FORMAT,
            )],
        });
        let compute_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("tonemap (compute)"),
            bind_group_layouts: &[Some(&layout), Some(&output_layout)],
            immediate_size: 0,
        });
        let make_compute = |label: &str, fxaa: bool| {
            let constants = fxaa_constants(fxaa);
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(&compute_layout),
                module: &shader,
                entry_point: Some("cs_screen"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                cache: None,
            })
        };
        let compute = make_compute("tonemap (compute)", false);
        let compute_fxaa = make_compute("tonemap + fxaa (compute)", true);
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tonemap"),
            size: std::mem::size_of::<TonemapUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("tonemap"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self {
            pipeline,
            pipeline_fxaa,
            compute,
            compute_fxaa,
            output_layout,
            layout,
            uniform,
            uniform_written: Default::default(),
            sampler,
            format,
            encode_srgb,
        }
    }

    /// A bind group that shows `source` (made once per source, not per frame).
    pub fn source(&self, ctx: &GpuContext, source: &wgpu::TextureView) -> wgpu::BindGroup {
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap source"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(source),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        })
    }

    /// Whether an image of `format` can be written by the compute path (into an image of
    /// [`STORAGE_FORMAT`], copied over: `format` is it or its sRGB form).
    pub fn computes_into(format: wgpu::TextureFormat) -> bool {
        matches!(
            format,
            wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb
        )
    }

    /// The compute path's bind group over `view`, a [`STORAGE_FORMAT`] image (made once per
    /// target).
    pub fn output(&self, ctx: &GpuContext, view: &wgpu::TextureView) -> wgpu::BindGroup {
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap output"),
            layout: &self.output_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            }],
        })
    }

    /// The next draw's source mode, for a target of `size`; with `overlay`, pixels of the screen
    /// views where the model is not (alpha 0) are left as the target holds them. `aa` applies to
    /// [`SourceMode::Screen`] alone (the source must then be of the target's size). `storage`:
    /// the draw is [`Self::record_compute`]'s, into a [`STORAGE_FORMAT`] image (the sRGB curve
    /// applied in the shader for an sRGB format).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &self,
        queue: &wgpu::Queue,
        exposure: f32,
        mode: SourceMode,
        size: (u32, u32),
        overlay: bool,
        aa: AntiAliasing,
        storage: bool,
    ) {
        let (m, scale, letterbox) = match mode {
            SourceMode::Screen => (0.0, 1.0, 0.0),
            SourceMode::AtlasHdr => (1.0, 1.0, 1.0),
            SourceMode::Stretch { scale } => (2.0, scale, 1.0),
            SourceMode::Scalar { scale } => (3.0, scale, 1.0),
            SourceMode::ScreenLinear => (4.0, 1.0, 0.0),
        };
        let u = TonemapUniform {
            params: [exposure, m, scale, letterbox],
            size: [
                size.0 as f32,
                size.1 as f32,
                (self.encode_srgb || (storage && self.format.is_srgb())) as u32 as f32,
                overlay as u32 as f32,
            ],
            aa: match mode {
                SourceMode::Screen => aa.uniform(),
                _ => AntiAliasing::None.uniform(),
            },
        };
        self.uniform_written.write(queue, &self.uniform, u);
    }

    /// Records the pass into `target`, loading or clearing it as `load` says; timed as
    /// `tonemap`, or `tonemap + fxaa` where `aa` (as given to [`Self::update`]) is on.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        source: &wgpu::BindGroup,
        target: &wgpu::TextureView,
        load: wgpu::LoadOp<wgpu::Color>,
        aa: AntiAliasing,
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("tonemap"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timer.render_writes(aa.tone_map_pass_name()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(match aa {
            AntiAliasing::None => &self.pipeline,
            AntiAliasing::Fxaa => &self.pipeline_fxaa,
        });
        pass.set_bind_group(0, source, &[]);
        pass.draw(0..3, 0..1);
    }

    /// The screen mode in compute into `output` ([`Self::output`]'s bind group of a target of
    /// `size`), as [`Self::record`] would draw it with a `Load` (a section of the frame's compute
    /// pass, timed under the same names).
    pub fn record_compute(
        &self,
        rec: &mut super::recorder::Recorder<'_>,
        source: &wgpu::BindGroup,
        output: &wgpu::BindGroup,
        size: (u32, u32),
        aa: AntiAliasing,
    ) {
        let pass = rec.compute(aa.tone_map_pass_name());
        pass.set_pipeline(match aa {
            AntiAliasing::None => &self.compute,
            AntiAliasing::Fxaa => &self.compute_fxaa,
        });
        pass.set_bind_group(0, source, &[]);
        pass.set_bind_group(1, output, &[]);
        pass.dispatch_workgroups(size.0.div_ceil(8), size.1.div_ceil(8), 1);
    }
}

/// The format the compute path writes (then copied into an Rgba8Unorm or Rgba8UnormSrgb image).
pub const STORAGE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
