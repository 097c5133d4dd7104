//! Blur kernels of the Gaussian chain: exact variance on a dense sweep of σ, unit sum, a sane
//! shape, and the copied 7-tap kernel's 1.08σ².

use dermis::skin::kernel::{BlurKernel, GPU_GEMS_7_TAP, discrete_variance};
use dermis::skin::profile::Profile;

/// σ from `lo` to `hi` texels, 0.2% apart (about 1 700 kernels from 0.5 to 30).
fn sweep(lo: f64, hi: f64) -> impl Iterator<Item = f64> {
    std::iter::successors(Some(lo), |s| Some(s * 1.002))
        .take_while(move |&s| s <= hi)
        .chain([hi])
}

#[test]
fn variance_is_exact_from_half_a_texel_to_thirty() {
    let mut count = 0;
    let mut worst: f64 = 0.0;
    for sigma in sweep(0.5, 30.0) {
        let k = BlurKernel::exact(sigma);
        assert_eq!(k.weights.len(), 2 * k.radius as usize + 1);
        let rel = (k.variance() / (sigma * sigma) - 1.0).abs();
        worst = worst.max(rel);
        // The requirement is 0.5%; the construction is exact to rounding.
        assert!(
            rel < 0.005,
            "σ = {sigma}: variance {} instead of {}",
            k.variance(),
            sigma * sigma
        );
        assert!(rel < 1e-9, "σ = {sigma}: relative variance error {rel:e}");
        assert!(
            (k.sum() - 1.0).abs() < 1e-12,
            "σ = {sigma}: weights sum to {}",
            k.sum()
        );
        assert!(k.mean().abs() < 1e-12, "σ = {sigma}: mean {}", k.mean());
        count += 1;
    }
    assert!(count > 1500, "the sweep covered only {count} values of σ");
    assert!(worst < 1e-9, "worst relative variance error {worst:e}");
}

#[test]
fn below_half_a_texel_the_variance_is_still_exact() {
    for sigma in sweep(0.01, 0.5) {
        let k = BlurKernel::exact(sigma);
        assert!(
            (k.variance() / (sigma * sigma) - 1.0).abs() < 1e-9,
            "σ = {sigma}: {}",
            k.variance()
        );
        assert!((k.sum() - 1.0).abs() < 1e-12);
    }
    // With only ±1 reachable the kernel is [σ²/2, 1 − σ², σ²/2].
    let k = BlurKernel::exact(0.2);
    assert_eq!(k.radius, 1);
    for (w, want) in k.weights.iter().zip([0.02, 0.96, 0.02]) {
        assert!((w - want).abs() < 1e-15, "{:?}", k.weights);
    }
}

/// Positive, falling off from the centre, and (σ ≥ 1) within 0.1% of the peak of the continuous
/// Gaussian density: no correction spike at the centre, at any width.
#[test]
fn weights_are_positive_monotone_and_gaussian_shaped() {
    for sigma in sweep(0.01, 64.0) {
        let k = BlurKernel::exact(sigma);
        let r = k.radius as usize;
        assert!(
            k.weights.iter().all(|&w| w > 0.0),
            "σ = {sigma}: non-positive weight in {:?}",
            k.weights
        );
        for i in 0..r {
            assert!(
                k.weights[r + i + 1] <= k.weights[r + i],
                "σ = {sigma}: weights rise at offset {}",
                i + 1
            );
            assert_eq!(
                k.weights[r + i + 1],
                k.weights[r - i - 1],
                "σ = {sigma}: asymmetric"
            );
        }
        if sigma >= 1.0 {
            let peak = 1.0 / ((2.0 * std::f64::consts::PI).sqrt() * sigma);
            for (j, w) in k.offsets().zip(&k.weights) {
                let g = peak * (-((j * j) as f64) / (2.0 * sigma * sigma)).exp();
                assert!(
                    (w - g).abs() < 1e-3 * peak,
                    "σ = {sigma}, offset {j}: weight {w}, Gaussian {g}"
                );
            }
        }
    }
}

#[test]
fn degenerate_sigmas_give_the_identity() {
    for sigma in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let k = BlurKernel::exact(sigma);
        assert_eq!(k.weights, vec![0.0, 1.0, 0.0], "σ = {sigma}");
    }
}

/// The trap of SKIN-TECHNIQUE.md: the 7 published weights at −3σ..3σ have variance 1.08σ².
#[test]
fn copied_seven_tap_kernel_is_eight_percent_too_wide() {
    for sigma in [0.5, 1.0, 2.0, 7.0] {
        let v = discrete_variance(&GPU_GEMS_7_TAP, sigma) / (sigma * sigma);
        assert!((v - 1.079).abs() < 1e-3, "7-tap variance is {v}σ²");
        assert!(
            v > 1.075,
            "7-tap variance is {v}σ², the document says 1.08σ²"
        );
    }
    let exact = BlurKernel::exact(2.0);
    assert!((discrete_variance(&exact.weights, 1.0) / 4.0 - 1.0).abs() < 1e-12);
}

fn convolve(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// The chain: blurring by the kernels of the variance increments, one after the other, gives a
/// total kernel of exactly the last Gaussian's variance (here at 0.28 mm a texel, the Lee
/// Perry-Smith head at 2048²; Gaussian 1 is under a texel and still exact).
#[test]
fn chain_of_increments_composes_to_the_profile_variances() {
    let mm_per_texel = 0.28;
    let profile = Profile::skin();
    let mut total = vec![1.0];
    for (i, dv) in profile.variance_increments().iter().enumerate() {
        let sigma_texels = dv.sqrt() / mm_per_texel;
        total = convolve(&total, &BlurKernel::exact(sigma_texels).weights);
        let want = profile.gaussians[i].variance_mm2 / (mm_per_texel * mm_per_texel);
        let got = discrete_variance(&total, 1.0);
        assert!(
            (got / want - 1.0).abs() < 1e-9,
            "Gaussian {}: chain variance {got}, want {want}",
            i + 1
        );
    }
}

/// Impulses of a deterministic LCG's heights at random places on a periodic line of `n` texels,
/// each the sampled Gaussian of `sigma` (not truncated): a chain's Gaussian of σ from sharp light.
fn blurred_impulses(n: usize, sigma: f64) -> Vec<f64> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let impulses: Vec<(f64, f64)> = (0..n / 16)
        .map(|_| (((next() * n as f64) as usize % n) as f64, next()))
        .collect();
    let norm = 1.0 / (2.0 * std::f64::consts::PI * sigma * sigma).sqrt();
    (0..n)
        .map(|x| {
            impulses
                .iter()
                .map(|&(at, h)| {
                    let d = (x as f64 - at).rem_euclid(n as f64);
                    let d = d.min(n as f64 - d);
                    h * norm * (-d * d / (2.0 * sigma * sigma)).exp()
                })
                .sum()
        })
        .collect()
}

/// The taps of a blur spaced by `tap_stride` (the chain's half-resolution blurs,
/// `BlurTaps::Strided`) blur as well as the unit taps: a source of sharp impulses blurred by σₛ,
/// blurred again by σ, against the impulses blurred by √(σₛ² + σ²) exactly. Both kernels end at
/// 4σ (the unit taps at ⌈4σ⌉, the strided ones at the next multiple of the spacing), so each
/// differs from the exact blur by up to 2·10⁻⁴ of the source's peak; the strided taps' error is
/// the unit taps' to within the rule's tolerance (measured: never more than the unit taps' over
/// these cases, the spaced taps ending further out; bound the unit taps' plus three times the
/// tolerance, at 10⁻⁶ and at the default 10⁻⁴), for increments and sources from 1 to 23 texels (the
/// scan's Gaussian 6 at half resolution: σ 3.75 over a source of 2.27, taps 2 apart;
/// `measure-profile`'s patch: 23 over 14). Over a source of σₛ = 1 the rule takes unit taps, and
/// taps two apart there are ten times and more the unit taps' error (10⁻³ to 8·10⁻²): the
/// source's width is what allows the spacing.
#[test]
fn strided_taps_blur_as_the_unit_taps_where_the_source_is_smooth() {
    use dermis::skin::kernel::{
        TAP_STRIDE_TOLERANCE, blur_periodic, stride_at, tap_stride, tap_stride_factor,
    };
    let n = 2048;
    let mut worst: f64 = 0.0;
    let mut strided = 0;
    for tolerance in [1e-6, TAP_STRIDE_TOLERANCE] {
        for source_sigma in [1.0, 1.6, 2.27, 3.0, 4.9, 7.5, 14.0] {
            let source = blurred_impulses(n, source_sigma);
            let peak = source.iter().cloned().fold(0.0, f64::max);
            for sigma in [1.0, 1.9, 2.0, 3.75, 5.5, 8.0, 23.0] {
                let exact =
                    blurred_impulses(n, (sigma * sigma + source_sigma * source_sigma).sqrt());
                let stride = stride_at(sigma, tap_stride_factor(source_sigma / sigma, tolerance));
                if tolerance == TAP_STRIDE_TOLERANCE {
                    assert_eq!(stride, tap_stride(sigma, source_sigma));
                }
                let error = |s| {
                    blur_periodic(&source, sigma, s)
                        .iter()
                        .zip(&exact)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                        / peak
                };
                let (unit, apart, wide) = (error(1), error(stride), error(2 * stride));
                eprintln!(
                    "ε {tolerance:e}, σ {sigma} over σₛ {source_sigma}: unit taps {unit:.1e}, {stride} apart {apart:.1e}, {} apart {wide:.1e}",
                    2 * stride
                );
                worst = worst.max(apart - unit);
                assert!(
                    apart < unit + 3.0 * tolerance,
                    "σ {sigma} over σₛ {source_sigma}, taps {stride} apart: {apart:e} against {unit:e}"
                );
                if source_sigma <= 1.0 {
                    // A source this sharp takes unit taps; spaced taps would alias it.
                    assert!(
                        wide > 10.0 * unit,
                        "σ {sigma} over σₛ {source_sigma}: taps {} apart only {wide:e} against {unit:e}",
                        2 * stride
                    );
                }
                if stride >= 2 {
                    strided += 1;
                }
            }
        }
    }
    eprintln!("strided worse by at most {worst:e} of the peak");
    assert!(strided >= 30, "only {strided} cases had strided taps");
    assert_eq!(
        tap_stride(3.75, 2.27),
        2,
        "the scan's Gaussian 6 at half resolution"
    );
    // Degenerate widths take unit taps.
    assert_eq!(tap_stride(f64::NAN, 5.0), 1);
    assert_eq!(tap_stride(0.5, 10.0), 1);
    assert_eq!(tap_stride(5.0, 0.0), 1);
}
