//! Spherical harmonics of order 2 (nine real coefficients per channel) for the diffuse light of an
//! environment (Ramamoorthi and Hanrahan 2001, "An Efficient Representation for Irradiance
//! Environment Maps").
//!
//! The environment's radiance `L(ω)` is projected, `L_lm = ∫ L(ω) Y_lm(ω) dω`. By the Funk–Hecke
//! theorem a rotationally symmetric kernel `k(ω·n)` convolves it band by band:
//! `∫ L(ω) k(ω·n) dω = Σ Λ_l L_lm Y_lm(n)` with `Λ_l = 2π ∫₋₁¹ k(μ) P_l(μ) dμ`.
//!
//! Two kernels are used, in the units of the lights (a white Lambertian surface under uniform
//! radiance `L` shows `L`, so irradiance carries a 1/π):
//! - `k(μ) = max(μ, 0)/π`: the irradiance, `Λ = (1, 2/3, 1/4)`;
//! - `k(μ) = max(μ, 0)·a(μ, m)/π`, with `a = 1 − ρdt` the directional albedo of the
//!   Kelemen/Szirmay-Kalos lobe (ρs = 1): the part of that irradiance which the specular layer
//!   reflects. The light entering the skin is then `E − ρs·E_a`, which is exactly
//!   `∫ L cosθ (1 − ρs(1 − ρdt(cosθ)))/π dω` to the order kept: the same per-direction energy
//!   conservation as the lights, with no average of ρdt (its cosine-weighted average is
//!   `Λ₀` of the second kernel, what a uniform sky gets).
//!
//! Truncation at order 2 loses at most about 1% of the peak irradiance of a cosine-lobe sky (the
//! l = 4 band, which the cosine kernel keeps at 1/24, is dropped).

use glam::Vec3;

use crate::scene::environment::{Environment, direction};

/// Real SH basis `Y_lm(d)` for l ≤ 2, in the order (0,0), (1,−1), (1,0), (1,1), (2,−2), (2,−1),
/// (2,0), (2,1), (2,2); y is up.
pub fn basis(d: Vec3) -> [f64; 9] {
    let (x, y, z) = (d.x as f64, d.y as f64, d.z as f64);
    [
        0.282_094_791_773_878_1,
        0.488_602_511_902_919_9 * y,
        0.488_602_511_902_919_9 * z,
        0.488_602_511_902_919_9 * x,
        1.092_548_430_592_079 * x * y,
        1.092_548_430_592_079 * y * z,
        0.315_391_565_252_520_0 * (3.0 * z * z - 1.0),
        1.092_548_430_592_079 * x * z,
        0.546_274_215_296_039_5 * (x * x - y * y),
    ]
}

/// The band of each coefficient.
const BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];

/// Nine coefficients per channel: `.0[k]` is (red, green, blue) of basis function `k` in the order
/// of [`basis`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients(pub [[f64; 3]; 9]);

impl Coefficients {
    /// All coefficients zero: no light.
    pub const ZERO: Coefficients = Coefficients([[0.0; 3]; 9]);

    /// Every coefficient times `s` (an intensity scale).
    pub fn scaled(&self, s: f64) -> Coefficients {
        Coefficients(self.0.map(|c| c.map(|x| x * s)))
    }

    /// Σ c_lm Y_lm(d), per channel.
    pub fn eval(&self, d: Vec3) -> [f64; 3] {
        let y = basis(d);
        let mut out = [0.0; 3];
        for (c, y) in self.0.iter().zip(y) {
            for k in 0..3 {
                out[k] += c[k] * y;
            }
        }
        out
    }

    fn convolved(&self, lambda: [f64; 3]) -> Coefficients {
        let mut out = *self;
        for (c, band) in out.0.iter_mut().zip(BAND) {
            *c = c.map(|x| x * lambda[band]);
        }
        out
    }

    /// The coefficients of a function that is `a + b·n.y` (a hemisphere light that blends from
    /// `ground` at −Y to `sky` at +Y): exact in bands 0 and 1.
    pub fn hemisphere(sky: [f32; 3], ground: [f32; 3]) -> Coefficients {
        let mut c = Coefficients::ZERO;
        for k in 0..3 {
            let (s, g) = (sky[k] as f64, ground[k] as f64);
            c.0[0][k] = 0.5 * (s + g) / 0.282_094_791_773_878_1;
            c.0[1][k] = 0.5 * (s - g) / 0.488_602_511_902_919_9;
        }
        c
    }
}

/// The projection's grid is at least this fine (a coarser panorama is sampled on it), so that
/// the basis stays orthonormal under the quadrature (to 2e-3 at 256 × 128).
const MIN_GRID: (u32, u32) = (256, 128);

/// Projects a panorama's radiance onto the basis, the panorama turned by `rotate_deg` about +Y
/// (see [`crate::scene::environment::unrotate`]): a sum over the cells of a grid at least
/// 256 × 128 fine, each weighted by its exact solid angle.
pub fn project(env: &Environment, rotate_deg: f32) -> Coefficients {
    let rot = glam::Quat::from_rotation_y(rotate_deg.to_radians());
    let (gw, gh) = (env.width.max(MIN_GRID.0), env.height.max(MIN_GRID.1));
    let mut c = [[0.0f64; 3]; 9];
    for y in 0..gh {
        let w = crate::scene::environment::row_solid_angle(gw, gh, y);
        let v = (y as f32 + 0.5) / gh as f32;
        let ty = (y as u64 * env.height as u64 / gh as u64) as u32;
        for x in 0..gw {
            let u = (x as f32 + 0.5) / gw as f32;
            let d = rot * direction(u, v);
            let tx = (x as u64 * env.width as u64 / gw as u64) as u32;
            let l = env.texels[(ty * env.width + tx) as usize];
            for (c, b) in c.iter_mut().zip(basis(d)) {
                for k in 0..3 {
                    c[k] += l[k] as f64 * b * w;
                }
            }
        }
    }
    Coefficients(c)
}

/// `Λ_l` of the irradiance kernel `max(μ, 0)/π`.
pub const COSINE_BANDS: [f64; 3] = [1.0, 2.0 / 3.0, 0.25];

/// `Λ_l` of `max(μ, 0)·a(μ, m)/π`, `a = 1 − ρdt` (ρs = 1): `2 ∫₀¹ μ a(μ) P_l(μ) dμ`.
pub fn specular_share_bands(m: f64) -> [f64; 3] {
    let nodes = crate::skin::lut::gauss_legendre(24);
    let mut out = [0.0; 3];
    for (x, w) in nodes {
        let mu = 0.5 * (x + 1.0);
        let k = mu * crate::skin::lut::specular_albedo(mu, m) * 0.5 * w;
        let p = [1.0, mu, 0.5 * (3.0 * mu * mu - 1.0)];
        for l in 0..3 {
            out[l] += 2.0 * k * p[l];
        }
    }
    out
}

/// The diffuse light of an environment, ready to evaluate at a normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Irradiance {
    /// Irradiance (units of the lights) at normal n: `Σ c·Y(n)`.
    pub irradiance: Coefficients,
    /// The share of it that the specular layer reflects, per unit ρs.
    pub specular_share: Coefficients,
}

impl Irradiance {
    /// Convolves projected radiance `L_lm` with the two kernels of the module docs; `roughness`
    /// is the Beckmann m of the specular share.
    pub fn from_radiance(radiance: &Coefficients, roughness: f64) -> Irradiance {
        Irradiance {
            irradiance: radiance.convolved(COSINE_BANDS),
            specular_share: radiance.convolved(specular_share_bands(roughness)),
        }
    }

    /// The light entering a surface of specular intensity ρs (`specular` off: all of it).
    pub fn entering(&self, n: Vec3, rho_s: f64, specular: bool) -> [f64; 3] {
        let e = self.irradiance.eval(n);
        if !specular {
            return e.map(|x| x.max(0.0));
        }
        let s = self.specular_share.eval(n);
        std::array::from_fn(|k| (e[k] - rho_s * s[k]).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_over_the_panorama() {
        // Quadrature over a fine panorama grid.
        let (w, h) = (256u32, 128u32);
        let mut gram = [[0.0f64; 9]; 9];
        for y in 0..h {
            let dw = crate::scene::environment::row_solid_angle(w, h, y);
            for x in 0..w {
                let d = direction((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                let b = basis(d);
                for i in 0..9 {
                    for j in 0..9 {
                        gram[i][j] += b[i] * b[j] * dw;
                    }
                }
            }
        }
        for i in 0..9 {
            for j in 0..9 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (gram[i][j] - want).abs() < 2e-3,
                    "({i},{j}) = {}",
                    gram[i][j]
                );
            }
        }
    }
}
