//! The shadow maps and translucent shadow maps rasterised in compute (shadow_compute.wgsl, on
//! the compute rasteriser of [`super::raster_compute`]): the layers [`super::shadow::ShadowPass`]
//! draws, made without the raster pipeline. On the lent H100s a raster pass fills at most
//! 13.9 Gpix/s depth-only and 7 Gpix/s with a colour target, so the two raster passes of a 2048²
//! layer cost 0.3 + 0.6 ms whatever the mesh; a head's tens of thousands of small triangles
//! rasterise in compute in a fraction of that (docs/PERFORMANCE.md). [`super::ShadowMapMode`]
//! chooses.
//!
//! The depth layer is [`DEPTH_FORMAT`] (compute cannot write a depth format), which the passes
//! that read shadows filter by hand (common.wgsl's `shadow_visibility`: the same 4×4 bilinear
//! comparisons as the raster layers' comparison sampler).

use super::gpu_mesh::GpuMesh;
use super::raster_compute::{ComputeRasteriser, Phase, texel_words};
use crate::gpu::GpuContext;
use crate::gpu::timing::PassTimer;

/// The WGSL of this pass: shadow.wgsl (the light's uniform, the material's mask), the compute
/// rasteriser, then shadow_compute.wgsl.
pub const SHADER: &str = concat!(
    include_str!("shadow.wgsl"),
    "\n",
    include_str!("raster_compute.wgsl"),
    "\n",
    include_str!("shadow_compute.wgsl")
);

/// Format of the depth layers the compute rasteriser writes.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// The compute rasteriser's pipelines and per-layer bind groups, built once for a mesh.
pub struct ShadowCompute {
    rasteriser: ComputeRasteriser,
    /// Per texel of the layer being drawn, the nearest depth kept (shared by the layers, which are
    /// drawn one after another).
    depth_words: wgpu::Buffer,
    layer_bgs: Vec<wgpu::BindGroup>,
    size: u32,
}

/// What one layer's bind group is made of.
pub struct LayerViews<'a> {
    /// The layer's light uniform (shadow.wgsl's ShadowUniform).
    pub uniform: &'a wgpu::Buffer,
    /// The depth layer ([`DEPTH_FORMAT`]), as a 2D view.
    pub depth: &'a wgpu::TextureView,
    /// The translucent layer, as a 2D view.
    pub tsm: &'a wgpu::TextureView,
}

impl ShadowCompute {
    /// The pipelines for `mesh`'s draws (all of them, both faces) into `size`² layers.
    pub fn new(ctx: &GpuContext, mesh: &GpuMesh, size: u32) -> Self {
        use crate::gpu::resources::storage_entry;
        let compute = wgpu::ShaderStages::COMPUTE;
        let rasteriser = ComputeRasteriser::new(
            &ctx.device,
            "shadow (compute)",
            SHADER,
            mesh,
            (0..mesh.draws.len()).map(|i| (i, false)),
            [
                storage_entry(2, compute, DEPTH_FORMAT),
                storage_entry(3, compute, super::shadow::TSM_FORMAT),
            ],
            &[
                ("BIAS_CONSTANT", super::shadow::DEPTH_BIAS.constant as f64),
                ("BIAS_SLOPE", super::shadow::DEPTH_BIAS.slope_scale as f64),
            ],
        );
        let depth_words = texel_words(&ctx.device, "shadow depth words", size as u64 * size as u64);
        Self {
            rasteriser,
            depth_words,
            layer_bgs: Vec::new(),
            size,
        }
    }

    /// The layers' bind groups over `layers` (again whenever the layers are made anew).
    pub fn bind_layers(&mut self, device: &wgpu::Device, mesh: &GpuMesh, layers: &[LayerViews]) {
        use wgpu::BindingResource as R;
        self.layer_bgs = layers
            .iter()
            .map(|l| {
                self.rasteriser.bind(
                    device,
                    "shadow layer (compute)",
                    l.uniform,
                    &self.depth_words,
                    [R::TextureView(l.depth), R::TextureView(l.tsm)],
                    mesh,
                )
            })
            .collect();
    }

    /// Rasterises layer `layer`: the depths (timed as "shadow depth", with the resolve that
    /// writes the layers; "shadow resolve" apart where the timer times steps), then the
    /// translucent entries ("shadow tsm").
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        layer: usize,
        timer: &mut PassTimer,
    ) {
        encoder.clear_buffer(&self.depth_words, 0, None);
        let bg = &self.layer_bgs[layer];
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("shadow depth (compute)"),
                timestamp_writes: timer.compute_writes("shadow depth"),
            });
            pass.set_bind_group(0, bg, &[]);
            self.rasteriser.rasterise(&mut pass, mesh, Phase::Depth);
            if !timer.times_steps() {
                self.rasteriser.resolve(&mut pass, (self.size, self.size));
            }
        }
        // Timed apart where steps are (`DERMIS_TIME_STEPS=1`): what writing the two layers costs.
        if timer.times_steps() {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("shadow resolve (compute)"),
                timestamp_writes: timer.compute_writes("shadow resolve"),
            });
            pass.set_bind_group(0, bg, &[]);
            self.rasteriser.resolve(&mut pass, (self.size, self.size));
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("translucent shadow (compute)"),
            timestamp_writes: timer.compute_writes("shadow tsm"),
        });
        pass.set_bind_group(0, bg, &[]);
        self.rasteriser.rasterise(&mut pass, mesh, Phase::Entries);
    }
}
