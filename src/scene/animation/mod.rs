//! How a model moves: the glTF node tree, skins, morph targets and animation clips (glTF 2.0
//! §3.7.3 morph targets, §3.7.3.3 skins, §3.11 animations), sampled into a [`Pose`] and applied to
//! the vertices by the formulas of the specification. The CPU deformation here is the reference the
//! GPU's (render/deform.wgsl) is tested against, vertex by vertex.
//!
//! A primitive that moves keeps its bind shape ([`Deformable::rest`], mesh-local, the glTF
//! accessors' vertices with normals and tangents completed) beside the drawn vertices of
//! [`crate::scene::mesh::Primitive`], which are the deformation at the model's rest pose.

use crate::scene::mesh::Vertex;
use glam::{Mat4, Quat, Vec3};

mod deform;
pub(crate) mod gltf;
pub mod motion;
mod posed;
mod sample;

pub(crate) use deform::{complete_rest_shapes, copy_atlas_uv};
pub use posed::posed_model;
pub use sample::{hermite, slerp, wrap_time};

/// A node's local transform (glTF TRS; a node given by a matrix is decomposed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Trs {
    fn default() -> Self {
        Self {
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        }
    }
}

impl Trs {
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

#[derive(Clone, Debug)]
pub struct Node {
    pub name: String,
    pub parent: Option<usize>,
    pub rest: Trs,
    /// The default morph weights of the mesh this node instances (glTF `node.weights`, else
    /// `mesh.weights`, else zeros); empty if it has no morph targets.
    pub weights: Vec<f32>,
    /// The names of its mesh's morph targets (`mesh.extras.targetNames`; `target N` where absent).
    pub target_names: Vec<String>,
}

#[derive(Clone, Debug)]
pub struct Skin {
    pub name: String,
    /// Node indices of the joints, in the order JOINTS_n refers to them.
    pub joints: Vec<usize>,
    /// One per joint (identity where the file gives none).
    pub inverse_bind: Vec<Mat4>,
}

/// One morph target of one primitive: per-vertex deltas, in the rest vertices' order. `normal` and
/// `tangent` are empty where the file gives none.
#[derive(Clone, Debug, Default)]
pub struct MorphTarget {
    pub position: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
    pub tangent: Vec<[f32; 3]>,
}

/// Up to eight joint influences per vertex (JOINTS_0/WEIGHTS_0 and JOINTS_1/WEIGHTS_1), joint
/// indices into the skin's `joints`; unused slots have weight 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Influences {
    pub joints: [u32; 8],
    pub weights: [f32; 8],
}

/// How one primitive of the model moves.
#[derive(Clone, Debug)]
pub struct Deformable {
    /// The node that instances the mesh: its morph weights and, without a skin, its transform.
    pub node: usize,
    pub skin: Option<usize>,
    /// The bind shape, mesh-local (positions, normals, tangents; uv and atlas_uv as drawn).
    /// Same length and order as the drawn primitive's vertices.
    pub rest: Vec<Vertex>,
    pub targets: Vec<MorphTarget>,
    /// Per rest vertex, empty without a skin.
    pub influences: Vec<Influences>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    Translation,
    Rotation,
    Scale,
    Weights,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Step,
    Linear,
    CubicSpline,
}

/// One animation channel with its sampler. `values` is flat: per key, 3 (T, S), 4 (R, xyzw) or the
/// target count (weights) floats; CUBICSPLINE stores in-tangent, value, out-tangent per key.
#[derive(Clone, Debug)]
pub struct Channel {
    pub node: usize,
    pub property: Property,
    pub interpolation: Interpolation,
    pub times: Vec<f32>,
    pub values: Vec<f32>,
}

#[derive(Clone, Debug)]
pub struct Clip {
    pub name: String,
    pub channels: Vec<Channel>,
    /// The largest key time over its channels, seconds.
    pub duration: f32,
}

/// Local transforms and morph weights of every node at one moment.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    pub local: Vec<Trs>,
    pub weights: Vec<Vec<f32>>,
}

/// Everything about how a model moves. One [`Deformable`] slot per model primitive, in the
/// model's order (`None`: the primitive never moves).
#[derive(Clone, Debug, Default)]
pub struct Rig {
    pub nodes: Vec<Node>,
    pub skins: Vec<Skin>,
    pub clips: Vec<Clip>,
    pub primitives: Vec<Option<Deformable>>,
}

impl Rig {
    /// Every morph target name with the node it belongs to, node by node.
    pub fn target_names(&self) -> Vec<(usize, &str)> {
        self.nodes
            .iter()
            .enumerate()
            .flat_map(|(i, n)| n.target_names.iter().map(move |t| (i, t.as_str())))
            .collect()
    }

    /// Sets morph target `name` to `weight` on every node that has a target of that name.
    pub fn set_morph(&self, pose: &mut Pose, name: &str, weight: f32) -> Result<(), String> {
        if !weight.is_finite() {
            return Err(format!(
                "morph target '{name}': the weight {weight} is not a finite number"
            ));
        }
        let mut found = false;
        for (i, node) in self.nodes.iter().enumerate() {
            for (k, _) in node
                .target_names
                .iter()
                .enumerate()
                .filter(|(_, t)| *t == name)
            {
                if let Some(w) = pose.weights.get_mut(i).and_then(|w| w.get_mut(k)) {
                    *w = weight;
                    found = true;
                }
            }
        }
        if found {
            return Ok(());
        }
        let mut known: Vec<&str> = self.target_names().into_iter().map(|(_, t)| t).collect();
        known.sort_unstable();
        known.dedup();
        Err(if known.is_empty() {
            format!("no morph target '{name}': the model has no morph targets")
        } else {
            format!(
                "no morph target '{name}'; the model's targets are: {}",
                known
                    .iter()
                    .map(|t| format!("'{t}'"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
    }

    /// The clip called `name_or_index`, else the clip of that index.
    pub fn clip_index(&self, name_or_index: &str) -> Result<usize, String> {
        if let Some(i) = self.clips.iter().position(|c| c.name == name_or_index) {
            return Ok(i);
        }
        if let Ok(i) = name_or_index.trim().parse::<usize>()
            && i < self.clips.len()
        {
            return Ok(i);
        }
        Err(if self.clips.is_empty() {
            format!("no animation clip '{name_or_index}': the model has no animations")
        } else {
            let list: Vec<String> = self
                .clips
                .iter()
                .enumerate()
                .map(|(i, c)| format!("{i} '{}'", c.name))
                .collect();
            format!(
                "no animation clip '{name_or_index}'; give a name or an index: {}",
                list.join(", ")
            )
        })
    }
}
