//! Final pass in screen space (composite.wgsl): scattered diffuse, post-scatter albedo, ρdt on the
//! way out, KSK specular; into a linear HDR target. For screen-space scattering the same pass
//! writes what the screen-space blurs need instead (see `Outputs`).

use super::gpu_mesh::{
    DepthMode, DrawPass, GpuMesh, begin_mesh_pass, cleared_color, color_target,
    culled_mesh_pipeline, depth_attachment,
};
use super::screen_space;
use crate::gpu::GpuContext;

/// The composite's WGSL as a module of its own holds it: `$before`, the shared declarations of
/// common.wgsl, the standard materials' BRDF (standard.wgsl), composite.wgsl, then `$after` (how
/// the module reads the material maps, and its entries). This pass and the visibility buffer's
/// (visibility.rs) build their modules with it.
macro_rules! composite_wgsl {
    ($before:expr; $after:expr) => {
        concat!(
            $before,
            include_str!("ordered_bits.wgsl"),
            "\n",
            include_str!("common.wgsl"),
            "\n",
            include_str!("standard.wgsl"),
            "\n",
            include_str!("composite.wgsl"),
            "\n",
            $after
        )
    };
}
pub(super) use composite_wgsl;

/// The WGSL of this pass: `composite_wgsl!`, with its fragment entries reading the material
/// maps by the rasteriser's derivatives (material_sample.wgsl).
pub const SHADER: &str = composite_wgsl!(""; include_str!("material_sample.wgsl"));

/// Format of the linear HDR image (alpha: the model's coverage).
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Format of the depth buffer dermis draws against (its own, or a host's).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The screen pass: the depth pre-pass, then each pixel shaded from the atlases (texture space) or
/// written for the screen-space blurs, with the environment as background where asked.
pub struct CompositePass {
    /// The depth pre-pass: both faces, front faces only, and alpha-masked (with holes).
    depth_pipelines: Pipelines,
    /// Texture space's shading.
    pipelines: Pipelines,
    gaussians_bg: wgpu::BindGroup,
    /// Screen space's.
    screen_space_pipelines: Pipelines,
    /// Blended surfaces, over the scattered frame.
    blend_pipeline: wgpu::RenderPipeline,
    /// The irradiance atlas as a one-layer array: where transmitted light is read from when the
    /// scattering happens in screen space.
    irradiance_bg: wgpu::BindGroup,
    /// The environment behind the model, for each method's targets.
    background_pipeline: wgpu::RenderPipeline,
    background_screen_space_pipeline: wgpu::RenderPipeline,
    /// The layout of group 2 (the Gaussians, or the irradiance as one layer).
    pub(super) gaussians_layout: wgpu::BindGroupLayout,
}

/// One pipeline per [`DrawPass`] of the opaque surfaces.
struct Pipelines {
    both_faces: wgpu::RenderPipeline,
    front_faces: wgpu::RenderPipeline,
    masked: wgpu::RenderPipeline,
}

impl Pipelines {
    fn new(make: impl Fn(Option<wgpu::Face>, bool) -> wgpu::RenderPipeline) -> Self {
        Pipelines {
            both_faces: make(None, false),
            front_faces: make(Some(wgpu::Face::Back), false),
            masked: make(None, true),
        }
    }

    /// Every opaque draw with its pipeline (materials in group 1 where `materials`).
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, mesh: &GpuMesh, materials: bool) {
        let group = materials.then_some(1);
        for (pipeline, which) in [
            (&self.both_faces, DrawPass::Opaque),
            (&self.front_faces, DrawPass::OpaqueCulled),
            (&self.masked, DrawPass::Masked),
        ] {
            if mesh.has(which) {
                pass.set_pipeline(pipeline);
                // The masked pre-pass samples the albedo's alpha.
                let group = group.or((which == DrawPass::Masked).then_some(1));
                mesh.draw_where(pass, group, |d| d.pass == which);
            }
        }
    }
}

/// A full-screen triangle at the far plane, drawn where the depth is still the cleared far.
fn make_background_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    entry: &str,
    targets: &[Option<wgpu::ColorTargetState>],
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("background"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_background"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Equal),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Where the composite pass writes.
/// The depth the model is drawn against.
#[derive(Clone, Copy)]
pub enum Depth<'a> {
    /// The renderer's own, cleared first.
    Own(&'a wgpu::TextureView),
    /// The host's: what it holds hides the model, and the model's depth is written into it.
    Host(&'a wgpu::TextureView),
}

impl<'a> Depth<'a> {
    /// The view, and whether it is the host's (kept as it is, not cleared).
    pub fn view(self) -> (&'a wgpu::TextureView, bool) {
        match self {
            Depth::Own(view) => (view, false),
            Depth::Host(view) => (view, true),
        }
    }
}

/// What the composite pass writes.
pub enum Outputs<'a> {
    /// Texture-space diffusion: the shaded frame, linear HDR.
    TextureSpace {
        /// A view of the HDR image.
        hdr: &'a wgpu::TextureView,
    },
    /// Screen-space scattering: the light entering the skin, and packed together the light that
    /// is not blurred, the exit factor and the view depth (formats in [`screen_space`]); the
    /// background colour goes into the packed target.
    ScreenSpace {
        /// Screen-space scattering's targets.
        targets: &'a screen_space::Targets,
    },
}

impl CompositePass {
    /// The pipelines, for meshes laid out as `mesh`, the chain's Gaussians (`gaussians` at the
    /// atlas's resolution, `half_gaussians` the ones at half, if any) and the irradiance.
    pub fn new(
        ctx: &GpuContext,
        frame_layout: &wgpu::BindGroupLayout,
        mesh: &GpuMesh,
        gaussians: &wgpu::TextureView,
        half_gaussians: Option<&wgpu::TextureView>,
        irradiance: &wgpu::Texture,
    ) -> Self {
        let device = &ctx.device;
        let source = SHADER;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("composite"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        // Compute too: the visibility buffer's shading reads them.
        let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let filterable = wgpu::TextureSampleType::Float { filterable: true };
        let gbgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gaussians"),
            entries: &[
                crate::gpu::resources::texture_entry(0, stages, filterable, true),
                crate::gpu::resources::texture_entry(1, stages, filterable, true),
            ],
        });
        let layers = |label, full: &wgpu::TextureView, half: &wgpu::TextureView| {
            crate::gpu::resources::bind_group_in_order(
                device,
                label,
                &gbgl,
                [
                    wgpu::BindingResource::TextureView(full),
                    wgpu::BindingResource::TextureView(half),
                ],
            )
        };
        // Where nothing is at half resolution, the full layers stand in (never read).
        let gaussians_bg = layers("gaussians", gaussians, half_gaussians.unwrap_or(gaussians));
        let irradiance = crate::gpu::resources::array_view(irradiance);
        let irradiance_bg = layers("irradiance layer", &irradiance, &irradiance);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("composite"),
            bind_group_layouts: &[Some(frame_layout), Some(&mesh.material_layout), Some(&gbgl)],
            immediate_size: 0,
        });
        // A depth pre-pass (cheap raster), then the shading once per pixel where the depth is equal:
        // the fragment shader is the expensive part, so no overdraw reaches it.
        let depth_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("depth prepass"),
            bind_group_layouts: &[Some(frame_layout)],
            immediate_size: 0,
        });
        let mask_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("depth prepass (masked)"),
            bind_group_layouts: &[Some(frame_layout), Some(&mesh.material_layout)],
            immediate_size: 0,
        });
        let bias = wgpu::DepthBiasState::default();
        let write = DepthMode::Write {
            format: DEPTH_FORMAT,
            bias,
        };
        let equal = DepthMode::Equal {
            format: DEPTH_FORMAT,
            bias,
        };
        let depth_pipelines = Pipelines::new(|cull, masked| {
            let (layout, fragment) = match masked {
                true => (&mask_layout, Some("fs_depth_mask")),
                false => (&depth_layout, None),
            };
            culled_mesh_pipeline(
                device,
                "depth prepass",
                layout,
                &shader,
                fragment,
                &[],
                &[],
                write,
                cull,
            )
        });
        let pipelines = Pipelines::new(|cull, _| {
            culled_mesh_pipeline(
                device,
                "composite",
                &layout,
                &shader,
                Some("fs_main"),
                &[],
                &[color_target(HDR_FORMAT)],
                equal,
                cull,
            )
        });
        let screen_space_pipelines = Pipelines::new(|cull, _| {
            culled_mesh_pipeline(
                device,
                "composite (screen-space scattering)",
                &layout,
                &shader,
                Some("fs_screen_space"),
                &[("SCREEN_SPACE", 1.0)],
                &[
                    color_target(screen_space::IRRADIANCE_FORMAT),
                    color_target(screen_space::SURFACE_FORMAT),
                    color_target(screen_space::PROFILES_FORMAT),
                ],
                equal,
                cull,
            )
        });
        // Premultiplied colour over the frame; alpha (coverage) accumulates the same way.
        let over = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        };
        let blend_pipeline = culled_mesh_pipeline(
            device,
            "blended surfaces",
            &layout,
            &shader,
            Some("fs_main"),
            &[],
            &[Some(wgpu::ColorTargetState {
                format: HDR_FORMAT,
                blend: Some(wgpu::BlendState {
                    color: over,
                    alpha: over,
                }),
                write_mask: wgpu::ColorWrites::ALL,
            })],
            DepthMode::Test {
                format: DEPTH_FORMAT,
            },
            None,
        );
        let background_pipeline = make_background_pipeline(
            device,
            &depth_layout,
            &shader,
            "fs_background",
            &[color_target(HDR_FORMAT)],
        );
        let background_screen_space_pipeline = make_background_pipeline(
            device,
            &depth_layout,
            &shader,
            "fs_background_screen_space",
            &[
                color_target(screen_space::IRRADIANCE_FORMAT),
                color_target(screen_space::SURFACE_FORMAT),
                color_target(screen_space::PROFILES_FORMAT),
            ],
        );
        Self {
            depth_pipelines,
            pipelines,
            gaussians_bg,
            screen_space_pipelines,
            blend_pipeline,
            irradiance_bg,
            background_pipeline,
            background_screen_space_pipeline,
            gaussians_layout: gbgl,
        }
    }

    /// Group 2 for a method: the chain's Gaussians (texture space) or the irradiance atlas as
    /// its one layer (screen space).
    pub(super) fn layers(&self, screen_space: bool) -> &wgpu::BindGroup {
        match screen_space {
            true => &self.irradiance_bg,
            false => &self.gaussians_bg,
        }
    }

    /// The depth pre-pass, then the shading into `outputs` where the depth is equal (and with
    /// `environment_background`, the environment where no surface is).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame_bg: &wgpu::BindGroup,
        mesh: &GpuMesh,
        outputs: Outputs<'_>,
        depth: Depth<'_>,
        background: [f32; 3],
        environment_background: bool,
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        let (depth, host_depth) = depth.view();
        {
            let mut pass = begin_mesh_pass(
                encoder,
                "depth prepass",
                &[],
                depth_attachment(depth, !host_depth, true),
                timer.render_writes("depth prepass"),
            );
            pass.set_bind_group(0, frame_bg, &[]);
            self.depth_pipelines.draw(&mut pass, mesh, false);
        }
        // The attachments in an array (no allocation a frame), `count` of them used.
        let (pipeline, background_pipeline, layers, attachments, count) = match outputs {
            Outputs::TextureSpace { hdr } => (
                &self.pipelines,
                &self.background_pipeline,
                &self.gaussians_bg,
                [
                    cleared_color(
                        hdr,
                        wgpu::Color {
                            r: background[0] as f64,
                            g: background[1] as f64,
                            b: background[2] as f64,
                            // Alpha is coverage: 0 until the model is drawn.
                            a: 0.0,
                        },
                    ),
                    None,
                    None,
                ],
                1,
            ),
            Outputs::ScreenSpace { targets } => {
                let [r, g, b, a] = screen_space::packed_background(background);
                (
                    &self.screen_space_pipelines,
                    &self.background_screen_space_pipeline,
                    &self.irradiance_bg,
                    [
                        cleared_color(&targets.irradiance_view, wgpu::Color::BLACK),
                        cleared_color(&targets.surface_view, wgpu::Color { r, g, b, a }),
                        cleared_color(&targets.profiles_view, wgpu::Color::BLACK),
                    ],
                    3,
                )
            }
        };
        let mut pass = begin_mesh_pass(
            encoder,
            "composite",
            &attachments[..count],
            // Kept for the blended surfaces, or for the host.
            depth_attachment(depth, false, host_depth || mesh.has(DrawPass::Blended)),
            timer.render_writes("composite"),
        );
        pass.set_bind_group(0, frame_bg, &[]);
        if environment_background {
            pass.set_pipeline(background_pipeline);
            pass.draw(0..3, 0..1);
        }
        pass.set_bind_group(2, layers, &[]);
        pipeline.draw(&mut pass, mesh, true);
    }

    /// The blended surfaces over the finished (scattered) HDR image `hdr`, in `order` (far to
    /// near), tested against the depth the opaque surfaces left; nothing when there are none.
    pub fn record_blended(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame_bg: &wgpu::BindGroup,
        mesh: &GpuMesh,
        hdr: &wgpu::TextureView,
        depth: Depth<'_>,
        order: &[usize],
        timer: &mut crate::gpu::timing::PassTimer,
    ) {
        if order.is_empty() {
            return;
        }
        let (Depth::Own(depth) | Depth::Host(depth)) = depth;
        let mut pass = begin_mesh_pass(
            encoder,
            "blended surfaces",
            &[Some(wgpu::RenderPassColorAttachment {
                view: hdr,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_attachment(depth, false, true),
            timer.render_writes("blended surfaces"),
        );
        pass.set_pipeline(&self.blend_pipeline);
        pass.set_bind_group(0, frame_bg, &[]);
        pass.set_bind_group(2, &self.gaussians_bg, &[]);
        mesh.draw_in_order(&mut pass, Some(1), order.iter().copied());
    }
}
