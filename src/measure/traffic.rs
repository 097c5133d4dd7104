//! The fewest bytes each pass of a frame must move, for `dermis bench`'s bandwidth column: every
//! texel a pass writes written once and every input texel read once (perfect caching). The bytes
//! come from the formats and extents of the textures the renderer creates ([`FrameTextures`]), so
//! a format that changes in a pass changes its floor.

use crate::render::{RenderSettings, ScatterMethod, SkinRenderer};
use crate::render::{atlas, composite, gaussian_chain, screen_space, shadow, visibility};

/// A texture as the floors see it: its format and its extent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureExtent {
    /// Its format, which sets the bytes per texel ([`TextureExtent::texel_bytes`]).
    pub format: wgpu::TextureFormat,
    /// Width, texels.
    pub width: u32,
    /// Height, texels.
    pub height: u32,
    /// Array layers (1 for a plain 2D texture).
    pub layers: u32,
}

impl TextureExtent {
    /// A texture of `format`, `(width, height)` texels, `layers` layers.
    pub fn new(format: wgpu::TextureFormat, (width, height): (u32, u32), layers: u32) -> Self {
        Self {
            format,
            width,
            height,
            layers,
        }
    }

    /// The format and extent of a texture the renderer made.
    pub fn of(texture: &wgpu::Texture) -> Self {
        let size = texture.size();
        Self::new(
            texture.format(),
            (size.width, size.height),
            size.depth_or_array_layers,
        )
    }

    /// Bytes of one texel of the format (a block's copy footprint over its texels; a depth format
    /// of unknown layout, `Depth24Plus`, as 4).
    pub fn texel_bytes(&self) -> f64 {
        use wgpu::TextureAspect as A;
        let f = self.format;
        let block = f.block_copy_size(None).or_else(|| {
            let depth = f.block_copy_size(Some(A::DepthOnly));
            let stencil = f.block_copy_size(Some(A::StencilOnly));
            match (depth, stencil) {
                (None, None) => None,
                (d, s) => Some(d.unwrap_or(4) + s.unwrap_or(0)),
            }
        });
        let (bw, bh) = f.block_dimensions();
        block.unwrap_or(4) as f64 / (bw * bh) as f64
    }

    /// Bytes of one layer.
    pub fn layer_bytes(&self) -> f64 {
        self.texel_bytes() * self.width as f64 * self.height as f64
    }

    /// Bytes of every layer.
    pub fn bytes(&self) -> f64 {
        self.layer_bytes() * self.layers as f64
    }
}

/// The textures whose traffic sets the passes' floors, by what they hold.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTextures {
    /// The scattering method, which decides what the composite pass reads and writes.
    pub method: ScatterMethod,
    /// Shadow depth maps, one layer per shadow-casting light drawn.
    pub shadow_depth: TextureExtent,
    /// Translucent shadow maps (entry UV and distance), one layer per shadow-casting light.
    pub tsm: TextureExtent,
    /// Whether the shadow maps are rasterised in compute: one pass a layer ("shadow depth")
    /// writes the depth words and the entries, as many bytes a texel as both maps.
    pub shadow_in_compute: bool,
    /// Atlas raster target before dilation: position.
    pub raster_position: TextureExtent,
    /// Atlas raster target before dilation: shading normal.
    pub raster_normal: TextureExtent,
    /// Atlas raster target before dilation: albedo.
    pub raster_albedo: TextureExtent,
    /// Atlas raster target before dilation: mm per texel along u and v.
    pub raster_stretch: TextureExtent,
    /// Atlas raster target before dilation: the triangles' geometric normal.
    pub raster_face_normal: TextureExtent,
    /// The dilated atlas: position (xyz, chart coverage in w).
    pub position: TextureExtent,
    /// The dilated atlas: shading normal.
    pub normal: TextureExtent,
    /// The dilated atlas: linear albedo and ambient occlusion.
    pub albedo: TextureExtent,
    /// The dilated atlas: the stretch map (mm per texel along u and v).
    pub stretch: TextureExtent,
    /// The dilated atlas: geometric normal.
    pub face_normal: TextureExtent,
    /// The irradiance atlas, the chain's input.
    pub irradiance: TextureExtent,
    /// How many Gaussians the chains blur.
    pub gaussian_count: u32,
    /// The Gaussian chain's layers at the atlas's resolution, one per such Gaussian.
    pub gaussians: TextureExtent,
    /// The stretch map blurred per Gaussian, one layer per Gaussian.
    pub stretch_levels: TextureExtent,
    /// The wide Gaussians at half resolution as the chain blurs them, one layer of words per
    /// such Gaussian (zero layers when the chain has none:
    /// [`crate::render::gaussian_chain::WideGaussians`]); their width sources and their
    /// temporary have the same texels and side.
    pub half_words: TextureExtent,
    /// Those Gaussians' published layers (what the frame samples), one per such Gaussian.
    pub half_gaussians: TextureExtent,
    /// The screen's depth buffer.
    pub depth: TextureExtent,
    /// The visibility buffer (triangle ids), for the compute composite.
    pub visibility: TextureExtent,
    /// The screen's linear HDR colour, before the tone map.
    pub hdr: TextureExtent,
    /// The tone map's target (the output format given).
    pub output: TextureExtent,
    /// Screen-space scattering's irradiance (these targets have their formats even when the
    /// method is texture space).
    pub screen_irradiance: TextureExtent,
    /// Screen-space scattering's packed surface: light, exit factor and view depth.
    pub screen_surface: TextureExtent,
    /// Screen-space scattering's Gaussians (light and view depth packed), one layer per
    /// Gaussian; the blurs' source and temporary have the same texels.
    pub screen_gaussians: TextureExtent,
    /// Screen-space scattering's weighted sum of the Gaussians.
    pub screen_combined: TextureExtent,
}

impl FrameTextures {
    /// What the renderer creates for these settings: the passes' formats, the atlas, shadow and
    /// screen sizes of the settings, `gaussians` layers in the chains, `shadow_layers` shadow
    /// maps drawn a frame, and `output` the tone map's target format.
    pub fn for_settings(
        s: &RenderSettings,
        gaussians: usize,
        shadow_layers: usize,
        output: wgpu::TextureFormat,
    ) -> Self {
        let atlas_size = (s.irradiance_size, s.irradiance_size);
        let a = |format| TextureExtent::new(format, atlas_size, 1);
        let screen = |format, layers| TextureExtent::new(format, (s.width, s.height), layers);
        let shadow = |format| {
            TextureExtent::new(format, (s.shadow_size, s.shadow_size), shadow_layers as u32)
        };
        let n = gaussians as u32;
        let half_side = (s.irradiance_size / 2, s.irradiance_size / 2);
        let half = |format| TextureExtent::new(format, half_side, 0);
        Self {
            method: s.method,
            shadow_depth: shadow(shadow::SHADOW_FORMAT),
            tsm: shadow(shadow::TSM_FORMAT),
            shadow_in_compute: false,
            raster_position: a(atlas::POSITION_FORMAT),
            raster_normal: a(atlas::HALF_FORMAT),
            raster_albedo: a(atlas::RASTER_ALBEDO_FORMAT),
            raster_stretch: a(atlas::RASTER_STRETCH_FORMAT),
            raster_face_normal: a(atlas::RASTER_FACE_NORMAL_FORMAT),
            position: a(atlas::POSITION_FORMAT),
            normal: a(atlas::HALF_FORMAT),
            albedo: a(atlas::HALF_FORMAT),
            stretch: a(atlas::HALF_FORMAT),
            face_normal: a(atlas::FACE_NORMAL_FORMAT),
            irradiance: a(atlas::HALF_FORMAT),
            gaussian_count: n,
            gaussians: TextureExtent::new(atlas::HALF_FORMAT, atlas_size, n),
            stretch_levels: TextureExtent::new(atlas::HALF_FORMAT, atlas_size, n),
            half_words: half(gaussian_chain::HALF_WORD_FORMAT),
            half_gaussians: half(gaussian_chain::HALF_RESOLUTION_FORMAT),
            depth: screen(composite::DEPTH_FORMAT, 1),
            visibility: screen(visibility::VISIBILITY_FORMAT, 1),
            hdr: screen(composite::HDR_FORMAT, 1),
            output: screen(output, 1),
            screen_irradiance: screen(screen_space::IRRADIANCE_FORMAT, 1),
            screen_surface: screen(screen_space::SURFACE_FORMAT, 1),
            screen_gaussians: screen(screen_space::LAYER_FORMAT, n),
            screen_combined: screen(screen_space::COMBINED_FORMAT, 1),
        }
    }

    /// [`FrameTextures::for_settings`] (which has no half-resolution Gaussians: where they start
    /// depends on the model) with the real textures of `renderer` wherever it shows them (the
    /// atlas, the irradiance, the chain, the HDR and output targets).
    pub fn of_renderer(renderer: &SkinRenderer, shadow_layers: usize) -> Self {
        let mut t = Self::for_settings(
            renderer.settings(),
            renderer.gaussian_count(),
            shadow_layers,
            renderer.output_texture().format(),
        );
        let of = TextureExtent::of;
        t.position = of(&renderer.atlas().position);
        t.normal = of(&renderer.atlas().normal);
        t.albedo = of(&renderer.atlas().albedo);
        t.stretch = of(&renderer.atlas().stretch);
        t.face_normal = of(&renderer.atlas().face_normal);
        t.irradiance = of(&renderer.irradiance().output);
        t.gaussians = of(&renderer.chain().gaussians);
        t.stretch_levels = of(&renderer.chain().stretch_levels);
        if let Some(half) = renderer.chain().half_gaussians() {
            t.half_gaussians = of(half);
            t.half_words.layers = t.half_gaussians.layers;
            // Every Gaussian at half resolution leaves the full-resolution array one unused layer.
            let full = t.gaussian_count - t.half_gaussians.layers;
            t.gaussians.layers = t.gaussians.layers.min(full);
        }
        t.hdr = of(renderer.hdr_texture());
        t.output = of(renderer.output_texture());
        t.shadow_in_compute = renderer.shadow_maps_in_compute();
        t
    }

    /// The fewest bytes the pass of this name (as the timer names it) must move; 0 for a name
    /// this does not know.
    pub fn pass_floor_bytes(&self, name: &str) -> f64 {
        let t = self;
        let n = t.gaussian_count as f64;
        let screen_pixels = (t.hdr.width as f64) * (t.hdr.height as f64);
        let atlas_texels = (t.irradiance.width as f64) * (t.irradiance.height as f64);
        // One 1-D blur pass over a layer: its source and width source read, the layer written.
        let atlas_blur = 2.0 * t.gaussians.layer_bytes() + t.stretch_levels.layer_bytes();
        let stretch_blur = 3.0 * t.stretch_levels.layer_bytes();
        // The wide Gaussians at half resolution: m of them, blurred as words (each 1-D pass
        // reads its source and width source, writes its result), the v pass also publishing
        // the layer (the last Gaussian's v pass only publishes: no later pass reads its words);
        // the last full-resolution one brought down before them.
        let m = t.half_words.layers as f64;
        let half = t.half_words.layer_bytes();
        let half_blur = 3.0 * half;
        let publish = t.half_gaussians.layer_bytes();
        let down = t.gaussians.layer_bytes() + half;
        let half_chain = if m > 0.0 {
            down + m * (2.0 * half_blur + publish) - half
        } else {
            0.0
        };
        let screen_blur = 2.0 * t.screen_gaussians.layer_bytes();
        match name {
            "shadow depth" if t.shadow_in_compute => t.shadow_depth.bytes() + t.tsm.bytes(),
            "shadow depth" => t.shadow_depth.bytes(),
            "shadow tsm" => t.tsm.bytes(),
            // Reads the atlas (position, normal, albedo, face normal), writes the irradiance.
            "irradiance" => {
                t.position.bytes()
                    + t.normal.bytes()
                    + t.albedo.bytes()
                    + t.face_normal.bytes()
                    + t.irradiance.bytes()
            }
            // Per Gaussian two 1-D passes (u, then v), at the atlas's resolution or at half.
            "gaussian chain" => 2.0 * (n - m) * atlas_blur + half_chain,
            // Its steps, timed apart (`DERMIS_TIME_STEPS=1`).
            "chain downsample" => down,
            step if step.starts_with("chain ") && step.ends_with("v (half)") => {
                let last = format!("chain {} v (half)", t.gaussian_count);
                half_blur + publish - if step == last { half } else { 0.0 }
            }
            step if step.starts_with("chain ") && step.ends_with("(half)") => half_blur,
            step if step.starts_with("chain ") => atlas_blur,
            "depth prepass" => t.depth.bytes(),
            // The visibility buffer's raster: the depth and the triangle id written (the compute
            // composite after it reads the id where the raster composite reads the depth).
            "visibility" => t.depth.bytes() + t.visibility.bytes(),
            // Screen space: reads depth, writes the irradiance and the packed surface.
            "composite" if t.method == ScatterMethod::ScreenSpace => {
                t.depth.bytes() + t.screen_irradiance.bytes() + t.screen_surface.bytes()
            }
            // Reads depth, writes HDR; reads each Gaussian once per texel of its layer at most
            // (bounded by the screen's footprint: the smaller of both).
            "composite" => {
                let half_texels = atlas_texels / 4.0;
                t.depth.bytes()
                    + t.hdr.bytes()
                    + t.gaussians.texel_bytes() * (n - m) * screen_pixels.min(atlas_texels)
                    + t.half_gaussians.texel_bytes() * m * screen_pixels.min(half_texels)
            }
            // The light and the view depth packed into the blurs' source, then per Gaussian two
            // 1-D passes (over the whole screen: the blurs write the skin's pixels only, so for
            // a model that covers part of it this is more than they move).
            "screen-space blur" => {
                t.screen_surface.bytes()
                    + t.screen_irradiance.bytes()
                    + t.screen_gaussians.layer_bytes()
                    + 2.0 * n * screen_blur
            }
            // Reads every Gaussian and the packed surface, writes the combined light.
            "screen-space combine" => {
                t.screen_gaussians.bytes() + t.screen_surface.bytes() + t.screen_combined.bytes()
            }
            // FXAA's 3×3 neighbourhood and edge walk read texels that neighbouring pixels read
            // too (cached): the floor stays one read of the HDR image and one write.
            "tonemap" | "tonemap + fxaa" => t.hdr.bytes() + t.output.bytes(),
            "atlas raster" => {
                t.raster_position.bytes() + t.raster_normal.bytes() + t.raster_albedo.bytes()
            }
            "atlas stretch" => t.raster_stretch.bytes() + t.raster_face_normal.bytes(),
            // Reads the five raster targets, writes the five dilated textures.
            "atlas dilate" => {
                t.raster_position.bytes()
                    + t.raster_normal.bytes()
                    + t.raster_albedo.bytes()
                    + t.raster_stretch.bytes()
                    + t.raster_face_normal.bytes()
                    + t.position.bytes()
                    + t.normal.bytes()
                    + t.albedo.bytes()
                    + t.stretch.bytes()
                    + t.face_normal.bytes()
            }
            // The stretch map copied into level 0, then two 1-D passes per level after it, and
            // the levels of the half-resolution Gaussians brought down.
            "stretch chain" => {
                t.stretch.bytes()
                    + t.stretch_levels.layer_bytes()
                    + 2.0 * (n - 1.0).max(0.0) * stretch_blur
                    + m * (t.stretch_levels.layer_bytes() + half)
            }
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1024² atlas, 1920×1080, 512² shadows for two lights, six Gaussians, sRGB output; the
    /// bytes per texel of each format written out by hand.
    fn known() -> FrameTextures {
        let s = RenderSettings {
            irradiance_size: 1024,
            width: 1920,
            height: 1080,
            shadow_size: 512,
            method: ScatterMethod::TextureSpace,
            ..RenderSettings::default()
        };
        FrameTextures::for_settings(&s, 6, 2, wgpu::TextureFormat::Rgba8UnormSrgb)
    }

    const ATLAS: f64 = 1024.0 * 1024.0;
    const SCREEN: f64 = 1920.0 * 1080.0;
    const SHADOW: f64 = 512.0 * 512.0 * 2.0;

    #[test]
    fn floors_of_a_known_configuration_are_its_formats_times_its_extents() {
        let t = known();
        // Depth32Float 4 B, Rg32Uint 8 B.
        assert_eq!(t.pass_floor_bytes("shadow depth"), SHADOW * 4.0);
        assert_eq!(t.pass_floor_bytes("shadow tsm"), SHADOW * 8.0);
        // In compute one pass writes both: the depth words (4 B) and the entries (8 B).
        let compute = FrameTextures {
            shadow_in_compute: true,
            ..t.clone()
        };
        assert_eq!(compute.pass_floor_bytes("shadow depth"), SHADOW * 12.0);
        // Rgba32Float position 16, Rgba16Float normal and albedo 8 + 8, Rgba8Snorm face normal 4;
        // writes Rgba16Float irradiance 8.
        assert_eq!(t.pass_floor_bytes("irradiance"), ATLAS * 44.0);
        // Six Gaussians × two passes × (8 + 8 + 8).
        assert_eq!(t.pass_floor_bytes("gaussian chain"), ATLAS * 288.0);
        // Depth32Float 4 + Rgba16Float HDR 8 per pixel, then 6 Gaussians × 8 B over the atlas
        // (smaller than the screen here).
        assert_eq!(
            t.pass_floor_bytes("composite"),
            SCREEN * 12.0 + 48.0 * ATLAS
        );
        // Rgba16Float 8 read, Rgba8UnormSrgb 4 written.
        assert_eq!(t.pass_floor_bytes("tonemap"), SCREEN * 12.0);
        assert_eq!(t.pass_floor_bytes("tonemap + fxaa"), SCREEN * 12.0);
        // Raster: 16 + 8 + 4 (Rgba8Unorm albedo); stretch: Rg16Float 4 + Rgba8Unorm 4.
        assert_eq!(t.pass_floor_bytes("atlas raster"), ATLAS * 28.0);
        assert_eq!(t.pass_floor_bytes("atlas stretch"), ATLAS * 8.0);
        // Five raster targets 36 B, five dilated 16 + 8 + 8 + 8 + 4 = 44 B.
        assert_eq!(t.pass_floor_bytes("atlas dilate"), ATLAS * 80.0);
        // Copy 8 + 8, then five levels × two passes × 24.
        assert_eq!(t.pass_floor_bytes("stretch chain"), ATLAS * 256.0);
        assert_eq!(t.pass_floor_bytes("depth prepass"), SCREEN * 4.0);
        // Screen space: the source packed from the surface 16 and the irradiance 8 into 8, six
        // Gaussians × two passes × (8 + 8: light and depth code in one texel); combine 6 × 8 +
        // 16 + 8; composite 4 + 8 + 16.
        assert_eq!(t.pass_floor_bytes("screen-space blur"), SCREEN * 224.0);
        assert_eq!(t.pass_floor_bytes("screen-space combine"), SCREEN * 72.0);
        let ss = FrameTextures {
            method: ScatterMethod::ScreenSpace,
            ..known()
        };
        assert_eq!(ss.pass_floor_bytes("composite"), SCREEN * 28.0);
        assert_eq!(t.pass_floor_bytes("no such pass"), 0.0);
    }

    #[test]
    fn half_resolution_gaussians_move_a_quarter_of_the_texels_at_their_format() {
        // The last two of six Gaussians at half resolution (512² words, 16 B a texel: 4 B per
        // atlas texel; published Rgba16Float, 2 B per atlas texel): four full-resolution
        // Gaussians × two passes × 24 B; down 8 + 4; two × (two passes × 3 × 4 + 2 published),
        // less the last v pass's words (4).
        let mut t = known();
        t.half_words.layers = 2;
        t.half_gaussians.layers = 2;
        t.gaussians.layers = 4;
        assert_eq!(t.half_words.layer_bytes(), ATLAS * 4.0);
        assert_eq!(t.half_gaussians.layer_bytes(), ATLAS * 2.0);
        assert_eq!(
            t.pass_floor_bytes("gaussian chain"),
            ATLAS * (4.0 * 2.0 * 24.0 + 12.0 + 2.0 * (2.0 * 12.0 + 2.0) - 4.0)
        );
        assert_eq!(t.pass_floor_bytes("chain downsample"), ATLAS * 12.0);
        assert_eq!(t.pass_floor_bytes("chain 5 u (half)"), ATLAS * 12.0);
        assert_eq!(t.pass_floor_bytes("chain 5 v (half)"), ATLAS * 14.0);
        assert_eq!(t.pass_floor_bytes("chain 6 v (half)"), ATLAS * 10.0);
        assert_eq!(t.pass_floor_bytes("chain 3 v"), ATLAS * 24.0);
        // The composite reads four layers over the atlas and two over a quarter of it.
        assert_eq!(
            t.pass_floor_bytes("composite"),
            SCREEN * 12.0 + ATLAS * (4.0 * 8.0 + 2.0 * 8.0 / 4.0)
        );
        // The stretch chain as before, and the two levels brought down (8 + 4 each).
        assert_eq!(t.pass_floor_bytes("stretch chain"), ATLAS * (256.0 + 24.0));
    }

    #[test]
    fn a_wider_format_raises_the_floors_of_the_passes_that_touch_it() {
        let base = known();
        // The irradiance as Rgba32Float: 8 more bytes per texel where it is written.
        let mut wide = base.clone();
        wide.irradiance.format = wgpu::TextureFormat::Rgba32Float;
        assert_eq!(
            wide.pass_floor_bytes("irradiance") - base.pass_floor_bytes("irradiance"),
            ATLAS * 8.0
        );
        // The Gaussians as Rgba32Float: each 1-D pass reads and writes 8 more bytes a texel.
        let mut wide = base.clone();
        wide.gaussians.format = wgpu::TextureFormat::Rgba32Float;
        assert_eq!(
            wide.pass_floor_bytes("gaussian chain"),
            ATLAS * 2.0 * 6.0 * (16.0 + 16.0 + 8.0)
        );
        // A 16-bit shadow depth halves the depth pass and leaves the TSM pass alone.
        let mut narrow = base.clone();
        narrow.shadow_depth.format = wgpu::TextureFormat::Depth16Unorm;
        assert_eq!(narrow.pass_floor_bytes("shadow depth"), SHADOW * 2.0);
        assert_eq!(narrow.pass_floor_bytes("shadow tsm"), SHADOW * 8.0);
        // A depth-stencil format counts both aspects.
        let mut stencil = base;
        stencil.depth.format = wgpu::TextureFormat::Depth32FloatStencil8;
        assert_eq!(stencil.pass_floor_bytes("depth prepass"), SCREEN * 5.0);
    }
}
