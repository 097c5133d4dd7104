//! Ambient occlusion: the share of a uniform sky's irradiance that reaches a point, by rays against
//! the mesh, once per mesh.
//!
//! `A(p, n) = (1/π) ∫ V(p, ω) max(n·ω, 0) dω`, with V = 1 where the ray from p along ω leaves the
//! model. The rays are cosine-distributed and stratified (a Fibonacci spiral on the unit disc,
//! lifted to the hemisphere: Malley's method), so each carries the same weight and `A` is the
//! fraction that escape. The same pattern, in each vertex's own frame, for every vertex: the
//! result is deterministic.
//!
//! The renderer takes A per vertex (interpolated over the triangles, and so per atlas texel) for
//! the environment's diffuse light, and as specular occlusion for its reflection.

use std::sync::{Arc, Mutex};

use glam::Vec3;
use rayon::prelude::*;

use crate::reference::bvh::Bvh;
use crate::scene::mesh::Model;

/// Rays per vertex: enough for 1.1% at a visible fraction of 0.24 (the bottom of an open box
/// twice as deep as wide); 128 would leave 8% there.
pub const RAYS: usize = 512;

/// The cosine-distributed, stratified directions about +Z.
pub fn hemisphere_pattern(count: usize) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
    (0..count)
        .map(|i| {
            let r2 = (i as f32 + 0.5) / count as f32;
            let r = r2.sqrt();
            let phi = i as f32 * golden;
            Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - r2).max(0.0).sqrt())
        })
        .collect()
}

/// The pattern's directions (about +Z) in the frame of the unit normal `n`, turned by `turn`
/// radians about it.
pub fn directions_about(n: Vec3, pattern: &[Vec3], turn: f32) -> impl Iterator<Item = Vec3> + '_ {
    let (t, b) = n.any_orthonormal_pair();
    let (s, c) = turn.sin_cos();
    pattern
        .iter()
        .map(move |d| t * (c * d.x - s * d.y) + b * (s * d.x + c * d.y) + n * d.z)
}

/// Occlusion queries against the triangles of a whole model.
pub struct Occluders {
    bvh: Bvh,
    /// Rays start this far out along the normal (model units), against self-hits.
    offset: f32,
}

impl Occluders {
    /// A BVH over `triangles` (model units); the self-hit offset is 1e-4 of their bounding
    /// diagonal.
    pub fn new(triangles: &[[Vec3; 3]]) -> Occluders {
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for t in triangles {
            for p in t {
                min = min.min(*p);
                max = max.max(*p);
            }
        }
        let size = if min.is_finite() {
            (max - min).length()
        } else {
            1.0
        };
        Occluders {
            bvh: Bvh::new(triangles),
            offset: 1e-4 * size.max(1e-6),
        }
    }

    /// [`Occluders::new`] over [`model_triangles`] of `model`, as drawn (not posed).
    pub fn of_model(model: &Model) -> Occluders {
        Occluders::new(&model_triangles(model))
    }

    /// `A(p, n)` with the given directions about +Z (see [`hemisphere_pattern`]).
    pub fn visible_fraction(&self, p: Vec3, n: Vec3, pattern: &[Vec3]) -> f32 {
        let n = n.normalize_or(Vec3::Z);
        let origin = p + n * self.offset;
        let open = directions_about(n, pattern, 0.0)
            .filter(|&dir| !self.bvh.any_hit(origin, dir, f32::INFINITY, u32::MAX))
            .count();
        open as f32 / pattern.len().max(1) as f32
    }
}

/// Every triangle of every primitive, in model units.
pub fn model_triangles(model: &Model) -> Vec<[Vec3; 3]> {
    model
        .primitives
        .iter()
        .flat_map(|p| {
            p.indices.chunks_exact(3).map(move |t| {
                [t[0], t[1], t[2]].map(|i| Vec3::from(p.vertices[i as usize].position))
            })
        })
        .collect()
}

/// Per primitive, per vertex: the occlusion `A` of the vertex. Cached by the model's geometry, so
/// that renderers of the same mesh compute it once per process.
pub fn vertex_occlusion(model: &Model) -> Arc<Vec<Vec<f32>>> {
    static CACHE: Mutex<Vec<(u64, Arc<Vec<Vec<f32>>>)>> = Mutex::new(Vec::new());
    let key = geometry_hash(model);
    if let Some((_, v)) = CACHE.lock().unwrap().iter().find(|(k, _)| *k == key) {
        return v.clone();
    }
    let occluders = Occluders::of_model(model);
    let pattern = hemisphere_pattern(RAYS);
    let result: Vec<Vec<f32>> = model
        .primitives
        .iter()
        .map(|p| {
            p.vertices
                .par_iter()
                .map(|v| {
                    occluders.visible_fraction(
                        Vec3::from(v.position),
                        Vec3::from(v.normal),
                        &pattern,
                    )
                })
                .collect()
        })
        .collect();
    let result = Arc::new(result);
    let mut cache = CACHE.lock().unwrap();
    if cache.len() >= 8 {
        cache.remove(0);
    }
    cache.push((key, result.clone()));
    result
}

fn geometry_hash(model: &Model) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for p in &model.primitives {
        p.indices.hash(&mut h);
        for v in &p.vertices {
            for x in v.position.iter().chain(&v.normal) {
                x.to_bits().hash(&mut h);
            }
        }
        u32::MAX.hash(&mut h);
    }
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pattern_is_cosine_weighted() {
        // E[cosθ] under a cosine distribution is 2/3.
        let p = hemisphere_pattern(512);
        let mean: f32 = p.iter().map(|d| d.z).sum::<f32>() / p.len() as f32;
        assert!((mean - 2.0 / 3.0).abs() < 2e-3, "{mean}");
        assert!(
            p.iter()
                .all(|d| (d.length() - 1.0).abs() < 1e-5 && d.z > 0.0)
        );
    }
}
