//! Whole renders: golden images of the built-in head with scattering on and off and of the Lee
//! Perry-Smith head (mean FLIP error under `DEFAULT_FLIP_THRESHOLD`; re-bless with
//! `DERMIS_BLESS=1`), and checks that would fail on a wrong picture even after a careless re-bless:
//! the head is in frame and skin-coloured, scattering softens the image, and light bleeds red.

mod common;

use common::golden::{
    BlessMode, DEFAULT_FLIP_THRESHOLD, GoldenFailure, GoldenOutcome, assert_golden, compare_golden,
    lsb_noise,
};
use common::gpu;
use dermis::gpu::GpuContext;
use dermis::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::mesh::Model;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

const W: u32 = 320;
const H: u32 = 240;

fn settings(mm_per_unit: f32, sss: bool) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        irradiance_size: 512,
        shadow_size: 512,
        sss,
        mm_per_unit,
        ..RenderSettings::default()
    }
}

fn render(ctx: &GpuContext, model: &Model, s: RenderSettings, lights: &[Light]) -> Vec<u8> {
    render_zoomed(ctx, model, s, lights, 1.0)
}

/// Framed as `render` does, with the field of view narrowed by `zoom` (about the same centre).
fn render_zoomed(
    ctx: &GpuContext,
    model: &Model,
    s: RenderSettings,
    lights: &[Light],
    zoom: f32,
) -> Vec<u8> {
    let (min, max) = dermis::render::model_bounds(model);
    let mut camera = Camera::framing(min, max, W as f32 / H as f32);
    camera.fov_y_deg /= zoom;
    let mut r = SkinRenderer::new(ctx, model, &Profile::skin(), s).unwrap();
    r.render_image(ctx, &camera, lights, DebugView::Final)
        .unwrap()
}

fn luminance(img: &[u8]) -> Vec<f64> {
    img.chunks_exact(4)
        .map(|p| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64)
        .collect()
}

/// Pixels that differ from the background colour (the top-left corner).
fn foreground(img: &[u8]) -> Vec<bool> {
    let bg = [img[0] as i32, img[1] as i32, img[2] as i32];
    img.chunks_exact(4)
        .map(|p| (0..3).map(|c| (p[c] as i32 - bg[c]).abs()).sum::<i32>() > 12)
        .collect()
}

/// Mean |Laplacian| of luminance over pixels whose 3×3 neighbourhood is all foreground in `mask`.
fn roughness(img: &[u8], mask: &[bool]) -> f64 {
    let l = luminance(img);
    let (w, h) = (W as usize, H as usize);
    let (mut sum, mut n) = (0.0, 0);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            if [
                i - w - 1,
                i - w,
                i - w + 1,
                i - 1,
                i,
                i + 1,
                i + w - 1,
                i + w,
                i + w + 1,
            ]
            .iter()
            .all(|&k| mask[k])
            {
                sum += (4.0 * l[i] - l[i - 1] - l[i + 1] - l[i - w] - l[i + w]).abs();
                n += 1;
            }
        }
    }
    sum / n.max(1) as f64
}

/// Asserts the head is inside the frame, covers a fair part of it, and is skin-coloured.
fn assert_in_frame_and_skin(img: &[u8], what: &str) {
    let fg = foreground(img);
    let (w, h) = (W as usize, H as usize);
    let (mut x0, mut y0, mut x1, mut y1, mut n) = (w, h, 0, 0, 0usize);
    let mut mean = [0.0f64; 3];
    for y in 0..h {
        for x in 0..w {
            if fg[y * w + x] {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
                n += 1;
                for c in 0..3 {
                    mean[c] += img[(y * w + x) * 4 + c] as f64;
                }
            }
        }
    }
    let share = n as f64 / (w * h) as f64;
    eprintln!(
        "{what}: foreground {:.0}% in x {x0}..{x1}, y {y0}..{y1}",
        share * 100.0
    );
    assert!(
        share > 0.15,
        "{what}: the head covers only {:.1}% of the image",
        share * 100.0
    );
    assert!(
        x0 > 0 && y0 > 0 && x1 < w - 1 && y1 < h - 1,
        "{what}: the head touches the frame edge"
    );
    let mean = mean.map(|v| v / n as f64);
    assert!(
        mean[0] > mean[1] && mean[1] > mean[2] && mean[0] > 70.0,
        "{what}: mean colour {mean:?} is not skin"
    );
}

#[test]
fn builtin_head_with_and_without_scattering() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let lights = [Light::default_key()];
    let on = render(&ctx, &head, settings(HEAD_MM_PER_UNIT, true), &lights);
    let off = render(&ctx, &head, settings(HEAD_MM_PER_UNIT, false), &lights);
    assert_in_frame_and_skin(&on, "built-in head");
    assert_scattering_softens_and_bleeds_red(&ctx, &head, ScatterMethod::TextureSpace);
    assert_golden("builtin-head-sss", W, H, &on, DEFAULT_FLIP_THRESHOLD);
    assert_golden("builtin-head-no-sss", W, H, &off, DEFAULT_FLIP_THRESHOLD);
}

/// The golden comparison tells a real change from noise (issue 16's honest check): against the
/// scattered head as the reference, random ±1 LSB noise passes, and the same frame with scattering
/// off, with the stretch correction off, or with the profile's variances doubled fails (on the
/// 99th percentile of FLIP over the model; the numbers are at `DEFAULT_FLIP_THRESHOLD`).
#[test]
fn the_golden_threshold_tells_scattering_on_from_off() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let lights = [Light::default_key()];
    let on = render(&ctx, &head, settings(HEAD_MM_PER_UNIT, true), &lights);
    let dir = tempfile::tempdir().unwrap();
    let compare = |img: &[u8]| {
        compare_golden(
            dir.path(),
            "on",
            W,
            H,
            img,
            DEFAULT_FLIP_THRESHOLD,
            BlessMode::Off,
        )
    };
    compare_golden(dir.path(), "on", W, H, &on, 1.0, BlessMode::All).unwrap();

    let noisy = lsb_noise(&on);
    match compare(&noisy) {
        Ok(GoldenOutcome::Matched { mean_error }) => assert!(mean_error > 0.0),
        other => panic!("±1 LSB noise failed: {other:?}"),
    }
    let off = render(&ctx, &head, settings(HEAD_MM_PER_UNIT, false), &lights);
    let no_stretch = render(
        &ctx,
        &head,
        RenderSettings {
            stretch: false,
            ..settings(HEAD_MM_PER_UNIT, true)
        },
        &lights,
    );
    let wide = {
        let mut profile = Profile::skin();
        for g in &mut profile.gaussians {
            g.variance_mm2 *= 2.0;
        }
        let (min, max) = dermis::render::model_bounds(&head);
        let camera = Camera::framing(min, max, W as f32 / H as f32);
        SkinRenderer::new(&ctx, &head, &profile, settings(HEAD_MM_PER_UNIT, true))
            .unwrap()
            .render_image(&ctx, &camera, &lights, DebugView::Final)
            .unwrap()
    };
    for (what, img) in [
        ("scattering off", &off),
        ("stretch off", &no_stretch),
        ("variances x2", &wide),
    ] {
        match compare(img) {
            Err(GoldenFailure::TooDifferent {
                mean_error,
                p99_error,
                ..
            }) => eprintln!("{what}: mean {mean_error:.4}, 99th percentile {p99_error:.4}"),
            other => panic!("{what} passed the golden comparison: {other:?}"),
        }
    }
}

/// The second method on the same head, profile and lights: its own golden image, the same
/// softening and red bleeding, and a picture close to texture space's (mean FLIP between the two
/// under 0.02; measured 0.0027 on lavapipe). Close up it is the less smooth of the two (mean
/// |Laplacian| 3.4 against 1.9): at 0.4 mm a pixel it resolves what a 512² atlas cannot.
#[test]
fn builtin_head_with_screen_space_scattering() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let lights = [Light::default_key()];
    let ssss = RenderSettings {
        method: ScatterMethod::ScreenSpace,
        ..settings(HEAD_MM_PER_UNIT, true)
    };
    let img = render(&ctx, &head, ssss, &lights);
    assert_in_frame_and_skin(&img, "built-in head, screen-space scattering");
    assert_scattering_softens_and_bleeds_red(&ctx, &head, ScatterMethod::ScreenSpace);
    let tsd = render(&ctx, &head, settings(HEAD_MM_PER_UNIT, true), &lights);
    let between = mean_flip(&tsd, &img);
    eprintln!("mean FLIP between the methods: {between:.4}");
    assert!(
        between < 0.02,
        "the methods disagree: mean FLIP {between:.4}"
    );
    assert_golden("builtin-head-ssss", W, H, &img, DEFAULT_FLIP_THRESHOLD);
}

fn mean_flip(a: &[u8], b: &[u8]) -> f32 {
    common::golden::mean_flip(W, H, a, b)
}

/// Scattering blurs light under the skin: the image is smoother, and red (the widest profile)
/// bleeds furthest, so the lit face is redder relative to green. Measured on the diffuse term,
/// close up (about 0.4 mm a pixel), where the profile spans several pixels.
fn assert_scattering_softens_and_bleeds_red(ctx: &GpuContext, head: &Model, method: ScatterMethod) {
    let lights = [Light::default_key()];
    let close = |sss| {
        let s = RenderSettings {
            specular: false,
            method,
            ..settings(HEAD_MM_PER_UNIT, sss)
        };
        render_zoomed(ctx, head, s, &lights, 4.0)
    };
    let (on_close, off_close) = (close(true), close(false));
    let mask: Vec<bool> = foreground(&on_close)
        .iter()
        .zip(foreground(&off_close))
        .map(|(a, b)| *a && b)
        .collect();
    let (r_on, r_off) = (roughness(&on_close, &mask), roughness(&off_close, &mask));
    eprintln!("{method}: mean |Laplacian|: scattering {r_on:.3}, none {r_off:.3}");
    assert!(
        r_on < 0.85 * r_off,
        "scattering did not soften the image: {r_on:.3} vs {r_off:.3}"
    );
    // Red bleeds furthest into the shadows: R/G over the pixels that are dark without scattering
    // (luminance under half the lit median). Measured here: +3.6% (1.819 against 1.757).
    let lum_off = luminance(&off_close);
    let mut lit: Vec<f64> = lum_off
        .iter()
        .zip(&mask)
        .filter(|(_, m)| **m)
        .map(|(l, _)| *l)
        .collect();
    lit.sort_by(f64::total_cmp);
    let median = lit[lit.len() / 2];
    let dark: Vec<bool> = lum_off
        .iter()
        .zip(&mask)
        .map(|(l, m)| *m && *l < 0.5 * median)
        .collect();
    assert!(
        dark.iter().filter(|d| **d).count() > 100,
        "too few shadowed pixels to test bleeding"
    );
    let ratio = |img: &[u8]| {
        let (mut r, mut g) = (0.0, 0.0);
        for (p, m) in img.chunks_exact(4).zip(&dark) {
            if *m {
                r += p[0] as f64;
                g += p[1] as f64;
            }
        }
        r / g
    };
    let (q_on, q_off) = (ratio(&on_close), ratio(&off_close));
    eprintln!("{method}: R/G: scattering {q_on:.4}, none {q_off:.4}");
    assert!(
        q_on > q_off * 1.02,
        "{method}: no red bleeding: R/G {q_on:.4} vs {q_off:.4}"
    );
}

#[test]
fn lee_perry_smith_head_renders_in_frame_and_skin_coloured() {
    let ctx = gpu();
    let model = common::lee_perry_smith();
    assert_eq!(model.triangle_count(), 17_684);
    let img = render(
        &ctx,
        &model,
        settings(common::LPS_MM_PER_UNIT, true),
        &[Light::default_key()],
    );
    assert_in_frame_and_skin(&img, "Lee Perry-Smith head");
    assert_golden("lee-perry-smith", W, H, &img, DEFAULT_FLIP_THRESHOLD);
}
