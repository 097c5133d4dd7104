//! The environment prefiltered for the specular (the split-sum approximation of Karis 2013).
//!
//! The specular radiance of an environment with the Kelemen/Szirmay-Kalos lobe is
//! `ρs ∫ L(ω) f(ω, V) cosθ dω / π` (the 1/π of the lights' units). It is split into
//! - the lobe's directional albedo `a(N·V, m) = (1/π) ∫ f cosθ dω = 1 − ρdt(N·V, m)`, the
//!   pre-integrated table, which is the ρdt table the renderer already has (tested against an
//!   independent Monte Carlo estimate in `tests/environment.rs`); and
//! - the environment averaged over the lobe, here with the view along the normal and the
//!   reflected direction R (N = V = R): `L̄(R, m) = ∫ L(ω) P(h) (R·ω) dω / ∫ P(h) (R·ω) dω`,
//!   `h` the half vector of ω and R, `P` the Beckmann distribution. One layer per roughness of
//!   [`ROUGHNESS_LEVELS`]; the GPU interpolates between the two nearest.
//!
//! Every layer is a [`WIDTH`]×[`HEIGHT`] panorama (2.8° a texel, finer than the narrowest lobe,
//! m = 0.1, about 11° across in ω). Layers of m ≥ 0.45 are filtered at half that resolution and
//! resampled.

use glam::Vec3;
use rayon::prelude::*;

use crate::scene::environment::{Environment, direction};
use crate::skin::brdf::beckmann;

/// Beckmann roughness m of each prefiltered layer, increasing.
pub const ROUGHNESS_LEVELS: [f32; 6] = [0.1, 0.2, 0.3, 0.45, 0.65, 1.0];
/// Width of every layer, texels (equirectangular, as [`Environment`]).
pub const WIDTH: u32 = 128;
/// Height of every layer, texels.
pub const HEIGHT: u32 = 64;

/// The specular part of an environment: `L̄(R, m)` of the module docs, linear radiance.
#[derive(Clone, Debug, PartialEq)]
pub struct Prefiltered {
    /// One `WIDTH × HEIGHT` panorama per roughness level, row-major.
    pub levels: Vec<Vec<[f32; 3]>>,
}

impl Prefiltered {
    /// Filters `env` at every level of [`ROUGHNESS_LEVELS`] (on all cores, by rayon).
    pub fn new(env: &Environment) -> Prefiltered {
        let fine = env.downsampled(WIDTH, HEIGHT);
        let coarse = env.downsampled(WIDTH / 2, HEIGHT / 2);
        let levels = ROUGHNESS_LEVELS
            .iter()
            .map(|&m| {
                if m >= 0.45 {
                    let small = filter(&coarse, m as f64, WIDTH / 2, HEIGHT / 2);
                    upsample(&small, WIDTH / 2, HEIGHT / 2)
                } else {
                    filter(&fine, m as f64, WIDTH, HEIGHT)
                }
            })
            .collect();
        Prefiltered { levels }
    }

    /// All layers, one after the other.
    pub fn texels(&self) -> Vec<[f32; 3]> {
        self.levels.iter().flatten().copied().collect()
    }
}

/// The fractional layer for roughness `m` (clamped to the levels' range).
pub fn layer_position(m: f32) -> f32 {
    let l = &ROUGHNESS_LEVELS;
    if m <= l[0] {
        return 0.0;
    }
    for i in 0..l.len() - 1 {
        if m <= l[i + 1] {
            return i as f32 + (m - l[i]) / (l[i + 1] - l[i]);
        }
    }
    (l.len() - 1) as f32
}

/// `L̄(R, m)` at each texel centre R of a `width × height` panorama, from `src`.
pub fn filter(src: &Environment, m: f64, width: u32, height: u32) -> Vec<[f32; 3]> {
    // Beyond tanθh = 4m the lobe holds e^(−16) of its weight; ω is 2θh from R.
    let cut_angle = (2.0 * (4.0 * m).atan()).min(std::f64::consts::FRAC_PI_2);
    let cos_cut = cut_angle.cos();
    let dirs: Vec<Vec3> = (0..src.height)
        .flat_map(|y| {
            (0..src.width).map(move |x| {
                direction(
                    (x as f32 + 0.5) / src.width as f32,
                    (y as f32 + 0.5) / src.height as f32,
                )
            })
        })
        .collect();
    let row_theta = |y: u32, h: u32| std::f64::consts::PI * (y as f64 + 0.5) / h as f64;
    let half_row = std::f64::consts::PI / src.height as f64;
    (0..width * height)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % width, i / width);
            let r = direction(
                (x as f32 + 0.5) / width as f32,
                (y as f32 + 0.5) / height as f32,
            );
            let theta_r = row_theta(y, height);
            let mut sum = [0.0f64; 3];
            let mut wsum = 0.0f64;
            for sy in 0..src.height {
                // Rows whose polar angle is farther than the cut from R's cannot hold the lobe.
                if (row_theta(sy, src.height) - theta_r).abs() > cut_angle + half_row {
                    continue;
                }
                let dw = src.texel_solid_angle(sy);
                for sx in 0..src.width {
                    let k = (sy * src.width + sx) as usize;
                    let c = r.dot(dirs[k]) as f64;
                    if c <= cos_cut {
                        continue;
                    }
                    let n_dot_h = (0.5 * (1.0 + c)).sqrt();
                    let w = beckmann(n_dot_h, m) * c * dw;
                    let l = src.texels[k];
                    for ch in 0..3 {
                        sum[ch] += w * l[ch] as f64;
                    }
                    wsum += w;
                }
            }
            if wsum <= 0.0 {
                return src.radiance(r);
            }
            sum.map(|s| (s / wsum) as f32)
        })
        .collect()
}

/// Bilinear resampling of a `w × h` panorama to twice its size (x wraps round).
fn upsample(src: &[[f32; 3]], w: u32, h: u32) -> Vec<[f32; 3]> {
    let (w2, h2) = (2 * w, 2 * h);
    let at = |x: i64, y: i64| {
        let x = x.rem_euclid(w as i64) as u32;
        let y = y.clamp(0, h as i64 - 1) as u32;
        src[(y * w + x) as usize]
    };
    let mut out = Vec::with_capacity((w2 * h2) as usize);
    for y in 0..h2 {
        let fy = (y as f32 + 0.5) / 2.0 - 0.5;
        let (y0, ty) = (fy.floor(), fy - fy.floor());
        for x in 0..w2 {
            let fx = (x as f32 + 0.5) / 2.0 - 0.5;
            let (x0, tx) = (fx.floor(), fx - fx.floor());
            let (x0, y0i) = (x0 as i64, y0 as i64);
            let (a, b, c, d) = (
                at(x0, y0i),
                at(x0 + 1, y0i),
                at(x0, y0i + 1),
                at(x0 + 1, y0i + 1),
            );
            out.push(std::array::from_fn(|k| {
                let top = a[k] + (b[k] - a[k]) * tx;
                let bottom = c[k] + (d[k] - c[k]) * tx;
                top + (bottom - top) * ty
            }));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_sky_stays_uniform_at_every_roughness() {
        let p = Prefiltered::new(&Environment::uniform([0.7, 0.5, 0.3]));
        for level in &p.levels {
            for t in level {
                assert!(
                    (t[0] - 0.7).abs() < 1e-5 && (t[2] - 0.3).abs() < 1e-5,
                    "{t:?}"
                );
            }
        }
    }

    #[test]
    fn layer_positions_interpolate_the_levels() {
        assert_eq!(layer_position(0.05), 0.0);
        assert!((layer_position(0.3) - 2.0).abs() < 1e-6);
        assert!((layer_position(0.375) - 2.5).abs() < 1e-6);
        assert_eq!(layer_position(1.0), 5.0);
    }
}
