//! The convolution over the surface by 3D distance, M(x) = ∫_S R(|x − y|) E(y) dA(y), one
//! Gaussian of the profile at a time: M = Σᵢ wᵢ ∫_S G(vᵢ, |x − y|) E(y) dA(y).
//!
//! Each Gaussian gets a quadrature of its own width. Every triangle within the Gaussian's cut-off
//! radius of x is cut into k² congruent sub-triangles no wider than the Gaussian's spacing (half
//! its σ, at most `max_spacing_mm`), and the integrand is taken at each sub-triangle's centroid
//! times its area (the midpoint rule). A sampled Gaussian needs a spacing below its σ: the
//! narrowest skin Gaussian (σ 0.08 mm) is integrated on 0.04 mm sub-triangles, the widest
//! (σ 2.72 mm) on 0.4 mm ones, so that it still sees the irradiance's texture detail. Nothing is
//! normalised: on a flat surface the Gaussians' discrete masses come out at 1 by themselves (the
//! tests check it), and on a curved one the 3D distance gives what it gives — more mass where the
//! surface folds back within reach (creases, thin ears), which is part of what is measured.

use glam::Vec3;

use super::bvh::Bvh;
use super::irradiance::Field;
use super::surface::{SkinSurface, SurfacePoint};
use crate::skin::profile::Profile;

/// How finely the convolution is integrated.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Quadrature {
    /// Sub-triangle size (longest edge) as a fraction of each Gaussian's σ.
    pub spacing_sigma: f32,
    /// Cap on the sub-triangle size in mm, whatever the σ.
    pub max_spacing_mm: f32,
    /// Cut-off radius in σ: a 2D Gaussian keeps e^(−r²/2σ²) of its mass beyond r, 4e-5 at 4.5σ.
    pub cutoff_sigma: f32,
}

impl Default for Quadrature {
    fn default() -> Self {
        Self {
            spacing_sigma: 0.5,
            max_spacing_mm: 0.4,
            cutoff_sigma: 4.5,
        }
    }
}

impl Quadrature {
    /// The same with every spacing divided by `factor` (factor² times the samples).
    pub fn refined(&self, factor: f32) -> Self {
        Self {
            spacing_sigma: self.spacing_sigma / factor,
            max_spacing_mm: self.max_spacing_mm / factor,
            ..*self
        }
    }
}

/// One Gaussian of the profile with its quadrature.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Term {
    /// The Gaussian's variance v, mm² (below 1e-8 it is taken as a delta).
    pub variance_mm2: f64,
    /// σ = √v, mm.
    pub sigma_mm: f32,
    /// The profile's weight per channel, red, green, blue.
    pub weight: [f64; 3],
    /// Sub-triangle size (longest edge) of its quadrature, mm.
    pub spacing_mm: f32,
    /// Distance beyond which it is not integrated, mm.
    pub cutoff_mm: f32,
    #[serde(skip)]
    inv_2v: f32,
    #[serde(skip)]
    norm: f32,
}

/// Variances below this (mm²) are taken as a delta: the Gaussian returns the irradiance itself.
const DELTA_VARIANCE_MM2: f64 = 1e-8;
/// No triangle is cut finer than this many times per edge.
const MAX_SUBDIVISION: u32 = 4096;

/// The exitance at one point, per field, and what it took.
#[derive(Clone, Debug)]
pub struct Exitance {
    /// Σᵢ wᵢ (G(vᵢ) ∗ E)(x), rgb, one entry per field.
    pub fields: Vec<[f64; 3]>,
    /// Per Gaussian: its discrete mass Σ G(vᵢ, d)·dA around x (1 on a flat, unbounded surface).
    pub kernel_mass: Vec<f64>,
    /// Integrand evaluations (sub-triangles, over all Gaussians).
    pub evaluations: usize,
}

/// Reusable buffers of one thread.
#[derive(Default)]
pub struct Scratch {
    candidates: Vec<(u32, f32)>,
    groups: Vec<(u32, usize)>,
    acc: Vec<[f64; 3]>,
    e: Vec<[f32; 3]>,
}

/// The convolution M(x) = Σᵢ wᵢ ∫_S G(vᵢ, |x − y|) E(y) dA(y) over a [`SkinSurface`], each
/// Gaussian on its own [`Quadrature`].
pub struct Convolver<'a> {
    surface: &'a SkinSurface,
    /// Over `surface.triangles`, in the same order.
    skin_bvh: &'a Bvh,
    /// The profile's Gaussians of non-zero weight, in its order.
    pub terms: Vec<Term>,
    cutoff_max: f32,
}

impl<'a> Convolver<'a> {
    /// The convolver of `profile` over `surface`; `skin_bvh` must be built over
    /// `surface.triangles`, in the same order.
    pub fn new(
        surface: &'a SkinSurface,
        skin_bvh: &'a Bvh,
        profile: &Profile,
        quadrature: &Quadrature,
    ) -> Self {
        let terms: Vec<Term> = profile
            .gaussians
            .iter()
            .filter(|g| g.weight.iter().any(|&w| w != 0.0))
            .map(|g| {
                let v = g.variance_mm2.max(0.0);
                let sigma = v.sqrt() as f32;
                Term {
                    variance_mm2: v,
                    sigma_mm: sigma,
                    weight: g.weight,
                    spacing_mm: (quadrature.spacing_sigma * sigma)
                        .min(quadrature.max_spacing_mm)
                        .max(1e-4),
                    cutoff_mm: quadrature.cutoff_sigma * sigma,
                    inv_2v: if v > DELTA_VARIANCE_MM2 {
                        (0.5 / v) as f32
                    } else {
                        0.0
                    },
                    norm: if v > DELTA_VARIANCE_MM2 {
                        (1.0 / (2.0 * std::f64::consts::PI * v)) as f32
                    } else {
                        0.0
                    },
                }
            })
            .collect();
        let cutoff_max = terms.iter().map(|t| t.cutoff_mm).fold(0.0, f32::max);
        Self {
            surface,
            skin_bvh,
            terms,
            cutoff_max,
        }
    }

    /// The widest cut-off radius, mm.
    pub fn reach_mm(&self) -> f32 {
        self.cutoff_max
    }

    /// M(x) for each field.
    pub fn exitance(
        &self,
        fields: &[&dyn Field],
        x: &SurfacePoint,
        scratch: &mut Scratch,
    ) -> Exitance {
        let nt = self.terms.len();
        let nf = fields.len();
        scratch.acc.clear();
        scratch.acc.resize(nf * nt, [0.0; 3]);
        let mut mass = vec![0.0f64; nt];
        let mut evaluations = 0usize;
        scratch.candidates.clear();
        self.skin_bvh
            .within(x.position, self.cutoff_max, &mut scratch.candidates);
        let p = x.position;
        let candidates = std::mem::take(&mut scratch.candidates);
        for &(ti, dist) in &candidates {
            let tri = &self.surface.triangles[ti as usize];
            // Gaussians that reach this triangle, grouped by how finely they cut it: one integrand
            // evaluation serves every Gaussian of a group.
            scratch.groups.clear();
            for (i, t) in self.terms.iter().enumerate() {
                if t.inv_2v == 0.0 || dist > t.cutoff_mm {
                    continue;
                }
                let k = (tri.max_edge_mm / t.spacing_mm)
                    .ceil()
                    .clamp(1.0, MAX_SUBDIVISION as f32) as u32;
                scratch.groups.push((k, i));
            }
            scratch.groups.sort_unstable();
            let mut g0 = 0;
            while g0 < scratch.groups.len() {
                let k = scratch.groups[g0].0;
                let mut g1 = g0;
                while g1 < scratch.groups.len() && scratch.groups[g1].0 == k {
                    g1 += 1;
                }
                let members = &scratch.groups[g0..g1];
                let reach = members
                    .iter()
                    .map(|&(_, i)| self.terms[i].cutoff_mm)
                    .fold(0.0, f32::max);
                evaluations += self.integrate_triangle(
                    ti,
                    k,
                    reach,
                    p,
                    members,
                    fields,
                    &mut scratch.acc,
                    &mut mass,
                    &mut scratch.e,
                );
                g0 = g1;
            }
        }
        scratch.candidates = candidates;
        // Delta terms: the irradiance at x itself.
        for (i, t) in self.terms.iter().enumerate() {
            if t.inv_2v == 0.0 {
                mass[i] = 1.0;
                for (f, field) in fields.iter().enumerate() {
                    let e = field.at(self.surface, x.triangle, x.bary, x.position, 0);
                    scratch.acc[f * nt + i] = e.map(|c| c as f64);
                }
            }
        }
        let out = (0..nf)
            .map(|f| {
                let mut m = [0.0; 3];
                for (i, t) in self.terms.iter().enumerate() {
                    let a = &scratch.acc[f * nt + i];
                    for ((m, w), a) in m.iter_mut().zip(t.weight).zip(a) {
                        *m += w * a;
                    }
                }
                m
            })
            .collect();
        Exitance {
            fields: out,
            kernel_mass: mass,
            evaluations,
        }
    }

    /// Adds ∫ G·E over the sub-triangles of triangle `ti` (k per edge) within `reach` of `p`, for
    /// the Gaussians in `members`. Returns the number of integrand evaluations.
    #[allow(clippy::too_many_arguments)]
    fn integrate_triangle(
        &self,
        ti: u32,
        k: u32,
        reach: f32,
        p: Vec3,
        members: &[(u32, usize)],
        fields: &[&dyn Field],
        acc: &mut [[f64; 3]],
        mass: &mut [f64],
        e: &mut Vec<[f32; 3]>,
    ) -> usize {
        let tri = &self.surface.triangles[ti as usize];
        let nt = self.terms.len();
        let a = tri.p[0];
        let e1 = tri.p[1] - a;
        let e2 = tri.p[2] - a;
        // Barycentric coordinates of p's projection onto the triangle's plane, and how far (in
        // barycentric units) `reach` goes along each: the sub-triangles worth visiting.
        let (d11, d12, d22) = (e1.dot(e1) as f64, e1.dot(e2) as f64, e2.dot(e2) as f64);
        let d = p - a;
        let (r1, r2) = (d.dot(e1) as f64, d.dot(e2) as f64);
        let det = d11 * d22 - d12 * d12;
        if det.is_nan() || det <= 0.0 {
            return 0;
        }
        let beta1 = (d22 * r1 - d12 * r2) / det;
        let beta2 = (d11 * r2 - d12 * r1) / det;
        let twice_area = det.sqrt();
        let span1 = reach as f64 * d22.sqrt() / twice_area;
        let span2 = reach as f64 * d11.sqrt() / twice_area;
        let kf = k as f64;
        let last = k as i64 - 1;
        let lo = |beta: f64, span: f64| (((beta - span) * kf).floor() as i64 - 1).clamp(0, last);
        let hi = |beta: f64, span: f64| (((beta + span) * kf).ceil() as i64).clamp(0, last);
        let (i_lo, i_hi) = (lo(beta1, span1), hi(beta1, span1));
        let (j_lo, j_hi) = (lo(beta2, span2), hi(beta2, span2));
        if i_lo > i_hi || j_lo > j_hi {
            return 0;
        }
        let d_area = tri.area_mm2 / (kf * kf);
        let reach2 = reach * reach;
        let inv_k = 1.0 / k as f32;
        let mut evaluations = 0;
        e.resize(fields.len(), [0.0; 3]);
        for i in i_lo..=i_hi {
            let j_max = j_hi.min(last - i);
            for j in j_lo..=j_max {
                for inverted in [false, true] {
                    if inverted && i + j + 2 > k as i64 {
                        continue;
                    }
                    let off = if inverted { 2.0 / 3.0 } else { 1.0 / 3.0 };
                    let b = [(i as f32 + off) * inv_k, (j as f32 + off) * inv_k];
                    let y = a + e1 * b[0] + e2 * b[1];
                    let d2 = (y - p).length_squared();
                    if d2 > reach2 {
                        continue;
                    }
                    evaluations += 1;
                    for (f, field) in fields.iter().enumerate() {
                        e[f] = field.at(self.surface, ti, b, y, k);
                    }
                    for &(_, t) in members {
                        let term = &self.terms[t];
                        if d2 > term.cutoff_mm * term.cutoff_mm {
                            continue;
                        }
                        let g = term.norm as f64 * ((-d2 * term.inv_2v).exp() as f64) * d_area;
                        mass[t] += g;
                        for f in 0..fields.len() {
                            let slot = &mut acc[f * nt + t];
                            for c in 0..3 {
                                slot[c] += g * e[f][c] as f64;
                            }
                        }
                    }
                }
            }
        }
        evaluations
    }
}
