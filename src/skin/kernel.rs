//! Discrete 1D blur kernels with an exact variance, for the separable Gaussian chain.
//!
//! Taps sit at the integer texel offsets `−R..=R` (spacing one texel, so no bilinear filtering
//! adds its own variance), `R = max(1, ceil(4σ))`. The weights are a sampled Gaussian with a
//! first-order variance correction:
//!
//! 1. `g_j = exp(−j² / (2σ²))`, `S₀ = Σ g_j`, `V = Σ g_j j² / S₀`, `M₄ = Σ g_j j⁴ / S₀`;
//! 2. `c = (σ² − V) / (M₄ − V²)`;
//! 3. `w_j = g_j (1 + c (j² − V)) / S₀`.
//!
//! Step 3 keeps `Σ w = 1` and the mean at 0, and makes `Σ w_j j² = V + c (M₄ − V²) = σ²` exactly
//! (up to rounding, ≈1e-15 relative), so blurs of variance `Δvᵢ` compose to exactly `Σ Δvᵢ`, as the
//! chain needs. The factor `1 + c (j² − V)` is the derivative of a Gaussian with respect to its
//! variance: the kernel is the sampled Gaussian nudged to the variance it should have had, which
//! the sampling (below σ ≈ 0.7, too narrow) and the truncation at 4σ (above, 0.1% too narrow) miss.
//! For `R = 1` (σ ≤ 0.25) it is exactly `[σ²/2, 1 − σ², σ²/2]`, which is used directly there (the
//! sampled tails underflow for σ below about 0.04).
//!
//! All weights are positive and fall off monotonically from the centre for every σ > 0 (tested on
//! a dense sweep from 0.01 to 64 texels); for σ ≥ 1 they differ from the continuous Gaussian
//! density by less than 0.1% of its peak. σ ≤ 0 or not finite gives the identity `[0, 1, 0]`.
//!
//! On the GPU the same weights come out of one loop over the taps accumulating `Σ g f`,
//! `Σ g j² f`, `S₀`, `Σ g j²`, `Σ g j⁴`: the result is `((1 − cV) Σ g f + c Σ g j² f) / S₀`.
//!
//! The trap this replaces: the often-copied 7-tap weights [`GPU_GEMS_7_TAP`] at −3σ..+3σ have
//! variance 1.08σ², so each blur of the chain comes out 8% too wide. An earlier version of this
//! module put the whole correction `σ² − V` on the taps at 0 and ±1: exact in variance, but above
//! σ ≈ 7 the centre tap went negative (−0.89 at σ = 30), a sharpening spike in a wide blur.

/// The 7-tap weights copied from GPU Gems 3, meant to be placed at −3σ, −2σ, …, +3σ.
pub const GPU_GEMS_7_TAP: [f64; 7] = [0.006, 0.061, 0.242, 0.383, 0.242, 0.061, 0.006];

/// A symmetric kernel with taps at the integer offsets `−radius..=radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct BlurKernel {
    /// Half-width in texels: `max(1, ceil(4σ))` for [`BlurKernel::exact`].
    pub radius: i32,
    /// `weights[k]` belongs to offset `k − radius`; `weights.len() == 2·radius + 1`.
    pub weights: Vec<f64>,
}

impl BlurKernel {
    /// The kernel of variance exactly `sigma_texels²` (texels²), by the algorithm of the module
    /// docs.
    pub fn exact(sigma_texels: f64) -> BlurKernel {
        if !(sigma_texels.is_finite() && sigma_texels > 0.0) {
            return BlurKernel {
                radius: 1,
                weights: vec![0.0, 1.0, 0.0],
            };
        }
        let s2 = sigma_texels * sigma_texels;
        let radius = ((4.0 * sigma_texels).ceil() as i32).max(1);
        if radius == 1 {
            return BlurKernel {
                radius,
                weights: vec![0.5 * s2, 1.0 - s2, 0.5 * s2],
            };
        }
        let g: Vec<f64> = (-radius..=radius)
            .map(|j| (-((j * j) as f64) / (2.0 * s2)).exp())
            .collect();
        let (mut s0, mut m2, mut m4) = (0.0, 0.0, 0.0);
        for (j, &gj) in (-radius..=radius).zip(&g) {
            let j2 = (j * j) as f64;
            s0 += gj;
            m2 += gj * j2;
            m4 += gj * j2 * j2;
        }
        let (v, m4) = (m2 / s0, m4 / s0);
        let c = (s2 - v) / (m4 - v * v);
        let weights = (-radius..=radius)
            .zip(&g)
            .map(|(j, &gj)| gj * (1.0 + c * ((j * j) as f64 - v)) / s0)
            .collect();
        BlurKernel { radius, weights }
    }

    /// `Σ w_j j²` (texels²), about the mean 0.
    pub fn variance(&self) -> f64 {
        self.offsets()
            .zip(&self.weights)
            .map(|(j, w)| w * (j * j) as f64)
            .sum()
    }

    /// `Σ w_j`.
    pub fn sum(&self) -> f64 {
        self.weights.iter().sum()
    }

    /// `Σ w_j j`; zero for these symmetric kernels.
    pub fn mean(&self) -> f64 {
        self.offsets()
            .zip(&self.weights)
            .map(|(j, w)| w * j as f64)
            .sum()
    }

    /// The integer offsets of the taps, in the order of `weights`.
    pub fn offsets(&self) -> impl Iterator<Item = i32> + use<> {
        -self.radius..=self.radius
    }
}

/// The spacing, in texels, of the taps of a blur of `sigma_texels` whose source is already blurred
/// by a Gaussian of `source_sigma_texels` (the chain's Gaussian before it): the widest whole
/// number of texels at which what the spacing lets through stays under
/// [`TAP_STRIDE_TOLERANCE`] of the source's content (the blur is then as near the exact one as the
/// unit taps': tests/skin_kernel.rs).
///
/// Taps `s` texels apart, weighted by [`BlurKernel::exact`] of `σ/s` (so the variance is σ²
/// exactly), respond to the source's content periodically, with a copy of the kernel's response
/// centred at the frequency 2π/s. Where that copy meets the source's own spectrum (a Gaussian of
/// width 1/σₛ) the blur passes what the unit taps would not: the two Gaussians, 2π/s apart, of
/// widths 1/σ and 1/σₛ, overlap by `exp(−2π²σₑ²/s²)` with `1/σₑ² = 1/σ² + 1/σₛ²`. So `s` is the
/// largest whole number with that at most the tolerance ([`tap_stride_factor`]), and 1 where no
/// spacing of two or more is (or σ is not finite). tests/skin_kernel.rs measures the blur on both
/// sides of the rule.
pub fn tap_stride(sigma_texels: f64, source_sigma_texels: f64) -> u32 {
    stride_at(
        sigma_texels,
        tap_stride_factor(source_sigma_texels / sigma_texels, TAP_STRIDE_TOLERANCE),
    )
}

/// Per Gaussian of a chain whose increments have standard deviations `sigmas` (any one unit),
/// its spacing over σ ([`tap_stride_factor`]) at the tolerance, or 0 (unit taps) for every one
/// without a tolerance: each increment's source is the Gaussian before it, of the increments'
/// variances so far (none for the first: unit taps).
pub fn chain_stride_factors(sigmas: &[f32], tolerance: Option<f64>) -> Vec<f32> {
    let mut source_variance = 0.0f64;
    sigmas
        .iter()
        .map(|&s| {
            let s = s as f64;
            let q = source_variance.sqrt() / s.max(1e-12);
            source_variance += s * s;
            tolerance.map_or(0.0, |t| tap_stride_factor(q, t) as f32)
        })
        .collect()
}

/// The spacing of a blur of `sigma_texels` whose spacing over σ is `factor`
/// ([`tap_stride_factor`]): `⌊σ·factor⌋`, at least 1 (as the shader computes it per texel).
pub fn stride_at(sigma_texels: f64, factor: f64) -> u32 {
    let s = sigma_texels * factor;
    if s.is_finite() && s >= 1.0 {
        s.floor() as u32
    } else {
        1
    }
}

/// The part of the source's content at its taps' period a strided blur may pass
/// ([`tap_stride`]): 10⁻⁴ of the source's swing, a fifth of the Rgba16Float layers' rounding
/// (2⁻¹¹ ≈ 4.9·10⁻⁴) and about what the kernels' own ends at 4σ leave out (6·10⁻⁵ of their
/// weight). tests/skin_kernel.rs measures the blur at it and at 10⁻⁶.
pub const TAP_STRIDE_TOLERANCE: f64 = 1e-4;

/// [`tap_stride`]'s spacing over σ, for a source of `q` times the blur's σ and a tolerance ε
/// (in 0..1): `σₑ/σ / √(ln(1/ε)/2π²)`, `σₑ/σ = q/√(1 + q²)`; 0 for no source or no tolerance
/// (the shader's `Step.taps.x`: the spacing at a texel is its σ times this, floored).
pub fn tap_stride_factor(q: f64, tolerance: f64) -> f64 {
    if !(tolerance > 0.0 && tolerance < 1.0) || q.is_nan() || q <= 0.0 {
        return 0.0;
    }
    // How many spacings σₑ must span for the overlap to be ε.
    let margin = ((1.0 / tolerance).ln() / (2.0 * std::f64::consts::PI.powi(2))).sqrt();
    let relative = if q.is_finite() {
        q / (1.0 + q * q).sqrt()
    } else {
        1.0
    };
    relative / margin
}

/// `signal` blurred by [`BlurKernel::exact`] of `sigma_texels / stride` with its taps `stride`
/// texels apart (variance `sigma_texels²`), periodic at the ends: what the chain's strided blurs
/// compute, in f64 (tests).
pub fn blur_periodic(signal: &[f64], sigma_texels: f64, stride: u32) -> Vec<f64> {
    let kernel = BlurKernel::exact(sigma_texels / stride.max(1) as f64);
    let n = signal.len() as i64;
    (0..n)
        .map(|x| {
            kernel
                .offsets()
                .zip(&kernel.weights)
                .map(|(j, w)| w * signal[(x + j as i64 * stride as i64).rem_euclid(n) as usize])
                .sum()
        })
        .collect()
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
