//! Kelemen/Szirmay-Kalos (KSK) specular with a Beckmann distribution and Schlick's Fresnel.
//!
//! Normalisation follows GPU Gems 3 ch. 14 exactly, because the lookup tables and the shaders are
//! built on it: `P` has no 1/π (so `∫ P(h) (N·H) dω_h = π`), and the light term of the renderer is
//! `E·(N·L)` without 1/π either, so the Lambertian diffuse in the same units is `albedo·E·(N·L)`.

use glam::DVec3;

/// Skin's Fresnel reflectance at normal incidence. `((1.4 − 1)/(1.4 + 1))² = 0.0278` for a
/// refractive index of 1.4; the published code and the issue use 0.028.
pub const F0_SKIN: f64 = 0.028;

/// Beckmann `P(h) = exp(−tan²α / m²) / (m² cos⁴α)` with `cos α = N·H`; 0 for `N·H ≤ 0`.
pub fn beckmann(n_dot_h: f64, m: f64) -> f64 {
    if n_dot_h <= 0.0 {
        return 0.0;
    }
    let c = n_dot_h.min(1.0);
    let c2 = c * c;
    let tan2 = (1.0 - c2) / c2;
    let m2 = m * m;
    (-tan2 / m2).exp() / (m2 * c2 * c2)
}

/// Schlick's approximation `F0 + (1 − F0)(1 − H·V)⁵`.
pub fn fresnel_schlick(h_dot_v: f64, f0: f64) -> f64 {
    let base = (1.0 - h_dot_v).clamp(0.0, 1.0);
    let b2 = base * base;
    f0 + (1.0 - f0) * b2 * b2 * base
}

/// The KSK BRDF `f = P(N·H) · F(H·V) / |L + V|²` (L + V unnormalised, so `|L + V|² = 4 (H·V)²`),
/// for unit vectors `n`, `l` (towards the light) and `v` (towards the eye). 0 when either is
/// below the surface. The specular radiance of a light is `E · (N·L) · ρs · f`.
pub fn ksk_brdf(n: DVec3, l: DVec3, v: DVec3, m: f64, f0: f64) -> f64 {
    let n_dot_l = n.dot(l);
    let n_dot_v = n.dot(v);
    if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
        return 0.0;
    }
    let sum = l + v;
    let len2 = sum.length_squared();
    if len2 <= 1e-300 {
        return 0.0;
    }
    let h = sum / len2.sqrt();
    beckmann(n.dot(h), m) * fresnel_schlick(h.dot(v), f0) / len2
}

/// The specular radiance `E · (N·L) · ρs · f` of one light of intensity `e`.
pub fn ksk_specular(n: DVec3, l: DVec3, v: DVec3, m: f64, rho_s: f64, e: f64) -> f64 {
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 {
        return 0.0;
    }
    e * n_dot_l * rho_s * ksk_brdf(n, l, v, m, F0_SKIN)
}
