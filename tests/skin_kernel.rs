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
