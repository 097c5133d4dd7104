//! The profile check of SKIN-TECHNIQUE.md (`dermis measure-profile`). Unit energy goes into one
//! texel of a flat patch with a known, uniform mm per texel; the same GPU passes that render a head
//! (stretch maps, the Gaussian chain, the profile's weights) spread it; the radial profile read
//! back, in mm⁻², is set next to the analytic R(r) of the profile used.
//!
//! With [`ScatterMethod::ScreenSpace`] the impulse goes into one pixel of the screen-space chain
//! instead, the patch seen by a camera at the distance where a pixel covers
//! [`MeasureOptions::mm_per_texel`] mm (head-on, or tilted by [`MeasureOptions::tilt_deg`]); each
//! pixel's place on the patch is found by casting its ray, so the radial profile is in mm of
//! surface either way.
//!
//! With [`MeasureOptions::morph_stretch_u`] = K the patch is built at rest (one texel =
//! `mm_per_texel` mm both ways) with a rig whose one morph target, `stretch_u`, makes it K times
//! longer along u at weight 1. The pose `stretch_u = 1` goes through [`SkinRenderer::set_pose`] and
//! one frame is drawn, so the GPU deforms the mesh and redoes the geometry atlas and the stretch
//! maps before the impulse; the spread is then measured with the deformed spacing (K · mm per
//! texel along u).

use std::io::Write;
use std::sync::Arc;

use super::{MeasureError, Quantity};
use crate::gpu::GpuContext;
use crate::render::gaussian_chain::{BlurTaps, WideGaussians};
use crate::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use crate::scene::animation::{Deformable, MorphTarget, Node, Rig, Trs};
use crate::scene::camera::Camera;
use crate::scene::mesh::Model;
use crate::scene::procedural::flat_patch;
use crate::skin::profile::Profile;

/// The CSV header, exactly (other tools read it).
pub const CSV_HEADER: &str = "r_mm,red,green,blue,analytic_red,analytic_green,analytic_blue";

/// What a measurement gives: radial bins and summary numbers.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// One row per radial bin: r (mm, the bin's mean), measured and analytic R (mm⁻²), per channel.
    pub rows: Vec<ProfileRow>,
    /// Total energy on the patch, measured and analytic (Σ R·texel area), per channel.
    pub total: [f64; 3],
    /// The analytic counterpart of [`Measurement::total`]: Σ R·texel area over the same texels.
    pub analytic_total: [f64; 3],
    /// Spread along u and along v in mm (root of the second moment), per channel.
    pub sigma_u_mm: [f64; 3],
    /// The spread along v, as [`Measurement::sigma_u_mm`].
    pub sigma_v_mm: [f64; 3],
    /// mm of surface one texel (pixel, in screen space) spans along u, as measured with (deformed,
    /// stretched).
    pub mm_per_texel_u: f64,
    /// mm of surface one texel spans along v.
    pub mm_per_texel_v: f64,
}

/// One radial bin of a [`Measurement`] (one CSV line, in [`CSV_HEADER`]'s order).
#[derive(Clone, Copy, Debug)]
pub struct ProfileRow {
    /// Distance from the impulse, mm: the mean over the bin's texels.
    pub r_mm: f64,
    /// The GPU's spread, mm⁻², red, green, blue (linear).
    pub measured: [f64; 3],
    /// The profile's R(r) at [`ProfileRow::r_mm`], mm⁻², red, green, blue.
    pub analytic: [f64; 3],
}

/// Σ r·|value − reference| / Σ r·reference over the (r, value, reference) bins with r in
/// [r_min, r_max], per channel (0 where the reference is all zero).
fn energy_weighted(
    bins: impl Iterator<Item = (f64, [f64; 3], [f64; 3])>,
    r_min: f64,
    r_max: f64,
) -> [f64; 3] {
    let (mut num, mut den) = ([0.0; 3], [0.0; 3]);
    for (r, value, reference) in bins.filter(|&(r, ..)| r >= r_min && r <= r_max) {
        for c in 0..3 {
            num[c] += r * (value[c] - reference[c]).abs();
            den[c] += r * reference[c];
        }
    }
    std::array::from_fn(|c| if den[c] > 0.0 { num[c] / den[c] } else { 0.0 })
}

impl Measurement {
    /// Σ r·|measured − R| / Σ r·R over bins with r in [r_min, r_max], per channel.
    pub fn energy_weighted_error(&self, r_min: f64, r_max: f64) -> [f64; 3] {
        energy_weighted(
            self.rows.iter().map(|r| (r.r_mm, r.measured, r.analytic)),
            r_min,
            r_max,
        )
    }

    /// [`Self::energy_weighted_error`] against `reference(r)` in place of this profile's R(r)
    /// (another profile's, say).
    pub fn energy_weighted_error_against(
        &self,
        r_min: f64,
        r_max: f64,
        reference: impl Fn(f64) -> [f64; 3],
    ) -> [f64; 3] {
        energy_weighted(
            self.rows
                .iter()
                .map(|r| (r.r_mm, r.measured, reference(r.r_mm))),
            r_min,
            r_max,
        )
    }

    /// How far this measurement is from `reference`, bin by bin (the same patch measured twice):
    /// Σ r·|measured − reference's measured| / Σ r·reference's measured over the reference's bins
    /// with r in [r_min, r_max], per channel.
    pub fn energy_weighted_difference(
        &self,
        reference: &Measurement,
        r_min: f64,
        r_max: f64,
    ) -> [f64; 3] {
        energy_weighted(
            reference
                .rows
                .iter()
                .zip(&self.rows)
                .map(|(a, b)| (a.r_mm, b.measured, a.measured)),
            r_min,
            r_max,
        )
    }

    /// Writes [`CSV_HEADER`] and one line per row (r to 5 decimals, values in `e` notation).
    pub fn write_csv(&self, w: &mut impl Write) -> std::io::Result<()> {
        writeln!(w, "{CSV_HEADER}")?;
        for r in &self.rows {
            writeln!(
                w,
                "{:.5},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
                r.r_mm,
                r.measured[0],
                r.measured[1],
                r.measured[2],
                r.analytic[0],
                r.analytic[1],
                r.analytic[2]
            )?;
        }
        Ok(())
    }
}

/// Options of one measurement (the command's, without paths).
#[derive(Clone, Debug)]
pub struct MeasureOptions {
    /// mm of surface per atlas texel along v (per pixel at the image centre, screen space); > 0.
    pub mm_per_texel: f32,
    /// How much longer the patch is along u than its UVs say (texture space only): one texel
    /// spans `stretch_u · mm_per_texel` mm along u; > 0.
    pub stretch_u: f32,
    /// Side of the atlas (the image, screen space), texels; 16 to 8192.
    pub size: u32,
    /// Whether the stretch maps set the blur widths per texel (off: one nominal mm per texel for
    /// the whole atlas, as [`RenderSettings::stretch`] off renders).
    pub stretch: bool,
    /// Which scattering chain the impulse goes through.
    pub method: ScatterMethod,
    /// Degrees the patch is tilted from head-on (screen-space only).
    pub tilt_deg: f32,
    /// `Some(K)`: the patch at rest with the morph target [`MORPH_STRETCH_U`] that makes it K
    /// times longer along u, measured posed at weight 1 (texture space only, `stretch_u` 1).
    pub morph_stretch_u: Option<f32>,
    /// Whether the chain blurs its wide Gaussians at half resolution (texture space only; the
    /// renderer's default unless set).
    pub wide_gaussians: WideGaussians,
    /// How the blurs read their taps (the chain's; screen space's spacing of them,
    /// `BlurTaps::Strided`; the renderer's default unless set).
    pub blur_taps: BlurTaps,
}

impl Default for MeasureOptions {
    fn default() -> Self {
        Self {
            mm_per_texel: 0.05,
            stretch_u: 1.0,
            size: 512,
            stretch: true,
            method: ScatterMethod::TextureSpace,
            tilt_deg: 0.0,
            morph_stretch_u: None,
            wide_gaussians: WideGaussians::default(),
            blur_taps: BlurTaps::default(),
        }
    }
}

/// The name of the morph target of [`morph_stretched_patch`].
pub const MORPH_STRETCH_U: &str = "stretch_u";

/// [`flat_patch`] at rest (stretch 1, side `size_mm`) with a rig: one identity node and one morph
/// target, [`MORPH_STRETCH_U`], whose position deltas make the patch `k` times longer along u (x)
/// at weight 1, x ↦ x + w·(k − 1)·x. Its normal and tangent deltas are zero: the patch stays flat
/// and its ∂P/∂u keeps its direction. At weight w one texel spans (1 + w·(k − 1)) times its rest
/// length along u and its rest length along v.
pub fn morph_stretched_patch(size_mm: f32, subdiv: u32, k: f32) -> Model {
    let mut model = flat_patch(size_mm, subdiv, 1.0);
    let rest = model.primitives[0].vertices.clone();
    let position = rest
        .iter()
        .map(|v| [(k - 1.0) * v.position[0], 0.0, 0.0])
        .collect();
    let rig = Rig {
        nodes: vec![Node {
            name: "stretched-patch".into(),
            parent: None,
            rest: Trs::default(),
            weights: vec![0.0],
            target_names: vec![MORPH_STRETCH_U.into()],
        }],
        skins: Vec::new(),
        clips: Vec::new(),
        primitives: vec![Some(Deformable {
            node: 0,
            skin: None,
            rest,
            targets: vec![MorphTarget {
                position,
                normal: Vec::new(),
                tangent: Vec::new(),
            }],
            influences: Vec::new(),
        })],
    };
    model.name = "morph-stretched-patch".into();
    model.rig = Some(Arc::new(rig));
    model
}

/// Runs the impulse through the GPU chain and bins the result radially.
pub fn measure(
    ctx: &GpuContext,
    profile: &Profile,
    opts: &MeasureOptions,
) -> Result<Measurement, MeasureError> {
    check_options(opts)?;
    if opts.method == ScatterMethod::ScreenSpace {
        return measure_screen_space(ctx, profile, opts);
    }
    if opts.morph_stretch_u.is_some() {
        let mut posed = measure_posed(ctx, profile, opts, &[1.0])?;
        return Ok(posed.remove(0));
    }
    let n = opts.size;
    let model = flat_patch(opts.mm_per_texel * n as f32, 8, opts.stretch_u);
    let mut renderer = atlas_renderer(ctx, &model, profile, opts)?;
    let du = (opts.stretch_u * opts.mm_per_texel) as f64;
    impulse_response(ctx, &mut renderer, profile, n, du, opts.mm_per_texel as f64)
}

/// The morph-driven measurement (`opts.morph_stretch_u` must be set, texture space): one
/// renderer of [`morph_stretched_patch`], and for each weight in `weights`, in order, the pose
/// `stretch_u = w` uploaded with [`SkinRenderer::set_pose`], one frame drawn (the GPU deforms the
/// mesh and redoes the atlas and the stretch maps), then the impulse measured with the deformed
/// spacing, (1 + w·(K − 1)) · mm per texel along u.
pub fn measure_posed(
    ctx: &GpuContext,
    profile: &Profile,
    opts: &MeasureOptions,
    weights: &[f32],
) -> Result<Vec<Measurement>, MeasureError> {
    check_options(opts)?;
    let Some(k) = opts.morph_stretch_u else {
        return Err(MeasureError::PosedWithoutMorph);
    };
    let n = opts.size;
    let model = morph_stretched_patch(opts.mm_per_texel * n as f32, 8, k);
    let mut renderer = atlas_renderer(ctx, &model, profile, opts)?;
    let rig = model.rig.clone().ok_or(MeasureError::NoDeformation)?;
    let camera = impulse_camera();
    let mut out = Vec::with_capacity(weights.len());
    for &w in weights {
        let mut pose = rig.rest_pose();
        rig.set_morph(&mut pose, MORPH_STRETCH_U, w)
            .map_err(MeasureError::Pose)?;
        if !renderer.set_pose(ctx, &pose) {
            return Err(MeasureError::NoDeformation);
        }
        // The frame after a pose deforms the mesh and redoes the atlas and the stretch maps.
        renderer.render_image(ctx, &camera, &[], DebugView::Final)?;
        let du = ((1.0 + w * (k - 1.0)) * opts.mm_per_texel) as f64;
        out.push(impulse_response(
            ctx,
            &mut renderer,
            profile,
            n,
            du,
            opts.mm_per_texel as f64,
        )?);
    }
    Ok(out)
}

/// [`measure`] in texture space (whatever `opts.method` and `opts.morph_stretch_u` say) of a renderer built with `built_with` whose
/// profile was then swapped for `profile` by [`SkinRenderer::set_profile`], as the viewer's live
/// physiology sliders do. The measurement is against the profile as the renderer put it on its
/// chain (returned, with the error of putting it there).
pub fn measure_after_swap(
    ctx: &GpuContext,
    built_with: &Profile,
    profile: &Profile,
    opts: &MeasureOptions,
) -> Result<(Measurement, Profile, [f64; 3]), MeasureError> {
    check_options(opts)?;
    let n = opts.size;
    let model = flat_patch(opts.mm_per_texel * n as f32, 8, opts.stretch_u);
    let mut renderer = atlas_renderer(ctx, &model, built_with, opts)?;
    let error = renderer.set_profile(ctx, profile)?;
    let on_chain = renderer.profiles()[0].0.clone();
    let du = (opts.stretch_u * opts.mm_per_texel) as f64;
    let m = impulse_response(
        ctx,
        &mut renderer,
        &on_chain,
        n,
        du,
        opts.mm_per_texel as f64,
    )?;
    Ok((m, on_chain, error))
}

/// The options' numbers in range and their combination one that means something.
pub fn check_options(opts: &MeasureOptions) -> Result<(), MeasureError> {
    const POSITIVE: &str = "must be a positive number";
    if !(opts.mm_per_texel.is_finite() && opts.mm_per_texel > 0.0) {
        return Err(MeasureError::out_of_range(
            Quantity::MmPerTexel,
            opts.mm_per_texel,
            POSITIVE,
        ));
    }
    if !(opts.stretch_u.is_finite() && opts.stretch_u > 0.0) {
        return Err(MeasureError::out_of_range(
            Quantity::StretchU,
            opts.stretch_u,
            POSITIVE,
        ));
    }
    if !(16..=8192).contains(&opts.size) {
        return Err(MeasureError::out_of_range(
            Quantity::Size,
            opts.size,
            "use 16 to 8192 texels",
        ));
    }
    if !(opts.tilt_deg.is_finite() && opts.tilt_deg.abs() < 80.0) {
        return Err(MeasureError::out_of_range(
            Quantity::Tilt,
            opts.tilt_deg,
            "use -80 to 80 degrees",
        ));
    }
    if let Some(k) = opts.morph_stretch_u {
        if !(k.is_finite() && k > 0.0) {
            return Err(MeasureError::out_of_range(
                Quantity::MorphStretchU,
                k,
                POSITIVE,
            ));
        }
        if opts.stretch_u != 1.0 {
            return Err(MeasureError::MorphWithStretch);
        }
    }
    if opts.method == ScatterMethod::ScreenSpace {
        if opts.stretch_u != 1.0 || opts.morph_stretch_u.is_some() {
            return Err(MeasureError::StretchInScreenSpace);
        }
    } else if opts.tilt_deg != 0.0 {
        return Err(MeasureError::TiltInTextureSpace);
    }
    Ok(())
}

/// A renderer of `model` (in mm) whose atlas is the measured `opts.size`² texels.
fn atlas_renderer(
    ctx: &GpuContext,
    model: &Model,
    profile: &Profile,
    opts: &MeasureOptions,
) -> Result<SkinRenderer, MeasureError> {
    let settings = RenderSettings {
        width: 16,
        height: 16,
        irradiance_size: opts.size,
        shadow_size: 64,
        mix: 0.0,
        specular: false,
        stretch: opts.stretch,
        mm_per_unit: 1.0,
        wide_gaussians: opts.wide_gaussians,
        blur_taps: opts.blur_taps,
        ..RenderSettings::default()
    };
    Ok(SkinRenderer::new(ctx, model, profile, settings)?)
}

fn impulse_camera() -> Camera {
    Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0), 1.0)
}

/// Unit energy into the centre texel of the `n`² atlas whose texels span `du` × `dv` mm, through
/// the chain, binned radially.
fn impulse_response(
    ctx: &GpuContext,
    renderer: &mut SkinRenderer,
    profile: &Profile,
    n: u32,
    du: f64,
    dv: f64,
) -> Result<Measurement, MeasureError> {
    let centre = [n / 2, n / 2];
    renderer
        .irradiance()
        .set_impulse(&ctx.queue, Some((centre, (1.0 / (du * dv)) as f32)));
    let atlas = renderer.diffuse_atlas(ctx, &impulse_camera(), &[])?;
    let samples = (0..n * n).map(|k| {
        let (i, j) = (k % n, k / n);
        Sample {
            x: (i as f64 - centre[0] as f64) * du,
            y: (j as f64 - centre[1] as f64) * dv,
            area: du * dv,
            value: rgb_at(&atlas, k as usize),
        }
    });
    let r_max = (centre[0] as f64 * du).min(centre[1] as f64 * dv);
    let mut m = bin_radially(samples, du.min(dv), r_max, profile);
    (m.mm_per_texel_u, m.mm_per_texel_v) = (du, dv);
    Ok(m)
}

fn rgb_at(rgba: &[f32], texel: usize) -> [f64; 3] {
    let k = texel * 4;
    [rgba[k] as f64, rgba[k + 1] as f64, rgba[k + 2] as f64]
}

/// The impulse through the screen-space chain: the patch (mm units) under a camera at the distance
/// where the centre pixel covers `mm_per_texel` mm, tilted about x by `tilt_deg`.
fn measure_screen_space(
    ctx: &GpuContext,
    profile: &Profile,
    opts: &MeasureOptions,
) -> Result<Measurement, MeasureError> {
    let n = opts.size;
    let tilt = (opts.tilt_deg as f64).to_radians();
    // The patch reaches well past the image, tilted or not.
    let size_mm = 4.0 * opts.mm_per_texel * n as f32 / (tilt.cos() as f32);
    let model = flat_patch(size_mm, 8, 1.0);
    let camera = patch_camera(opts.mm_per_texel, n, opts.tilt_deg);
    let settings = RenderSettings {
        blur_taps: opts.blur_taps,
        ..screen_space_impulse_settings(n)
    };
    let mut renderer = SkinRenderer::new(ctx, &model, profile, settings)?;
    // Where each pixel centre's ray meets the patch (z = 0), in mm.
    let view = PatchView::new(&camera, n);
    let on_patch = |px: f64, py: f64| view.on_patch(px, py);
    let area = |i: u32, j: u32| view.area(i, j);
    let centre = [n / 2, n / 2];
    let centre_area = area(centre[0], centre[1]);
    let (scattered, _) = renderer.screen_space_scattered(
        ctx,
        &camera,
        &[],
        Some((centre, (1.0 / centre_area) as f32)),
    )?;
    // The impulse's own pixel: measure positions from it.
    let origin = on_patch(centre[0] as f64 + 0.5, centre[1] as f64 + 0.5);
    let samples = (0..n * n).map(|k| {
        let (i, j) = (k % n, k / n);
        let p = on_patch(i as f64 + 0.5, j as f64 + 0.5) - origin;
        Sample {
            x: p.x,
            y: p.y,
            area: area(i, j),
            value: rgb_at(&scattered, k as usize),
        }
    });
    // The largest circle on the patch inside the image: the image's half-width along x, where
    // the tilt does not stretch it.
    let r_max = (on_patch(0.0, centre[1] as f64 + 0.5) - origin).length() * 0.98;
    let mut m = bin_radially(samples, opts.mm_per_texel as f64, r_max, profile);
    m.mm_per_texel_u = (on_patch(centre[0] as f64 + 1.5, centre[1] as f64 + 0.5) - origin).length();
    m.mm_per_texel_v = (on_patch(centre[0] as f64 + 0.5, centre[1] as f64 + 1.5) - origin).length();
    Ok(m)
}

/// A camera looking at the origin (a patch in the XY plane, facing +Z) from the distance where a
/// pixel at the centre of a `size`² image covers `mm_per_px` mm, tilted about x by `tilt_deg`.
pub fn patch_camera(mm_per_px: f32, size: u32, tilt_deg: f32) -> Camera {
    let fov = crate::scene::camera::DEFAULT_FOV_Y_DEG;
    let k = crate::render::screen_space::mm_per_px_at_unit_depth(fov, size, 1.0) as f64;
    let distance = mm_per_px as f64 / k;
    let tilt = (tilt_deg as f64).to_radians();
    Camera {
        eye: (glam::DVec3::new(0.0, -tilt.sin(), tilt.cos()) * distance).as_vec3(),
        target: glam::Vec3::ZERO,
        up: glam::Vec3::Y,
        fov_y_deg: fov,
        near: (distance * 0.05) as f32,
        far: (distance * 20.0) as f32,
    }
}

/// Screen-space scattering of the diffusion alone on a `size`² image of a model in mm: no
/// specular, the whole albedo after the scattering, small atlases (only the translucent shadow
/// maps use them).
pub fn screen_space_impulse_settings(size: u32) -> RenderSettings {
    RenderSettings {
        width: size,
        height: size,
        irradiance_size: 64,
        shadow_size: 64,
        mix: 0.0,
        specular: false,
        mm_per_unit: 1.0,
        method: ScatterMethod::ScreenSpace,
        ..RenderSettings::default()
    }
}

fn camera_basis(c: &Camera) -> (glam::DVec3, glam::DVec3, glam::DVec3) {
    let forward = (c.target - c.eye).normalize().as_dvec3();
    let right = forward.cross(c.up.as_dvec3()).normalize();
    let up = right.cross(forward);
    (forward, right, up)
}

/// A point of the measured spread: its place on the surface (mm from the impulse), the surface
/// area it stands for (mm²) and its value (mm⁻²).
struct Sample {
    x: f64,
    y: f64,
    area: f64,
    value: [f64; 3],
}

/// Radial bins `bin` mm wide up to `r_max` (the largest circle inside what was measured).
fn bin_radially(
    samples: impl Iterator<Item = Sample>,
    bin: f64,
    r_max: f64,
    profile: &Profile,
) -> Measurement {
    let bins = (r_max / bin).floor() as usize;
    let mut sum_r = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    let mut measured = vec![[0.0f64; 3]; bins];
    let mut analytic = vec![[0.0f64; 3]; bins];
    let (mut total, mut analytic_total) = ([0.0; 3], [0.0; 3]);
    let (mut mu, mut mv, mut m0) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for Sample {
        x,
        y,
        area,
        value: m,
    } in samples
    {
        let r = (x * x + y * y).sqrt();
        let a = profile.eval(r);
        for c in 0..3 {
            total[c] += m[c] * area;
            analytic_total[c] += a[c] * area;
            m0[c] += m[c] * area;
            mu[c] += m[c] * area * x * x;
            mv[c] += m[c] * area * y * y;
        }
        let b = (r / bin).floor() as usize;
        if b < bins {
            sum_r[b] += r;
            count[b] += 1;
            for c in 0..3 {
                measured[b][c] += m[c];
                analytic[b][c] += a[c];
            }
        }
    }
    let rows = (0..bins)
        .filter(|&b| count[b] > 0)
        .map(|b| {
            let k = count[b] as f64;
            ProfileRow {
                r_mm: sum_r[b] / k,
                measured: measured[b].map(|v| v / k),
                analytic: analytic[b].map(|v| v / k),
            }
        })
        .collect();
    let spread = |m: [f64; 3]| {
        let mut s = [0.0; 3];
        for c in 0..3 {
            s[c] = if m0[c] > 0.0 {
                (m[c] / m0[c]).max(0.0).sqrt()
            } else {
                0.0
            };
        }
        s
    };
    Measurement {
        rows,
        total,
        analytic_total,
        sigma_u_mm: spread(mu),
        sigma_v_mm: spread(mv),
        mm_per_texel_u: bin,
        mm_per_texel_v: bin,
    }
}

/// The check of per-texel profiles: a flat patch whose profile map ([`crate::scene::mesh::ProfileMap`])
/// gives its left half `regions[0]` and its right half `regions[1]` (the renderer's own profile
/// being `primary`), unit energy into the middle of each half in turn, each spread read from the
/// final HDR image (texture space: through the composite; screen space: the combine pass) and
/// binned radially against its own region's profile, out to 0.8 of the way to the border between
/// the regions. Options as for [`measure`] (`stretch_u` 1, no tilt, no morph).
pub fn measure_profile_regions(
    ctx: &GpuContext,
    primary: &Profile,
    regions: [&Profile; 2],
    opts: &MeasureOptions,
) -> Result<[Measurement; 2], MeasureError> {
    check_options(opts)?;
    if opts.stretch_u != 1.0 || opts.morph_stretch_u.is_some() || opts.tilt_deg != 0.0 {
        return Err(MeasureError::RegionsNeedAFlatPatch);
    }
    let n = opts.size;
    let mm = opts.mm_per_texel;
    let screen_space = opts.method == ScatterMethod::ScreenSpace;
    // Screen space: the patch reaches well past the image; texture space: the patch is the image
    // and its atlas, one texel a pixel at the centre.
    let size_mm = if screen_space { 4.0 } else { 1.0 } * mm * n as f32;
    let mut model = flat_patch(size_mm, 8, 1.0);
    let map_side = 64u32;
    let rgba8 = (0..map_side * map_side)
        .flat_map(|k| match k % map_side < map_side / 2 {
            true => [255, 0, 0, 0],
            false => [0, 255, 0, 0],
        })
        .collect();
    model.materials[0].profile_map = Some(crate::scene::mesh::ProfileMap {
        texture: Arc::new(crate::scene::mesh::Texture {
            name: "left/right regions".into(),
            width: map_side,
            height: map_side,
            rgba8,
        }),
        profiles: vec![Arc::new(regions[0].clone()), Arc::new(regions[1].clone())],
    });
    let settings = RenderSettings {
        width: n,
        height: n,
        irradiance_size: if screen_space { 64 } else { n },
        shadow_size: 64,
        mix: 0.0,
        specular: false,
        tsm: false,
        stretch: opts.stretch,
        mm_per_unit: 1.0,
        method: opts.method,
        ..RenderSettings::default()
    };
    let mut renderer = SkinRenderer::new(ctx, &model, primary, settings)?;
    let camera = patch_camera(mm, n, 0.0);
    let view = PatchView::new(&camera, n);
    // The middle of each half, and how far from it the border is.
    let centres = [[n / 4, n / 2], [3 * n / 4, n / 2]];
    let to_border = 0.8 * (n / 4) as f64 * mm as f64;
    let mut out = Vec::with_capacity(2);
    for (centre, profile) in centres.into_iter().zip(regions) {
        let image = if screen_space {
            let area = view.area(centre[0], centre[1]);
            renderer
                .screen_space_scattered(ctx, &camera, &[], Some((centre, (1.0 / area) as f32)))?
                .0
        } else {
            let texel_mm = (size_mm / n as f32) as f64;
            renderer.irradiance().set_impulse(
                &ctx.queue,
                Some((centre, (1.0 / (texel_mm * texel_mm)) as f32)),
            );
            renderer.invalidate_lighting();
            renderer.render_image(ctx, &camera, &[], DebugView::Final)?;
            let (hdr, channels) =
                crate::gpu::readback::read_texture_f32(ctx, renderer.hdr_texture())?;
            hdr.chunks_exact(channels as usize)
                .flat_map(|px| [px[0], px[1], px[2], 1.0])
                .collect()
        };
        // Where the impulse went in: the pixel's place (screen space), the texel's (texture space).
        let origin = if screen_space {
            view.on_patch(centre[0] as f64 + 0.5, centre[1] as f64 + 0.5)
        } else {
            let t = |i: u32| (i as f64 + 0.5) / n as f64 * size_mm as f64 - 0.5 * size_mm as f64;
            glam::DVec2::new(t(centre[0]), -t(centre[1]))
        };
        let samples = (0..n * n).map(|k| {
            let (i, j) = (k % n, k / n);
            let p = view.on_patch(i as f64 + 0.5, j as f64 + 0.5) - origin;
            Sample {
                x: p.x,
                y: p.y,
                area: view.area(i, j),
                value: rgb_at(&image, k as usize),
            }
        });
        out.push(bin_radially(samples, mm as f64, to_border, profile));
    }
    let second = out.pop().expect("two regions");
    let first = out.pop().expect("two regions");
    Ok([first, second])
}

/// Where each pixel of a camera's `n`² image meets the patch (the plane z = 0), in mm.
struct PatchView {
    eye: glam::DVec3,
    forward: glam::DVec3,
    right: glam::DVec3,
    up: glam::DVec3,
    half: f64,
    n: u32,
}

impl PatchView {
    fn new(camera: &Camera, n: u32) -> Self {
        let (forward, right, up) = camera_basis(camera);
        PatchView {
            eye: camera.eye.as_dvec3(),
            forward,
            right,
            up,
            half: (0.5 * camera.fov_y_deg as f64).to_radians().tan(),
            n,
        }
    }

    fn on_patch(&self, px: f64, py: f64) -> glam::DVec2 {
        let n = self.n as f64;
        let x = (2.0 * px / n - 1.0) * self.half;
        let y = (1.0 - 2.0 * py / n) * self.half;
        let d = self.forward + self.right * x + self.up * y;
        let t = -self.eye.z / d.z;
        let p = self.eye + d * t;
        glam::DVec2::new(p.x, p.y)
    }

    /// The patch's area under pixel (i, j), mm².
    fn area(&self, i: u32, j: u32) -> f64 {
        let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
        let a = self.on_patch(x + 0.5, y) - self.on_patch(x - 0.5, y);
        let b = self.on_patch(x, y + 0.5) - self.on_patch(x, y - 0.5);
        (a.x * b.y - a.y * b.x).abs()
    }
}
