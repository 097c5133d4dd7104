//! A perspective camera, automatic framing of a model, and the `--camera` command-line form.
//!
//! Right-handed, +Y up, the head faces +Z; projections use wgpu's depth range 0..1.

#![warn(missing_docs)]

use std::str::FromStr;

use glam::{Mat4, Vec3};

use super::light::{SpecProblem, fmt_triple, parse_f32, parse_vec3, split_pairs};

/// The accepted command-line form of a camera.
pub const CAMERA_FORM: &str = "eye=X,Y,Z [target=X,Y,Z] [up=X,Y,Z] [fov=DEGREES] [near=D] [far=D]";
/// Every key a camera accepts, on the command line and in a scene file.
pub const CAMERA_KEYS: &[&str] = &["eye", "target", "up", "fov", "near", "far"];

/// Vertical field of view, in degrees, of framed cameras and of cameras that give none.
pub const DEFAULT_FOV_Y_DEG: f32 = 30.0;
/// Fraction of the field of view left free around a framed model's bounding sphere.
pub const FRAMING_MARGIN: f32 = 0.1;

/// A look-at perspective camera; positions in world space, model units.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Where the camera is.
    pub eye: Vec3,
    /// The point it looks at (the centre of the image).
    pub target: Vec3,
    /// Roughly up in the image; need not be unit or orthogonal to the view (+Y if zero).
    pub up: Vec3,
    /// Vertical field of view, in degrees.
    pub fov_y_deg: f32,
    /// Near clip distance from `eye`, model units, > 0.
    pub near: f32,
    /// Far clip distance from `eye`, model units, > `near`.
    pub far: f32,
}

/// A camera as a host application has it: its view and projection matrices.
///
/// Conventions are WebGPU's: right-handed view space looking down −Z, clip depth 0 at the near
/// plane and 1 at the far one (not reversed), compared `Less`. Screen-space scattering sizes its
/// blurs from a perspective projection (the y scale `1 / tan(fov_y / 2)` and clip w = view depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraView {
    /// World to view space.
    pub view: Mat4,
    /// View to clip space.
    pub projection: Mat4,
}

impl CameraView {
    /// World to clip space, `projection · view` (column vectors).
    pub fn view_projection(&self) -> Mat4 {
        self.projection * self.view
    }

    /// The camera's position in the world.
    pub fn eye(&self) -> Vec3 {
        self.view.inverse().w_axis.truncate()
    }

    /// tan(fov_y / 2) of a perspective projection (its y scale is the inverse).
    pub fn tan_half_fov_y(&self) -> f32 {
        1.0 / self.projection.y_axis.y
    }

    /// Whether the matrices can be used: finite, the view invertible, a perspective projection
    /// (clip w grows with view depth) that is not mirrored or degenerate.
    pub fn check(&self) -> Result<(), String> {
        if !(self.view.is_finite() && self.projection.is_finite()) {
            return Err("the camera's matrices hold a NaN or an infinity".into());
        }
        if self.view.determinant().abs() < 1e-12 {
            return Err("the camera's view matrix is not invertible".into());
        }
        if self.projection.y_axis.y <= 0.0 || self.projection.x_axis.x <= 0.0 {
            return Err("the camera's projection has no positive x and y scale".into());
        }
        if self.projection.z_axis.w >= 0.0 {
            return Err("the camera's projection is not a right-handed perspective \
                 (clip w must be the view depth along −Z)"
                .into());
        }
        Ok(())
    }
}

/// A `--camera` value that could not be read; the message quotes the value, says which token was
/// wrong and shows the accepted form.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("--camera '{input}': {problem}\n  accepted form: {CAMERA_FORM}")]
pub struct CameraParseError {
    /// The whole `--camera` value as given.
    pub input: String,
    /// What is wrong with it, naming the token.
    pub problem: String,
}

impl Camera {
    /// A three-quarter front view of the box: from +Z, a little above and to the right of its
    /// centre, far enough that the bounding sphere fits both the vertical and the horizontal field
    /// of view with [`FRAMING_MARGIN`] to spare.
    pub fn framing(bounds_min: Vec3, bounds_max: Vec3, aspect: f32) -> Camera {
        // Swapped corners (an empty box's ±inf, or a caller's mistake) still give a usable view.
        let lo = bounds_min.min(bounds_max);
        let hi = bounds_min.max(bounds_max);
        let center = (lo + hi) * 0.5;
        let scale = center.abs().max_element().max(1.0);
        // A single point gets a small sphere rather than a zero distance.
        let radius = ((hi - lo).length() * 0.5).max(scale * 1e-4);

        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let half_v = DEFAULT_FOV_Y_DEG.to_radians() * 0.5;
        let half_h = (half_v.tan() * aspect).atan();
        let half = half_v.min(half_h);
        // The nearest distance at which every corner of the box projects inside the field of view
        // with the margin to spare: for a corner at lateral offsets (x, y) and depth z toward the
        // camera, d ≥ z + |x| / tan(half_h) and d ≥ z + |y| / tan(half_v).
        let view_dir = Vec3::new(0.35, 0.2, 1.0).normalize();
        let right = Vec3::Y.cross(view_dir).normalize();
        let up = view_dir.cross(right);
        let (tan_v, tan_h) = (
            half_v.tan() * (1.0 - FRAMING_MARGIN),
            half_h.tan() * (1.0 - FRAMING_MARGIN),
        );
        let mut distance = radius * 1e-3;
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            ) - center;
            let z = corner.dot(view_dir);
            distance = distance
                .max(z + corner.dot(right).abs() / tan_h)
                .max(z + corner.dot(up).abs() / tan_v);
        }
        let _ = half;
        Camera {
            eye: center + view_dir * distance,
            target: center,
            up: Vec3::Y,
            fov_y_deg: DEFAULT_FOV_Y_DEG,
            // The sphere spans [distance − r, distance + r] along the view axis; leave slack on both
            // sides without wasting depth precision.
            near: ((distance - radius) * 0.5).max(distance * 1e-3),
            far: (distance + radius) * 2.0,
        }
    }

    /// World to view space (right-handed, looking down −Z). glam 0.34 moved the old
    /// `Mat4::look_at_rh` to `glam::camera::rh::view`.
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up.normalize_or(Vec3::Y))
    }

    /// View to clip space, depth 0 at `near` and 1 at `far`, Y up: the `directx` convention,
    /// which is also WebGPU's (the old `Mat4::perspective_rh`).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(
            self.fov_y_deg.to_radians(),
            aspect,
            self.near,
            self.far,
        )
    }

    /// World to clip space for an image of width/height `aspect`: `projection · view`.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// This camera as view and projection matrices, for an image of width/height `aspect`.
    pub fn matrices(&self, aspect: f32) -> CameraView {
        CameraView {
            view: self.view(),
            projection: self.projection(aspect),
        }
    }

    /// The `--camera` form of this camera; `s.parse::<Camera>()` gives it back exactly.
    pub fn to_cli_string(&self) -> String {
        format!(
            "eye={} target={} up={} fov={} near={} far={}",
            fmt_triple(self.eye.to_array()),
            fmt_triple(self.target.to_array()),
            fmt_triple(self.up.to_array()),
            self.fov_y_deg,
            self.near,
            self.far
        )
    }
}

impl FromStr for Camera {
    type Err = CameraParseError;

    fn from_str(s: &str) -> Result<Camera, CameraParseError> {
        parse_camera(s).map_err(|problem| CameraParseError {
            input: s.to_string(),
            problem,
        })
    }
}

fn parse_camera(s: &str) -> Result<Camera, String> {
    let mut spec = CameraSpec::default();
    for (key, value) in split_pairs(s.split_whitespace(), CAMERA_KEYS)? {
        match key {
            "eye" => spec.eye = Some(parse_vec3(key, value)?),
            "target" => spec.target = Some(parse_vec3(key, value)?),
            "up" => spec.up = Some(parse_vec3(key, value)?),
            "fov" => spec.fov = Some(parse_f32(key, value)?),
            "near" => spec.near = Some(parse_f32(key, value)?),
            "far" => spec.far = Some(parse_f32(key, value)?),
            other => return Err(format!("unknown key '{other}'")),
        }
    }
    spec.build().map_err(|p| p.message)
}

/// A camera's settings as written, before defaults and checks (shared with scene files).
#[derive(Clone, Debug, Default)]
pub(crate) struct CameraSpec {
    pub eye: Option<Vec3>,
    pub target: Option<Vec3>,
    pub up: Option<Vec3>,
    pub fov: Option<f32>,
    pub near: Option<f32>,
    pub far: Option<f32>,
}

impl CameraSpec {
    pub(crate) fn build(&self) -> Result<Camera, SpecProblem> {
        let Some(eye) = self.eye else {
            return Err(SpecProblem {
                key: None,
                message: "a camera needs 'eye' (where it stands)".to_string(),
            });
        };
        let target = self.target.unwrap_or(Vec3::ZERO);
        let up = self.up.unwrap_or(Vec3::Y);
        for (key, v) in [("eye", eye), ("target", target), ("up", up)] {
            if !v.is_finite() {
                return Err(SpecProblem::at(
                    key,
                    format!("'{key}' must be finite, got {}", fmt_triple(v.to_array())),
                ));
            }
        }
        let forward = target - eye;
        let dist = forward.length();
        if dist == 0.0 || !dist.is_finite() {
            return Err(SpecProblem::at(
                "target",
                format!(
                    "'target' must differ from 'eye' (both {}), or the camera has no direction",
                    fmt_triple(eye.to_array())
                ),
            ));
        }
        // look_at needs an up that is not along the view direction.
        if up.length_squared() == 0.0 || forward.normalize().cross(up.normalize()).length() < 1e-4 {
            return Err(SpecProblem::at(
                "up",
                format!(
                    "'up' ({}) must have nonzero length and not point along the view direction; \
                     give a different up, e.g. up=0,0,1 for a camera looking straight down",
                    fmt_triple(up.to_array())
                ),
            ));
        }
        let fov_y_deg = self.fov.unwrap_or(DEFAULT_FOV_Y_DEG);
        if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
            return Err(SpecProblem::at(
                "fov",
                format!(
                    "'fov' is the vertical field of view in degrees and must lie strictly between \
                     0 and 180, got {fov_y_deg}"
                ),
            ));
        }
        let near = self.near.unwrap_or(dist / 100.0);
        let far = self.far.unwrap_or(dist * 10.0);
        if !(near.is_finite() && near > 0.0) {
            return Err(SpecProblem::at(
                "near",
                format!("'near' must be > 0, got {near}"),
            ));
        }
        if !(far.is_finite() && far > near) {
            let blame = if self.far.is_some() { "far" } else { "near" };
            return Err(SpecProblem::at(
                blame,
                format!(
                    "'far' ({far}) must be greater than 'near' ({near}); when left out, near is \
                     the eye–target distance / 100 and far is that distance × 10"
                ),
            ));
        }
        Ok(Camera {
            eye,
            target,
            up,
            fov_y_deg,
            near,
            far,
        })
    }
}
