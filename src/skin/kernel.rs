//! Discrete 1D blur kernels with an exact variance, for the separable Gaussian chain.
//!
//! The GPU shader builds the same kernel per texel (σ there depends on the stretch map), so the
//! algorithm is fixed and must stay in step with the WGSL:
//!
//! 1. radius `R = max(1, ceil(4σ))`, taps at the integer offsets `−R..=R` (spacing one texel);
//! 2. `g_j = exp(−j² / (2σ²))`, normalised so that `Σ g_j = 1`;
//! 3. `V = Σ g_j j²` (the sampled, truncated Gaussian's variance, which is below σ² for small σ);
//! 4. `Δ = σ² − V`: add `Δ/2` to the taps at ±1 and subtract `Δ` from the tap at 0.
//!
//! Step 4 keeps `Σ = 1` and the mean at 0 and makes the variance σ² up to rounding (≈1e-12
//! relative), so `N` blurs of variance `Δvᵢ` compose to exactly `Σ Δvᵢ`, as the chain needs.
//!
//! Valid range: every σ > 0. All weights stay positive: for σ ≥ 1, |Δ| is below 1e-6; for σ → 0,
//! `V → 0` and the kernel tends to `[σ²/2, 1 − σ², σ²/2]`, whose centre is positive for σ < 1. Below
//! about σ = 0.5 the kernel is no longer Gaussian in shape (only its variance is right), which cannot
//! be resolved at one-texel spacing anyway. σ ≤ 0 or not finite gives the identity `[0, 1, 0]`.
//!
//! The trap this replaces: the often-copied 7-tap weights [`GPU_GEMS_7_TAP`] at −3σ..+3σ have
//! variance 1.08σ², so each blur of the chain comes out 8% too wide.

/// The 7-tap weights copied from GPU Gems 3, meant to be placed at −3σ, −2σ, …, +3σ.
pub const GPU_GEMS_7_TAP: [f64; 7] = [0.006, 0.061, 0.242, 0.383, 0.242, 0.061, 0.006];

/// A symmetric kernel with taps at the integer offsets `−radius..=radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct BlurKernel {
    pub radius: i32,
    /// `weights[k]` belongs to offset `k − radius`; `weights.len() == 2·radius + 1`.
    pub weights: Vec<f64>,
}

impl BlurKernel {
    /// The kernel of variance exactly `sigma_texels²` (see the module docs for the algorithm).
    pub fn exact(sigma_texels: f64) -> BlurKernel {
        if !(sigma_texels.is_finite() && sigma_texels > 0.0) {
            return BlurKernel { radius: 1, weights: vec![0.0, 1.0, 0.0] };
        }
        let s2 = sigma_texels * sigma_texels;
        let radius = ((4.0 * sigma_texels).ceil() as i32).max(1);
        let mut weights: Vec<f64> = (-radius..=radius)
            .map(|j| (-(j * j) as f64 / (2.0 * s2)).exp())
            .collect();
        let sum: f64 = weights.iter().sum();
        for w in &mut weights {
            *w /= sum;
        }
        let v: f64 = (-radius..=radius)
            .zip(&weights)
            .map(|(j, w)| w * (j * j) as f64)
            .sum();
        let delta = s2 - v;
        let c = radius as usize;
        weights[c - 1] += 0.5 * delta;
        weights[c + 1] += 0.5 * delta;
        weights[c] -= delta;
        BlurKernel { radius, weights }
    }

    /// `Σ w_j j²` (texels²), about the mean 0.
    pub fn variance(&self) -> f64 {
        self.offsets().zip(&self.weights).map(|(j, w)| w * (j * j) as f64).sum()
    }

    /// `Σ w_j`.
    pub fn sum(&self) -> f64 {
        self.weights.iter().sum()
    }

    /// `Σ w_j j`; zero for these symmetric kernels.
    pub fn mean(&self) -> f64 {
        self.offsets().zip(&self.weights).map(|(j, w)| w * j as f64).sum()
    }

    /// The integer offsets of the taps, in the order of `weights`.
    pub fn offsets(&self) -> impl Iterator<Item = i32> + use<> {
        -self.radius..=self.radius
    }
}

/// Variance of a symmetric tap list centred on its middle element, with taps `spacing` apart,
/// normalised by the weights' sum: `Σ w_k (k·spacing)² / Σ w_k`.
pub fn discrete_variance(weights: &[f64], spacing: f64) -> f64 {
    let centre = (weights.len() as f64 - 1.0) / 2.0;
    let sum: f64 = weights.iter().sum();
    weights
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let x = (k as f64 - centre) * spacing;
            w * x * x
        })
        .sum::<f64>()
        / sum
}
