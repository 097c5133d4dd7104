//! The built-in head: a deformed ellipsoid with a neck stub, and two thin ears, in one UV atlas.
//!
//! Geometry is defined in millimetres with the head centre (about ear-canal height) at the origin,
//! +Y up, the face looking toward +Z, and stored in decimetres ([`HEAD_MM_PER_UNIT`] = 100).

use std::f64::consts::PI;
use std::sync::Arc;

use glam::{DMat3, DVec3};

use super::grid::{Surface, UvRect, append_polar_grid};
use super::noise::smoothstep;
use super::textures;
use crate::scene::mesh::{Material, Model, Primitive};

/// Millimetres per model unit of the built-in head (the model is in decimetres).
pub const HEAD_MM_PER_UNIT: f32 = 100.0;

/// How finely the built-in head is tessellated and how large its textures are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeadDetail {
    /// Quads around the head (azimuth). At least 8.
    pub segments: u32,
    /// Quads from crown to neck (polar). At least 4.
    pub rings: u32,
    /// Quads around each ear's cross-section and from its top to its lobe.
    pub ear_segments: u32,
    pub ear_rings: u32,
    /// Width and height of the albedo, normal and specular maps. At least 16.
    pub texture_size: u32,
}

impl HeadDetail {
    /// About 89k triangles, 1024² maps: what `dermis render` shows.
    pub const STANDARD: Self = Self {
        segments: 256,
        rings: 160,
        ear_segments: 48,
        ear_rings: 40,
        texture_size: 1024,
    };
    /// About 13k triangles, 256² maps: for tests and quick looks.
    pub const COARSE: Self = Self {
        segments: 96,
        rings: 64,
        ear_segments: 24,
        ear_rings: 20,
        texture_size: 256,
    };

    fn clamped(self) -> Self {
        Self {
            segments: self.segments.max(8),
            rings: self.rings.max(4),
            ear_segments: self.ear_segments.max(8),
            ear_rings: self.ear_rings.max(4),
            texture_size: self.texture_size.clamp(16, 8192),
        }
    }
}

impl Default for HeadDetail {
    fn default() -> Self {
        Self::STANDARD
    }
}

/// The three charts of the head atlas. Gutters of about 6 texels at 1024² separate them so that
/// blurs in texture space do not bleed from one chart into another.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeadChart {
    /// The head and neck; s = 0 and s = 1 are the seam at the back of the head.
    Head,
    /// The ear on the +X side (the person's left).
    EarPosX,
    /// The ear on the −X side (the person's right).
    EarNegX,
}

impl HeadChart {
    pub const ALL: [HeadChart; 3] = [HeadChart::Head, HeadChart::EarPosX, HeadChart::EarNegX];

    /// Where the chart lies in the atlas.
    pub fn rect(self) -> UvRect {
        match self {
            HeadChart::Head => UvRect::new([0.006, 0.006], [0.786, 0.994]),
            HeadChart::EarPosX => UvRect::new([0.804, 0.006], [0.994, 0.494]),
            HeadChart::EarNegX => UvRect::new([0.804, 0.506], [0.994, 0.994]),
        }
    }

    /// The surface point (mm) of chart coordinates (s, t) ∈ [0, 1]².
    pub fn point_mm(self, s: f64, t: f64) -> DVec3 {
        match self {
            HeadChart::Head => HeadSurface.position(s, t),
            HeadChart::EarPosX => EarSurface { side: 1.0 }.position(s, t),
            HeadChart::EarNegX => EarSurface { side: -1.0 }.position(s, t),
        }
    }

    pub(crate) fn surface(self) -> Box<dyn Surface> {
        match self {
            HeadChart::Head => Box::new(HeadSurface),
            HeadChart::EarPosX => Box::new(EarSurface { side: 1.0 }),
            HeadChart::EarNegX => Box::new(EarSurface { side: -1.0 }),
        }
    }
}

/// Points of the built-in head that tests and camera set-ups can aim at, in millimetres.
#[derive(Clone, Copy, Debug)]
pub struct HeadLandmarks {
    pub nose_tip: [f32; 3],
    /// Middle of the lower lip.
    pub lower_lip: [f32; 3],
    /// Middle of the forehead.
    pub forehead: [f32; 3],
    /// Centre of the cheek on the +X side.
    pub cheek: [f32; 3],
    /// Centre of the ear shell on the +X side, and the ear's thin axis (unit, outward).
    pub ear_centre: [f32; 3],
    pub ear_thin_axis: [f32; 3],
}

/// Landmarks of the built-in head, on its surface (the head chart) or at the ear's centre.
pub fn head_landmarks() -> HeadLandmarks {
    let on_face = |x: f64, y: f64| front_point_mm(x, y).as_vec3().to_array();
    let ear = EarSurface { side: 1.0 };
    HeadLandmarks {
        nose_tip: on_face(0.0, NOSE_TIP_Y),
        lower_lip: on_face(0.0, -54.0),
        forehead: on_face(0.0, 55.0),
        cheek: on_face(42.0, -14.0),
        ear_centre: ear.to_world(DVec3::ZERO).as_vec3().to_array(),
        ear_thin_axis: ear.basis().z_axis.as_vec3().to_array(),
    }
}

/// The built-in head as one primitive (head, two ears) with one skin material whose albedo,
/// normal and specular maps are baked from the same parametrisation as the mesh.
pub fn builtin_head(detail: HeadDetail) -> Model {
    let d = detail.clamped();
    let units_per_mm = 1.0 / HEAD_MM_PER_UNIT as f64;
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for chart in HeadChart::ALL {
        let (segments, rings) = match chart {
            HeadChart::Head => (d.segments, d.rings),
            _ => (d.ear_segments, d.ear_rings),
        };
        let surface = chart.surface();
        append_polar_grid(
            surface.as_ref(),
            segments,
            rings,
            chart.rect(),
            units_per_mm,
            &mut vertices,
            &mut indices,
        );
    }
    let maps = textures::bake_head_maps(d.texture_size);
    let material = Material {
        name: "builtin-skin".into(),
        base_color: [1.0; 4],
        albedo: Some(Arc::new(maps.albedo)),
        normal: Some(Arc::new(maps.normal)),
        specular: Some(Arc::new(maps.specular)),
        roughness: Some(0.35),
    };
    Model {
        name: "builtin-head".into(),
        primitives: vec![Primitive {
            name: "builtin-head".into(),
            vertices,
            indices,
            material: 0,
            has_uv: true,
            has_normals: true,
            has_tangents: true,
        }],
        materials: vec![material],
        mm_per_unit: Some(HEAD_MM_PER_UNIT),
        warnings: Vec::new(),
    }
}

// ---------------------------------------------------------------------------------------------
// Head shape.

const NOSE_TIP_Y: f64 = -17.0;

fn g2(x: f64, y: f64, cx: f64, cy: f64, sx: f64, sy: f64) -> f64 {
    let a = (x - cx) / sx;
    let b = (y - cy) / sy;
    (-0.5 * (a * a + b * b)).exp()
}

/// Polynomial smooth minimum: equals min(a, b) where they differ by more than k.
fn smin(a: f64, b: f64, k: f64) -> f64 {
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h - k * h * (1.0 - h)
}

fn smax(a: f64, b: f64, k: f64) -> f64 {
    -smin(-a, -b, k)
}

/// Azimuth of chart coordinate s: 0 at the face (s = 0.5), ±π at the seam. The cubic warp gives
/// the face about 4.7 times as much atlas width per radian as the back of the head, as a scan's
/// atlas does.
fn azimuth(s: f64) -> f64 {
    const A: f64 = 0.45;
    let x = 2.0 * s - 1.0;
    PI * (A * x + (1.0 - A) * x * x * x)
}

/// Radial displacement (mm) of the facial features, as a function of the undisplaced point.
fn face_relief(q: DVec3) -> f64 {
    // A softened |x|: mirrored features must not meet in a crease along the midline.
    let (x, y, ax) = (q.x, q.y, (q.x * q.x + 4.0).sqrt());
    let front = smoothstep(25.0, 65.0, q.z);
    if front <= 0.0 {
        return 0.0;
    }
    let mut r = 0.0;
    r -= 9.0 * g2(ax, y, 33.0, 12.0, 13.0, 9.0); // eye sockets
    r += 5.5 * g2(ax, y, 32.0, 10.0, 9.0, 5.5); // closed eyelids over the eyeballs
    r += 4.0 * g2(ax, y, 30.0, 27.0, 20.0, 5.5); // brow ridge
    r += 2.0 * g2(x, y, 0.0, 26.0, 10.0, 7.0); // glabella
    // Nose: a ridge whose height grows from the bridge to the tip, then falls under the tip.
    let height = (3.0 + 17.0 * smoothstep(24.0, NOSE_TIP_Y, y)) * smoothstep(-31.0, -19.0, y);
    let width = 5.0 + 5.5 * smoothstep(12.0, -20.0, y);
    r += height * (-0.5 * (x / width).powi(2)).exp();
    r += 5.0 * g2(ax, y, 12.0, -21.0, 4.5, 4.5); // alae
    r -= 3.5 * g2(ax, y, 6.5, -27.0, 2.5, 2.0); // nostrils
    r += 6.0 * g2(ax, y, 42.0, -14.0, 16.0, 16.0); // cheeks
    r += 5.0 * g2(x, y, 0.0, -43.0, 18.0, 4.5); // upper lip
    r += 5.5 * g2(x, y, 0.0, -54.0, 15.0, 4.5); // lower lip
    r -= 3.0 * g2(x, y, 0.0, -48.5, 21.0, 1.3); // mouth line
    r -= 1.5 * g2(x, y, 0.0, -63.0, 14.0, 3.0); // groove under the lower lip
    r += 7.0 * g2(x, y, 0.0, -79.0, 15.0, 9.0); // chin
    r * front
}

/// Radius (mm) of the head-and-neck surface along the unit direction `d`.
fn head_radius(d: DVec3) -> f64 {
    let front = (0.5 + 0.5 * d.z).clamp(0.0, 1.0);
    // The jaw narrows toward the chin, mostly at the front.
    let jaw = smoothstep(0.1, -0.75, d.y) * (0.4 + 0.6 * front);
    let ax = 76.0 * (1.0 - 0.22 * jaw);
    let ay = if d.y > 0.0 { 104.0 } else { 100.0 };
    let az = if d.z > 0.0 { 90.0 } else { 101.0 };
    let e = 1.0 / ((d.x / ax).powi(2) + (d.y / ay).powi(2) + (d.z / az).powi(2)).sqrt();
    let q = d * e;
    let temple = -3.0 * g2((q.x * q.x + 4.0).sqrt(), q.y, 62.0, 30.0, 12.0, 14.0) * smoothstep(-60.0, 0.0, q.z);
    let head = e + face_relief(q) + temple;
    // Neck: a vertical cylinder (radius 52 mm, axis 12 mm behind the centre) cut at y = -140 mm.
    let (zn, rn) = (-12.0, 52.0);
    let hh = d.x * d.x + d.z * d.z;
    let cyl = if hh < 1e-12 {
        1e6
    } else {
        let b = d.z * zn;
        (b + (b * b - hh * (zn * zn - rn * rn)).sqrt()) / hh
    };
    // Only downward rays meet the neck; elsewhere the head is at least 14 mm outside the
    // cylinder, so the smooth maximum below equals the head there and no step shows.
    if d.y >= 0.0 {
        return head;
    }
    let neck = smin(cyl, 140.0 / -d.y, 8.0);
    smax(head, neck, 14.0)
}

pub(crate) struct HeadSurface;

impl Surface for HeadSurface {
    fn position(&self, s: f64, t: f64) -> DVec3 {
        let phi = azimuth(s);
        let theta = PI * t;
        let d = DVec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            theta.sin() * phi.cos(),
        );
        d * head_radius(d)
    }
}

/// The head surface point in front of (x, y) (the face side).
fn front_point_mm(x: f64, y: f64) -> DVec3 {
    // Fixed-point search for the direction whose surface point projects to (x, y).
    let mut d = DVec3::new(x, y, 80.0).normalize();
    for _ in 0..40 {
        let p = d * head_radius(d);
        let z = p.z.max(1.0);
        d = DVec3::new(x, y, z).normalize();
    }
    d * head_radius(d)
}

// ---------------------------------------------------------------------------------------------
// Ears.

/// An ear: a thin rounded slab (stadium cross-section, 3.6 mm thick, 5 mm at the lobe) with an
/// ear-like outline, cupped slightly, standing out from the side of the head at 35°.
/// Local frame: x along the ear's width (front to back), y up along its height, z the thin axis.
pub(crate) struct EarSurface {
    /// +1 for the ear on the +X side, −1 for its mirror image.
    pub side: f64,
}

impl EarSurface {
    const HALF_HEIGHT: f64 = 31.0;
    const HALF_WIDTH: f64 = 17.0;
    const HALF_THICKNESS: f64 = 1.8;

    /// Local axes of the +X ear in the head frame (columns: width, height, thin axis).
    fn basis(&self) -> DMat3 {
        let lean = DMat3::from_rotation_x(-0.22); // the top leans back
        let out = DMat3::from_rotation_y(-0.61); // the back rim stands out from the head
        // Width runs toward −Z (backwards), the thin axis toward +X (away from the head).
        let base = DMat3::from_cols(DVec3::NEG_Z, DVec3::Y, DVec3::X);
        out * lean * base
    }

    fn to_world(&self, local: DVec3) -> DVec3 {
        let p = self.basis() * local + DVec3::new(80.0, 4.0, -14.0);
        DVec3::new(p.x * self.side, p.y, p.z)
    }

    /// Local point of the +X ear; s runs around the cross-section, t from top to lobe.
    fn local(s: f64, t: f64) -> DVec3 {
        let omega = PI * t;
        let lobe = smoothstep(0.6, 0.95, t);
        let w = Self::HALF_WIDTH * omega.sin().powf(0.8) * (1.0 + 0.18 * omega.cos());
        let h0 = Self::HALF_THICKNESS * (1.0 + 0.35 * lobe);
        // Half-thickness never exceeds half-width, so the stadium stays valid at the tips.
        let h = w * h0 / (w * w + h0 * h0).sqrt();
        let flat = w - h;
        // Stadium perimeter: front face (z = +h), rim arc at +x, back face (z = −h), arc at −x.
        // s = 0 is the middle of the −x rim (the edge buried in the head), so the seam hides there.
        let arc = PI * h;
        let per = 4.0 * flat + 2.0 * arc;
        let y = Self::HALF_HEIGHT * omega.cos();
        if per < 1e-12 {
            return DVec3::new(0.0, y, Self::cup(0.0, y));
        }
        let l = (s.rem_euclid(1.0) * per + per - 0.5 * arc) % per;
        let (x, z) = if l < 2.0 * flat {
            (-flat + l, h)
        } else if l < 2.0 * flat + arc {
            let a = PI / 2.0 - (l - 2.0 * flat) / h;
            (flat + h * a.cos(), h * a.sin())
        } else if l < 4.0 * flat + arc {
            (flat - (l - 2.0 * flat - arc), -h)
        } else {
            let a = -PI / 2.0 - (l - 4.0 * flat - arc) / h;
            (-flat + h * a.cos(), h * a.sin())
        };
        DVec3::new(x, y, z + Self::cup(x, y))
    }

    /// Bends the slab into a shallow bowl open away from the head, as the concha is.
    fn cup(x: f64, y: f64) -> f64 {
        0.006 * (x * x + 0.3 * y * y) - 1.0
    }
}

impl Surface for EarSurface {
    fn position(&self, s: f64, t: f64) -> DVec3 {
        // The mirrored ear runs s backwards so that its parametrisation stays outward-oriented.
        let s = if self.side > 0.0 { s } else { 1.0 - s };
        self.to_world(Self::local(s, t))
    }
}
