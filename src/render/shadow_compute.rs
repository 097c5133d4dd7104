//! The shadow maps and translucent shadow maps rasterised in compute (shadow_compute.wgsl, on
//! the compute rasteriser of [`super::raster_compute`]): the layers [`super::shadow::ShadowPass`]
//! draws, made without the raster pipeline. On the lent H100s a raster pass fills at most
//! 13.9 Gpix/s depth-only and 7 Gpix/s with a colour target, so the two raster passes of a 2048²
//! layer cost 0.3 + 0.6 ms whatever the mesh; a head's tens of thousands of small triangles
//! rasterise in compute in a fraction of that (docs/PERFORMANCE.md). [`super::ShadowMapMode`]
//! chooses.
//!
//! The depths and the translucent entries stay in the storage words the rasteriser keeps them in
//! (one range a layer), which the passes that read shadows read as they are (common.wgsl's
//! `shadow_visibility`: the same 4×4 bilinear comparisons as the raster layers' comparison
//! sampler; `thinnest_crossing`): no pass writes a layer each frame (a 2048² pass costs 0.045 ms
//! on the H200 whatever it writes, docs/PERFORMANCE.md). Both are kept in one pass a layer, the
//! entries by a 64-bit atomic max ([`FEATURES`]). The depth and translucent layers
//! ([`DEPTH_FORMAT`], [`super::shadow::TSM_FORMAT`]) are written only on demand
//! ([`ShadowCompute::resolve_depths`]).

use super::gpu_mesh::GpuMesh;
use super::raster_compute::{ComputeRasteriser, texel_words};
use super::recorder::Recorder;
use crate::gpu::GpuContext;

/// The WGSL of this pass: shadow.wgsl (the light's uniform, the material's mask), the compute
/// rasteriser, the ordered bits of floats, then shadow_compute.wgsl.
pub const SHADER: &str = concat!(
    include_str!("shadow.wgsl"),
    "\n",
    include_str!("ordered_bits.wgsl"),
    "\n",
    include_str!("raster_compute.wgsl"),
    "\n",
    include_str!("shadow_compute.wgsl")
);

/// Format of the depth layers the compute rasteriser writes.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// What the compute rasteriser of the shadow maps needs of the device: 64-bit integers and their
/// atomics (the translucent entries' max; the resolve's loads). Without them the raster passes
/// draw the layers.
pub const FEATURES: wgpu::Features = wgpu::Features::SHADER_INT64
    .union(wgpu::Features::SHADER_INT64_ATOMIC_MIN_MAX)
    .union(wgpu::Features::SHADER_INT64_ATOMIC_ALL_OPS);

/// Bytes of a translucent entry word (u64: the complement of the distance's ordered bits, the
/// atlas UV).
const TSM_WORD: u64 = 8;

/// The compute rasteriser's pipelines and per-layer bind groups, built once for a mesh.
pub struct ShadowCompute {
    rasteriser: ComputeRasteriser,
    /// Per texel of every layer, layer after layer, the nearest depth kept (the complement of its
    /// bits; 0 where nothing was drawn): what the passes that read shadows read
    /// ([`Self::depth_words`]), and what [`Self::resolve_depths`] writes into the depth layers.
    depth_words: wgpu::Buffer,
    /// Per texel of every layer, layer after layer, the translucent entry of the surface nearest
    /// the light (0 where nothing was drawn; shadow_compute.wgsl): what the passes that read the
    /// translucent shadows read ([`Self::tsm_words`]).
    tsm_words: wgpu::Buffer,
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
    /// The pipelines for `mesh`'s draws (all of them, both faces) into `layers` layers of
    /// `size`² texels ([`Self::bind_layers`] binds them).
    pub fn new(ctx: &GpuContext, mesh: &GpuMesh, size: u32, layers: u32) -> Self {
        use crate::gpu::resources::storage_entry;
        let compute = wgpu::ShaderStages::COMPUTE;
        let rasteriser = ComputeRasteriser::new(
            &ctx.device,
            "shadow (compute)",
            SHADER,
            mesh,
            (0..mesh.draws.len()).map(|i| (i, false)),
            &[
                storage_entry(2, compute, DEPTH_FORMAT),
                storage_entry(3, compute, super::shadow::TSM_FORMAT),
                crate::gpu::resources::storage_buffer_entry(6, false),
            ],
            &[
                ("BIAS_CONSTANT", super::shadow::DEPTH_BIAS.constant as f64),
                ("BIAS_SLOPE", super::shadow::DEPTH_BIAS.slope_scale as f64),
            ],
        );
        let texels = size as u64 * size as u64 * layers as u64;
        let depth_words = texel_words(&ctx.device, "shadow depth words", texels);
        let tsm_words = entry_words(&ctx.device, texels);
        Self {
            rasteriser,
            depth_words,
            tsm_words,
            layer_bgs: Vec::new(),
            size,
        }
    }

    /// The layers' bind groups over `layers`, and their depth words (again whenever the layers
    /// are made anew).
    pub fn bind_layers(&mut self, device: &wgpu::Device, mesh: &GpuMesh, layers: &[LayerViews]) {
        use wgpu::BindingResource as R;
        let texels = self.size as u64 * self.size as u64 * layers.len() as u64;
        if self.depth_words.size() != texels * 4 {
            self.depth_words = texel_words(device, "shadow depth words", texels);
            self.tsm_words = entry_words(device, texels);
        }
        self.layer_bgs = layers
            .iter()
            .enumerate()
            .map(|(i, l)| {
                self.rasteriser.bind(
                    device,
                    "shadow layer (compute)",
                    l.uniform,
                    self.layer_words(i),
                    &[
                        (2, R::TextureView(l.depth)),
                        (3, R::TextureView(l.tsm)),
                        (6, R::Buffer(self.layer_entries(i))),
                    ],
                    mesh,
                )
            })
            .collect();
    }

    /// Layer `i`'s range of the depth words.
    fn layer_words(&self, i: usize) -> wgpu::BufferBinding<'_> {
        let bytes = self.size as u64 * self.size as u64 * 4;
        wgpu::BufferBinding {
            buffer: &self.depth_words,
            offset: i as u64 * bytes,
            size: wgpu::BufferSize::new(bytes),
        }
    }

    /// Layer `i`'s range of the translucent entry words.
    fn layer_entries(&self, i: usize) -> wgpu::BufferBinding<'_> {
        let bytes = self.size as u64 * self.size as u64 * TSM_WORD;
        wgpu::BufferBinding {
            buffer: &self.tsm_words,
            offset: i as u64 * bytes,
            size: wgpu::BufferSize::new(bytes),
        }
    }

    /// Every layer's depth words, layer after layer (size² words a layer): the passes that read
    /// shadows read these (common.wgsl's `shadow_words`).
    pub fn depth_words(&self) -> &wgpu::Buffer {
        &self.depth_words
    }

    /// Every layer's translucent entry words, layer after layer (size² a layer, 8 bytes each):
    /// the passes that read the translucent shadows read these (common.wgsl's `tsm_words`).
    pub fn tsm_words(&self) -> &wgpu::Buffer {
        &self.tsm_words
    }

    /// The depth and translucent layers written from the words (the frame reads the words; this
    /// is for whoever reads the layers as textures: tests, debugging).
    pub fn resolve_depths(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("shadow resolve (compute)"),
            timestamp_writes: None,
        });
        for bg in &self.layer_bgs {
            pass.set_bind_group(0, bg, &[]);
            self.rasteriser.resolve(&mut pass, (self.size, self.size));
        }
    }

    /// Clears layer `layer`'s words, before [`Self::record`] rasterises it (the clears of a
    /// frame's layers go first, so that its compute work stays in one pass: render::recorder).
    pub fn clear(&self, encoder: &mut wgpu::CommandEncoder, layer: usize) {
        let words = self.layer_words(layer);
        encoder.clear_buffer(&self.depth_words, words.offset, words.size.map(|s| s.get()));
        let entries = self.layer_entries(layer);
        encoder.clear_buffer(
            &self.tsm_words,
            entries.offset,
            entries.size.map(|s| s.get()),
        );
    }

    /// Rasterises layer `layer` (cleared by [`Self::clear`]) as a section timed as "shadow
    /// depth": the depths and the translucent entries into its words. The layers themselves are
    /// not written ([`Self::resolve_depths`] does, on demand).
    pub fn record(&self, rec: &mut Recorder<'_>, mesh: &GpuMesh, layer: usize) {
        let pass = rec.compute("shadow depth");
        pass.set_bind_group(0, &self.layer_bgs[layer], &[]);
        self.rasteriser.rasterise(pass, mesh);
    }
}

/// The translucent entry words of `texels` texels (8 bytes each).
fn entry_words(device: &wgpu::Device, texels: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("shadow translucent entry words"),
        size: texels.max(1) * TSM_WORD,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
