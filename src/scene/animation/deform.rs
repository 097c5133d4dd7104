//! From a pose to matrices and vertices: node transforms, joint matrices, and the CPU deformation
//! of glTF 2.0 §3.7.3 (morph targets, then linear blend skinning), the reference the GPU pass is
//! compared with.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::{Deformable, Pose, Rig};
use crate::scene::mesh::{Model, Primitive, Vertex};

impl Rig {
    /// Node indices with every parent before its children, whatever order the file gave them in.
    /// A node on a parent cycle (glTF forbids them) is taken as a root where the cycle closes.
    pub fn parents_first(&self) -> Vec<usize> {
        let n = self.nodes.len();
        let mut placed = vec![false; n];
        let mut order = Vec::with_capacity(n);
        let mut chain = Vec::new();
        for i in 0..n {
            let mut j = i;
            while !placed[j] && !chain.contains(&j) {
                chain.push(j);
                match self.nodes[j].parent {
                    Some(p) if p < n => j = p,
                    _ => break,
                }
            }
            while let Some(c) = chain.pop() {
                placed[c] = true;
                order.push(c);
            }
        }
        order
    }

    /// World transform of every node in `pose` (the product of the local transforms from its root
    /// down).
    pub fn global_transforms(&self, pose: &Pose) -> Vec<Mat4> {
        let n = self.nodes.len();
        let mut global = vec![Mat4::IDENTITY; n];
        let mut done = vec![false; n];
        for i in self.parents_first() {
            let local = pose.local.get(i).unwrap_or(&self.nodes[i].rest).matrix();
            global[i] = match self.nodes[i].parent {
                Some(p) if p < n && done[p] => global[p] * local,
                _ => local,
            };
            done[i] = true;
        }
        global
    }

    /// The matrices the GPU deforms primitive `prim` with. Skinned: per joint
    /// `global(joint) · inverse_bind(joint)` (the skinned node's own transform plays no part, as
    /// the spec says). Unskinned: one, the global transform of its node. A primitive that never
    /// moves: none.
    pub fn joint_matrices(&self, prim: usize, globals: &[Mat4]) -> Vec<Mat4> {
        let Some(Some(d)) = self.primitives.get(prim) else {
            return Vec::new();
        };
        let at = |node: usize| globals.get(node).copied().unwrap_or(Mat4::IDENTITY);
        match d.skin.and_then(|s| self.skins.get(s)) {
            Some(skin) => skin
                .joints
                .iter()
                .enumerate()
                .map(|(j, &node)| {
                    at(node) * skin.inverse_bind.get(j).copied().unwrap_or(Mat4::IDENTITY)
                })
                .collect(),
            None => vec![at(d.node)],
        }
    }

    /// The morph weights primitive `prim` is drawn with in `pose` (its node's); empty for a
    /// primitive without targets.
    pub fn morph_weights<'p>(&self, prim: usize, pose: &'p Pose) -> &'p [f32] {
        match self.primitives.get(prim) {
            Some(Some(d)) if !d.targets.is_empty() => {
                pose.weights.get(d.node).map_or(&[], Vec::as_slice)
            }
            _ => &[],
        }
    }

    /// Primitive `prim`'s vertices in `pose`, world space (see [`Rig::deform_with`]).
    pub fn deform(&self, prim: usize, pose: &Pose) -> Vec<Vertex> {
        self.deform_with(prim, pose, &self.global_transforms(pose))
    }

    /// Primitive `prim`'s vertices in `pose` with the node transforms `globals` already computed.
    /// Per vertex, with morph weights m_k and joint matrices M_i of weights w_i:
    /// position Σ w_i M_i (p + Σ m_k Δp_k); normal normalize(Σ w_i N_i (n + Σ m_k Δn_k)), N_i the
    /// inverse transpose of M_i's 3×3; tangent normalize(Σ w_i L_i (t + Σ m_k Δt_k)), L_i the 3×3,
    /// its handedness flipped where det(Σ w_i L_i) < 0. Unskinned, one matrix of weight 1. Skin
    /// weights are used as given. Empty for a primitive that never moves.
    pub fn deform_with(&self, prim: usize, pose: &Pose, globals: &[Mat4]) -> Vec<Vertex> {
        let Some(Some(d)) = self.primitives.get(prim) else {
            return Vec::new();
        };
        let matrices = self.joint_matrices(prim, globals);
        let normal_matrices: Vec<Mat3> = matrices.iter().map(|m| normal_matrix(*m)).collect();
        let weights = self.morph_weights(prim, pose);
        let skinned = d.skin.is_some() && !d.influences.is_empty();
        d.rest
            .iter()
            .enumerate()
            .map(|(v, rest)| {
                let (p, n, t) = morphed(d, weights, v, rest);
                let (m, nm) = if skinned {
                    let inf = &d.influences[v];
                    let mut m = Mat4::ZERO;
                    let mut nm = Mat3::ZERO;
                    for (&j, &w) in inf.joints.iter().zip(&inf.weights) {
                        if w == 0.0 {
                            continue;
                        }
                        let j = j as usize;
                        if let (Some(mj), Some(nj)) = (matrices.get(j), normal_matrices.get(j)) {
                            m += *mj * w;
                            nm += *nj * w;
                        }
                    }
                    (m, nm)
                } else {
                    (matrices[0], normal_matrices[0])
                };
                let linear = Mat3::from_mat4(m);
                let handed = if rest.tangent[3] < 0.0 { -1.0 } else { 1.0 };
                let handed = if linear.determinant() < 0.0 {
                    -handed
                } else {
                    handed
                };
                let normal = (nm * n).try_normalize().unwrap_or(Vec3::Z);
                let tangent = (linear * t).try_normalize().unwrap_or(Vec3::X);
                Vertex {
                    position: m.transform_point3(p).into(),
                    normal: normal.into(),
                    tangent: tangent.extend(handed).into(),
                    uv: rest.uv,
                    atlas_uv: rest.atlas_uv,
                }
            })
            .collect()
    }
}

/// Rest position, normal and tangent of vertex `v` with the morph targets added.
fn morphed(d: &Deformable, weights: &[f32], v: usize, rest: &Vertex) -> (Vec3, Vec3, Vec3) {
    let mut p = Vec3::from(rest.position);
    let mut n = Vec3::from(rest.normal);
    let mut t = Vec4::from(rest.tangent).truncate();
    for (target, &w) in d.targets.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        let delta = |deltas: &[[f32; 3]]| deltas.get(v).map_or(Vec3::ZERO, |&x| Vec3::from(x) * w);
        p += delta(&target.position);
        n += delta(&target.normal);
        t += delta(&target.tangent);
    }
    (p, n, t)
}

/// Inverse transpose of the 3×3; the 3×3 itself where it is singular.
fn normal_matrix(m: Mat4) -> Mat3 {
    let linear = Mat3::from_mat4(m);
    if linear.determinant().abs() > f32::MIN_POSITIVE {
        linear.inverse().transpose()
    } else {
        linear
    }
}

/// For [`Model::finalize`]: completes each moving primitive's rest shape (normals where the file
/// had none, on the rest shape; MikkTSpace tangents), expands its morph targets and skin
/// influences through the vertices tangent generation duplicated, and redraws it at the rest
/// pose. Returns, per model primitive, whether it was handled here.
pub(crate) fn complete_rest_shapes(model: &mut Model) -> Vec<bool> {
    let mut handled = vec![false; model.primitives.len()];
    let Model {
        primitives,
        rig,
        warnings,
        ..
    } = model;
    let Some(rig) = rig.as_mut() else {
        return handled;
    };
    let rig = Arc::make_mut(rig);
    for (i, p) in primitives.iter_mut().enumerate() {
        let Some(Some(d)) = rig.primitives.get_mut(i) else {
            continue;
        };
        if d.rest.len() != p.vertices.len() {
            continue;
        }
        let mut shape = Primitive {
            name: p.name.clone(),
            vertices: std::mem::take(&mut d.rest),
            indices: std::mem::take(&mut p.indices),
            has_uv: p.has_uv,
            ..Default::default()
        };
        // --flip-v and overrides act on the drawn vertices before this.
        for (r, v) in shape.vertices.iter_mut().zip(&p.vertices) {
            r.uv = v.uv;
        }
        if !p.has_normals {
            shape.compute_normals();
        }
        if !p.has_tangents {
            let (ok, remap) = shape.generate_tangents_remapped();
            if !ok && p.has_uv {
                warnings.push(format!(
                    "primitive '{}': MikkTSpace could not build tangents (degenerate UVs?); \
                     using arbitrary tangents, so its normal map will look wrong",
                    p.name
                ));
            }
            expand(d, &remap);
        }
        d.rest = shape.vertices;
        p.indices = shape.indices;
        handled[i] = true;
    }
    let pose = rig.rest_pose();
    let globals = rig.global_transforms(&pose);
    for (i, p) in primitives.iter_mut().enumerate() {
        if handled[i] {
            p.vertices = rig.deform_with(i, &pose, &globals);
        }
    }
    handled
}

/// Per-vertex data of `d` re-indexed so that vertex k takes what original vertex `remap[k]` had.
fn expand(d: &mut Deformable, remap: &[u32]) {
    let identity = remap.iter().enumerate().all(|(k, &r)| k == r as usize);
    if identity {
        return;
    }
    fn pick<T: Copy>(data: &mut Vec<T>, remap: &[u32]) {
        if !data.is_empty() {
            *data = remap.iter().map(|&r| data[r as usize]).collect();
        }
    }
    for t in &mut d.targets {
        pick(&mut t.position, remap);
        pick(&mut t.normal, remap);
        pick(&mut t.tangent, remap);
    }
    pick(&mut d.influences, remap);
}

/// For [`Model::finalize`], after the atlas is packed: each moving primitive's rest vertices take
/// the drawn vertices' texture and atlas coordinates.
pub(crate) fn copy_atlas_uv(model: &mut Model) {
    let Some(rig) = model.rig.as_mut() else {
        return;
    };
    let rig = Arc::make_mut(rig);
    for (p, d) in model.primitives.iter().zip(&mut rig.primitives) {
        let Some(d) = d else { continue };
        if d.rest.len() == p.vertices.len() {
            for (r, v) in d.rest.iter_mut().zip(&p.vertices) {
                r.uv = v.uv;
                r.atlas_uv = v.atlas_uv;
            }
        }
    }
}
