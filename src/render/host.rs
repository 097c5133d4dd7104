//! Drawing into a host application's frame: what a frame is drawn into ([`Target`]), what happens
//! to the pixels the model does not cover ([`Background`]), and the instance transform's check.

use glam::{Mat4, Vec3};

use super::RenderError;
use super::composite::DEPTH_FORMAT;

/// What the pixels that the model does not cover show.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Background {
    /// dermis's own: the settings' background colour, or the environment behind the model.
    #[default]
    Own,
    /// What the target already holds (the host's scene drawn before): drawn over, not cleared.
    Keep,
    /// The target cleared to this colour first.
    Clear(wgpu::Color),
}

impl Background {
    /// The tone map's load operation, and whether it draws over the target (skipping the pixels
    /// the model does not cover).
    pub(super) fn tone_map_load(self) -> (wgpu::LoadOp<wgpu::Color>, bool) {
        match self {
            Background::Own => (wgpu::LoadOp::Clear(wgpu::Color::BLACK), false),
            Background::Keep => (wgpu::LoadOp::Load, true),
            Background::Clear(c) => (wgpu::LoadOp::Clear(c), true),
        }
    }
}

/// Where a frame goes.
///
/// A host that draws its own scene passes its colour target with [`Background::Keep`] and its
/// depth buffer: the model is hidden behind what is nearer and writes its depth there, so later
/// host geometry is hidden behind the model in turn. Several renderers (instances) drawn one after
/// another into one target and one depth buffer occlude each other correctly.
#[derive(Clone, Copy, Debug)]
pub struct Target<'a> {
    /// A view of a texture of the renderer's output format and size, or `None` to stop at the
    /// linear HDR image ([`super::SkinRenderer::hdr_texture`], alpha = coverage) for hosts that
    /// tone-map themselves.
    pub color: Option<&'a wgpu::TextureView>,
    /// What the pixels without the model show.
    pub background: Background,
    /// The host's depth buffer (`Depth32Float`, the renderer's size; standard depth, 0 near,
    /// compared `Less`): tested against and written. `None`: the renderer's own
    /// ([`super::SkinRenderer::depth_texture`]), cleared every frame.
    pub depth: Option<&'a wgpu::TextureView>,
}

impl<'a> Target<'a> {
    /// dermis's whole image into `color`: its background, its own depth.
    pub fn image(color: &'a wgpu::TextureView) -> Self {
        Target {
            color: Some(color),
            background: Background::Own,
            depth: None,
        }
    }

    /// Over a host's scene: its colour kept where the model is not, and its depth shared.
    pub fn over(color: &'a wgpu::TextureView, depth: &'a wgpu::TextureView) -> Self {
        Target {
            color: Some(color),
            background: Background::Keep,
            depth: Some(depth),
        }
    }

    /// Checks the views against the renderer's output `format` and `size`.
    pub(super) fn check(
        &self,
        format: wgpu::TextureFormat,
        size: (u32, u32),
    ) -> Result<(), RenderError> {
        let extent = |t: &wgpu::Texture| (t.width(), t.height());
        if let Some(color) = self.color {
            let t = color.texture();
            // A view may reinterpret sRGB-ness (a surface's view_formats); nothing else.
            if t.format().remove_srgb_suffix() != format.remove_srgb_suffix() {
                return Err(RenderError::Target(format!(
                    "the colour target is {:?}; this renderer was built for {format:?} \
                     (SkinRenderer::with_output_format)",
                    t.format()
                )));
            }
            if extent(t) != size {
                return Err(RenderError::Target(format!(
                    "the colour target is {}x{}; the renderer draws {}x{} (resize it first)",
                    t.width(),
                    t.height(),
                    size.0,
                    size.1
                )));
            }
        }
        if let Some(depth) = self.depth {
            let t = depth.texture();
            if t.format() != DEPTH_FORMAT {
                return Err(RenderError::Target(format!(
                    "the depth target is {:?}; dermis draws against {DEPTH_FORMAT:?}",
                    t.format()
                )));
            }
            if extent(t) != size {
                return Err(RenderError::Target(format!(
                    "the depth target is {}x{}; the renderer draws {}x{}",
                    t.width(),
                    t.height(),
                    size.0,
                    size.1
                )));
            }
        }
        Ok(())
    }
}

/// An instance transform's uniform scale, if it is a rotation, a positive uniform scale and a
/// translation (what keeps the skin's scattering distances the same in every direction).
pub(super) fn uniform_scale(transform: &Mat4) -> Result<f32, RenderError> {
    if !transform.is_finite() {
        return Err(RenderError::Transform(
            "it holds a NaN or an infinity".into(),
        ));
    }
    let row3 = transform.row(3);
    if row3.truncate().length() > 1e-6 || (row3.w - 1.0).abs() > 1e-6 {
        return Err(RenderError::Transform(
            "it is projective (its last row must be 0, 0, 0, 1)".into(),
        ));
    }
    let axes = [
        transform.x_axis.truncate(),
        transform.y_axis.truncate(),
        transform.z_axis.truncate(),
    ];
    let scale = axes[0].length();
    if scale < 1e-12 {
        return Err(RenderError::Transform("its scale is zero".into()));
    }
    let tol = 1e-4 * scale;
    let orthogonal = axes[0].dot(axes[1]).abs() < tol * scale
        && axes[1].dot(axes[2]).abs() < tol * scale
        && axes[0].dot(axes[2]).abs() < tol * scale;
    let uniform = axes.iter().all(|a| (a.length() - scale).abs() < tol);
    if !orthogonal || !uniform {
        return Err(RenderError::Transform(format!(
            "it shears or scales unevenly (axis lengths {:.4}, {:.4}, {:.4}): the skin's \
             scattering distances would differ by direction; scale the model uniformly",
            axes[0].length(),
            axes[1].length(),
            axes[2].length()
        )));
    }
    if axes[0].cross(axes[1]).dot(axes[2]) < 0.0 {
        return Err(RenderError::Transform(
            "it mirrors the model (negative determinant); mirror the mesh instead".into(),
        ));
    }
    Ok(scale)
}

/// Where the model's bounding sphere (`center`, `radius` in model units) lies in the world.
pub(super) fn world_sphere(transform: &Mat4, scale: f32, center: Vec3, radius: f32) -> (Vec3, f32) {
    (transform.transform_point3(center), radius * scale)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn rigid_motions_with_uniform_scale_are_accepted_and_others_refused() {
        let ok = Mat4::from_scale_rotation_translation(
            Vec3::splat(2.5),
            Quat::from_euler(glam::EulerRot::YXZ, 0.3, -1.1, 0.7),
            Vec3::new(1.0, -2.0, 3.0),
        );
        assert!((uniform_scale(&ok).unwrap() - 2.5).abs() < 1e-5);
        assert!((uniform_scale(&Mat4::IDENTITY).unwrap() - 1.0).abs() < 1e-7);
        let uneven = Mat4::from_scale(Vec3::new(1.0, 1.2, 1.0));
        assert!(matches!(
            uniform_scale(&uneven),
            Err(RenderError::Transform(_))
        ));
        let mirrored = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        assert!(uniform_scale(&mirrored).is_err());
        let shear = Mat4::from_cols_array(&[
            1.0, 0.0, 0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ]);
        assert!(uniform_scale(&shear).is_err());
        let nan = Mat4::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
        assert!(uniform_scale(&nan).is_err());
        let projective = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 10.0);
        assert!(uniform_scale(&projective).is_err());
    }
}
