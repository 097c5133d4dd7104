//! What a model needs of the device, checked before anything is created: wgpu answers a buffer
//! over `max_buffer_size` with a validation error deep inside renderer construction; this says
//! which model, how big, and what to do.

use crate::scene::mesh::{Model, Vertex};

/// The buffers [`crate::render::gpu_mesh::GpuMesh`] makes for `model`: one vertex buffer and one
/// u32 index buffer holding every primitive.
pub fn mesh_buffer_sizes(model: &Model) -> (u64, u64) {
    let vertices = model
        .primitives
        .iter()
        .map(|p| p.vertices.len() as u64)
        .sum::<u64>();
    let indices = model
        .primitives
        .iter()
        .map(|p| p.indices.len() as u64)
        .sum::<u64>();
    (vertices * std::mem::size_of::<Vertex>() as u64, indices * 4)
}

/// Refuses a model whose vertex or index buffer would exceed `limits.max_buffer_size`, or whose
/// counts overflow what a draw call addresses (u32 first index, i32 base vertex).
pub fn check_model_fits(model: &Model, limits: &wgpu::Limits) -> Result<(), String> {
    let (vertex_bytes, index_bytes) = mesh_buffer_sizes(model);
    let vertices = vertex_bytes / std::mem::size_of::<Vertex>() as u64;
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    let max = limits.max_buffer_size;
    let name = &model.name;
    let advice = "decimate the mesh (e.g. Blender's Decimate modifier) or split it into parts";
    if vertex_bytes > max {
        return Err(format!(
            "model '{name}': its {vertices} vertices need a {:.0} MiB vertex buffer, more than this GPU's \
             largest buffer ({:.0} MiB); {advice}",
            mib(vertex_bytes),
            mib(max)
        ));
    }
    if index_bytes > max {
        return Err(format!(
            "model '{name}': its {} triangles need a {:.0} MiB index buffer, more than this GPU's largest \
             buffer ({:.0} MiB); {advice}",
            index_bytes / 12,
            mib(index_bytes),
            mib(max)
        ));
    }
    if vertices > i32::MAX as u64 || index_bytes / 4 > u32::MAX as u64 {
        return Err(format!(
            "model '{name}' has more vertices or indices than one draw can address; {advice}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::mesh::Primitive;

    fn model(vertices: usize, triangles: usize) -> Model {
        Model {
            primitives: vec![Primitive {
                vertices: vec![Vertex::default(); vertices],
                indices: vec![0; triangles * 3],
                ..Default::default()
            }],
            ..Default::default()
        }
    }

    #[test]
    fn a_mesh_over_the_buffer_limit_is_refused_with_sizes() {
        let limits = wgpu::Limits {
            max_buffer_size: 56 * 1000,
            ..wgpu::Limits::default()
        };
        assert!(check_model_fits(&model(1000, 10), &limits).is_ok());
        let err = check_model_fits(&model(1001, 10), &limits).unwrap_err();
        assert!(
            err.contains("1001 vertices") && err.contains("decimate"),
            "{err}"
        );
        let err = check_model_fits(&model(10, 5000), &limits).unwrap_err();
        assert!(
            err.contains("5000 triangles") && err.contains("index buffer"),
            "{err}"
        );
    }
}
