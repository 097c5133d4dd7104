//! How a model moves: the glTF node tree, skins, morph targets and animation clips (glTF 2.0
//! §3.7.3 morph targets, §3.7.3.3 skins, §3.11 animations), sampled into a [`Pose`] and applied to
//! the vertices by the formulas of the specification. The CPU deformation here is the reference the
//! GPU's (render/deform.wgsl) is tested against, vertex by vertex.
//!
//! A primitive that moves keeps its bind shape ([`Deformable::rest`], mesh-local, the glTF
//! accessors' vertices with normals and tangents completed) beside the drawn vertices of
//! [`crate::scene::mesh::Primitive`], which are the deformation at the model's rest pose.

#![warn(missing_docs)]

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
    /// Offset from the parent node, in the parent's units (model units at a root).
    pub translation: Vec3,
    /// Unit quaternion (glTF stores it as xyzw).
    pub rotation: Quat,
    /// Per-axis factor, applied first (T · R · S).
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
    /// The local matrix T · R · S (column vectors: it maps child space into the parent's).
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// One glTF node, reduced to what deformation needs.
#[derive(Clone, Debug)]
pub struct Node {
    /// The file's `node.name` (control characters escaped), else `node#<index>`.
    pub name: String,
    /// Index of the parent in [`Rig::nodes`]; `None` for a scene root.
    pub parent: Option<usize>,
    /// The local transform the file gives, used where no animation channel overrides it.
    pub rest: Trs,
    /// The default morph weights of the mesh this node instances (glTF `node.weights`, else
    /// `mesh.weights`, else zeros); empty if it has no morph targets.
    pub weights: Vec<f32>,
    /// The names of its mesh's morph targets (`mesh.extras.targetNames`; `target N` where absent).
    pub target_names: Vec<String>,
}

/// One glTF skin (§3.7.3.3): the joints a skinned primitive's `JOINTS_n` refer to.
#[derive(Clone, Debug)]
pub struct Skin {
    /// The file's `skin.name` (control characters escaped), else `skin#<index>`.
    pub name: String,
    /// Node indices of the joints, in the order JOINTS_n refers to them.
    pub joints: Vec<usize>,
    /// One per joint (identity where the file gives none): mesh space to the joint's space at
    /// bind time.
    pub inverse_bind: Vec<Mat4>,
}

/// One morph target of one primitive: per-vertex deltas, in the rest vertices' order. `normal` and
/// `tangent` are empty where the file gives none.
#[derive(Clone, Debug, Default)]
pub struct MorphTarget {
    /// Position displacement per vertex, mesh-local units.
    pub position: Vec<[f32; 3]>,
    /// Normal displacement per vertex (added before renormalising).
    pub normal: Vec<[f32; 3]>,
    /// Tangent xyz displacement per vertex (the handedness `w` is not morphed).
    pub tangent: Vec<[f32; 3]>,
}

/// Up to eight joint influences per vertex (JOINTS_0/WEIGHTS_0 and JOINTS_1/WEIGHTS_1), joint
/// indices into the skin's `joints`; unused slots have weight 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Influences {
    /// Indices into [`Skin::joints`] (not node indices).
    pub joints: [u32; 8],
    /// The matching weights, used as given (a sum off 1 is warned about, not renormalised).
    pub weights: [f32; 8],
}

/// How one primitive of the model moves.
#[derive(Clone, Debug)]
pub struct Deformable {
    /// The node that instances the mesh: its morph weights and, without a skin, its transform.
    pub node: usize,
    /// Index into [`Rig::skins`]; `None` for a primitive moved only by its node and morph targets.
    pub skin: Option<usize>,
    /// The bind shape, mesh-local (positions, normals, tangents; uv and atlas_uv as drawn).
    /// Same length and order as the drawn primitive's vertices.
    pub rest: Vec<Vertex>,
    /// The primitive's morph targets, in the order of its node's weights; empty if it has none.
    pub targets: Vec<MorphTarget>,
    /// Per rest vertex, empty without a skin.
    pub influences: Vec<Influences>,
}

/// What an animation channel drives (glTF `channel.target.path`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    /// [`Trs::translation`], 3 floats per key.
    Translation,
    /// [`Trs::rotation`], 4 floats (xyzw) per key; interpolated by [`slerp`].
    Rotation,
    /// [`Trs::scale`], 3 floats per key.
    Scale,
    /// The node's morph weights, one float per target per key.
    Weights,
}

/// How a sampler fills the time between keys (glTF 2.0 Appendix C).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The earlier key's value holds until the next key.
    Step,
    /// Linear, and spherical linear ([`slerp`]) for rotations.
    Linear,
    /// Cubic Hermite ([`hermite`]) with per-key in- and out-tangents.
    CubicSpline,
}

/// One animation channel with its sampler. `values` is flat: per key, 3 (T, S), 4 (R, xyzw) or the
/// target count (weights) floats; CUBICSPLINE stores in-tangent, value, out-tangent per key.
#[derive(Clone, Debug)]
pub struct Channel {
    /// The animated node, an index into [`Rig::nodes`].
    pub node: usize,
    /// Which of the node's values the channel sets.
    pub property: Property,
    /// How values between keys are made.
    pub interpolation: Interpolation,
    /// Key times in seconds, finite and strictly increasing.
    pub times: Vec<f32>,
    /// Key values, flat (see above).
    pub values: Vec<f32>,
}

/// One glTF animation: channels played together on one timeline.
#[derive(Clone, Debug)]
pub struct Clip {
    /// The file's `animation.name` (control characters escaped), else `animation#<index>`.
    pub name: String,
    /// Its channels; two on the same node and property: the later wins.
    pub channels: Vec<Channel>,
    /// The largest key time over its channels, seconds.
    pub duration: f32,
}

/// Local transforms and morph weights of every node at one moment.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Local transform per node, indexed like [`Rig::nodes`].
    pub local: Vec<Trs>,
    /// Morph weights per node, indexed like [`Rig::nodes`] (empty for a node without targets).
    pub weights: Vec<Vec<f32>>,
}

/// Everything about how a model moves. One [`Deformable`] slot per model primitive, in the
/// model's order (`None`: the primitive never moves).
#[derive(Clone, Debug, Default)]
pub struct Rig {
    /// Every node of the file, in the file's order (so glTF node indices work as they are).
    pub nodes: Vec<Node>,
    /// Every skin of the file, in the file's order.
    pub skins: Vec<Skin>,
    /// Every animation of the file, in the file's order.
    pub clips: Vec<Clip>,
    /// One slot per [`crate::scene::mesh::Model::primitives`] entry.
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
    /// Errors (a message listing the known names) if no node has it or `weight` is not finite.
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

    /// The clip called `name_or_index`, else the clip of that index. Errors with a message that
    /// lists the clips if neither exists.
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
