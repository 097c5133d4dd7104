//! `dermis render`: one image of a model (the built-in head by default), written as an sRGB PNG.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::scene_args::{SceneArgs, check_output_path};
use crate::gpu::{AdapterChoice, GpuContext};
use crate::ranges;
use crate::render::{
    AntiAliasing, CompositeMode, DebugView, RenderSettings, ScatterMethod, ShadowMapMode,
    SkinRenderer, VisibilityMode,
};
use crate::scene::spec::{Scene, describe_extent};

/// Default output when `--out` is not given; never overwritten silently.
pub const DEFAULT_OUT: &str = "dermis.png";

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// Output image, by its extension: .png (tone-mapped sRGB), or .exr / .hdr (the linear,
    /// scene-referred radiance before tone mapping, times --exposure; 32-bit float RGB in EXR).
    /// Written atomically: a failed render leaves no file. Without --out the image goes to
    /// dermis.png, and an existing dermis.png is not overwritten.
    #[arg(long, short, value_name = "PNG|EXR|HDR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub render: RenderOptions,
    #[command(flatten)]
    pub motion: super::motion_args::MotionArgs,
    /// Also write one image with every intermediate texture side by side (final, irradiance,
    /// stretch, each Gaussian, diffuse, specular, thickness, transmitted, occlusion; left to
    /// right, top to bottom).
    #[arg(long = "passes-sheet", value_name = "PNG")]
    pub passes_sheet: Option<PathBuf>,
}

/// Options of the method and of the image, shared by `render`, `bench` and `view`.
#[derive(Args, Debug, Clone)]
pub struct RenderOptions {
    /// How light scatters under the skin: tsd (texture-space diffusion, d'Eon & Luebke: the
    /// Gaussian blurs run in the UV atlas) or ssss (separable screen-space scattering, Jimenez et
    /// al.: the same profile's Gaussians blurred over the image, following the surface's depth).
    /// Both use the same profile, lights, shadows, translucency and specular.
    #[arg(long, value_name = "METHOD", default_value = "tsd")]
    pub method: ScatterMethod,
    /// Anti-aliasing of the final image: none, or fxaa (FXAA, Lottes 2009: edges found by the
    /// contrast of the tone-mapped neighbours and blended across, in the tone-map pass; smooths
    /// the stair steps of silhouettes; no extra pass or target).
    #[arg(long = "aa", value_name = "none|fxaa", default_value_t = RenderSettings::default().anti_aliasing)]
    pub anti_aliasing: AntiAliasing,
    /// Where the composite (the pass that shades each pixel) runs: compute (a thin raster pass
    /// writes which triangle each pixel sees, then compute shades it: fast on GPUs whose fragment
    /// stage is slow), raster (a depth pre-pass, then fragment shading), or auto (compute on GPUs
    /// that support primitive indices, raster on CPU adapters such as lavapipe). The images
    /// agree (docs/PERFORMANCE.md).
    #[arg(long, value_name = "auto|raster|compute", default_value_t = RenderSettings::default().composite)]
    pub composite: CompositeMode,
    /// Where the shadow and translucent shadow maps are rasterised: compute (each triangle
    /// rasterised by compute invocations, for GPUs whose raster pipeline is the limit),
    /// raster (the raster pipeline), or auto (the raster pipeline on CPU adapters such as
    /// lavapipe, compute on GPUs: 3× faster on the H200). The maps and images agree
    /// (docs/PERFORMANCE.md).
    #[arg(long, value_name = "auto|raster|compute", default_value_t = RenderSettings::default().shadow_maps)]
    pub shadow_maps: ShadowMapMode,
    /// How the compute composite's visibility buffer (which triangle each pixel sees) is made:
    /// raster (a thin raster pass), compute (the triangles rasterised by compute invocations),
    /// or auto (raster on CPU adapters such as lavapipe, compute on GPUs: 3.4× faster on the
    /// H200). Frames with blended materials, drawn against a host's depth, or whose near plane
    /// cuts the model take the raster pass. The buffers and images agree
    /// (docs/PERFORMANCE.md).
    #[arg(long, value_name = "auto|raster|compute", default_value_t = RenderSettings::default().visibility)]
    pub visibility: VisibilityMode,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1920)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 1080)]
    pub height: u32,
    /// GPU adapter: a case-insensitive part of its name (see `dermis adapters`). Also
    /// WGPU_ADAPTER_NAME; WGPU_BACKEND=vulkan|gl|metal|dx12 picks the backend.
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Pre-scatter share of the albedo: irradiance × albedo^mix, exit × albedo^(1−mix).
    #[arg(long, default_value_t = 0.5)]
    pub mix: f32,
    /// Beckmann roughness m of the Kelemen/Szirmay-Kalos specular, for the skin materials that
    /// give none of their own (a glTF roughnessFactor below 1 or a metallic-roughness map wins).
    #[arg(long, default_value_t = 0.3)]
    pub roughness: f32,
    /// The skin's specular as two Beckmann lobes, `M1,M2,MIX`: f = (1 − MIX)·f(M1) + MIX·f(M2),
    /// with the diffuse getting what both leave (ρdt of both lobes). M1 and M2 are the lobes'
    /// roughness at --roughness; a material with its own roughness scales both. Unreal's and
    /// HDRP's skin use such a pair, e.g. 0.35,0.15,0.15.
    #[arg(long = "dual-lobe", value_name = "M1,M2,MIX")]
    pub dual_lobe: Option<crate::render::DualLobe>,
    /// Specular intensity ρs (scaled per texel by the specular map, if any).
    #[arg(long = "rho-s", default_value_t = 0.18)]
    pub rho_s: f32,
    /// Side of the square irradiance atlas in texels (512 to 4096).
    #[arg(long = "irradiance-size", default_value_t = 2048)]
    pub irradiance_size: u32,
    /// Side of each light's shadow map in texels.
    #[arg(long = "shadow-size", default_value_t = 2048)]
    pub shadow_size: u32,
    /// Turn subsurface scattering off (plain Lambert diffuse with the same lighting).
    #[arg(long = "no-sss")]
    pub no_sss: bool,
    /// Blur with a uniform width instead of the stretch maps (shows what stretch correction does).
    #[arg(long = "no-stretch")]
    pub no_stretch: bool,
    /// Turn the specular reflection off.
    #[arg(long = "no-specular")]
    pub no_specular: bool,
    /// Turn the translucent shadow maps off (no light through ears and nostrils).
    #[arg(long = "no-tsm")]
    pub no_tsm: bool,
    /// Exposure multiplier before tone mapping (ACES filmic, Narkowicz fit).
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// Show an intermediate: irradiance, stretch, gaussian:N (N from 1), diffuse, specular,
    /// thickness (grey = mm crossed / 10), transmitted (light through thin parts only) or
    /// occlusion (the share of the sky each point sees, from rays against the mesh).
    #[arg(long = "debug-view", value_name = "VIEW", default_value = "final")]
    pub debug_view: DebugView,
    /// What is behind the model: `env` (the environment, as the camera would see it) or a
    /// linear colour `R,G,B`. Default: a solid dark grey, 0.02,0.02,0.025.
    #[arg(long, value_name = "env|R,G,B")]
    pub background: Option<Background>,
}

/// `--background`: the environment or a colour.
#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    Environment,
    Color([f32; 3]),
}

impl std::str::FromStr for Background {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim().eq_ignore_ascii_case("env") {
            return Ok(Background::Environment);
        }
        let c: Vec<f32> = s
            .split(',')
            .map(|x| x.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("'{s}': use env or a linear colour R,G,B such as 0.1,0.1,0.1"))?;
        match c[..] {
            [r, g, b] if [r, g, b].iter().all(|x| x.is_finite() && *x >= 0.0) => {
                Ok(Background::Color([r, g, b]))
            }
            _ => Err(format!(
                "'{s}': a colour is three finite, non-negative numbers R,G,B"
            )),
        }
    }
}

impl RenderOptions {
    pub fn settings(&self, scene: &Scene) -> Result<RenderSettings> {
        let o = self;
        checked("--mix", o.mix, ranges::mix)?;
        checked("--roughness", o.roughness, ranges::roughness)?;
        checked("--rho-s", o.rho_s, ranges::rho_s)?;
        checked("--exposure", o.exposure, ranges::exposure)?;
        checked(
            "--irradiance-size",
            o.irradiance_size,
            ranges::irradiance_size,
        )?;
        checked("--shadow-size", o.shadow_size, ranges::shadow_size)?;
        if o.width == 0 || o.height == 0 {
            bail!("--width and --height must be at least 1");
        }
        if o.background == Some(Background::Environment) && scene.environment.is_none() {
            bail!(
                "--background env shows the environment, and there is none (--env none); give --env studio or a panorama"
            );
        }
        Ok(RenderSettings {
            width: o.width,
            height: o.height,
            irradiance_size: o.irradiance_size,
            shadow_size: o.shadow_size,
            mix: o.mix,
            roughness: o.roughness,
            rho_s: o.rho_s,
            sss: !o.no_sss,
            stretch: !o.no_stretch,
            specular: !o.no_specular,
            tsm: !o.no_tsm,
            exposure: o.exposure,
            mm_per_unit: scene.mm_per_unit,
            ambient_sky: scene.ambient.sky,
            ambient_ground: scene.ambient.ground,
            method: o.method,
            background: match &o.background {
                Some(Background::Color(c)) => *c,
                _ => RenderSettings::default().background,
            },
            background_environment: o.background == Some(Background::Environment),
            blur_taps: crate::render::gaussian_chain::BlurTaps::from_env(),
            wide_gaussians: crate::render::gaussian_chain::WideGaussians::from_env(),
            anti_aliasing: o.anti_aliasing,
            composite: o.composite,
            shadow_maps: o.shadow_maps,
            visibility: o.visibility,
            dual_lobe: o.dual_lobe,
            ..RenderSettings::default()
        })
    }
}

/// `option value: rule` where `value` breaks its range.
fn checked<T: std::fmt::Display + Copy>(
    option: &str,
    value: T,
    check: fn(T) -> Result<(), ranges::Rule>,
) -> Result<()> {
    check(value).map_err(|rule| anyhow::anyhow!("{option} {value}: {rule}"))
}

/// Opens the GPU named by `--adapter` / WGPU_ADAPTER_NAME.
pub fn open_gpu(adapter: &Option<String>) -> Result<GpuContext> {
    let ctx = GpuContext::headless(&AdapterChoice::from_env_or(adapter.clone()))?;
    eprintln!("GPU: {}", ctx.describe());
    Ok(ctx)
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let out = match &args.out {
        Some(p) => p.clone(),
        None => {
            let p = PathBuf::from(DEFAULT_OUT);
            if p.exists() {
                bail!(
                    "{DEFAULT_OUT} exists; pass `--out {DEFAULT_OUT}` to overwrite it, or another --out"
                );
            }
            p
        }
    };
    check_output_path(&out, "--out")?;
    let kind = crate::io::ImageKind::of(&out).ok_or_else(|| {
        anyhow::anyhow!(
            "--out {}: name a .png (tone-mapped), .exr or .hdr (linear radiance) file",
            out.display()
        )
    })?;
    if let Some(sheet) = &args.passes_sheet {
        check_output_path(sheet, "--passes-sheet")?;
    }
    let t0 = Instant::now();
    let scene = args.scene.load()?;
    eprintln!("{}", describe_extent(&scene));
    let settings = args.render.settings(&scene)?;
    let pose = args.motion.pose(&scene.model)?;
    let ctx = open_gpu(&args.render.adapter)?;
    let mut renderer = SkinRenderer::new(&ctx, &scene.model, &scene.profile, settings.clone())?;
    note_composite(&renderer);
    if let Some(pose) = &pose {
        renderer.set_pose(&ctx, pose);
    }
    light_by_environment(&ctx, &mut renderer, &scene);
    let camera = scene.camera_for(settings.width as f32 / settings.height as f32);
    eprintln!(
        "rendering {}×{} (irradiance {}², {} lights, profile '{}')…",
        settings.width,
        settings.height,
        settings.irradiance_size,
        scene.lights.len(),
        scene.profile.name
    );
    let rgba = renderer.render_image(&ctx, &camera, &scene.lights, args.render.debug_view)?;
    if kind == crate::io::ImageKind::Png {
        crate::io::save_png_rgba8(&out, settings.width, settings.height, &rgba)
    } else {
        let (w, h, rgb) = linear_image(&ctx, &renderer)?;
        crate::io::save_float_rgb(&out, kind, w, h, rgb)
    }
    .with_context(|| format!("writing --out {}", out.display()))?;
    eprintln!(
        "wrote {} ({:.1} s)",
        out.display(),
        t0.elapsed().as_secs_f32()
    );
    if let Some(sheet) = &args.passes_sheet {
        let (w, h, rgba) = passes_sheet(&ctx, &mut renderer, &scene, &camera)?;
        crate::io::save_png_rgba8(sheet, w, h, &rgba)
            .with_context(|| format!("writing --passes-sheet {}", sheet.display()))?;
        eprintln!(
            "wrote {} (passes: {})",
            sheet.display(),
            renderer
                .available_views()
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

/// Lights the renderer by the scene's environment, if it has one, saying what that costs.
pub fn light_by_environment(ctx: &GpuContext, renderer: &mut SkinRenderer, scene: &Scene) {
    if let Some(env) = &scene.environment {
        let t0 = Instant::now();
        eprintln!(
            "environment '{}' ({}×{}): prefiltering, occlusion of the mesh…",
            env.environment.name, env.environment.width, env.environment.height
        );
        renderer.set_environment(ctx, Some(env.settings()));
        eprintln!("environment ready ({:.1} s)", t0.elapsed().as_secs_f32());
    }
}

/// The last frame's linear radiance (before tone mapping, times the exposure) as RGB floats.
pub fn linear_image(ctx: &GpuContext, renderer: &SkinRenderer) -> Result<(u32, u32, Vec<f32>)> {
    let texture = renderer.hdr_texture();
    let (data, channels) = crate::gpu::readback::read_texture_f32(ctx, texture)?;
    let exposure = renderer.settings().exposure;
    let rgb: Vec<f32> = data
        .chunks_exact(channels as usize)
        .flat_map(|p| [p[0] * exposure, p[1] * exposure, p[2] * exposure])
        .collect();
    Ok((texture.width(), texture.height(), rgb))
}

/// Renders every view at a quarter of the image size and tiles them, four to a row.
pub fn passes_sheet(
    ctx: &GpuContext,
    renderer: &mut SkinRenderer,
    scene: &Scene,
    camera: &crate::scene::camera::Camera,
) -> Result<(u32, u32, Vec<u8>)> {
    let (full_w, full_h) = (renderer.settings().width, renderer.settings().height);
    let (tw, th) = ((full_w / 4).max(64), (full_h / 4).max(36));
    let views = renderer.available_views();
    let cols = 4u32;
    let rows = (views.len() as u32).div_ceil(cols);
    let (w, h) = (tw * cols, th * rows);
    let mut sheet = vec![0u8; (w * h * 4) as usize];
    renderer.resize(ctx, tw, th);
    for (i, view) in views.iter().enumerate() {
        let tile = renderer.render_image(ctx, camera, &scene.lights, *view)?;
        let (cx, cy) = ((i as u32 % cols) * tw, (i as u32 / cols) * th);
        for y in 0..th {
            let src = &tile[(y * tw * 4) as usize..((y + 1) * tw * 4) as usize];
            let start = (((cy + y) * w + cx) * 4) as usize;
            sheet[start..start + src.len()].copy_from_slice(src);
        }
    }
    renderer.resize(ctx, full_w, full_h);
    Ok((w, h, sheet))
}

/// Says so when `--composite compute` was asked for and the raster composite draws instead.
pub(crate) fn note_composite(renderer: &SkinRenderer) {
    if renderer.settings().composite == CompositeMode::Compute && !renderer.composite_in_compute() {
        eprintln!(
            "note: --composite compute needs primitive indices (Vulkan geometryShader), which \
             this device lacks, or a mesh of at most 255 primitives of at most 2^24 triangles \
             each: drawing with the raster composite"
        );
    }
}
