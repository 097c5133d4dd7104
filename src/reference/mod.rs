//! The exact answer that texture-space diffusion approximates, on the CPU, and how far the GPU is
//! from it (issue 8, docs/ACCURACY.md).
//!
//! Texture-space diffusion blurs the irradiance in the UV atlas; the answer it stands for is the
//! convolution over the surface, M(x) = ∫_S R(|x − y|) E(y) dA(y), with R the diffusion profile
//! and |x − y| the 3D distance. Here that integral is computed directly:
//!
//! - [`surface`]: the skin triangles in mm, with their normals, maps and atlas UVs, and points
//!   drawn uniformly by area over them (where the error is measured);
//! - [`irradiance`]: E at any point, by the GPU's formula with ray-cast shadows, or read from the
//!   GPU's own irradiance atlas (which takes the shadow maps and the atlas sampling out of the
//!   comparison, leaving the diffusion alone);
//! - [`convolve`]: the integral, one Gaussian of the profile at a time, each on a quadrature of
//!   its own width;
//! - [`stats`], [`heatmap`]: the relative error per channel, and pictures of it.
//!
//! The GPU side is [`run_gpu`]: the renderer's scattering passes read back as Σ wᵢ·Gaussianᵢ over
//! the atlas, looked up at each sample's atlas UV as the final pass looks it up; and for
//! screen-space scattering, Σ wᵢ·Gaussianᵢ over the image, looked up at the pixel each sample
//! projects to where the camera sees it (other samples have no value for that method).

#![warn(missing_docs)]

pub mod bvh;
pub mod convolve;
pub mod environment;
pub mod heatmap;
pub mod irradiance;
mod report;
pub mod stats;
pub mod surface;

use std::time::Instant;

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use serde::Serialize;

use self::bvh::Bvh;
use self::convolve::{Convolver, Quadrature, Scratch, Term};
use self::irradiance::{AtlasField, AtlasImage, CpuIrradiance, Field, MIXED};
use self::stats::{ErrorStats, dominant, relative_errors, summarize};
use self::surface::{SkinSurface, SurfacePoint};
use crate::gpu::GpuContext;
use crate::render::{RenderError, RenderSettings, ScatterMethod, SkinRenderer};
use crate::scene::camera::Camera;
use crate::scene::light::{Light, LightKind};
use crate::scene::mesh::Model;
use crate::skin::profile::Profile;
pub use report::{
    Comparison, KernelMass, Report, RunReport, Split, WorstPoint, compare, error_image, points_csv,
    split,
};

/// How the reference is computed.
#[derive(Clone, Debug)]
pub struct ReferenceOptions {
    /// Points drawn uniformly by area where the exitance is computed and compared.
    pub samples: usize,
    /// Seed of the sample points (the same seed, model and count give the same points).
    pub seed: u64,
    /// Sub-triangle spacing and cut-off of the convolution, per Gaussian.
    pub quadrature: Quadrature,
    /// Cell size (mm) of the shadow-ray grid on triangles that a shadow edge crosses.
    pub visibility_cell_mm: f32,
    /// A sample within this distance (mm) of a triangle whose light differs from its own counts as
    /// near a shadow edge (where ray casts and filtered shadow maps must differ). `None`: from the
    /// shadow-map and atlas texel sizes (see [`shadow_edge_radius_mm`]).
    pub shadow_edge_radius_mm: Option<f32>,
    /// A sample within this distance (mm) of a UV seam or an open border counts as near a seam,
    /// where the atlas blur is cut. `None`: twice the widest Gaussian's σ.
    pub seam_radius_mm: Option<f32>,
    /// A sample whose widest Gaussian's kernel mass differs from 1 by more than this is on a fold:
    /// the surface comes back within reach (thin ears, creases) or ends (an open border).
    pub fold_tolerance: f64,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self {
            samples: 20_000,
            seed: 1,
            quadrature: Quadrature::default(),
            visibility_cell_mm: 0.1,
            shadow_edge_radius_mm: None,
            seam_radius_mm: None,
            fold_tolerance: 0.02,
        }
    }
}

/// What the GPU gives, read back.
pub struct GpuAtlases {
    /// Side of the atlases, texels (the settings' `irradiance_size`).
    pub size: u32,
    /// The irradiance atlas (rgb premultiplied by a).
    pub irradiance: AtlasImage,
    /// The geometry atlas position's w: 1 in a chart, 0.5 in the gutter, 0 outside.
    pub coverage: Vec<f32>,
    /// Σ wᵢ·Gaussianᵢ per method and stretch setting asked for.
    pub runs: Vec<GpuRun>,
    /// The renderer's mean mm per texel (the blur width when stretch correction is off).
    pub nominal_mm_per_texel: f32,
    /// mm of surface per shadow-map texel, largest over the shadow-casting lights.
    pub shadow_texel_mm: f32,
    /// Wall-clock time of the GPU part, readbacks included, seconds.
    pub seconds: f64,
}

/// One GPU result: which method (and, for texture space, which stretch setting) and its
/// Σ wᵢ·Gaussianᵢ.
pub struct GpuRun {
    /// The scattering method of this run.
    pub method: ScatterMethod,
    /// Whether the stretch correction was on (screen space: the settings' value, which it ignores).
    pub stretch: bool,
    /// Σ wᵢ·Gaussianᵢ, linear, over the atlas or the image.
    pub scattered: Scattered,
}

impl GpuRun {
    /// A short name: `tsd, stretch on`, `ssss`.
    pub fn label(&self) -> String {
        match self.method {
            ScatterMethod::TextureSpace => {
                format!("tsd, stretch {}", if self.stretch { "on" } else { "off" })
            }
            ScatterMethod::ScreenSpace => "ssss".to_string(),
        }
    }
}

/// Where a [`GpuRun`]'s scattered light lies.
pub enum Scattered {
    /// Over the atlas (texture space).
    Atlas(AtlasImage),
    /// Over the image a camera sees (screen space).
    Screen(ScreenImage),
}

/// Screen-space scattering's Σ wᵢ·Gaussianᵢ per pixel and the view it was made from.
pub struct ScreenImage {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// RGBA per pixel, row-major.
    pub scattered: Vec<f32>,
    /// View depth per pixel, model units; 0 where there is no skin.
    pub view_depth: Vec<f32>,
    /// The camera's view-projection at this image's aspect.
    pub view_proj: glam::Mat4,
    /// mm of a surface facing the camera per pixel at a view depth of one model unit.
    pub mm_per_px_at_unit_depth: f32,
    /// mm per model unit, to go from the reference's mm to the camera's model units.
    pub mm_per_unit: f32,
}

impl ScreenImage {
    /// `scattered` and `view_depth` as `camera` made them at `width`×`height`.
    pub fn new(
        (width, height): (u32, u32),
        scattered: Vec<f32>,
        view_depth: Vec<f32>,
        camera: &Camera,
        mm_per_unit: f32,
    ) -> Self {
        Self {
            width,
            height,
            scattered,
            view_depth,
            view_proj: camera.view_projection(width as f32 / height as f32),
            mm_per_px_at_unit_depth: crate::render::screen_space::mm_per_px_at_unit_depth(
                camera.fov_y_deg,
                height,
                mm_per_unit,
            ),
            mm_per_unit,
        }
    }

    /// The value the camera sees at a point (mm), interpolated bilinearly between the four pixel
    /// centres around it: NaN off the image, hidden (the depth there is another surface's), or
    /// within a pixel of a silhouette (where the blur has one side only).
    pub fn at(&self, position_mm: Vec3) -> [f64; 3] {
        let nan = [f64::NAN; 3];
        let q = position_mm / self.mm_per_unit;
        let clip = self.view_proj * q.extend(1.0);
        if clip.w <= 0.0 {
            return nan;
        }
        // Continuous pixel coordinates, pixel centres at integers.
        let (x, y) = (
            ((clip.x / clip.w) * 0.5 + 0.5) * self.width as f32 - 0.5,
            (0.5 - (clip.y / clip.w) * 0.5) * self.height as f32 - 0.5,
        );
        let (x0, y0) = (x.floor() as i64, y.floor() as i64);
        if x0 < 1 || y0 < 1 || x0 + 2 >= self.width as i64 || y0 + 2 >= self.height as i64 {
            return nan;
        }
        let at = |px: i64, py: i64| (py * self.width as i64 + px) as usize;
        let mm_per_px = self.mm_per_px_at_unit_depth * clip.w;
        // Visible: the depth at the four centres is the point's own, to a millimetre or a few
        // pixels' slope; and no pixel around them is off the skin.
        let tolerance_mm = (3.0 * mm_per_px).max(1.0);
        for py in y0 - 1..=y0 + 2 {
            for px in x0 - 1..=x0 + 2 {
                let d = self.view_depth[at(px, py)];
                let centre = (x0..=x0 + 1).contains(&px) && (y0..=y0 + 1).contains(&py);
                if d <= 0.0 || (centre && ((d - clip.w) * self.mm_per_unit).abs() > tolerance_mm) {
                    return nan;
                }
            }
        }
        let (fx, fy) = ((x - x0 as f32) as f64, (y - y0 as f32) as f64);
        let mut out = [0.0; 3];
        for (px, py, w) in [
            (x0, y0, (1.0 - fx) * (1.0 - fy)),
            (x0 + 1, y0, fx * (1.0 - fy)),
            (x0, y0 + 1, (1.0 - fx) * fy),
            (x0 + 1, y0 + 1, fx * fy),
        ] {
            let k = at(px, py) * 4;
            for (c, o) in out.iter_mut().enumerate() {
                *o += w * self.scattered[k + c] as f64;
            }
        }
        out
    }
}

/// The renderer's scattering passes for each stretch setting in `stretch` (the irradiance does not
/// depend on it, so it is read once), and with `screen_space` also screen-space scattering as that
/// camera sees the model at the settings' image size.
pub fn run_gpu(
    ctx: &GpuContext,
    model: &Model,
    profile: &Profile,
    settings: &RenderSettings,
    lights: &[Light],
    stretch: &[bool],
    screen_space: Option<&Camera>,
    environment: Option<&crate::render::environment::EnvironmentSettings>,
) -> Result<GpuAtlases, RenderError> {
    let t0 = Instant::now();
    let texture_space = RenderSettings {
        method: ScatterMethod::TextureSpace,
        ..settings.clone()
    };
    let mut renderer = SkinRenderer::new(ctx, model, profile, texture_space)?;
    renderer.set_environment(ctx, environment.cloned());
    let (min, max) = crate::render::model_bounds(model);
    let camera = Camera::framing(min, max, 1.0);
    let size = settings.irradiance_size;
    let mut runs = Vec::new();
    for &s in stretch {
        renderer.update_settings(ctx, |r| r.stretch = s)?;
        let data = renderer.diffuse_atlas(ctx, &camera, lights)?;
        runs.push(GpuRun {
            method: ScatterMethod::TextureSpace,
            stretch: s,
            scattered: Scattered::Atlas(AtlasImage::from_rgba(size, &data)),
        });
    }
    if runs.is_empty() && screen_space.is_none() {
        let data = renderer.diffuse_atlas(ctx, &camera, lights)?;
        runs.push(GpuRun {
            method: ScatterMethod::TextureSpace,
            stretch: settings.stretch,
            scattered: Scattered::Atlas(AtlasImage::from_rgba(size, &data)),
        });
    }
    if let Some(view) = screen_space {
        // The same renderer (its atlases, shadow maps and tables), switched to screen space.
        renderer.update_settings(ctx, |r| {
            r.method = ScatterMethod::ScreenSpace;
            r.stretch = settings.stretch;
        })?;
        let (scattered, view_depth) = renderer.screen_space_scattered(ctx, view, lights, None)?;
        runs.push(GpuRun {
            method: ScatterMethod::ScreenSpace,
            stretch: settings.stretch,
            scattered: Scattered::Screen(ScreenImage::new(
                (settings.width, settings.height),
                scattered,
                view_depth,
                view,
                settings.mm_per_unit,
            )),
        });
    }
    let (irr, _) = crate::gpu::readback::read_texture_f32(ctx, &renderer.irradiance().output)?;
    let (pos, _) = crate::gpu::readback::read_texture_f32(ctx, &renderer.atlas().position)?;
    let coverage = pos.chunks_exact(4).map(|c| c[3]).collect();
    let (_, radius) = renderer.bounds();
    let shadow_texel_mm = lights
        .iter()
        .filter(|l| l.casts_shadow)
        .map(|l| {
            shadow_texel_model_units(l, renderer.bounds().0, radius, settings.shadow_size)
                * settings.mm_per_unit
        })
        .fold(0.0, f32::max);
    Ok(GpuAtlases {
        size,
        irradiance: AtlasImage::from_rgba(size, &irr),
        coverage,
        runs,
        nominal_mm_per_texel: renderer.nominal_mm_per_texel(),
        shadow_texel_mm,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Size of one shadow-map texel on the model (model units), from the light's projection
/// (render::shadow::light_view_proj): an orthographic box of 2.04 radii for a directional light, a
/// perspective cone of 1.1 × the spot's cone at the model's distance for a spot, a cube face of a
/// little over 90° for a point light.
fn shadow_texel_model_units(light: &Light, center: Vec3, radius: f32, size: u32) -> f32 {
    match &light.kind {
        LightKind::Directional { .. } => 2.04 * radius / size as f32,
        LightKind::Spot {
            position, cone_deg, ..
        } => {
            let fov = (cone_deg.to_radians() * 1.1).clamp(0.05, 3.0);
            2.0 * (0.5 * fov).tan() * (center - *position).length() / size as f32
        }
        // A cube face: 2·k·distance across at the model's distance.
        LightKind::Point { position, .. } => {
            2.0 * crate::render::shadow::cube_face_scale(size) * (center - *position).length()
                / size as f32
        }
    }
}

/// The default radius around shadow edges left out of the irradiance comparison: 2 mm, or more
/// where shadow-map texels (4 of them: the 4×4 filter's reach and the 0.5 mm lookup offset) or
/// atlas texels (2: the bilinear footprint) are coarser.
pub fn shadow_edge_radius_mm(shadow_texel_mm: f32, atlas_texel_mm: f32) -> f32 {
    (2.0f32)
        .max(4.0 * shadow_texel_mm)
        .max(2.0 * atlas_texel_mm)
}

/// The reference at the sample points.
pub struct Reference {
    /// The sample points, in mm, drawn uniformly by area over the skin; every per-point vector
    /// below is in this order.
    pub points: Vec<SurfacePoint>,
    /// Exitance with the irradiance computed on the CPU (ray-cast shadows).
    pub with_cpu_irradiance: Vec<[f64; 3]>,
    /// Exitance with the GPU's irradiance atlas as input, where one was given.
    pub with_gpu_irradiance: Option<Vec<[f64; 3]>>,
    /// The irradiance at each point, CPU and (where given) the GPU atlas.
    pub irradiance_cpu: Vec<[f32; 3]>,
    /// The GPU atlas's irradiance at each point, where an atlas was given.
    pub irradiance_gpu: Option<Vec<[f32; 3]>>,
    /// Per point, the triangle's geometric normal and the normal-mapped shading normal.
    pub normals: Vec<[Vec3; 2]>,
    /// Within `shadow_edge_radius_mm` of a triangle a shadow edge crosses, or of one whose light
    /// differs from the point's own (ray casts and filtered shadow maps must differ there).
    pub near_shadow_edge: Vec<bool>,
    /// Within `seam_radius_mm` of a UV seam or an open border.
    pub near_seam: Vec<bool>,
    /// The widest Gaussian's kernel mass off 1 by more than the fold tolerance.
    pub fold: Vec<bool>,
    /// Per point, per Gaussian of `terms`: the discrete kernel mass.
    pub kernel_mass: Vec<Vec<f64>>,
    /// The profile's Gaussians with their quadrature, in the profile's order (those of zero weight
    /// in every channel left out); [`Reference::kernel_mass`] follows it.
    pub terms: Vec<Term>,
    /// Integrand evaluations (sub-triangles) over all points and Gaussians.
    pub evaluations: u64,
    /// Area of the skin the reference integrates over, mm².
    pub surface_area_mm2: f64,
    /// Skin triangles integrated over.
    pub triangles: usize,
    /// Triangles with UVs left out for having (next to) no area in the atlas.
    pub excluded_triangles: usize,
    /// Their area, mm².
    pub excluded_area_mm2: f64,
    /// Per light: triangles a shadow edge crosses (ray grid), `None` for lights without shadows.
    pub shadow_edge_triangles: Vec<Option<usize>>,
    /// The radius used for [`Reference::near_shadow_edge`], mm.
    pub shadow_edge_radius_mm: f32,
    /// The radius used for [`Reference::near_seam`], mm.
    pub seam_radius_mm: f32,
    /// Mesh edges on a UV seam or an open border.
    pub seam_edges: usize,
    /// The ray estimate's own relative noise in the environment's light (RMS over the vertices,
    /// per channel), where an environment lights the model.
    pub environment_noise: Option<[f64; 3]>,
    /// Wall-clock time of the reference, seconds.
    pub seconds: f64,
}

/// What the reference needs of a scene.
pub struct Setup<'a> {
    /// The model in its own units ([`RenderSettings::mm_per_unit`] scales it to mm).
    pub model: &'a Model,
    /// The diffusion profile R(r) convolved with, one Gaussian at a time.
    pub profile: &'a Profile,
    /// The lights; shadows are cast by rays against every triangle of the model.
    pub lights: &'a [Light],
    /// Lighting and material settings (mix, roughness, ρs, specular, ambient, mm per unit).
    pub settings: &'a RenderSettings,
    /// The environment lighting the model, if any.
    pub environment: Option<&'a crate::render::environment::EnvironmentSettings>,
}

/// The reference at `options.samples` points drawn uniformly by area. `gpu_irradiance`: also
/// convolve the GPU's irradiance atlas. `progress` is called once per point done.
pub fn compute_reference(
    setup: &Setup,
    gpu_irradiance: Option<&AtlasImage>,
    shadow_edge_radius: f32,
    options: &ReferenceOptions,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Reference {
    let t0 = Instant::now();
    let surface = SkinSurface::new(setup.model, setup.settings.mm_per_unit);
    let occluders = Bvh::new(&surface.occluders);
    let skin_tris: Vec<[Vec3; 3]> = surface.triangles.iter().map(|t| t.p).collect();
    let skin_bvh = Bvh::new(&skin_tris);
    let cpu = CpuIrradiance::new(
        &surface,
        &occluders,
        setup.lights,
        setup.settings,
        setup.environment,
        options.visibility_cell_mm,
    );
    let points = surface.sample_uniform(options.samples, options.seed);
    let convolver = Convolver::new(&surface, &skin_bvh, setup.profile, &options.quadrature);
    let gpu_field = gpu_irradiance.map(AtlasField);
    let mut fields: Vec<&dyn Field> = vec![&cpu];
    if let Some(g) = &gpu_field {
        fields.push(g);
    }
    let radius = options.shadow_edge_radius_mm.unwrap_or(shadow_edge_radius);
    let seams = seam_edges(&surface);
    let seam_bvh = Bvh::new(&seams);
    let widest = convolver
        .terms
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.variance_mm2.total_cmp(&b.1.variance_mm2))
        .map(|(i, _)| i);
    let seam_radius = options
        .seam_radius_mm
        .unwrap_or_else(|| 2.0 * widest.map_or(0.0, |i| convolver.terms[i].sigma_mm));
    let results: Vec<_> = points
        .par_iter()
        .map_init(
            || (Scratch::default(), Vec::new()),
            |(scratch, near), x| {
                let m = convolver.exitance(&fields, x, scratch);
                let e_cpu = cpu.at(&surface, x.triangle, x.bary, x.position, 0);
                let e_gpu = gpu_field
                    .as_ref()
                    .map(|g| g.at(&surface, x.triangle, x.bary, x.position, 0));
                let edge = near_shadow_edge(&skin_bvh, &cpu, x, radius, near);
                near.clear();
                seam_bvh.within(x.position, seam_radius, near);
                let seam = !near.is_empty();
                if let Some(p) = progress {
                    p();
                }
                (m, e_cpu, e_gpu, edge, seam)
            },
        )
        .collect();
    let normals = points
        .iter()
        .map(|x| {
            let s = surface.shading(x.triangle, x.bary);
            [s.face_normal, s.normal]
        })
        .collect();
    let mut r = Reference {
        points,
        with_cpu_irradiance: Vec::with_capacity(results.len()),
        with_gpu_irradiance: gpu_irradiance.map(|_| Vec::with_capacity(results.len())),
        irradiance_cpu: Vec::with_capacity(results.len()),
        irradiance_gpu: gpu_irradiance.map(|_| Vec::with_capacity(results.len())),
        normals,
        near_shadow_edge: Vec::with_capacity(results.len()),
        near_seam: Vec::with_capacity(results.len()),
        fold: Vec::with_capacity(results.len()),
        kernel_mass: Vec::with_capacity(results.len()),
        terms: convolver.terms.clone(),
        evaluations: 0,
        surface_area_mm2: surface.area_mm2,
        triangles: surface.triangles.len(),
        excluded_triangles: surface.excluded_triangles,
        excluded_area_mm2: surface.excluded_area_mm2,
        shadow_edge_triangles: cpu
            .visibility
            .iter()
            .map(|v| v.as_ref().map(|v| v.mixed_triangles()))
            .collect(),
        shadow_edge_radius_mm: radius,
        seam_radius_mm: seam_radius,
        seam_edges: seams.len(),
        environment_noise: cpu.environment.as_ref().map(|e| e.noise),
        seconds: 0.0,
    };
    for (m, e_cpu, e_gpu, edge, seam) in results {
        r.with_cpu_irradiance.push(m.fields[0]);
        if let Some(v) = r.with_gpu_irradiance.as_mut() {
            v.push(m.fields[1]);
        }
        r.irradiance_cpu.push(e_cpu);
        if let (Some(v), Some(e)) = (r.irradiance_gpu.as_mut(), e_gpu) {
            v.push(e);
        }
        r.near_shadow_edge.push(edge);
        r.near_seam.push(seam);
        r.fold
            .push(widest.is_some_and(|i| (m.kernel_mass[i] - 1.0).abs() > options.fold_tolerance));
        r.kernel_mass.push(m.kernel_mass);
        r.evaluations += m.evaluations as u64;
    }
    r.seconds = t0.elapsed().as_secs_f64();
    r
}

/// Mesh edges where the atlas is cut: a seam (the two triangles that share the edge in 3D give it
/// different atlas UVs) or an open border (one triangle only), as degenerate triangles for a
/// [`Bvh`]. Positions are matched to 1 µm.
fn seam_edges(surface: &SkinSurface) -> Vec<[Vec3; 3]> {
    use std::collections::HashMap;
    let key = |p: Vec3| (p * 1000.0).round().as_ivec3().to_array();
    type Edge = ([i32; 3], [i32; 3]);
    let mut edges: HashMap<Edge, Vec<(Vec2, Vec2)>> = HashMap::new();
    let mut ends: HashMap<Edge, (Vec3, Vec3)> = HashMap::new();
    for t in &surface.triangles {
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            let (ka, kb) = (key(t.p[a]), key(t.p[b]));
            let (k, uv) = if ka <= kb {
                ((ka, kb), (t.atlas_uv[a], t.atlas_uv[b]))
            } else {
                ((kb, ka), (t.atlas_uv[b], t.atlas_uv[a]))
            };
            edges.entry(k).or_default().push(uv);
            ends.entry(k).or_insert((t.p[a], t.p[b]));
        }
    }
    let same = |x: Vec2, y: Vec2| (x - y).abs().max_element() < 1e-6;
    edges
        .iter()
        .filter(|(_, uvs)| {
            uvs.len() != 2 || !(same(uvs[0].0, uvs[1].0) && same(uvs[0].1, uvs[1].1))
        })
        .map(|(k, _)| {
            let (a, b) = ends[k];
            [a, b, b]
        })
        .collect()
}

/// Whether a shadow edge (of any shadow-casting light) comes within `radius` of `x`: a triangle
/// there is crossed by one, or its light differs from the light at x.
fn near_shadow_edge(
    skin_bvh: &Bvh,
    cpu: &CpuIrradiance,
    x: &SurfacePoint,
    radius: f32,
    near: &mut Vec<(u32, f32)>,
) -> bool {
    if cpu.visibility.iter().all(|v| v.is_none()) {
        return false;
    }
    near.clear();
    skin_bvh.within(x.position, radius, near);
    cpu.visibility.iter().flatten().any(|v| {
        let own = v.class(x.triangle);
        own == MIXED || near.iter().any(|&(t, _)| v.class(t) != own)
    })
}
