//! Anti-aliasing of the final image (`RenderSettings::anti_aliasing`).

mod common;

use common::golden::{BlessMode, golden_dir};
use common::gpu;
use dermis::gpu::GpuContext;
use dermis::render::gaussian_chain::WideGaussians;
use dermis::render::{
    AntiAliasing, DebugView, RenderSettings, ScatterMethod, SettingsChange, SkinRenderer,
};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::mesh::Model;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

const W: u32 = 320;
const H: u32 = 240;

fn settings(method: ScatterMethod, scale: u32) -> RenderSettings {
    RenderSettings {
        width: W * scale,
        height: H * scale,
        irradiance_size: 512,
        shadow_size: 512,
        mm_per_unit: HEAD_MM_PER_UNIT,
        background: [0.0; 3],
        method,
        // Each test says when it wants FXAA (the default).
        anti_aliasing: AntiAliasing::None,
        // The goldens compared byte for byte are from before the chain's wide Gaussians went to
        // half resolution (which moves 60 of these pixels by a level): this test is about the
        // anti-aliasing alone.
        wide_gaussians: WideGaussians::Full,
        ..RenderSettings::default()
    }
}

fn head() -> Model {
    builtin_head(HeadDetail::COARSE)
}

/// The head framed as the goldens frame it, against black, lit by the default key light.
fn render(ctx: &GpuContext, model: &Model, s: RenderSettings) -> Vec<u8> {
    let (min, max) = dermis::render::model_bounds(model);
    let camera = Camera::framing(min, max, W as f32 / H as f32);
    let mut r = SkinRenderer::new(ctx, model, &Profile::skin(), s).unwrap();
    r.render_image(ctx, &camera, &[Light::default_key()], DebugView::Final)
        .unwrap()
}

/// Byte for byte against `tests/golden/{name}.png` (blessed as `DERMIS_BLESS` says).
fn assert_identical_to_golden(name: &str, w: u32, h: u32, rgba: &[u8]) {
    let path = golden_dir().join(format!("{name}.png"));
    let bless = BlessMode::from_env();
    if bless == BlessMode::All || (bless == BlessMode::Missing && !path.is_file()) {
        dermis::io::save_png_rgba8(&path, w, h, rgba).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let expected = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (DERMIS_BLESS=missing writes it)", path.display()))
        .into_rgba8();
    assert_eq!(expected.dimensions(), (w, h), "{name}: size");
    let differing = expected
        .as_raw()
        .chunks_exact(4)
        .zip(rgba.chunks_exact(4))
        .filter(|(a, b)| a[..3] != b[..3])
        .count();
    assert_eq!(
        differing, 0,
        "{name}: {differing} pixels differ from the golden"
    );
}

/// With anti-aliasing off the frame is byte for byte what it was before anti-aliasing existed
/// (the goldens `antialias-off-{tsd,ssss}` were rendered by main at 3f08d21, before this setting, and matched byte for byte; they were rendered again with `--aa none` when the built-in head got its eyes, and when the
/// blurs' Rgba16Float stores were rounded to nearest: mean FLIP over the model 0.0061 (tsd) and
/// 0.0067 (ssss) against the ones before, the scattered light the truncating stores had lost;
/// and `ssss` when the screen-space blurs' layers took the view depth as a 16-bit code beside the
/// light: 21 pixels by a level, mean FLIP over the model 0.00013).
#[test]
fn anti_aliasing_off_changes_nothing() {
    let ctx = gpu();
    let model = head();
    for method in ScatterMethod::ALL {
        let img = render(&ctx, &model, settings(method, 1));
        assert_identical_to_golden(&format!("antialias-off-{}", method.key()), W, H, &img);
    }
}

/// sRGB-encoded 8-bit value → linear.
fn decode(v: u8) -> f64 {
    let c = v as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear → sRGB-encoded, 0..255 (not rounded).
fn encode(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    255.0
        * if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        }
}

/// An image as sRGB-encoded RGB, f64 per channel (0..255), `w` × `h`.
struct Rgb {
    w: usize,
    h: usize,
    px: Vec<[f64; 3]>,
}

impl Rgb {
    fn of(rgba: &[u8], w: u32, h: u32) -> Rgb {
        Rgb {
            w: w as usize,
            h: h as usize,
            px: rgba
                .chunks_exact(4)
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
                .collect(),
        }
    }

    /// A `k`× supersampled image box-filtered down by `k`×`k`, averaged in linear light (what
    /// the display shows of the sub-pixels), then encoded again.
    fn downsampled(rgba: &[u8], w: u32, h: u32, k: u32) -> Rgb {
        let (w, h, k) = (w as usize, h as usize, k as usize);
        let (ow, oh) = (w / k, h / k);
        let mut px = Vec::with_capacity(ow * oh);
        for y in 0..oh {
            for x in 0..ow {
                let mut sum = [0.0; 3];
                for dy in 0..k {
                    for dx in 0..k {
                        let i = ((y * k + dy) * w + x * k + dx) * 4;
                        for c in 0..3 {
                            sum[c] += decode(rgba[i + c]);
                        }
                    }
                }
                px.push(sum.map(|s| encode(s / (k * k) as f64)));
            }
        }
        Rgb { w: ow, h: oh, px }
    }

    fn luma(&self, i: usize) -> f64 {
        let p = self.px[i];
        0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
    }

    /// Mean absolute difference per channel against `other` over the pixels of `mask`.
    fn mean_abs(&self, other: &Rgb, mask: &[bool]) -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
            for c in 0..3 {
                sum += (self.px[i][c] - other.px[i][c]).abs();
            }
            n += 1;
        }
        sum / (3 * n.max(1)) as f64
    }

    /// A 3×3 box blur (the smear the interior bound must catch).
    fn box_blurred(&self) -> Rgb {
        let mut px = self.px.clone();
        for y in 1..self.h - 1 {
            for x in 1..self.w - 1 {
                let mut s = [0.0; 3];
                for dy in 0..3 {
                    for dx in 0..3 {
                        let q = self.px[(y + dy - 1) * self.w + x + dx - 1];
                        for c in 0..3 {
                            s[c] += q[c] / 9.0;
                        }
                    }
                }
                px[y * self.w + x] = s;
            }
        }
        Rgb { px, ..*self }
    }
}

/// Edge pixels: where the reference's luma steps by more than `step` (of 255) to a 4-neighbour.
/// Interior: pixels of the model (reference luma above 8) farther than 3 pixels from every edge.
fn edge_and_interior(reference: &Rgb, step: f64) -> (Vec<bool>, Vec<bool>) {
    let (w, h) = (reference.w, reference.h);
    let mut edge = vec![false; w * h];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            let l = reference.luma(i);
            edge[i] = [i - 1, i + 1, i - w, i + w]
                .iter()
                .any(|&j| (reference.luma(j) - l).abs() > step);
        }
    }
    let r = 3usize;
    let mut interior = vec![false; w * h];
    for y in r..h - r {
        for x in r..w - r {
            let i = y * w + x;
            let near_edge = (y - r..=y + r).any(|yy| (x - r..=x + r).any(|xx| edge[yy * w + xx]));
            interior[i] = !near_edge && reference.luma(i) > 8.0;
        }
    }
    (edge, interior)
}

fn with_aa(mut s: RenderSettings, aa: AntiAliasing) -> RenderSettings {
    s.anti_aliasing = aa;
    s
}

/// FXAA against a 4×4-supersampled reference (the same scene at 1280×960, box-filtered in linear
/// light), both methods: over the edges (a luma step over 24/255 to a neighbour in the reference)
/// and over the aliased pixels (no AA off the reference by over 16/255) its error must be well
/// under the aliased image's, and over the skin away from edges it must stay what the aliased
/// image is (skin detail not smeared). A 3×3 box blur of the aliased image must fail the interior
/// bound. `DERMIS_AA_DUMP=DIR` writes the three images there.
#[test]
fn fxaa_brings_edges_toward_the_supersampled_reference_and_keeps_the_interior() {
    let ctx = gpu();
    let model = head();
    for method in ScatterMethod::ALL {
        let k = method.key();
        let plain = Rgb::of(&render(&ctx, &model, settings(method, 1)), W, H);
        let fxaa = Rgb::of(
            &render(
                &ctx,
                &model,
                with_aa(settings(method, 1), AntiAliasing::Fxaa),
            ),
            W,
            H,
        );
        let big = render(&ctx, &model, settings(method, 4));
        let reference = Rgb::downsampled(&big, 4 * W, 4 * H, 4);
        let (edge, interior) = edge_and_interior(&reference, 24.0);
        if let Ok(dir) = std::env::var("DERMIS_AA_DUMP") {
            for (name, img) in [("plain", &plain), ("fxaa", &fxaa), ("ref", &reference)] {
                let bytes: Vec<u8> = img
                    .px
                    .iter()
                    .flat_map(|p| {
                        [
                            p[0].round() as u8,
                            p[1].round() as u8,
                            p[2].round() as u8,
                            255,
                        ]
                    })
                    .collect();
                let path = std::path::Path::new(&dir).join(format!("{k}-{name}.png"));
                dermis::io::save_png_rgba8(&path, W, H, &bytes).unwrap();
            }
        }
        // The aliased pixels: where the image without AA is off the reference by more than 16
        // of 255 in some channel (the silhouette's stair steps, mostly).
        let aliased: Vec<bool> = plain
            .px
            .iter()
            .zip(&reference.px)
            .map(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 16.0))
            .collect();
        let n_aliased = aliased.iter().filter(|m| **m).count();
        let alias_plain = plain.mean_abs(&reference, &aliased);
        let alias_fxaa = fxaa.mean_abs(&reference, &aliased);
        eprintln!(
            "{k}: {n_aliased} aliased px: error no AA {alias_plain:.3}, FXAA {alias_fxaa:.3} \
             ({:.1}% lower)",
            100.0 * (1.0 - alias_fxaa / alias_plain)
        );
        let edges = edge.iter().filter(|e| **e).count();
        let inside = interior.iter().filter(|e| **e).count();
        let err_plain = plain.mean_abs(&reference, &edge);
        let err_fxaa = fxaa.mean_abs(&reference, &edge);
        let drift = fxaa.mean_abs(&plain, &interior);
        let blurred = plain.box_blurred();
        let err_blur = blurred.mean_abs(&reference, &edge);
        let drift_blur = blurred.mean_abs(&plain, &interior);
        eprintln!(
            "{k}: {edges} edge px: error no AA {err_plain:.3}, FXAA {err_fxaa:.3} ({:.1}% lower), \
             3×3 blur {err_blur:.3}; {inside} interior px: FXAA moves them {drift:.4}, \
             the blur {drift_blur:.4} (of 255)",
            100.0 * (1.0 - err_fxaa / err_plain)
        );
        assert!(
            edges > 300 && inside > 3000,
            "{k}: {edges} edge, {inside} interior pixels"
        );
        assert!(
            err_fxaa < (1.0 - MIN_EDGE_GAIN) * err_plain,
            "{k}: FXAA's edge error {err_fxaa:.3} is not {:.0}% under no AA's {err_plain:.3}",
            100.0 * MIN_EDGE_GAIN
        );
        assert!(
            alias_fxaa < (1.0 - MIN_ALIASED_GAIN) * alias_plain,
            "{k}: FXAA's error {alias_fxaa:.3} over the aliased pixels is not {:.0}% under no \
             AA's {alias_plain:.3}",
            100.0 * MIN_ALIASED_GAIN
        );
        assert!(
            drift < MAX_INTERIOR_DRIFT,
            "{k}: FXAA moved the interior by {drift:.4} of 255 (bound {MAX_INTERIOR_DRIFT})"
        );
        assert!(
            drift_blur > MAX_INTERIOR_DRIFT,
            "{k}: the interior bound {MAX_INTERIOR_DRIFT} does not catch a 3×3 blur ({drift_blur:.4})"
        );
    }
}

// Measured on lavapipe (Mesa 23, llvmpipe 256 bits), 320×240 against the 4×4-supersampled
// reference, tsd / ssss, the built-in head with its eyes (issue 19):
// - edge pixels (2371 / 2384): mean error no AA 10.83 / 11.56, FXAA 8.52 / 8.91 of 255, i.e.
//   21.3% / 22.9% lower (a 3×3 box blur: 19.8, twice worse);
// - aliased pixels (476 / 527): no AA 47.1 / 46.1, FXAA 18.6 / 18.6, i.e. 60.6% / 59.7% lower;
// - interior (6921 / 6949 px): FXAA moves them by 0.0090 / 0.0115 of 255 on average, the 3×3 box
//   blur by 0.46.
// (Before the eyes: edges 23.5% / 25.1%, aliased 67.3% / 66.8% lower.)
// The bounds sit just under the measured gains, and the drift's between FXAA's and the blur's.

/// FXAA's error over the edge pixels is at least this share under no AA's (measured 21.3%).
const MIN_EDGE_GAIN: f64 = 0.20;
/// FXAA's error over the aliased pixels is at least this share under no AA's (measured 59.7%).
const MIN_ALIASED_GAIN: f64 = 0.57;
/// Mean |FXAA − no AA| over the interior, of 255, at most (measured 0.01; a 3×3 blur 0.48).
const MAX_INTERIOR_DRIFT: f64 = 0.03;

/// The setting applies to a running renderer without rebuilding it, and turning it back off gives
/// the first image again, byte for byte.
#[test]
fn anti_aliasing_switches_on_a_running_renderer_and_back() {
    let ctx = gpu();
    let model = head();
    let (min, max) = dermis::render::model_bounds(&model);
    let camera = Camera::framing(min, max, W as f32 / H as f32);
    let lights = [Light::default_key()];
    let s = settings(ScatterMethod::TextureSpace, 1);
    let mut r = SkinRenderer::new(&ctx, &model, &Profile::skin(), s).unwrap();
    let off = r
        .render_image(&ctx, &camera, &lights, DebugView::Final)
        .unwrap();
    let set = |r: &mut SkinRenderer, aa| r.update_settings(&ctx, |s| s.anti_aliasing = aa).unwrap();
    assert_eq!(set(&mut r, AntiAliasing::Fxaa), SettingsChange::Applied);
    let on = r
        .render_image(&ctx, &camera, &lights, DebugView::Final)
        .unwrap();
    let changed = off
        .chunks_exact(4)
        .zip(on.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert!(changed > 300, "FXAA changed only {changed} pixels");
    assert_eq!(set(&mut r, AntiAliasing::None), SettingsChange::Applied);
    let off_again = r
        .render_image(&ctx, &camera, &lights, DebugView::Final)
        .unwrap();
    assert!(
        off == off_again,
        "turning FXAA off did not restore the image"
    );
}

/// `--aa` on the command line: a bad value is refused naming the option and the choices.
#[test]
fn the_aa_option_refuses_unknown_values() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args(["render", "--aa", "msaa", "--out"])
        .arg(std::env::temp_dir().join("dermis-aa-never-written.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--aa") && stderr.contains("msaa") && stderr.contains("none or fxaa"),
        "{stderr}"
    );
    let help = std::process::Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args(["render", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(
        help.contains("--aa <none|fxaa>") && help.contains("[default: fxaa]"),
        "{help}"
    );
}
