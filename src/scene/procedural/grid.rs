//! A closed surface parametrised over (s, t) ∈ [0, 1]², periodic in s, with poles at t = 0 and
//! t = 1, turned into vertices and triangles. Shared by the head, the ears and the UV sphere.

use glam::DVec3;

use crate::scene::mesh::Vertex;

/// A rectangle of the atlas, in [0, 1]².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvRect {
    /// The corner of smallest u and v (top-left in the image), chart coordinates (0, 0).
    pub min: [f32; 2],
    /// The corner of largest u and v (bottom-right), chart coordinates (1, 1).
    pub max: [f32; 2],
}

impl UvRect {
    /// The rectangle from `min` to `max` (not checked: `min` should be below `max` in u and v).
    pub const fn new(min: [f32; 2], max: [f32; 2]) -> Self {
        Self { min, max }
    }

    /// Chart coordinates (s, t) ∈ [0, 1]² to atlas UV.
    pub fn to_uv(&self, s: f64, t: f64) -> [f32; 2] {
        [
            (self.min[0] as f64 + s * (self.max[0] - self.min[0]) as f64) as f32,
            (self.min[1] as f64 + t * (self.max[1] - self.min[1]) as f64) as f32,
        ]
    }

    /// Atlas UV to chart coordinates, not clamped.
    pub fn to_chart(&self, u: f64, v: f64) -> (f64, f64) {
        (
            (u - self.min[0] as f64) / (self.max[0] - self.min[0]) as f64,
            (v - self.min[1] as f64) / (self.max[1] - self.min[1]) as f64,
        )
    }

    /// Distance from a UV point to the rectangle (0 inside).
    pub fn distance(&self, u: f64, v: f64) -> f64 {
        let du = (self.min[0] as f64 - u)
            .max(u - self.max[0] as f64)
            .max(0.0);
        let dv = (self.min[1] as f64 - v)
            .max(v - self.max[1] as f64)
            .max(0.0);
        (du * du + dv * dv).sqrt()
    }
}

/// A parametrised surface in millimetres. s wraps around (s = 0 and s = 1 are the same curve),
/// t runs from one pole to the other. The parametrisation must be oriented so that
/// cross(∂P/∂t, ∂P/∂s) points out of the enclosed volume.
pub(crate) trait Surface: Sync {
    fn position(&self, s: f64, t: f64) -> DVec3;

    /// (∂P/∂s, ∂P/∂t). Central differences by default: exact enough in f64 and always in step
    /// with `position`.
    fn derivatives(&self, s: f64, t: f64) -> (DVec3, DVec3) {
        const H: f64 = 1e-6;
        let ds = (self.position(s + H, t) - self.position(s - H, t)) / (2.0 * H);
        let dt = (self.position(s, t + H) - self.position(s, t - H)) / (2.0 * H);
        (ds, dt)
    }

    /// The exact outward unit normal where the surface knows it (overrides the one from the
    /// derivatives, which at a pole are taken a hair away from it).
    fn exact_normal(&self, _s: f64, _t: f64) -> Option<DVec3> {
        None
    }
}

/// The frame a vertex gets: normal = cross(∂P/∂t, ∂P/∂s) normalised, tangent = ∂P/∂s made
/// orthogonal to it, w so that w · cross(normal, tangent) points along ∂P/∂t (+v, down the image).
pub(crate) fn frame(ds: DVec3, dt: DVec3, exact: Option<DVec3>) -> ([f32; 3], [f32; 4]) {
    let n = exact.unwrap_or_else(|| dt.cross(ds).normalize_or(DVec3::Z));
    let mut t = ds - n * n.dot(ds);
    if t.length_squared() < 1e-24 {
        t = n.any_orthonormal_vector();
    }
    let t = t.normalize();
    let w = if n.cross(t).dot(dt) < 0.0 { -1.0 } else { 1.0 };
    (
        n.as_vec3().to_array(),
        [t.x as f32, t.y as f32, t.z as f32, w],
    )
}

/// Appends the tessellated surface. `segments` quads around (s), `rings` quads from pole to pole
/// (t); pole rows become one triangle per segment, so no triangle is degenerate. The s = 1
/// column and every pole vertex copy their position bit for bit from s = 0 and the single pole
/// evaluation, so welding by exact equality closes the shell.
pub(crate) fn append_polar_grid(
    surface: &dyn Surface,
    segments: u32,
    rings: u32,
    rect: UvRect,
    units_per_mm: f64,
    vertices: &mut Vec<Vertex>,
    indices: &mut Vec<u32>,
) {
    let m = segments.max(3) as usize;
    let r = rings.max(2) as usize;
    // Derivatives at a pole are degenerate; take them a hair inside.
    const POLE_T: f64 = 1e-3;
    let vertex = |p: DVec3, s: f64, t: f64| {
        let (ds, dt) = surface.derivatives(s, t.clamp(POLE_T, 1.0 - POLE_T));
        let (normal, tangent) = frame(ds, dt, surface.exact_normal(s, t));
        let uv = rect.to_uv(s, t);
        Vertex {
            position: (p * units_per_mm).as_vec3().to_array(),
            normal,
            tangent,
            uv,
            atlas_uv: uv,
        }
    };
    let base = vertices.len() as u32;
    let top = surface.position(0.0, 0.0);
    let bottom = surface.position(0.0, 1.0);
    // Top pole: one vertex per segment, at the middle of its column in UV.
    for i in 0..m {
        vertices.push(vertex(top, (i as f64 + 0.5) / m as f64, 0.0));
    }
    let ring_start = base + m as u32;
    for j in 1..r {
        let t = j as f64 / r as f64;
        let first = surface.position(0.0, t);
        for i in 0..=m {
            let s = i as f64 / m as f64;
            let p = if i == 0 || i == m {
                first
            } else {
                surface.position(s, t)
            };
            vertices.push(vertex(p, s, t));
        }
    }
    let bottom_start = vertices.len() as u32;
    for i in 0..m {
        vertices.push(vertex(bottom, (i as f64 + 0.5) / m as f64, 1.0));
    }
    let row = |j: usize, i: usize| ring_start + ((j - 1) * (m + 1) + i) as u32;
    for i in 0..m {
        // Quad corners: a = (i, j), b = (i+1, j), c = (i, j+1), d = (i+1, j+1); with the outward
        // orientation above, (a, c, d) and (a, d, b) wind counter-clockwise seen from outside.
        indices.extend_from_slice(&[base + i as u32, row(1, i), row(1, i + 1)]);
    }
    for j in 1..r - 1 {
        for i in 0..m {
            let (a, b, c, d) = (row(j, i), row(j, i + 1), row(j + 1, i), row(j + 1, i + 1));
            indices.extend_from_slice(&[a, c, d, a, d, b]);
        }
    }
    for i in 0..m {
        indices.extend_from_slice(&[row(r - 1, i), bottom_start + i as u32, row(r - 1, i + 1)]);
    }
}
