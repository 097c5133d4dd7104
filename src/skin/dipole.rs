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
//! Not implemented: the multipole for thin layers and a layered skin model.

use std::f64::consts::PI;

/// Optical properties of a homogeneous medium, per channel (red, green, blue), in mm⁻¹.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Medium {
    pub sigma_a: [f64; 3],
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
        Medium { sigma_a: [0.032, 0.17, 0.48], sigma_s_prime: [0.74, 0.88, 1.01], eta: 1.3 }
    }

    /// Jensen et al. 2001, measured skin 2 (η = 1.3).
    pub fn skin2() -> Medium {
        Medium { sigma_a: [0.013, 0.070, 0.145], sigma_s_prime: [1.09, 1.59, 1.79], eta: 1.3 }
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
}
