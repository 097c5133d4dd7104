//! The classic dipole diffusion profile of Jensen et al. 2001 ("A practical model for subsurface
//! light transport"), per colour channel, for a semi-infinite homogeneous medium.
//!
//! With `σt′ = σa + σs′`, `α′ = σs′/σt′`, `σtr = √(3 σa σt′)`, `zr = 1/σt′`,
//! `zv = zr (1 + 4A/3)`, `A = (1 + Fdr)/(1 − Fdr)` and Fdr the usual polynomial fit
//! `−1.440/η² + 0.710/η + 0.668 + 0.0636 η` (A = 2.602 at η = 1.3):
//!
//! `R(r) = α′/(4π) · [zr (1 + σtr dr) e^(−σtr dr) / dr³ + zv (1 + σtr dv) e^(−σtr dv) / dv³]`
//! with `dr = √(r² + zr²)`, `dv = √(r² + zv²)`, and its integral over the plane in closed form,
//! `Rd = α′/2 · (1 + e^(−4/3 A √(3(1 − α′)))) e^(−√(3(1 − α′)))`.
//!
//! The multipole of Donner and Jensen 2005 ("Light diffusion in multi-layered translucent
//! materials") for a slab of thickness `d` with the same boundary on both faces is here too
//! ([`Medium::multipole_r`], [`Medium::multipole_t`]): with `zb = 2AD`, `D = 1/(3σt′)`, poles
//! `z_{r,i} = 2i(d + 2zb) + zr` and `z_{v,i} = 2i(d + 2zb) − zr − 2zb` for `i = −n..=n`,
//!
//! `R(r) = α′/(4π) Σᵢ [P(z_{r,i}) − P(z_{v,i})]`, `P(z) = z (1 + σtr δ) e^(−σtr δ) / δ³`, `δ = √(r² + z²)`,
//!
//! and T(r) the same with `z` replaced by `d − z`. Each pole integrates over the plane to
//! `2π sgn(z) e^(−σtr |z|)`, which gives the closed-form totals. `i = 0` alone is the dipole.
//!
//! Not implemented: a layered skin model (several slabs combined by convolution of their R and T).

use std::f64::consts::PI;

/// Optical properties of a homogeneous medium, per channel (red, green, blue), in mm⁻¹.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Medium {
    /// Absorption coefficient σa, mm⁻¹.
    pub sigma_a: [f64; 3],
    /// Reduced scattering coefficient σs′ = σs(1 − g), mm⁻¹.
    pub sigma_s_prime: [f64; 3],
    /// Relative index of refraction.
    pub eta: f64,
}

/// The per-channel quantities of the dipole.
#[derive(Debug, Clone, Copy)]
struct Channel {
    alpha_prime: f64,
    sigma_tr: f64,
    z_r: f64,
    z_v: f64,
}

impl Medium {
    /// Jensen et al. 2001, measured skin 1 (η = 1.3).
    pub fn skin1() -> Medium {
        Medium {
            sigma_a: [0.032, 0.17, 0.48],
            sigma_s_prime: [0.74, 0.88, 1.01],
            eta: 1.3,
        }
    }

    /// Jensen et al. 2001, measured skin 2 (η = 1.3).
    pub fn skin2() -> Medium {
        Medium {
            sigma_a: [0.013, 0.070, 0.145],
            sigma_s_prime: [1.09, 1.59, 1.79],
            eta: 1.3,
        }
    }

    /// A preset by name: `skin1` or `skin2`.
    pub fn preset(name: &str) -> Option<Medium> {
        match name {
            "skin1" => Some(Medium::skin1()),
            "skin2" => Some(Medium::skin2()),
            _ => None,
        }
    }

    /// The diffuse Fresnel reflectance Fdr (polynomial fit of Egan and Hilgeman, for η > 1).
    pub fn fdr(&self) -> f64 {
        let e = self.eta;
        -1.440 / (e * e) + 0.710 / e + 0.668 + 0.0636 * e
    }

    /// `A = (1 + Fdr) / (1 − Fdr)`, the boundary-condition factor.
    pub fn a(&self) -> f64 {
        let f = self.fdr();
        (1.0 + f) / (1.0 - f)
    }

    /// The depth of the real source, `zr = 1/σt′` (one transport mean free path), per channel, mm.
    /// The multipole describes slabs thicker than this; in a thinner one the source lies beyond
    /// the far face and its transmittance comes out negative.
    pub fn source_depth_mm(&self) -> [f64; 3] {
        std::array::from_fn(|c| self.channel(c).z_r)
    }

    fn channel(&self, c: usize) -> Channel {
        let sigma_t_prime = self.sigma_a[c] + self.sigma_s_prime[c];
        let z_r = 1.0 / sigma_t_prime;
        Channel {
            alpha_prime: self.sigma_s_prime[c] / sigma_t_prime,
            sigma_tr: (3.0 * self.sigma_a[c] * sigma_t_prime).sqrt(),
            z_r,
            z_v: z_r * (1.0 + 4.0 * self.a() / 3.0),
        }
    }

    /// Total diffuse reflectance Rd per channel (closed form, dimensionless).
    pub fn dipole_rd(&self) -> [f64; 3] {
        let a = self.a();
        std::array::from_fn(|c| {
            let ap = self.channel(c).alpha_prime;
            let k = (3.0 * (1.0 - ap)).sqrt();
            0.5 * ap * (1.0 + (-4.0 / 3.0 * a * k).exp()) * (-k).exp()
        })
    }

    /// The diffusion profile R(r) per channel, mm⁻², for `r` in mm.
    pub fn dipole_r(&self, r_mm: f64) -> [f64; 3] {
        std::array::from_fn(|c| {
            let ch = self.channel(c);
            let term = |z: f64| {
                let d = (r_mm * r_mm + z * z).sqrt();
                z * (1.0 + ch.sigma_tr * d) * (-ch.sigma_tr * d).exp() / (d * d * d)
            };
            ch.alpha_prime / (4.0 * PI) * (term(ch.z_r) + term(ch.z_v))
        })
    }

    /// Energy inside radius `r`, `∫₀^r 2πs R(s) ds`, per channel, in closed form (each pole
    /// contributes `α′/2 · (e^(−σtr z) − z e^(−σtr d)/d)`).
    pub fn dipole_energy_within(&self, r_mm: f64) -> [f64; 3] {
        std::array::from_fn(|c| {
            let ch = self.channel(c);
            let term = |z: f64| {
                let d = (r_mm * r_mm + z * z).sqrt();
                (-ch.sigma_tr * z).exp() - z * (-ch.sigma_tr * d).exp() / d
            };
            0.5 * ch.alpha_prime * (term(ch.z_r) + term(ch.z_v))
        })
    }

    /// Diffuse reflectance R(r) of a slab `thickness_mm` thick (multipole, `2n + 1` pole pairs), per
    /// channel, mm⁻², for `r` in mm. Tends to [`Medium::dipole_r`] as the slab thickens. Meant for
    /// slabs thicker than the first source depth `zr = 1/σt′` (1.3 mm in skin1's red); n = 10 pairs
    /// are converged to 1e-12 for the slabs tested (1.5 to 12 mm of skin1).
    pub fn multipole_r(&self, thickness_mm: f64, r_mm: f64, n: usize) -> [f64; 3] {
        self.multipole(thickness_mm, n, |ch, z| pole_profile(ch.sigma_tr, z, r_mm))
    }

    /// Diffuse transmittance T(r) through a slab `thickness_mm` thick, measured on the far face at
    /// distance `r` (mm) from the point below the entry point, per channel, mm⁻².
    pub fn multipole_t(&self, thickness_mm: f64, r_mm: f64, n: usize) -> [f64; 3] {
        self.multipole(thickness_mm, n, |ch, z| {
            pole_profile(ch.sigma_tr, thickness_mm - z, r_mm)
        })
    }

    /// Total diffuse reflectance of the slab, `∫ 2πr R(r) dr`, in closed form.
    pub fn multipole_rd(&self, thickness_mm: f64, n: usize) -> [f64; 3] {
        self.multipole(thickness_mm, n, |ch, z| pole_total(ch.sigma_tr, z))
    }

    /// Total diffuse transmittance of the slab, `∫ 2πr T(r) dr`, in closed form.
    pub fn multipole_td(&self, thickness_mm: f64, n: usize) -> [f64; 3] {
        self.multipole(thickness_mm, n, |ch, z| {
            pole_total(ch.sigma_tr, thickness_mm - z)
        })
    }

    /// `α′/(4π) Σᵢ [f(z_{r,i}) − f(z_{v,i})]` per channel.
    fn multipole(&self, d: f64, n: usize, f: impl Fn(&Channel, f64) -> f64) -> [f64; 3] {
        let a = self.a();
        std::array::from_fn(|c| {
            let ch = self.channel(c);
            let diffusion = 1.0 / (3.0 * (self.sigma_a[c] + self.sigma_s_prime[c]));
            let zb = 2.0 * a * diffusion;
            let n = n as i64;
            let sum: f64 = (-n..=n)
                .map(|i| {
                    let shift = 2.0 * i as f64 * (d + 2.0 * zb);
                    f(&ch, shift + ch.z_r) - f(&ch, shift - ch.z_r - 2.0 * zb)
                })
                .sum();
            ch.alpha_prime / (4.0 * PI) * sum
        })
    }
}

/// `z (1 + σtr δ) e^(−σtr δ) / δ³` with `δ = √(r² + z²)`: one pole of a dipole or multipole.
fn pole_profile(sigma_tr: f64, z: f64, r: f64) -> f64 {
    let d = (r * r + z * z).sqrt();
    if d <= 0.0 {
        return 0.0;
    }
    z * (1.0 + sigma_tr * d) * (-sigma_tr * d).exp() / (d * d * d)
}

/// `∫ 2πr · pole_profile dr = 2π sgn(z) e^(−σtr |z|)` (0 for a pole on the surface).
fn pole_total(sigma_tr: f64, z: f64) -> f64 {
    if z == 0.0 {
        return 0.0;
    }
    2.0 * PI * z.signum() * (-sigma_tr * z.abs()).exp()
}
