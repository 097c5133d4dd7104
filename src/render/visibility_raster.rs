//! The visibility buffer rasterised in compute (visibility_raster.wgsl, on the compute rasteriser
//! of [`super::raster_compute`]): the value per pixel that [`super::visibility`]'s thin raster
//! pass writes, (draw + 1) << 24 | triangle of the nearest opaque triangle, made without a raster
//! pass. On the lent H100s that pass costs 0.40 ms at 1080p (a colour target fills about
//! 7 Gpix/s), the largest part of a frame whose lights stand still (docs/PERFORMANCE.md).
//! [`super::VisibilityMode`] chooses.
//!
//! What it does not make is the depth buffer: it runs only for frames where nothing reads the
//! renderer's depth after the composite ([`VisibilityRaster::can_draw_frame`]: the renderer's own
//! depth, no blended draws, and the whole model beyond the camera's near plane, so that no
//! triangle needs clipping); the raster pass draws the others.

use glam::{Mat4, Vec3, Vec4};

use super::gpu_mesh::{DrawPass, GpuMesh};
use super::raster_compute::{ComputeRasteriser, texel_words};
use super::recorder::Recorder;

/// The WGSL of this pass: shadow.wgsl (its uniform holds the camera; the material's mask), the
/// compute rasteriser, then visibility_raster.wgsl.
pub const SHADER: &str = concat!(
    include_str!("shadow.wgsl"),
    "\n",
    include_str!("raster_compute.wgsl"),
    "\n",
    include_str!("visibility_raster.wgsl")
);

/// Whether [`super::VisibilityMode::Auto`] rasterises the visibility buffer in compute on GPUs
/// (on CPU adapters it never does: compute is lavapipe's slow path). Chosen by measurement: on
/// the H200 the scan's 1080p visibility buffer takes 0.119 ms in compute against 0.399 by the
/// raster pass, the built-in head's (119,104 triangles) 0.174 against 0.469
/// (docs/PERFORMANCE.md, issue 17's fourth round).
pub const COMPUTE_ON_GPUS: bool = true;

/// Whether `mode` rasterises the visibility buffer in compute on an adapter of `device_type` whose
/// device has `features` (the rasteriser keeps depth and triangle in one 64-bit word:
/// [`FEATURES`]; without them the raster pass draws, whatever the mode).
pub fn in_compute(
    mode: super::VisibilityMode,
    device_type: wgpu::DeviceType,
    features: wgpu::Features,
) -> bool {
    mode.chooses_compute(device_type, COMPUTE_ON_GPUS) && features.contains(FEATURES)
}

/// What the compute rasteriser of the visibility buffer needs of the device: the shadow maps'
/// 64-bit integers and atomics.
pub const FEATURES: wgpu::Features = super::shadow_compute::FEATURES;

/// Bytes of a value word (u64: the depth's complement, the visibility value).
const VALUE_WORD: u64 = 8;

/// Whether a sphere lies wholly on the visible side of the near plane of `view_proj` (clip z ≥ 0,
/// the WebGPU convention) and in front of the eye (clip w > 0): then no triangle inside it needs
/// clipping, and every corner projects.
pub fn beyond_near_plane(view_proj: Mat4, center: Vec3, radius: f32) -> bool {
    let row = |i: usize| view_proj.row(i);
    // Each plane, row · (p, 1) ≥ 0, as a distance: the sphere's centre at least its radius in.
    [row(2), row(3)].into_iter().all(|plane: Vec4| {
        let normal = plane.truncate();
        let length = normal.length();
        length > 0.0 && (normal.dot(center) + plane.w) / length > radius
    })
}

/// The compute rasteriser's pipelines for a mesh's opaque draws, and the camera's uniform.
pub struct VisibilityRaster {
    rasteriser: ComputeRasteriser,
    /// shadow.wgsl's ShadowUniform: the camera's view-projection and the model's transform.
    view: wgpu::Buffer,
    /// What `view` holds (a still camera writes nothing).
    view_written: crate::gpu::resources::LastWritten<super::shadow::ViewUniform>,
    /// Whether the mesh has blended draws (which test against the depth this pass does not
    /// write).
    blended: bool,
}

/// The rasteriser's buffers and bind group over one visibility texture.
pub struct RasterTargets {
    /// Kept for the bind group (the shared rasteriser's binding 1; unused here).
    _depth_words: wgpu::Buffer,
    /// Kept for the bind group: per pixel the nearest triangle's depth and value, zero between
    /// frames (the resolve zeroes what it reads).
    _value_words: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    size: (u32, u32),
}

impl VisibilityRaster {
    /// The pipelines for `draws`, the opaque draws of `mesh` with whether each culls its back
    /// faces, in the order the raster pass draws them.
    pub fn new(
        device: &wgpu::Device,
        mesh: &GpuMesh,
        draws: impl IntoIterator<Item = (usize, bool)>,
    ) -> Self {
        use crate::gpu::resources::storage_entry;
        let rasteriser = ComputeRasteriser::new(
            device,
            "visibility (compute)",
            SHADER,
            mesh,
            draws,
            &[
                storage_entry(
                    2,
                    wgpu::ShaderStages::COMPUTE,
                    super::visibility::VISIBILITY_FORMAT,
                ),
                crate::gpu::resources::storage_buffer_entry(3, false),
            ],
            &[],
        );
        let view = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("visibility view (compute)"),
            size: std::mem::size_of::<super::shadow::ViewUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let blended = mesh.draws.iter().any(|d| d.pass == DrawPass::Blended);
        Self {
            rasteriser,
            view,
            view_written: Default::default(),
            blended,
        }
    }

    /// The buffers and bind group over `visibility` (the visibility texture, `size` pixels).
    pub fn targets(
        &self,
        device: &wgpu::Device,
        mesh: &GpuMesh,
        visibility: &wgpu::TextureView,
        size: (u32, u32),
    ) -> RasterTargets {
        let texels = size.0 as u64 * size.1 as u64;
        // The shared rasteriser's depth words: bound, not used (the depth is in the value words).
        let depth_words = texel_words(device, "visibility depth words (unused)", 1);
        let value_words = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("visibility value words"),
            size: texels.max(1) * VALUE_WORD,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let bind_group = self.rasteriser.bind(
            device,
            "visibility (compute)",
            &self.view,
            depth_words.as_entire_buffer_binding(),
            &[
                (2, wgpu::BindingResource::TextureView(visibility)),
                (3, value_words.as_entire_binding()),
            ],
            mesh,
        );
        RasterTargets {
            _depth_words: depth_words,
            _value_words: value_words,
            bind_group,
            size,
        }
    }

    /// Whether this pass can make a frame seen through `view_proj`, of the model in the sphere
    /// (`center`, `radius`, world), against the renderer's own depth (`host_depth` false): see
    /// the module's documentation.
    pub fn can_draw_frame(
        &self,
        host_depth: bool,
        view_proj: Mat4,
        center: Vec3,
        radius: f32,
    ) -> bool {
        !host_depth && !self.blended && beyond_near_plane(view_proj, center, radius)
    }

    /// Write the camera's `view_proj` and the model's `model` transform for the next recording.
    pub fn set_view(&self, queue: &wgpu::Queue, view_proj: Mat4, model: Mat4) {
        let uniform = super::shadow::ViewUniform::new(view_proj, model, [0.0; 4]);
        self.view_written.write(queue, &self.view, uniform);
    }

    /// The visibility buffer of `targets` rasterised (a section of the frame's compute pass,
    /// timed as "visibility", as the raster pass). The words need no clear: they are zero when
    /// made, and the resolve puts every word it reads back to zero for the next frame.
    pub fn record(&self, rec: &mut Recorder<'_>, mesh: &GpuMesh, targets: &RasterTargets) {
        let pass = rec.compute("visibility");
        pass.set_bind_group(0, &targets.bind_group, &[]);
        self.rasteriser.rasterise(pass, mesh);
        self.rasteriser.resolve(pass, targets.size);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_is_beyond_the_near_plane_only_when_all_of_it_is() {
        // Looking down −z from the origin, near 0.1, far 100.
        let proj =
            glam::camera::rh::proj::directx::perspective(60f32.to_radians(), 1.5, 0.1, 100.0);
        let vp = proj * Mat4::IDENTITY;
        assert!(beyond_near_plane(vp, Vec3::new(0.0, 0.0, -3.0), 1.0));
        // Its nearest point 0.15 from the eye, past the near plane at 0.1.
        assert!(beyond_near_plane(vp, Vec3::new(0.0, 0.0, -1.15), 1.0));
        // Its nearest point 0.05 from the eye: across the near plane.
        assert!(!beyond_near_plane(vp, Vec3::new(0.0, 0.0, -1.05), 1.0));
        // Around the eye, and behind it.
        assert!(!beyond_near_plane(vp, Vec3::ZERO, 0.5));
        assert!(!beyond_near_plane(vp, Vec3::new(0.0, 0.0, 3.0), 1.0));
        // Off to the side but in front: the near plane is a plane, not the frustum.
        assert!(beyond_near_plane(vp, Vec3::new(50.0, 0.0, -3.0), 1.0));
    }
}
