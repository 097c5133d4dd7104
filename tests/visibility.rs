//! The composite through a visibility buffer (`--composite compute`) against the raster
//! composite, in the scenes of the goldens (both methods, the built-in head, the studio, the
//! scan with its maps, a panorama behind it). The compute shading rebuilds from the triangle and
//! the pixel's ray what the rasteriser interpolates; a wrong triangle, wrong barycentrics, a
//! wrong side or wrong material maps would each move the image far past the bounds (the last
//! test shows a 20% roughness change moving it far further).
//!
//! The linear images (before the tone map) are compared, and the final ones: mean FLIP over the
//! model at most 0.01 (issue 17's bound against the goldens), and at most two levels apart
//! anywhere.
//!
//! Both paths filter the material maps trilinearly here (`anisotropy: 1`): lavapipe's
//! anisotropic filter in compute takes its footprint from the invocations' layout, not from the
//! derivatives given to textureSampleGrad, so with the default 8 its compute images differ
//! (mean FLIP 0.025 on the built-in head, all in minified maps: the eyes' irises, the lips).
//! On the H100 both paths were compared at the default (docs/PERFORMANCE.md).

mod common;

use common::compare::hdr_difference;
use common::gpu;
use dermis::gpu::GpuContext;
use dermis::ibl::EnvironmentLight;
use dermis::render::environment::EnvironmentSettings;
use dermis::render::{CompositeMode, DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::environment::{Environment, studio};
use dermis::scene::light::Light;
use dermis::scene::mesh::Model;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

const W: u32 = 320;
const H: u32 = 240;
/// Mean FLIP over the model the final images may differ by (issue 17's bound against the goldens).
const THRESHOLD: f32 = 0.01;
/// The linear images (before the tone map): mean difference over mean value, and the share of
/// pixels more than 1% apart.
/// Measured on lavapipe: at most 0.0007% and 0.008% (one pixel in 12,000): the compute shading
/// rebuilds the rasteriser's interpolation to float rounding.
const HDR_BOUND: f64 = 1e-4;
const FAR_BOUND: f64 = 1e-3;
/// The final images may differ by one level more than rounding allows: lavapipe's own sRGB
/// encoding (the raster tone map writes an sRGB target) is not the shader's exact curve (the
/// compute tone map's). That alone gives the FLIP of 0.007 measured (±1 level noise everywhere
/// gives 0.013, tests/render_golden.rs).
const MAX_LEVELS: i32 = 2;
/// ... except for this share of the pixels (measured: at most 4 of 76,800; the bound is 15).
const MAX_APART: f64 = 2e-4;

/// The settings of tests/render_golden.rs (`frontal` false) or tests/environment.rs (true).
fn settings(mm_per_unit: f32, method: ScatterMethod, frontal: bool) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        irradiance_size: 512,
        shadow_size: 512,
        mm_per_unit,
        method,
        background: if frontal {
            [0.0; 3]
        } else {
            RenderSettings::default().background
        },
        ..RenderSettings::default()
    }
}

struct Scene<'a> {
    /// The golden whose scene this is, or what it shows.
    name: String,
    model: &'a Model,
    settings: RenderSettings,
    environment: Option<EnvironmentSettings>,
    lights: Vec<Light>,
    frontal: bool,
}

/// The final image (sRGB bytes) and the linear HDR image before the tone map (RGBA f32).
fn render(ctx: &GpuContext, scene: &Scene<'_>, composite: CompositeMode) -> (Vec<u8>, Vec<f32>) {
    let (min, max) = dermis::render::model_bounds(scene.model);
    let mut camera = Camera::framing(min, max, W as f32 / H as f32);
    if scene.frontal {
        let distance = (camera.eye - camera.target).length();
        camera.eye = camera.target + glam::Vec3::Z * distance;
    }
    let s = RenderSettings {
        composite,
        // lavapipe's anisotropic filter in compute ignores the derivatives it is given (it takes
        // them from the invocations' layout): both paths filter trilinearly here.
        anisotropy: 1,
        ..scene.settings.clone()
    };
    let mut r = SkinRenderer::new(ctx, scene.model, &Profile::skin(), s).unwrap();
    if let Some(env) = &scene.environment {
        r.set_environment(ctx, Some(env.clone()));
    }
    let image = r
        .render_image(ctx, &camera, &scene.lights, DebugView::Final)
        .unwrap();
    let (linear, channels) = dermis::gpu::readback::read_texture_f32(ctx, r.hdr_texture()).unwrap();
    assert_eq!(channels, 4);
    (image, linear)
}

/// Mean FLIP over the model (the pixels off the background), as the goldens measure it.
fn model_flip(a: &[u8], b: &[u8]) -> f32 {
    common::compare::model_flip(W, H, a, b)
}

fn lit_by(env: &Environment) -> EnvironmentSettings {
    EnvironmentSettings {
        light: EnvironmentLight::new(env),
        rotate_deg: 0.0,
        intensity: 1.0,
    }
}

fn require_primitive_index(ctx: &GpuContext) {
    assert!(
        ctx.device
            .features()
            .contains(wgpu::Features::PRIMITIVE_INDEX),
        "adapter {} has no primitive indices (Vulkan geometryShader): the visibility buffer \
         cannot be tested on it",
        ctx.describe()
    );
}

/// Renders `scene` both ways; the compute image must match the raster one.
fn check(ctx: &GpuContext, scene: &Scene<'_>) -> f64 {
    let (raster, raster_hdr) = render(ctx, scene, CompositeMode::Raster);
    let (compute, compute_hdr) = render(ctx, scene, CompositeMode::Compute);
    let name = scene.name.as_str();
    let (relative, far) = hdr_difference(&raster_hdr, &compute_hdr);
    let between = model_flip(&raster, &compute);
    eprintln!(
        "{name}: linear image {:.4}% apart, {:.3}% of pixels over 1%; final image mean FLIP {between:.5}",
        relative * 100.0,
        far * 100.0
    );
    assert!(
        raster != compute,
        "{name}: the compute image is the raster one byte for byte: did the compute path run?"
    );
    assert!(
        relative < HDR_BOUND && far < FAR_BOUND,
        "{name}: the compute composite's linear image is {:.4}% from the raster one's, {:.3}% of \
         pixels over 1% (bounds {}%, {}%)",
        relative * 100.0,
        far * 100.0,
        HDR_BOUND * 100.0,
        FAR_BOUND * 100.0
    );
    assert!(
        between <= THRESHOLD,
        "{name}: compute against raster: mean FLIP {between:.4} > {THRESHOLD}"
    );
    // Pixels more than two levels apart (FXAA can decide an edge otherwise on a difference of
    // rounding, and then blends differently there).
    let apart = raster
        .chunks_exact(4)
        .zip(compute.chunks_exact(4))
        .filter(|(a, b)| (0..3).any(|c| (a[c] as i32 - b[c] as i32).abs() > MAX_LEVELS))
        .count();
    eprintln!("{name}: {apart} pixels more than {MAX_LEVELS} levels apart");
    assert!(
        apart as f64 <= MAX_APART * (W * H) as f64,
        "{name}: {apart} pixels of the final images are more than {MAX_LEVELS} levels apart"
    );
    relative
}

#[test]
fn compute_composite_matches_raster_on_the_built_in_head() {
    let ctx = gpu();
    require_primitive_index(&ctx);
    let head = builtin_head(HeadDetail::default());
    for (golden, method) in [
        ("builtin-head-sss", ScatterMethod::TextureSpace),
        ("builtin-head-ssss", ScatterMethod::ScreenSpace),
    ] {
        check(
            &ctx,
            &Scene {
                name: golden.into(),
                model: &head,
                settings: settings(HEAD_MM_PER_UNIT, method, false),
                environment: None,
                lights: vec![Light::default_key()],
                frontal: false,
            },
        );
    }
}

#[test]
fn compute_composite_matches_raster_in_the_studio() {
    let ctx = gpu();
    require_primitive_index(&ctx);
    let head = builtin_head(HeadDetail::default());
    for method in ScatterMethod::ALL {
        check(
            &ctx,
            &Scene {
                name: format!("builtin-head-studio-{method}"),
                model: &head,
                settings: settings(HEAD_MM_PER_UNIT, method, true),
                environment: Some(lit_by(&studio())),
                lights: vec![Light::default_key()],
                frontal: true,
            },
        );
    }
}

/// The scan: material maps (albedo, normal, specular) read with the derivatives the compute
/// shading computes, and a real panorama shown behind the head.
#[test]
fn compute_composite_matches_raster_on_the_scan() {
    let ctx = gpu();
    require_primitive_index(&ctx);
    let lps = common::lee_perry_smith();
    check(
        &ctx,
        &Scene {
            name: "lee-perry-smith".into(),
            model: &lps,
            settings: settings(common::LPS_MM_PER_UNIT, ScatterMethod::TextureSpace, false),
            environment: None,
            lights: vec![Light::default_key()],
            frontal: false,
        },
    );
    let (env, _) =
        Environment::load(&common::shared_environment("potsdamer_platz_1k.hdr")).unwrap();
    for method in ScatterMethod::ALL {
        check(
            &ctx,
            &Scene {
                name: format!("lee-perry-smith-potsdamer-{method}"),
                model: &lps,
                settings: settings(common::LPS_MM_PER_UNIT, method, true),
                environment: Some(lit_by(&env)),
                lights: vec![],
                frontal: true,
            },
        );
        // The panorama behind the head: the first dispatch writes it where no triangle is.
        check(
            &ctx,
            &Scene {
                name: format!("lee-perry-smith, the panorama behind, {method}"),
                model: &lps,
                settings: RenderSettings {
                    background_environment: true,
                    ..settings(common::LPS_MM_PER_UNIT, method, true)
                },
                environment: Some(lit_by(&env)),
                lights: vec![Light::default_key()],
                frontal: true,
            },
        );
    }
}

/// The bounds tell a real change: the same scene with the roughness a fifth higher (a change a
/// user would see on the skin's sheen) moves the linear image far past the bound.
#[test]
fn the_bound_tells_a_real_change() {
    let ctx = gpu();
    require_primitive_index(&ctx);
    let head = builtin_head(HeadDetail::default());
    let base = Scene {
        name: "builtin-head-sss".into(),
        model: &head,
        settings: settings(HEAD_MM_PER_UNIT, ScatterMethod::TextureSpace, false),
        environment: None,
        lights: vec![Light::default_key()],
        frontal: false,
    };
    let between = check(&ctx, &base);
    let (_, compute) = render(&ctx, &base, CompositeMode::Compute);
    let changed = Scene {
        settings: RenderSettings {
            roughness: base.settings.roughness * 1.2,
            ..base.settings.clone()
        },
        ..base
    };
    let (_, raster) = render(&ctx, &changed, CompositeMode::Raster);
    let (moved, far) = hdr_difference(&raster, &compute);
    eprintln!(
        "roughness × 1.2: linear image {:.3}% apart, {:.1}% of pixels over 1% (the paths: {:.4}%)",
        moved * 100.0,
        far * 100.0,
        between * 100.0
    );
    assert!(
        moved > 10.0 * HDR_BOUND && far > 10.0 * FAR_BOUND,
        "a 20% roughness change moves the linear image by only {:.4}%",
        moved * 100.0
    );
}

/// The visibility buffer is built only when the setting asks for compute on the adapter: a
/// renderer built for the raster composite has none, and switching the setting later builds it
/// (an applied change, no rebuild) and then draws the image a renderer built for compute draws.
#[test]
fn switching_to_compute_later_builds_the_visibility_buffer() {
    let ctx = gpu();
    require_primitive_index(&ctx);
    let head = builtin_head(HeadDetail::COARSE);
    let scene = Scene {
        name: "coarse built-in head".into(),
        model: &head,
        settings: settings(HEAD_MM_PER_UNIT, ScatterMethod::TextureSpace, false),
        environment: None,
        lights: vec![Light::default_key()],
        frontal: false,
    };
    let (min, max) = dermis::render::model_bounds(&head);
    let camera = Camera::framing(min, max, W as f32 / H as f32);
    let raster = RenderSettings {
        composite: CompositeMode::Raster,
        anisotropy: 1,
        ..scene.settings.clone()
    };
    let mut r = SkinRenderer::new(&ctx, &head, &Profile::skin(), raster).unwrap();
    assert!(!r.composite_in_compute());
    let change = r
        .update_settings(&ctx, |s| s.composite = CompositeMode::Compute)
        .unwrap();
    assert_eq!(change, dermis::render::SettingsChange::Applied);
    assert!(r.composite_in_compute());
    let switched = r
        .render_image(&ctx, &camera, &scene.lights, DebugView::Final)
        .unwrap();
    let (fresh, _) = render(&ctx, &scene, CompositeMode::Compute);
    assert!(
        switched == fresh,
        "the switched renderer draws another image"
    );
}
