//! What the renderer is asked to do, apart from the scene: the scattering method, the debug
//! views, and [`RenderSettings`] (with what changing each one costs: [`SkinRenderer::update_settings`]).

use super::{RenderError, SkinRenderer};
use crate::gpu::GpuContext;

/// How the light is scattered under the skin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum ScatterMethod {
    /// Texture-space diffusion (d'Eon & Luebke): the Gaussian chain in the UV atlas.
    #[default]
    TextureSpace,
    /// Separable screen-space scattering (Jimenez et al.): the Gaussian chain over the image.
    ScreenSpace,
}

impl ScatterMethod {
    /// Both methods.
    pub const ALL: [ScatterMethod; 2] = [ScatterMethod::TextureSpace, ScatterMethod::ScreenSpace];

    /// The name on the command line and in files: `tsd` or `ssss`.
    pub fn key(self) -> &'static str {
        match self {
            ScatterMethod::TextureSpace => "tsd",
            ScatterMethod::ScreenSpace => "ssss",
        }
    }

    /// A sentence for `--help` and the panel.
    pub fn description(self) -> &'static str {
        match self {
            ScatterMethod::TextureSpace => "texture-space diffusion",
            ScatterMethod::ScreenSpace => "screen-space scattering",
        }
    }
}

impl std::str::FromStr for ScatterMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "tsd" | "texture-space" => Ok(ScatterMethod::TextureSpace),
            "ssss" | "screen-space" => Ok(ScatterMethod::ScreenSpace),
            other => Err(format!(
                "unknown method '{other}'; use tsd (texture-space diffusion) or ssss (screen-space scattering)"
            )),
        }
    }
}

impl std::fmt::Display for ScatterMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// Which image a frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DebugView {
    /// The frame.
    #[default]
    Final,
    /// The irradiance atlas: the light entering the skin per texel, before the blurs.
    Irradiance,
    /// The stretch map in false colour (mm per texel along u in red, v in green).
    Stretch,
    /// Gaussian N, counted from 1 as in the method.
    Gaussian(usize),
    /// The diffuse light leaving the skin alone.
    Diffuse,
    /// The specular reflection alone.
    Specular,
    /// Thickness the light crossed (translucent shadow maps): grey level = mm / 10.
    Thickness,
    /// Only the light transmitted through thin parts (translucent shadow maps), linear HDR.
    Transmitted,
    /// The ambient occlusion of each point (the share of the sky it sees), grey.
    Occlusion,
}

impl DebugView {
    /// Views made by the screen pass (the others show an atlas texture).
    pub fn is_screen_space(self) -> bool {
        matches!(
            self,
            DebugView::Final
                | DebugView::Diffuse
                | DebugView::Specular
                | DebugView::Thickness
                | DebugView::Transmitted
                | DebugView::Occlusion
        )
    }
}

impl std::str::FromStr for DebugView {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim().to_ascii_lowercase();
        Ok(match s.as_str() {
            "final" | "none" => DebugView::Final,
            "irradiance" => DebugView::Irradiance,
            "stretch" => DebugView::Stretch,
            "diffuse" => DebugView::Diffuse,
            "specular" => DebugView::Specular,
            "thickness" => DebugView::Thickness,
            "transmitted" => DebugView::Transmitted,
            "occlusion" => DebugView::Occlusion,
            _ => match s.strip_prefix("gaussian:") {
                Some(n) => match n.parse::<usize>() {
                    Ok(n) if n >= 1 => DebugView::Gaussian(n),
                    _ => return Err(format!("'{s}': gaussian:N needs N = 1, 2, ...")),
                },
                None => {
                    return Err(format!(
                        "unknown debug view '{s}'; use irradiance, stretch, gaussian:N, diffuse, specular, thickness, transmitted or occlusion"
                    ));
                }
            },
        })
    }
}

impl std::fmt::Display for DebugView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DebugView::Final => write!(f, "final"),
            DebugView::Irradiance => write!(f, "irradiance"),
            DebugView::Stretch => write!(f, "stretch"),
            DebugView::Gaussian(n) => write!(f, "gaussian:{n}"),
            DebugView::Diffuse => write!(f, "diffuse"),
            DebugView::Specular => write!(f, "specular"),
            DebugView::Thickness => write!(f, "thickness"),
            DebugView::Transmitted => write!(f, "transmitted"),
            DebugView::Occlusion => write!(f, "occlusion"),
        }
    }
}

/// Where a pass made both ways runs: the composite's shading
/// ([`RenderSettings::composite`]: raster, or compute through the visibility buffer) and the
/// shadow maps ([`RenderSettings::shadow_maps`]: the raster pipeline, or rasterised in compute)
/// and the compute composite's visibility buffer ([`RenderSettings::visibility`]: the same two).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum PassMode {
    /// What measured faster, per pass: the raster pass on CPU adapters (lavapipe), where compute
    /// is the slow path; on GPUs compute for the composite (where the adapter can), for the
    /// shadow maps [`super::shadow::COMPUTE_ON_GPUS`] and for the visibility buffer
    /// [`super::visibility_raster::COMPUTE_ON_GPUS`] (docs/PERFORMANCE.md).
    #[default]
    Auto,
    /// The raster pipeline (for the composite: the depth pre-pass, then fragment shading where
    /// the depth is equal).
    Raster,
    /// Compute (the raster pass where it cannot run).
    Compute,
}

/// Where the composite's shading runs.
pub type CompositeMode = PassMode;
/// Where the shadow maps are rasterised.
pub type ShadowMapMode = PassMode;
/// Where the compute composite's visibility buffer is rasterised.
pub type VisibilityMode = PassMode;

impl PassMode {
    /// Every choice.
    pub const ALL: [PassMode; 3] = [PassMode::Auto, PassMode::Raster, PassMode::Compute];

    /// The name on the command line: `auto`, `raster` or `compute`.
    pub fn key(self) -> &'static str {
        match self {
            PassMode::Auto => "auto",
            PassMode::Raster => "raster",
            PassMode::Compute => "compute",
        }
    }

    /// Whether the composite shades in compute in this mode on an adapter of `device_type` (that
    /// can); the shadow maps choose by [`super::shadow::in_compute`].
    pub fn uses_compute(self, device_type: wgpu::DeviceType) -> bool {
        self.chooses_compute(device_type, true)
    }

    /// Whether this mode runs the pass in compute on an adapter of `device_type`, where `Auto`
    /// takes compute on GPUs when `on_gpus` (and never on CPU adapters).
    pub fn chooses_compute(self, device_type: wgpu::DeviceType, on_gpus: bool) -> bool {
        match self {
            PassMode::Auto => on_gpus && device_type != wgpu::DeviceType::Cpu,
            PassMode::Raster => false,
            PassMode::Compute => true,
        }
    }
}

impl std::str::FromStr for PassMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(PassMode::Auto),
            "raster" => Ok(PassMode::Raster),
            "compute" => Ok(PassMode::Compute),
            other => Err(format!(
                "unknown mode '{other}'; use auto, raster or compute"
            )),
        }
    }
}

impl std::fmt::Display for PassMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// Everything about how to render that is not the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Width of the image, pixels.
    pub width: u32,
    /// Height of the image, pixels.
    pub height: u32,
    /// Side of the square irradiance atlas, texels.
    pub irradiance_size: u32,
    /// Side of each shadow map (and translucent shadow map), texels.
    pub shadow_size: u32,
    /// Pre-scatter share of the albedo: irradiance × albedo^mix, exit × albedo^(1−mix).
    pub mix: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    /// Specular intensity ρs (scaled per texel by a specular map, normalised to its mean).
    pub rho_s: f32,
    /// Subsurface scattering on (off: the light entering the skin leaves where it entered).
    pub sss: bool,
    /// Stretch correction of the blur widths per texel on.
    pub stretch: bool,
    /// The Kelemen/Szirmay-Kalos specular on.
    pub specular: bool,
    /// Translucent shadow maps: light through thin parts (ears, nostrils).
    pub tsm: bool,
    /// Multiplies the linear image before the tone map.
    pub exposure: f32,
    /// Millimetres per model unit: every blur width depends on it.
    pub mm_per_unit: f32,
    /// Hemisphere ambient without an environment: radiance from above (linear RGB).
    pub ambient_sky: [f32; 3],
    /// ... and from below.
    pub ambient_ground: [f32; 3],
    /// Background radiance where the model is not (linear RGB).
    pub background: [f32; 3],
    /// Show the environment behind the model instead of `background` (when there is one).
    pub background_environment: bool,
    /// Side of the Beckmann and ρdt lookup tables.
    pub lut_size: u32,
    /// Texture-space or screen-space scattering.
    pub method: ScatterMethod,
    /// How the Gaussian chain's blurs read their taps (a benchmark switch; the results agree).
    pub blur_taps: super::gaussian_chain::BlurTaps,
    /// Whether the chain blurs its wide Gaussians at half the atlas's resolution (the default:
    /// increments whose 4σ passes 8 atlas texels; docs/PERFORMANCE.md).
    pub wide_gaussians: super::gaussian_chain::WideGaussians,
    /// Anti-aliasing of the final image (and of the other screen views), done in the tone map;
    /// FXAA by default.
    pub anti_aliasing: super::AntiAliasing,
    /// Where the composite shades: compute through a visibility buffer, or the raster pass
    /// (`Auto`: compute on GPUs that can, raster on CPU adapters; docs/PERFORMANCE.md).
    pub composite: CompositeMode,
    /// Where the shadow and translucent shadow maps are rasterised: by the raster pipeline, or
    /// in compute (`Auto`: the raster pipeline on CPU adapters, and on GPUs what measured faster,
    /// [`super::shadow::COMPUTE_ON_GPUS`]; docs/PERFORMANCE.md).
    pub shadow_maps: ShadowMapMode,
    /// How the compute composite's visibility buffer is made: by a thin raster pass, or
    /// rasterised in compute (`Auto`: the raster pass on CPU adapters, and on GPUs what measured
    /// faster, [`super::visibility_raster::COMPUTE_ON_GPUS`]; docs/PERFORMANCE.md). Frames that
    /// need the depth buffer (blended draws, a host's depth) or whose camera's near plane cuts
    /// the model take the raster pass whatever this says.
    pub visibility: VisibilityMode,
    /// Anisotropic filtering of the material maps: at most this many samples along the
    /// footprint (1 = trilinear only; 1 to 16). lavapipe filters anisotropically in compute
    /// from the invocations' own layout rather than from the given derivatives, so its
    /// compute composite agrees with its raster one only at 1 (tests/visibility.rs).
    pub anisotropy: u16,
    /// Two Beckmann lobes instead of one in the skin's specular (as Unreal's and HDRP's skin
    /// have); `None`: one lobe of `roughness`.
    pub dual_lobe: Option<DualLobe>,
}

/// The skin's specular as two Kelemen/Szirmay-Kalos lobes: f = (1 − mix)·f(m1) + mix·f(m2), and
/// the diffuse gets what both leave, ρdt = (1 − mix)·ρdt(m1) + mix·ρdt(m2) (ρdt is linear in
/// the BRDF). The roughnesses are those at the `roughness` setting; a material with its own
/// roughness m scales both by m / roughness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualLobe {
    /// Beckmann roughness of the first lobe, (0, 1].
    pub m1: f32,
    /// Beckmann roughness of the second lobe, (0, 1].
    pub m2: f32,
    /// The second lobe's share, [0, 1].
    pub mix: f32,
}

impl std::str::FromStr for DualLobe {
    type Err = String;
    /// `M1,M2,MIX`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let [m1, m2, mix] = parts[..] else {
            return Err(format!(
                "'{text}': give M1,M2,MIX (two Beckmann roughnesses and the second lobe's share), e.g. 0.35,0.15,0.15"
            ));
        };
        let number = |what: &str, v: &str| {
            v.parse::<f32>()
                .map_err(|_| format!("'{text}': {what} '{v}' is not a number"))
        };
        let lobe = DualLobe {
            m1: number("M1", m1)?,
            m2: number("M2", m2)?,
            mix: number("MIX", mix)?,
        };
        lobe.check().map_err(|p| format!("'{text}': {p}"))?;
        Ok(lobe)
    }
}

impl DualLobe {
    /// Why these values cannot serve, if they cannot.
    pub fn check(&self) -> Result<(), String> {
        for (what, m) in [("M1", self.m1), ("M2", self.m2)] {
            if !(m.is_finite() && m > 0.0 && m <= 1.0) {
                return Err(format!("{what} = {m} must be a roughness in (0, 1]"));
            }
        }
        if !(self.mix.is_finite() && (0.0..=1.0).contains(&self.mix)) {
            return Err(format!("MIX = {} must be between 0 and 1", self.mix));
        }
        Ok(())
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 1920,
            height: 1080,
            irradiance_size: 2048,
            shadow_size: 2048,
            mix: 0.5,
            roughness: 0.3,
            rho_s: 0.18,
            sss: true,
            stretch: true,
            specular: true,
            tsm: true,
            exposure: 1.0,
            mm_per_unit: 1.0,
            ambient_sky: [0.10, 0.11, 0.13],
            ambient_ground: [0.05, 0.04, 0.035],
            background: [0.02, 0.02, 0.025],
            background_environment: false,
            lut_size: 256,
            method: ScatterMethod::TextureSpace,
            blur_taps: Default::default(),
            wide_gaussians: Default::default(),
            anti_aliasing: super::AntiAliasing::Fxaa,
            composite: CompositeMode::Auto,
            shadow_maps: ShadowMapMode::Auto,
            visibility: VisibilityMode::Auto,
            anisotropy: 8,
            dual_lobe: None,
        }
    }
}

/// What [`SkinRenderer::update_settings`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SettingsChange {
    /// Nothing changed.
    None,
    /// Applied: the next frame uses them (uniforms, and the screen targets where the method or
    /// the size changed; the anti-aliasing is a uniform of the tone map).
    Applied,
    /// Not applied: this field is built into the renderer's textures or pipelines (the atlas
    /// size, the shadow map size, the lookup tables, the model's scale, the blur's taps); make a
    /// new [`SkinRenderer`] with them.
    NeedsRebuild(&'static str),
}

impl RenderSettings {
    /// Checks the values a renderer cannot use (NaN, out of range), `max_dim` being the
    /// adapter's largest texture side.
    pub fn check(&self, max_dim: u32) -> Result<(), RenderError> {
        // The same rules as every way a person gives them (crate::ranges).
        let rule =
            |name: &'static str, v: f32, check: fn(f32) -> Result<(), crate::ranges::Rule>| {
                check(v).map_err(|rule| RenderError::setting(name, v, rule))
            };
        rule("exposure", self.exposure, crate::ranges::exposure)?;
        rule("mm_per_unit", self.mm_per_unit, crate::ranges::mm_per_unit)?;
        rule("mix", self.mix, crate::ranges::mix)?;
        rule("rho_s", self.rho_s, crate::ranges::rho_s)?;
        if let Some(lobe) = &self.dual_lobe {
            lobe.check()
                .map_err(|p| RenderError::setting("dual_lobe", format!("{lobe:?}"), p))?;
        }
        // The frame clamps the roughness to at least 0.02; 0 is taken.
        if !(0.0..=1.0).contains(&self.roughness) {
            return Err(RenderError::setting(
                "roughness",
                self.roughness,
                "must be between 0 and 1",
            ));
        }
        for (name, c) in [
            ("ambient_sky", self.ambient_sky),
            ("ambient_ground", self.ambient_ground),
            ("background", self.background),
        ] {
            if !c.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return Err(RenderError::setting(
                    name,
                    format!("{c:?}"),
                    "must be three finite values of at least 0",
                ));
            }
        }
        for (name, v) in [
            ("irradiance_size", self.irradiance_size),
            ("shadow_size", self.shadow_size),
        ] {
            if !(16..=max_dim).contains(&v) {
                return Err(RenderError::setting(
                    name,
                    v,
                    format!("is outside 16..={max_dim} (this adapter's texture limit)"),
                ));
            }
        }
        if !(1..=16).contains(&self.anisotropy) {
            return Err(RenderError::setting(
                "anisotropy",
                self.anisotropy,
                "is outside 1..=16",
            ));
        }
        if !(16..=4096).contains(&self.lut_size) {
            return Err(RenderError::setting(
                "lut_size",
                self.lut_size,
                "is outside 16..=4096",
            ));
        }
        Ok(())
    }

    /// The first field that only a new renderer can change, if `other` differs there.
    pub fn rebuild_field(&self, other: &RenderSettings) -> Option<&'static str> {
        if self.irradiance_size != other.irradiance_size {
            Some("irradiance_size")
        } else if self.shadow_size != other.shadow_size {
            Some("shadow_size")
        } else if self.lut_size != other.lut_size {
            Some("lut_size")
        } else if self.mm_per_unit != other.mm_per_unit {
            Some("mm_per_unit")
        } else if self.blur_taps != other.blur_taps {
            Some("blur_taps")
        } else if self.wide_gaussians != other.wide_gaussians {
            Some("wide_gaussians")
        } else if self.anisotropy != other.anisotropy {
            Some("anisotropy")
        } else if self.shadow_maps != other.shadow_maps {
            Some("shadow_maps")
        } else if self.visibility != other.visibility {
            Some("visibility")
        } else {
            None
        }
    }
}

impl SkinRenderer {
    /// The settings the renderer draws with.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Change settings: `change` edits a copy, which is checked, then applied, or refused with
    /// [`SettingsChange::NeedsRebuild`] (and nothing changed) when it touches a field built into
    /// the renderer.
    pub fn update_settings(
        &mut self,
        ctx: &GpuContext,
        change: impl FnOnce(&mut RenderSettings),
    ) -> Result<SettingsChange, RenderError> {
        let mut next = self.settings.clone();
        change(&mut next);
        if next == self.settings {
            return Ok(SettingsChange::None);
        }
        next.check(ctx.device.limits().max_texture_dimension_2d)?;
        if let Some(field) = self.settings.rebuild_field(&next) {
            return Ok(SettingsChange::NeedsRebuild(field));
        }
        let size = (next.width, next.height);
        self.settings = next;
        if size != self.targets.size {
            self.targets = self.screen_targets(ctx, size);
        }
        self.apply_settings(ctx);
        Ok(SettingsChange::Applied)
    }
}
