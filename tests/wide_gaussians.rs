//! The wide Gaussians at half resolution (`WideGaussians::Half`) measured against the chain's
//! own variances: an impulse on a flat patch, each Gaussian layer of the chain read back (the
//! full-resolution layers, then the half-resolution ones the chain publishes), its energy and its
//! variance (second moment about its centroid, mm², per axis) against the profile's variance of
//! that Gaussian; and the full-resolution chain the same way.

mod common;

use common::gpu;
use dermis::gpu::readback::{f16_to_f32, read_layer_bytes};
use dermis::render::gaussian_chain::{BlurTaps, WideGaussians};
use dermis::render::{RenderSettings, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::procedural::flat_patch;
use dermis::skin::profile::Profile;

const N: u32 = 512;
const MM_PER_TEXEL: f64 = 0.05;

/// Per Gaussian layer: (energy, variance along u, variance along v), mm units, as the frame
/// reads the layer at the atlas texels' centres. A half-resolution layer is read at its own
/// texels: half texel (x, y) covers atlas texels 2x, 2x + 1 (centre 2x + ½ in atlas texels), and
/// read bilinearly at the atlas texels' centres its samples weigh 2 atlas texels along each axis
/// and spread by ¾ atlas texel² more (weights ¾, ¾, ¼, ¼ at ±½, ±3/2 atlas texels about each
/// sample: Σw·d² = 1.5 over Σw = 2), which is added.
fn layer_moments(wide: WideGaussians, blur_taps: BlurTaps) -> (Vec<[f64; 3]>, Option<usize>) {
    let ctx = gpu();
    let model = flat_patch((MM_PER_TEXEL * N as f64) as f32, 8, 1.0);
    let settings = RenderSettings {
        width: 16,
        height: 16,
        irradiance_size: N,
        shadow_size: 64,
        mix: 0.0,
        specular: false,
        mm_per_unit: 1.0,
        wide_gaussians: wide,
        blur_taps,
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).unwrap();
    let centre = [N / 2, N / 2];
    let area = MM_PER_TEXEL * MM_PER_TEXEL;
    r.irradiance()
        .set_impulse(&ctx.queue, Some((centre, (1.0 / area) as f32)));
    let camera = Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0), 1.0);
    r.diffuse_atlas(&ctx, &camera, &[]).unwrap();
    let chain = r.chain();
    let first = chain.first_half_resolution();
    let moments = (0..chain.count())
        .map(|i| {
            // The layer, its side, its texel's centre along each axis (atlas texels) and
            // the atlas texels each of its texels stands for.
            let (bytes, side, centre_of, weight, spread) = match first {
                Some(f) if i >= f => (
                    read_layer_bytes(&ctx, chain.half_gaussians().unwrap(), (i - f) as u32),
                    N / 2,
                    (|t: u32| 2.0 * t as f64 + 0.5) as fn(u32) -> f64,
                    4.0,
                    0.75 * MM_PER_TEXEL * MM_PER_TEXEL,
                ),
                _ => (
                    read_layer_bytes(&ctx, &chain.gaussians, i as u32),
                    N,
                    (|t: u32| t as f64) as fn(u32) -> f64,
                    1.0,
                    0.0,
                ),
            };
            let halves: Vec<u16> = bytemuck::pod_collect_to_vec(&bytes.unwrap());
            let (mut e, mut mx, mut my, mut mxx, mut myy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (k, t) in halves.chunks_exact(4).enumerate() {
                // Red: the premultiplied weight is 1 on the patch.
                let v = f16_to_f32(t[0]) as f64 * area * weight;
                let x = (centre_of(k as u32 % side) - centre[0] as f64) * MM_PER_TEXEL;
                let y = (centre_of(k as u32 / side) - centre[1] as f64) * MM_PER_TEXEL;
                e += v;
                mx += v * x;
                my += v * y;
                mxx += v * x * x;
                myy += v * y * y;
            }
            let (cx, cy) = (mx / e, my / e);
            [e, mxx / e - cx * cx + spread, myy / e - cy * cy + spread]
        })
        .collect();
    (moments, first)
}

/// Measured on lavapipe (512² patch, 0.05 mm a texel, Gaussians 2–6 at half resolution):
/// the half-resolution layers' variances are the full-resolution chain's to 0.005% (both are
/// the profile's to within 0.18%: the kernel's taps end at 4σ), while without the resampling's
/// variance left out they would be one atlas texel² (0.0025 mm²) wider: +5% at Gaussian 2,
/// +0.44% at Gaussian 4. Energy: every layer keeps 0.99956 of the impulse, full or half
/// resolution (the kernels round what they store to the nearest f16, blur_kernel.wgsl's
/// `stored`; with the stores' own conversion, which truncates on lavapipe, the full-resolution
/// chain kept 0.9958 by Gaussian 6, the half-resolution one 0.9990). Bound: 0.9993 at every
/// Gaussian.
#[test]
fn half_resolution_layers_keep_energy_and_variance() {
    let variances: Vec<f64> = Profile::skin()
        .gaussians
        .iter()
        .map(|g| g.variance_mm2)
        .collect();
    let (full, none) = layer_moments(WideGaussians::Full, BlurTaps::default());
    assert_eq!(none, None);
    let (half, first) = layer_moments(WideGaussians::default(), BlurTaps::default());
    // 4σ of the Gaussians over 0.05 mm: 6.4, 17.6, ... texels: Gaussian 1 is the first source
    // past the default 5.
    assert_eq!(first, Some(1), "Gaussians 2 to 6 at half resolution");
    for (i, ((f, h), v)) in full.iter().zip(&half).zip(&variances).enumerate() {
        eprintln!(
            "gaussian {}: energy full {:.5} half {:.5}; variance u/v full {:.5}/{:.5} half {:.5}/{:.5} mm² (profile {v:.5})",
            i + 1,
            f[0],
            h[0],
            f[1],
            f[2],
            h[1],
            h[2]
        );
        for axis in 1..3 {
            assert!(
                (f[axis] / v - 1.0).abs() < 0.0025,
                "gaussian {}: the full-resolution chain's variance {} against {v}",
                i + 1,
                f[axis]
            );
            assert!(
                (h[axis] / f[axis] - 1.0).abs() < 2e-4,
                "gaussian {}: variance at half resolution {} against {} at full",
                i + 1,
                h[axis],
                f[axis]
            );
        }
        // No Gaussian loses energy to the stores' rounding.
        assert!(
            f[0] > 0.9993 && h[0] > 0.9993,
            "gaussian {}: energy {} (full) and {} (half) of the impulse",
            i + 1,
            f[0],
            h[0]
        );
        // Energy: never less than the full-resolution chain's, less 0.01% for the one rounding.
        assert!(
            h[0] > f[0] - 1e-4 && h[0] < 1.0 + 1e-4,
            "gaussian {}: energy {} at half resolution against {} at full",
            i + 1,
            h[0],
            f[0]
        );
    }
}

/// The default's threshold (`WideGaussians::FROM_RADIUS`: a source of 4σ ≥ 5 atlas texels)
/// measured where it bites: at 0.176 mm a texel Gaussian 2's 4σ is 5.0 texels (Gaussians 3–6 at
/// half resolution), at 0.3459 mm Gaussian 3's (4–6). There the profile measured at half
/// resolution differs from the full-resolution chain's by at most 0.08% per channel
/// (energy-weighted over 0.2–8 mm, lavapipe: 0.040 / 0.076 / 0.000% and 0.060 / 0.006 / 0.010%);
/// a source of 4σ ≈ 2.8–2.9 texels (a threshold of 3) gave 1.3–1.8%. Bound: 0.1%.
#[test]
fn half_resolution_at_the_threshold_keeps_the_profile() {
    use dermis::measure::profile::{MeasureOptions, measure};
    let ctx = gpu();
    for (mm_per_texel, first) in [(0.176f32, 2usize), (0.3459, 3)] {
        let sigmas: Vec<f32> = Profile::skin()
            .variance_increments()
            .iter()
            .map(|v| v.max(0.0).sqrt() as f32)
            .collect();
        assert_eq!(
            WideGaussians::default().first_half(&sigmas, 512, mm_per_texel),
            Some(first),
            "at {mm_per_texel} mm a texel"
        );
        let at = |wide_gaussians| {
            let opts = MeasureOptions {
                mm_per_texel,
                wide_gaussians,
                ..MeasureOptions::default()
            };
            measure(&ctx, &Profile::skin(), &opts).unwrap()
        };
        let (full, half) = (at(WideGaussians::Full), at(WideGaussians::default()));
        for c in 0..3 {
            let d = common::profile_difference(&full, &half, c);
            eprintln!(
                "{mm_per_texel} mm, channel {c}: half against full {:.3}%",
                100.0 * d
            );
            assert!(d < 1e-3, "{mm_per_texel} mm, channel {c}: {d}");
        }
    }
}

/// The profile's increment blurred by taps spaced by their sources' widths
/// (`BlurTaps::Strided`, skin::kernel::tap_stride) against the unit taps (`BlurTaps::Columns`):
/// on the impulse patch (0.05 mm, Gaussians 2–6 at half resolution, taps up to 14 half texels
/// apart) every half-resolution layer keeps its variance (measured, lavapipe: the unit taps' to
/// 0.003%; bound 0.02%, and the full chain's 0.25% of the profile's) and its energy (to 5·10⁻⁵;
/// bound 10⁻⁴); `measure-profile` at that texel and at the scan's (0.31 mm: Gaussian 6's taps two
/// apart) differs from the unit taps' by at most 0.019% per channel (energy-weighted over
/// 0.2–8 mm; bound 0.05%). A kernel that spaced its taps without shrinking σ by the spacing, or
/// shrank it without spacing them, would be off in variance by the spacing squared. (The rule's
/// margin is the CPU test's: tests/skin_kernel.rs; here even taps ⌊σ⌋ apart, whatever the
/// source, move the profile by only 0.06%.)
#[test]
fn strided_taps_keep_the_chain() {
    use dermis::measure::profile::{MeasureOptions, measure};
    let strided = BlurTaps::Strided {
        texel_radius: BlurTaps::AUTO_TEXEL_RADIUS,
        tolerance_digits: BlurTaps::STRIDE_TOLERANCE_DIGITS,
    };
    let unit_taps = BlurTaps::Columns {
        texel_radius: BlurTaps::AUTO_TEXEL_RADIUS,
    };
    let variances: Vec<f64> = Profile::skin()
        .gaussians
        .iter()
        .map(|g| g.variance_mm2)
        .collect();
    let (unit, first) = layer_moments(WideGaussians::default(), unit_taps);
    let (apart, first_apart) = layer_moments(WideGaussians::default(), strided);
    assert_eq!((first, first_apart), (Some(1), Some(1)));
    for (i, ((u, a), v)) in unit.iter().zip(&apart).zip(&variances).enumerate() {
        eprintln!(
            "gaussian {}: energy unit {:.5} strided {:.5}; variance u/v unit {:.5}/{:.5} strided {:.5}/{:.5} mm² (profile {v:.5})",
            i + 1,
            u[0],
            a[0],
            u[1],
            u[2],
            a[1],
            a[2]
        );
        for axis in 1..3 {
            assert!(
                (a[axis] / u[axis] - 1.0).abs() < 2e-4 && (a[axis] / v - 1.0).abs() < 0.0025,
                "gaussian {}: variance {} with strided taps against {} (unit) and {v} (profile)",
                i + 1,
                a[axis],
                u[axis]
            );
        }
        assert!(
            (a[0] - u[0]).abs() < 1e-4,
            "gaussian {}: energy {} with strided taps against {}",
            i + 1,
            a[0],
            u[0]
        );
    }
    let ctx = gpu();
    for mm_per_texel in [0.05f32, 0.31] {
        let at = |blur_taps| {
            let opts = MeasureOptions {
                mm_per_texel,
                blur_taps,
                ..MeasureOptions::default()
            };
            measure(&ctx, &Profile::skin(), &opts).unwrap()
        };
        let (unit, apart) = (at(unit_taps), at(strided));
        for c in 0..3 {
            let d = common::profile_difference(&unit, &apart, c);
            eprintln!(
                "{mm_per_texel} mm, channel {c}: strided against unit taps {:.3}%",
                100.0 * d
            );
            assert!(d < 5e-4, "{mm_per_texel} mm, channel {c}: {d}");
        }
    }
}
