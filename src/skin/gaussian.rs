//! The normalised 2D Gaussian of the sum-of-Gaussians skin model and its radial integrals.
//!
//! `G(v, r) = exp(−r² / (2v)) / (2πv)` integrates to 1 over the plane, so a weight `w` in front of
//! it is exactly the share of light that Gaussian carries.

use std::f64::consts::PI;

/// `G(v, r)` in mm⁻², for variance `v` in mm² and distance `r` in mm.
pub fn gaussian(variance_mm2: f64, r_mm: f64) -> f64 {
    (-r_mm * r_mm / (2.0 * variance_mm2)).exp() / (2.0 * PI * variance_mm2)
}

/// `∫₀^r 2πs G(v, s) ds = 1 − exp(−r² / (2v))`: the share of a Gaussian's energy inside radius `r`.
pub fn gaussian_energy_within(variance_mm2: f64, r_mm: f64) -> f64 {
    -(-r_mm * r_mm / (2.0 * variance_mm2)).exp_m1()
}

/// `Σ wᵢ G(vᵢ, r)` for a list of (variance, weight) pairs.
pub fn sum_of_gaussians(terms: impl IntoIterator<Item = (f64, f64)>, r_mm: f64) -> f64 {
    terms.into_iter().map(|(v, w)| w * gaussian(v, r_mm)).sum()
}

/// Variance increments of a blur chain: `Δvᵢ = vᵢ − vᵢ₋₁` with `v₀ = 0`. Because
/// `G(a) ∗ G(b) = G(a + b)`, blurring Gaussian `i − 1` by `Δvᵢ` gives Gaussian `i`.
pub fn variance_increments(variances: &[f64]) -> Vec<f64> {
    let mut prev = 0.0;
    variances
        .iter()
        .map(|&v| {
            let d = v - prev;
            prev = v;
            d
        })
        .collect()
}
