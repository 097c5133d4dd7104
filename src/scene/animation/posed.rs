//! One frame of a moving model as a model that does not move: what the CPU reference (which knows
//! nothing of rigs) measures, and what the GPU draws for the same frame.

use super::Pose;
use crate::scene::mesh::Model;

/// A copy of `model` whose moving primitives' vertices are [`super::Rig::deform`] in `pose`
/// (world space, texture and atlas coordinates as drawn) and whose rig is `None`: a static
/// snapshot of that frame. Primitives that never move, indices, materials and everything else are
/// unchanged; a model without a rig is returned as it is.
pub fn posed_model(model: &Model, pose: &Pose) -> Model {
    let mut posed = model.clone();
    let Some(rig) = posed.rig.take() else {
        return posed;
    };
    let globals = rig.global_transforms(pose);
    for (i, p) in posed.primitives.iter_mut().enumerate() {
        let moved = rig.deform_with(i, pose, &globals);
        // Empty for a primitive that never moves; a length that differs would be a rig that does
        // not belong to this model, and its vertices would not fit the indices.
        if !moved.is_empty() && moved.len() == p.vertices.len() {
            p.vertices = moved;
        }
    }
    posed
}
