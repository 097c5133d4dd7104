//! Reading a [`Rig`] from a glTF document: the node tree, skins, per-primitive morph targets and
//! skin influences, and the animations, each checked before it is read (the gltf crate's readers
//! trust every accessor).

use glam::{Mat4, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Semantic;

use super::{
    Channel, Clip, Influences, Interpolation, MorphTarget, Node, Property, Rig, Skin, Trs,
};
use crate::scene::gltf_loader::{Kind, accessor_problem};
use crate::scene::mesh::printable_name;

/// A skin weight sum further than this from 1 is reported (the spec wants them to sum to 1).
pub const WEIGHT_SUM_TOLERANCE: f32 = 2e-3;

/// The rig of a document, before its primitives are added.
pub(crate) struct RigSource {
    pub rig: Rig,
    /// Per node: a translation, rotation or scale channel moves it or one of its ancestors.
    pub moving: Vec<bool>,
}

/// Whether the document has anything that moves: skins, morph targets or animations.
pub(crate) fn has_rig(document: &gltf::Document) -> bool {
    document.skins().len() > 0
        || document.animations().len() > 0
        || document
            .meshes()
            .any(|m| m.primitives().any(|p| p.morph_targets().len() > 0))
}

/// The node tree, skins and clips of `document`; `Ok(None)` where nothing moves. Errors name the
/// skin, animation or channel at fault.
pub(crate) fn read_rig(
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    warnings: &mut Vec<String>,
) -> Result<Option<RigSource>, String> {
    if !has_rig(document) {
        return Ok(None);
    }
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    let mut rig = Rig::default();
    let mut parent = vec![None; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            if let Some(p) = parent.get_mut(child.index()) {
                *p = Some(node.index());
            }
        }
    }
    for node in document.nodes() {
        let (translation, rotation, scale) = match node.transform() {
            gltf::scene::Transform::Matrix { matrix } => {
                let (s, r, t) = Mat4::from_cols_array_2d(&matrix).to_scale_rotation_translation();
                (t, r, s)
            }
            gltf::scene::Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => (
                Vec3::from(translation),
                Quat::from_array(rotation),
                Vec3::from(scale),
            ),
        };
        let rotation = if rotation.is_finite() && rotation.length() > 0.0 {
            rotation.normalize()
        } else {
            Quat::IDENTITY
        };
        let name = node
            .name()
            .map(printable_name)
            .unwrap_or_else(|| format!("node#{}", node.index()));
        let (weights, target_names) = match node.mesh() {
            Some(mesh) => morph_defaults(&node, &mesh, &name, warnings),
            None => (Vec::new(), Vec::new()),
        };
        rig.nodes.push(Node {
            name,
            parent: parent[node.index()],
            rest: Trs {
                translation,
                rotation,
                scale,
            },
            weights,
            target_names,
        });
    }
    let skins: Vec<gltf::Skin> = document.skins().collect();
    for skin in &skins {
        rig.skins.push(read_skin(skin, buffers, get)?);
    }
    for animation in document.animations() {
        rig.clips.push(read_clip(&animation, &rig, buffers, get)?);
    }

    let mut animated = vec![false; rig.nodes.len()];
    for c in rig.clips.iter().flat_map(|c| &c.channels) {
        if c.property != Property::Weights {
            animated[c.node] = true;
        }
    }
    let mut moving = vec![false; rig.nodes.len()];
    for i in rig.parents_first() {
        let parent_moves = rig.nodes[i].parent.is_some_and(|p| moving[p]);
        moving[i] = animated[i] || parent_moves;
    }
    Ok(Some(RigSource { rig, moving }))
}

/// A node's default morph weights (node.weights, else mesh.weights, else zeros) and its mesh's
/// target names (`extras.targetNames`, else `target N`).
fn morph_defaults(
    node: &gltf::Node,
    mesh: &gltf::Mesh,
    node_name: &str,
    warnings: &mut Vec<String>,
) -> (Vec<f32>, Vec<String>) {
    let count = mesh
        .primitives()
        .map(|p| p.morph_targets().len())
        .max()
        .unwrap_or(0);
    if count == 0 {
        return (Vec::new(), Vec::new());
    }
    let given = node.weights().or_else(|| mesh.weights());
    let mut weights = given.map(<[f32]>::to_vec).unwrap_or_default();
    if given.is_some() && weights.len() != count {
        warnings.push(format!(
            "node '{node_name}': {} default morph weights for {count} targets; the missing ones \
             are 0",
            weights.len()
        ));
    }
    weights.resize(count, 0.0);
    for w in &mut weights {
        if !w.is_finite() {
            *w = 0.0;
        }
    }
    let mut names: Vec<String> = mesh
        .extras()
        .as_ref()
        .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
        .and_then(|extras| {
            extras.get("targetNames")?.as_array().map(|names| {
                names
                    .iter()
                    .map(|n| n.as_str().map(printable_name).unwrap_or_default())
                    .collect()
            })
        })
        .unwrap_or_default();
    names.truncate(count);
    // Without extras.targetNames, some exporters name each target's POSITION accessor.
    let accessor_name = |k: usize| {
        let mut prims = mesh.primitives();
        let first = prims.next()?;
        let name = first
            .morph_targets()
            .nth(k)?
            .positions()?
            .name()?
            .to_owned();
        Some(printable_name(&name))
    };
    for k in 0..count {
        let fallback = || accessor_name(k).unwrap_or_else(|| format!("target {k}"));
        match names.get_mut(k) {
            Some(n) if !n.is_empty() => {}
            Some(n) => *n = fallback(),
            None => names.push(fallback()),
        }
    }
    (weights, names)
}

fn read_skin<'a, 's>(
    skin: &'a gltf::Skin<'a>,
    buffers: &[gltf::buffer::Data],
    get: impl Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
) -> Result<Skin, String> {
    let name = skin
        .name()
        .map(printable_name)
        .unwrap_or_else(|| format!("skin#{}", skin.index()));
    let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
    let inverse_bind = match skin.inverse_bind_matrices() {
        None => vec![Mat4::IDENTITY; joints.len()],
        Some(a) => {
            const MAT4: &[Kind] = &[(DataType::F32, Dimensions::Mat4)];
            if let Some(problem) = accessor_problem(&a, MAT4, buffers) {
                return Err(format!("skin '{name}': inverseBindMatrices {problem}"));
            }
            let m: Vec<Mat4> = skin
                .reader(get)
                .read_inverse_bind_matrices()
                .map(|it| it.map(|m| Mat4::from_cols_array_2d(&m)).collect())
                .unwrap_or_default();
            if m.len() < joints.len() {
                return Err(format!(
                    "skin '{name}': {} inverse bind matrices for {} joints",
                    m.len(),
                    joints.len()
                ));
            }
            if let Some(j) = m.iter().position(|m| !m.is_finite()) {
                return Err(format!(
                    "skin '{name}': the inverse bind matrix of joint {j} is not finite"
                ));
            }
            m
        }
    };
    Ok(Skin {
        name,
        joints,
        inverse_bind,
    })
}

fn read_clip<'a, 's>(
    animation: &gltf::Animation<'a>,
    rig: &Rig,
    buffers: &[gltf::buffer::Data],
    get: impl Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
) -> Result<Clip, String> {
    const TIMES: &[Kind] = &[(DataType::F32, Dimensions::Scalar)];
    const VEC3: &[Kind] = &[(DataType::F32, Dimensions::Vec3)];
    const QUAT: &[Kind] = &[
        (DataType::F32, Dimensions::Vec4),
        (DataType::I8, Dimensions::Vec4),
        (DataType::U8, Dimensions::Vec4),
        (DataType::I16, Dimensions::Vec4),
        (DataType::U16, Dimensions::Vec4),
    ];
    const WEIGHTS: &[Kind] = &[
        (DataType::F32, Dimensions::Scalar),
        (DataType::I8, Dimensions::Scalar),
        (DataType::U8, Dimensions::Scalar),
        (DataType::I16, Dimensions::Scalar),
        (DataType::U16, Dimensions::Scalar),
    ];
    let name = animation
        .name()
        .map(printable_name)
        .unwrap_or_else(|| format!("animation#{}", animation.index()));
    let mut channels = Vec::new();
    for (ci, channel) in animation.channels().enumerate() {
        let node = channel.target().node().index();
        let property = match channel.target().property() {
            gltf::animation::Property::Translation => Property::Translation,
            gltf::animation::Property::Rotation => Property::Rotation,
            gltf::animation::Property::Scale => Property::Scale,
            gltf::animation::Property::MorphTargetWeights => Property::Weights,
        };
        let fail = |problem: String| {
            format!(
                "animation '{name}' (#{}), channel {ci} ({} of node {node}): {problem}",
                animation.index(),
                match property {
                    Property::Translation => "translation",
                    Property::Rotation => "rotation",
                    Property::Scale => "scale",
                    Property::Weights => "weights",
                }
            )
        };
        let sampler = channel.sampler();
        let interpolation = match sampler.interpolation() {
            gltf::animation::Interpolation::Step => Interpolation::Step,
            gltf::animation::Interpolation::Linear => Interpolation::Linear,
            gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
        };
        let (input, output) = (sampler.input(), sampler.output());
        if let Some(problem) = accessor_problem(&input, TIMES, buffers) {
            return Err(fail(format!("its input (key times) {problem}")));
        }
        let (kinds, components) = match property {
            Property::Translation | Property::Scale => (VEC3, 3),
            Property::Rotation => (QUAT, 4),
            Property::Weights => (WEIGHTS, rig.nodes.get(node).map_or(0, |n| n.weights.len())),
        };
        if components == 0 {
            return Err(fail(format!(
                "it animates morph weights, but node {node} has no morph targets"
            )));
        }
        if let Some(problem) = accessor_problem(&output, kinds, buffers) {
            return Err(fail(format!("its output {problem}")));
        }
        let reader = channel.reader(get.clone());
        let times: Vec<f32> = reader
            .read_inputs()
            .map(Iterator::collect)
            .unwrap_or_default();
        if times.len() != input.count() {
            return Err(fail(format!(
                "its key times could not be read ({} of {})",
                times.len(),
                input.count()
            )));
        }
        if let Some(k) = times.iter().position(|t| !t.is_finite()) {
            return Err(fail(format!("key time {k} is {}, not finite", times[k])));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(fail(format!(
                "key times are not strictly increasing: key {} at {} s follows key {k} at {} s",
                k + 1,
                times[k + 1],
                times[k]
            )));
        }
        use gltf::animation::util::ReadOutputs;
        let values: Vec<f32> = match reader.read_outputs() {
            Some(ReadOutputs::Translations(it)) | Some(ReadOutputs::Scales(it)) => {
                it.flatten().collect()
            }
            Some(ReadOutputs::Rotations(it)) => it.into_f32().flatten().collect(),
            Some(ReadOutputs::MorphTargetWeights(it)) => it.into_f32().collect(),
            None => Vec::new(),
        };
        let per_key = match interpolation {
            Interpolation::CubicSpline => 3,
            _ => 1,
        };
        let expected = times.len() * per_key * components;
        if values.len() != expected {
            let what = if property == Property::Weights {
                format!("{components} morph targets")
            } else {
                format!("{components} components")
            };
            let layout = if per_key == 3 {
                " (CUBICSPLINE: in-tangent, value, out-tangent per key)"
            } else {
                ""
            };
            return Err(fail(format!(
                "its output has {} values, but {} keys of {what} need {expected}{layout}",
                values.len(),
                times.len()
            )));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(fail("its output holds a non-finite value".into()));
        }
        channels.push(Channel {
            node,
            property,
            interpolation,
            times,
            values,
        });
    }
    let duration = channels
        .iter()
        .filter_map(|c| c.times.last().copied())
        .fold(0.0, f32::max);
    Ok(Clip {
        name,
        channels,
        duration,
    })
}

/// What a moving primitive carries beside its vertices.
pub(crate) struct PrimitiveRig {
    pub skin: Option<usize>,
    pub targets: Vec<MorphTarget>,
    pub influences: Vec<Influences>,
}

/// Whether `prim` on `node` is skinned: the node has a skin and the primitive JOINTS_0 and
/// WEIGHTS_0.
pub(crate) fn is_skinned(prim: &gltf::Primitive, node: &gltf::Node) -> bool {
    node.skin().is_some()
        && prim.get(&Semantic::Joints(0)).is_some()
        && prim.get(&Semantic::Weights(0)).is_some()
}

/// The morph targets and skin influences of `prim` (on `node`, `n` vertices), checked. `warn`
/// hears about weight sums off 1 (once per primitive).
pub(crate) fn read_primitive_rig<'a, 's>(
    prim: &gltf::Primitive<'a>,
    node: &gltf::Node,
    n: usize,
    rig: &Rig,
    buffers: &'s [gltf::buffer::Data],
    name: &str,
    warn: &mut dyn FnMut(String),
) -> Result<PrimitiveRig, String> {
    const DELTAS: &[Kind] = &[(DataType::F32, Dimensions::Vec3)];
    const JOINTS: &[Kind] = &[
        (DataType::U8, Dimensions::Vec4),
        (DataType::U16, Dimensions::Vec4),
    ];
    const WEIGHTS: &[Kind] = &[
        (DataType::F32, Dimensions::Vec4),
        (DataType::U8, Dimensions::Vec4),
        (DataType::U16, Dimensions::Vec4),
    ];
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    let fail = |problem: String| format!("primitive '{name}': {problem}");
    let reader = prim.reader(get);

    for (k, target) in prim.morph_targets().enumerate() {
        let accessors = [
            ("POSITION", target.positions()),
            ("NORMAL", target.normals()),
            ("TANGENT", target.tangents()),
        ];
        for (what, a) in accessors {
            let Some(a) = a else { continue };
            if let Some(problem) = accessor_problem(&a, DELTAS, buffers) {
                return Err(fail(format!("morph target {k} {what} {problem}")));
            }
            if a.count() != n {
                return Err(fail(format!(
                    "morph target {k} {what} has {} elements for {n} vertices",
                    a.count()
                )));
            }
        }
    }
    let mut targets = Vec::new();
    for (k, (p, nrm, t)) in reader.read_morph_targets().enumerate() {
        let collect = |it: Option<gltf::accessor::Iter<'s, [f32; 3]>>, dense: bool| {
            let v: Vec<[f32; 3]> = it.map(Iterator::collect).unwrap_or_default();
            if dense && v.len() != n {
                vec![[0.0; 3]; n]
            } else {
                v
            }
        };
        let target = MorphTarget {
            position: collect(p, true),
            normal: collect(nrm, false),
            tangent: collect(t, false),
        };
        let finite = |d: &[[f32; 3]]| d.iter().flatten().all(|x| x.is_finite());
        if !(finite(&target.position) && finite(&target.normal) && finite(&target.tangent)) {
            return Err(fail(format!("morph target {k} holds a non-finite delta")));
        }
        targets.push(target);
    }

    let skin = node.skin().filter(|_| is_skinned(prim, node));
    let mut influences = Vec::new();
    if let Some(skin) = &skin {
        let joint_count = rig.skins.get(skin.index()).map_or(0, |s| s.joints.len());
        influences = vec![Influences::default(); n];
        let mut off_sum = 0usize;
        for set in 0..2u32 {
            let (Some(ja), Some(wa)) = (
                prim.get(&Semantic::Joints(set)),
                prim.get(&Semantic::Weights(set)),
            ) else {
                continue;
            };
            if let Some(problem) = accessor_problem(&ja, JOINTS, buffers) {
                return Err(fail(format!("JOINTS_{set} {problem}")));
            }
            if let Some(problem) = accessor_problem(&wa, WEIGHTS, buffers) {
                return Err(fail(format!("WEIGHTS_{set} {problem}")));
            }
            let joints: Vec<[u16; 4]> = reader
                .read_joints(set)
                .map(|j| j.into_u16().collect())
                .unwrap_or_default();
            let weights: Vec<[f32; 4]> = reader
                .read_weights(set)
                .map(|w| w.into_f32().collect())
                .unwrap_or_default();
            if joints.len() != n || weights.len() != n {
                return Err(fail(format!(
                    "JOINTS_{set} / WEIGHTS_{set} have {} / {} elements for {n} vertices",
                    joints.len(),
                    weights.len()
                )));
            }
            let base = 4 * set as usize;
            for (v, ((j, w), inf)) in joints.iter().zip(&weights).zip(&mut influences).enumerate() {
                for s in 0..4 {
                    if !w[s].is_finite() || w[s] < 0.0 {
                        return Err(fail(format!(
                            "WEIGHTS_{set} of vertex {v} is {:?}: weights must be finite and \
                             not negative",
                            w
                        )));
                    }
                    if w[s] > 0.0 && j[s] as usize >= joint_count {
                        return Err(fail(format!(
                            "JOINTS_{set} of vertex {v} names joint {}, but its skin has {} \
                             joints",
                            j[s], joint_count
                        )));
                    }
                    // A slot of weight 0 may name any joint; it must not index past the list.
                    inf.joints[base + s] = if w[s] > 0.0 { j[s] as u32 } else { 0 };
                    inf.weights[base + s] = w[s];
                }
            }
        }
        for inf in &influences {
            if (inf.weights.iter().sum::<f32>() - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
                off_sum += 1;
            }
        }
        if off_sum > 0 {
            warn(format!(
                "primitive '{name}': the skin weights of {off_sum} of {n} vertices do not sum \
                 to 1 (off by more than {WEIGHT_SUM_TOLERANCE}); used as given"
            ));
        }
    }
    Ok(PrimitiveRig {
        skin: skin.map(|s| s.index()),
        targets,
        influences,
    })
}
