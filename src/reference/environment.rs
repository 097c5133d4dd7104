//! The environment's light entering the skin, computed by rays on the CPU: the reference for the
//! GPU's spherical harmonics times per-vertex occlusion.
//!
//! At each distinct vertex of the skin (position and normal), `RAYS` cosine-distributed directions
//! about the vertex normal are cast against every triangle of the model: two stratified spirals of
//! `RAYS / 2`, each turned about the normal by its own pseudo-random angle (so that neighbours do not
//! share their error, and the two are independent estimates). Those that
//! escape carry the panorama's radiance (nearest texel of the full panorama, up to 2048 wide), so
//! the estimate of `(1/π) ∫ L V cosθ dω` is the mean over rays of `L·V`, and of the part the
//! specular reflects the mean of `L·V·a(cosθ)`, `a = 1 − ρdt` (no spherical harmonics, no
//! occlusion factor). A point between vertices takes the barycentric mean of its triangle's
//! three, scaled per channel by how the unoccluded irradiance changes from the interpolated vertex
//! normal to the point's normal-mapped shading normal (the normal map's detail, which the vertices
//! do not see).
//!
//! Its own noise is the standard error of the mean of the two independent estimates,
//! `|m₀ − m₁| / 2`, stated as an RMS over the vertices.

use std::collections::HashMap;

use glam::Vec3;
use rayon::prelude::*;

use super::bvh::Bvh;
use super::surface::{SkinSurface, Triangle};
use crate::ibl::{occlusion, sh};
use crate::render::environment::EnvironmentSettings;
use crate::scene::environment::unrotate;

/// Rays per vertex (two independent halves).
pub const RAYS: usize = 4096;

/// The light an environment map sends into the skin, estimated by rays at every vertex (occluded
/// by the mesh) and interpolated over the triangles.
pub struct EnvironmentField {
    /// Per distinct vertex: the mean of L·V and of L·V·a over the rays, per channel.
    entering: Vec<[[f32; 3]; 2]>,
    /// Per triangle, the index of each corner in `entering`.
    corners: Vec<[u32; 3]>,
    /// The unoccluded SH irradiance, for the normal map's correction.
    sh: sh::Irradiance,
    /// RMS over the vertices of the estimate's relative standard error, per channel.
    pub noise: [f64; 3],
}

impl EnvironmentField {
    /// Casts [`RAYS`] rays from every distinct vertex of `surface` against `occluders` (a tree
    /// over every triangle, mm); `roughness` is the Beckmann m of the specular whose share is
    /// taken off the light that enters.
    pub fn compute(
        surface: &SkinSurface,
        occluders: &Bvh,
        env: &EnvironmentSettings,
        roughness: f32,
    ) -> EnvironmentField {
        let mut index: HashMap<[u32; 6], u32> = HashMap::new();
        let mut vertices: Vec<(Vec3, Vec3)> = Vec::new();
        let corners: Vec<[u32; 3]> = surface
            .triangles
            .iter()
            .map(|t| {
                std::array::from_fn(|k| {
                    let (p, n) = (t.p[k], t.n[k].normalize_or(t.face_normal));
                    let key = [p.x, p.y, p.z, n.x, n.y, n.z].map(f32::to_bits);
                    *index.entry(key).or_insert_with(|| {
                        vertices.push((p, n));
                        vertices.len() as u32 - 1
                    })
                })
            })
            .collect();
        let panorama = &env.light.background;
        let table = crate::skin::lut::bake_rho_dt(256, 256);
        let pattern = occlusion::hemisphere_pattern(RAYS / 2);
        let results: Vec<([[f32; 3]; 2], [f64; 3])> = vertices
            .par_iter()
            .enumerate()
            .map(|(i, &(p, n))| {
                // 0.01 mm out, against hits on the vertex's own triangles.
                let origin = p + n * 0.01;
                let mut rng = super::surface::SplitMix64::new(0x5eed ^ i as u64);
                let mut sums = [[[0.0f64; 3]; 2]; 2];
                for half in &mut sums {
                    let turn =
                        std::f32::consts::TAU * (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
                    for dir in occlusion::directions_about(n, &pattern, turn) {
                        if occluders.any_hit(origin, dir, f32::INFINITY, u32::MAX) {
                            continue;
                        }
                        let l = panorama.radiance(unrotate(dir, env.rotate_deg));
                        let cos = n.dot(dir) as f64;
                        let a = 1.0 - table.sample(cos, roughness as f64) as f64;
                        for ch in 0..3 {
                            let lv = l[ch] as f64 * env.intensity as f64;
                            half[0][ch] += lv;
                            half[1][ch] += lv * a;
                        }
                    }
                }
                let half = (RAYS / 2) as f64;
                let mean: [[f32; 3]; 2] = std::array::from_fn(|j| {
                    std::array::from_fn(|ch| {
                        ((sums[0][j][ch] + sums[1][j][ch]) / RAYS as f64) as f32
                    })
                });
                // The standard error of the mean of two independent estimates: |m₀ − m₁| / 2.
                let noise = std::array::from_fn(|ch| {
                    let (m0, m1) = (sums[0][0][ch] / half, sums[1][0][ch] / half);
                    let m = 0.5 * (m0 + m1);
                    if m > 1e-9 {
                        (m0 - m1).abs() * 0.5 / m
                    } else {
                        0.0
                    }
                });
                (mean, noise)
            })
            .collect();
        let n = results.len().max(1) as f64;
        let noise = std::array::from_fn(|ch| {
            (results.iter().map(|r| r.1[ch] * r.1[ch]).sum::<f64>() / n).sqrt()
        });
        let radiance =
            sh::project(&env.light.projection_source, env.rotate_deg).scaled(env.intensity as f64);
        EnvironmentField {
            entering: results.into_iter().map(|r| r.0).collect(),
            corners,
            sh: sh::Irradiance::from_radiance(&radiance, roughness as f64),
            noise,
        }
    }

    /// The light entering the skin at barycentric `b` of `triangle` with shading normal `n` and
    /// specular intensity `rho_s` (the specular off: `None`).
    pub fn at(
        &self,
        triangle: u32,
        tri: &Triangle,
        b: [f32; 2],
        n: Vec3,
        rho_s: Option<f32>,
    ) -> [f32; 3] {
        let c = self.corners[triangle as usize];
        let w = [1.0 - b[0] - b[1], b[0], b[1]];
        let mut e = [[0.0f32; 3]; 2];
        for (k, wk) in w.iter().enumerate() {
            let v = &self.entering[c[k] as usize];
            for j in 0..2 {
                for ch in 0..3 {
                    e[j][ch] += wk * v[j][ch];
                }
            }
        }
        let n_vertex = (tri.n[0] * w[0] + tri.n[1] * w[1] + tri.n[2] * w[2]).normalize_or(n);
        let (at_shading, at_vertex) = (
            self.sh.irradiance.eval(n),
            self.sh.irradiance.eval(n_vertex),
        );
        std::array::from_fn(|ch| {
            let scale = if at_vertex[ch] > 1e-6 {
                (at_shading[ch].max(0.0) / at_vertex[ch]) as f32
            } else {
                1.0
            };
            let entering = match rho_s {
                Some(r) => e[0][ch] - r * e[1][ch],
                None => e[0][ch],
            };
            (entering * scale).max(0.0)
        })
    }
}
