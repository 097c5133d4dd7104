//! Light from the whole sky through the GPU chain: the white furnace for both methods (diffuse
//! alone gives back the sky's radiance, diffuse + specular never more), rotating the sky moves
//! the lit side of the head, the occlusion view is dark where the head hides its sky, and golden
//! images of the built-in head in the studio and of the Lee Perry-Smith head in a real panorama.

mod common;

use common::golden::{DEFAULT_FLIP_THRESHOLD, assert_golden};
use common::gpu;
use dermis::gpu::GpuContext;
use dermis::ibl::EnvironmentLight;
use dermis::render::environment::EnvironmentSettings;
use dermis::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::environment::{Environment, studio};
use dermis::scene::light::Light;
use dermis::scene::mesh::Model;
use dermis::scene::procedural::uv_sphere;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

const W: u32 = 256;
const H: u32 = 256;

fn settings(mm_per_unit: f32, method: ScatterMethod) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        irradiance_size: 512,
        shadow_size: 512,
        mm_per_unit,
        method,
        background: [0.0; 3],
        ..RenderSettings::default()
    }
}

fn lit_by(env: &Environment, rotate_deg: f32) -> EnvironmentSettings {
    EnvironmentSettings {
        light: EnvironmentLight::new(env),
        rotate_deg,
        intensity: 1.0,
    }
}

/// Renders and reads back the linear image (RGBA f32) and the sRGB one.
fn render(
    ctx: &GpuContext,
    model: &Model,
    s: RenderSettings,
    env: Option<EnvironmentSettings>,
    lights: &[Light],
    view: DebugView,
) -> (Vec<f32>, Vec<u8>) {
    let (min, max) = dermis::render::model_bounds(model);
    // Framed as `render` frames, but from straight ahead (+Z), so that left and right mirror.
    let mut camera = Camera::framing(min, max, s.width as f32 / s.height as f32);
    let distance = (camera.eye - camera.target).length();
    camera.eye = camera.target + glam::Vec3::Z * distance;
    let mut r = SkinRenderer::new(ctx, model, &Profile::skin(), s).unwrap();
    r.set_environment(ctx, env);
    let srgb = r.render_image(ctx, &camera, lights, view).unwrap();
    let (linear, channels) = dermis::gpu::readback::read_texture_f32(ctx, r.hdr_texture()).unwrap();
    assert_eq!(channels, 4);
    (linear, srgb)
}

fn white_sphere() -> Model {
    let mut sphere = uv_sphere(20.0, 64, 32);
    sphere.materials[0].base_color = [1.0; 4];
    sphere
}

/// A sphere of albedo 1 in a uniform sky of radiance L, no lights: every pixel of the sphere
/// shows L (within 2%) with the specular off; with it on, diffuse + specular is at most L and
/// matches, at the centre (N·V = 1), L·[(1 − ρs·ā)(1 − ρs·a(1)) + ρs·a(1)] with ā the cosine
/// average of the lobe's albedo a = 1 − ρdt.
#[test]
fn white_furnace_through_both_methods() {
    let ctx = gpu();
    let l = 0.5f32;
    let sky = Environment::uniform([l; 3]);
    let sphere = white_sphere();
    for method in ScatterMethod::ALL {
        let diffuse_only = RenderSettings {
            specular: false,
            ..settings(1.0, method)
        };
        let (img, _) = render(
            &ctx,
            &sphere,
            diffuse_only,
            Some(lit_by(&sky, 0.0)),
            &[],
            DebugView::Final,
        );
        let sphere_px: Vec<[f32; 3]> = img
            .chunks_exact(4)
            .map(|p| [p[0], p[1], p[2]])
            .filter(|p| p[1] > 0.05 * l)
            .collect();
        assert!(
            sphere_px.len() > (W * H / 4) as usize,
            "{method}: the sphere is small"
        );
        let worst = sphere_px
            .iter()
            .flatten()
            .map(|v| (v / l - 1.0).abs())
            .fold(0.0f32, f32::max);
        eprintln!(
            "{method}: diffuse furnace, worst pixel off by {:.3}%",
            worst * 100.0
        );
        assert!(
            worst < 0.02,
            "{method}: a pixel is {:.2}% off L",
            worst * 100.0
        );

        let (img, _) = render(
            &ctx,
            &sphere,
            settings(1.0, method),
            Some(lit_by(&sky, 0.0)),
            &[],
            DebugView::Final,
        );
        let most = img
            .chunks_exact(4)
            .map(|p| p[0].max(p[1]).max(p[2]))
            .fold(0.0f32, f32::max);
        assert!(
            most <= l * 1.02,
            "{method}: diffuse + specular reaches {most} > L = {l}"
        );
        let (m, rho_s) = (0.3f64, 0.18f64);
        let a1 = dermis::skin::lut::specular_albedo(1.0, m);
        let abar = dermis::ibl::sh::specular_share_bands(m)[0];
        let want = l as f64 * ((1.0 - rho_s * abar) * (1.0 - rho_s * a1) + rho_s * a1);
        let c = ((H / 2) * W + W / 2) as usize * 4;
        let centre = img[c + 1] as f64;
        eprintln!("{method}: furnace with specular, centre {centre:.4}, expected {want:.4}");
        assert!(
            (centre / want - 1.0).abs() < 0.01,
            "{method}: centre {centre} against {want}"
        );
    }
}

/// Mean luminance of the head's left and right halves of the image (x < W/2, x ≥ W/2).
fn halves(img: &[f32]) -> (f64, f64) {
    let (mut left, mut right) = ((0.0, 0usize), (0.0, 0usize));
    for (i, p) in img.chunks_exact(4).enumerate() {
        let y = 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
        if y <= 1e-4 {
            continue;
        }
        let side = if (i as u32 % W) < W / 2 {
            &mut left
        } else {
            &mut right
        };
        side.0 += y;
        side.1 += 1;
    }
    (
        left.0 / left.1.max(1) as f64,
        right.0 / right.1.max(1) as f64,
    )
}

#[test]
fn rotating_the_environment_by_180_degrees_swaps_the_lit_side() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    // Light from the +X half of the sky only (the head's left, the image's right).
    let half = Environment::from_fn(
        "half",
        128,
        64,
        |d| if d.x > 0.0 { [1.0; 3] } else { [0.0; 3] },
    );
    let s = settings(HEAD_MM_PER_UNIT, ScatterMethod::TextureSpace);
    let (a, _) = render(
        &ctx,
        &head,
        s.clone(),
        Some(lit_by(&half, 0.0)),
        &[],
        DebugView::Final,
    );
    let (b, _) = render(
        &ctx,
        &head,
        s,
        Some(lit_by(&half, 180.0)),
        &[],
        DebugView::Final,
    );
    let ((al, ar), (bl, br)) = (halves(&a), halves(&b));
    eprintln!("unrotated: left {al:.4}, right {ar:.4}; rotated: left {bl:.4}, right {br:.4}");
    assert!(
        ar > 2.0 * al,
        "unrotated: the +X side is not the lit one ({al} vs {ar})"
    );
    assert!(
        bl > 2.0 * br,
        "rotated by 180°: the lit side did not move ({bl} vs {br})"
    );
    // The head is nearly symmetric: the swap keeps the brightness.
    assert!((ar / bl - 1.0).abs() < 0.15, "{ar} against {bl}");
}

#[test]
fn the_occlusion_view_is_dark_where_the_head_hides_its_sky() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let s = settings(HEAD_MM_PER_UNIT, ScatterMethod::TextureSpace);
    let (img, _) = render(
        &ctx,
        &head,
        s,
        Some(lit_by(&studio(), 0.0)),
        &[],
        DebugView::Occlusion,
    );
    let values: Vec<f32> = img
        .chunks_exact(4)
        .map(|p| p[0])
        .filter(|&v| v > 1e-3)
        .collect();
    let mut sorted = values.clone();
    sorted.sort_by(f32::total_cmp);
    let q = |p: f32| sorted[((sorted.len() - 1) as f32 * p) as usize];
    let open = values.iter().filter(|&&v| v > 0.9).count() as f32 / values.len() as f32;
    eprintln!(
        "occlusion: {:.0}% of the head above 0.9; 1st percentile {:.3}, 5th {:.3}, least {:.3}",
        open * 100.0,
        q(0.01),
        q(0.05),
        sorted[0]
    );
    assert!(values.iter().all(|&v| v <= 1.0 + 1e-3));
    // Measured on lavapipe: 92% above 0.9; 1st percentile 0.715, least 0.18 (behind the ears,
    // under the chin). Without occlusion every value would be 1.
    assert!(open > 0.8, "most of a head sees most of its sky ({open})");
    assert!(q(0.01) < 0.8, "no part of the head is hidden from its sky");
}

#[test]
fn builtin_head_in_the_studio() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let lights = [Light::default_key()];
    for method in ScatterMethod::ALL {
        let s = RenderSettings {
            width: 320,
            height: 240,
            ..settings(HEAD_MM_PER_UNIT, method)
        };
        let (with_env, img) = render(
            &ctx,
            &head,
            s.clone(),
            Some(lit_by(&studio(), 0.0)),
            &lights,
            DebugView::Final,
        );
        let (without, _) = render(&ctx, &head, s, None, &lights, DebugView::Final);
        // The studio adds light on every side (the hemisphere ambient it replaces is dimmer).
        let sum = |img: &[f32]| img.chunks_exact(4).map(|p| p[1] as f64).sum::<f64>();
        assert!(
            sum(&with_env) > 1.05 * sum(&without),
            "{method}: the studio adds no light"
        );
        assert_golden(
            &format!("builtin-head-studio-{method}"),
            320,
            240,
            &img,
            DEFAULT_FLIP_THRESHOLD,
        );
    }
}

#[test]
fn lee_perry_smith_in_a_real_panorama() {
    let ctx = gpu();
    let lps = common::lee_perry_smith();
    let (env, _) =
        Environment::load(&common::shared_environment("potsdamer_platz_1k.hdr")).unwrap();
    for method in ScatterMethod::ALL {
        let s = RenderSettings {
            width: 320,
            height: 240,
            ..settings(common::LPS_MM_PER_UNIT, method)
        };
        let (_, img) = render(
            &ctx,
            &lps,
            s,
            Some(lit_by(&env, 0.0)),
            &[],
            DebugView::Final,
        );
        assert_golden(
            &format!("lee-perry-smith-potsdamer-{method}"),
            320,
            240,
            &img,
            DEFAULT_FLIP_THRESHOLD,
        );
    }
}

/// The environment's sources are still lights: with the key light turning, their shadow layers
/// are kept from frame to frame, and the image is the one a fresh renderer draws.
#[test]
fn kept_shadow_layers_give_the_image_of_a_fresh_render() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::COARSE);
    let s = settings(HEAD_MM_PER_UNIT, ScatterMethod::TextureSpace);
    let env = lit_by(&studio(), 0.0);
    assert_eq!(
        env.light.sources.len(),
        3,
        "the studio's discs are its sources"
    );
    let turned = |deg: f32| {
        let mut l = Light::default_key();
        if let dermis::scene::light::LightKind::Directional { from } = &mut l.kind {
            *from = glam::Quat::from_rotation_y(deg.to_radians()) * *from;
        }
        [l]
    };
    let (min, max) = dermis::render::model_bounds(&head);
    let camera = Camera::framing(min, max, 1.0);
    let mut r = SkinRenderer::new(&ctx, &head, &Profile::skin(), s.clone()).unwrap();
    r.set_environment(&ctx, Some(env.clone()));
    for deg in [0.0, 20.0] {
        r.render_image(&ctx, &camera, &turned(deg), DebugView::Final)
            .unwrap();
    }
    let kept = r
        .render_image(&ctx, &camera, &turned(40.0), DebugView::Final)
        .unwrap();
    let mut fresh = SkinRenderer::new(&ctx, &head, &Profile::skin(), s).unwrap();
    fresh.set_environment(&ctx, Some(env));
    let new = fresh
        .render_image(&ctx, &camera, &turned(40.0), DebugView::Final)
        .unwrap();
    let differ = kept.iter().zip(&new).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} bytes differ from a fresh render");
}
