//! The translucent-shadow-map check of SKIN-TECHNIQUE.md (`dermis measure-transmission`). A slab
//! of known thickness is lit uniformly from behind; the light transmitted to the centre of its
//! front face, over the irradiance where it entered the back face, must be Σ wᵢ·exp(−d²/(2vᵢ)) for
//! the profile used.

use std::io::Write;

use glam::Vec3;

use super::{MeasureError, Quantity};
use crate::gpu::GpuContext;
use crate::gpu::readback::read_texture_f32;
use crate::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use crate::scene::camera::Camera;
use crate::scene::light::{Light, LightKind};
use crate::scene::procedural::{SlabFace, slab, slab_face_uv};
use crate::skin::profile::Profile;

/// The CSV header, exactly (other tools read it).
pub const CSV_HEADER: &str =
    "thickness_mm,red,green,blue,analytic_red,analytic_green,analytic_blue";

/// Side of the measured slab, mm: wide enough that the widest Gaussian at the centre of the back
/// face never reaches the face's edges.
pub const SLAB_SIZE_MM: f32 = 60.0;

/// One measured thickness: transmitted fraction per channel, measured and Σ wᵢ exp(−d²/2vᵢ).
#[derive(Clone, Copy, Debug)]
pub struct TransmissionRow {
    pub thickness_mm: f64,
    pub measured: [f64; 3],
    pub analytic: [f64; 3],
}

/// The transmitted fraction of a profile through thickness d: Σ wᵢ·exp(−d²/(2vᵢ)).
pub fn analytic_transmission(profile: &Profile, thickness_mm: f64) -> [f64; 3] {
    let mut t = [0.0; 3];
    for g in &profile.gaussians {
        let f = (-thickness_mm * thickness_mm / (2.0 * g.variance_mm2)).exp();
        for c in 0..3 {
            t[c] += g.weight[c] * f;
        }
    }
    t
}

/// Renders the slab lit from behind (or, with `front_lit`, from the front, which must transmit
/// nothing) and measures the transmitted fraction at the centre of the front face.
pub fn measure_transmission(
    ctx: &GpuContext,
    profile: &Profile,
    thickness_mm: f32,
    irradiance_size: u32,
    front_lit: bool,
    method: ScatterMethod,
) -> Result<TransmissionRow, MeasureError> {
    if !(thickness_mm.is_finite() && thickness_mm > 0.0) {
        return Err(MeasureError::out_of_range(
            Quantity::Thickness,
            thickness_mm,
            "must be a positive number of mm",
        ));
    }
    let model = slab(thickness_mm, SLAB_SIZE_MM);
    let (w, h) = (64u32, 64u32);
    let settings = RenderSettings {
        width: w,
        height: h,
        irradiance_size,
        shadow_size: 512,
        mix: 0.5,
        specular: false,
        tsm: true,
        mm_per_unit: 1.0,
        ambient_sky: [0.0; 3],
        ambient_ground: [0.0; 3],
        method,
        ..RenderSettings::default()
    };
    let mut renderer = SkinRenderer::new(ctx, &model, profile, settings)?;
    let light = Light {
        kind: LightKind::Directional {
            from: if front_lit { Vec3::Z } else { -Vec3::Z },
        },
        color: [1.0; 3],
        intensity: 1.0,
        casts_shadow: true,
    };
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 0.5 * thickness_mm + 100.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 20.0,
        near: 10.0,
        far: 400.0,
    };
    renderer.render_image(ctx, &camera, &[light], DebugView::Transmitted)?;
    let (hdr, _) = read_texture_f32(ctx, renderer.hdr_texture())?;
    let k = (((h / 2) * w + w / 2) * 4) as usize;
    let transmitted = [hdr[k] as f64, hdr[k + 1] as f64, hdr[k + 2] as f64];
    // The irradiance where the light entered: the lit face's centre (the back face when lit from
    // behind; the front otherwise, which is lit and must pass nothing through).
    let face = if front_lit {
        SlabFace::Front
    } else {
        SlabFace::Back
    };
    let uv = slab_face_uv(face, SLAB_SIZE_MM, 0.0, 0.0);
    let (irr, _) = read_texture_f32(ctx, &renderer.irradiance.output)?;
    let n = irradiance_size as usize;
    let (tx, ty) = ((uv[0] * n as f32) as usize, (uv[1] * n as f32) as usize);
    let e = &irr[(ty * n + tx) * 4..(ty * n + tx) * 4 + 4];
    if e[3] <= 0.0 || e[0] <= 0.0 {
        return Err(MeasureError::NoEntryLight {
            irradiance: [e[0], e[1], e[2], e[3]],
        });
    }
    let entry = [
        e[0] as f64 / e[3] as f64,
        e[1] as f64 / e[3] as f64,
        e[2] as f64 / e[3] as f64,
    ];
    Ok(TransmissionRow {
        thickness_mm: thickness_mm as f64,
        measured: [0, 1, 2].map(|c| transmitted[c] / entry[c]),
        analytic: if front_lit {
            [0.0; 3]
        } else {
            analytic_transmission(profile, thickness_mm as f64)
        },
    })
}

pub fn write_csv(rows: &[TransmissionRow], w: &mut impl Write) -> std::io::Result<()> {
    writeln!(w, "{CSV_HEADER}")?;
    for r in rows {
        writeln!(
            w,
            "{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            r.thickness_mm,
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

