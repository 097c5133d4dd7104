//! The translucent-shadow-map check of SKIN-TECHNIQUE.md (`dermis measure-transmission`). A slab
//! of known thickness is lit uniformly from behind; the light transmitted to the centre of its
//! front face, over the irradiance where it entered the back face, must be Σ wᵢ·exp(−d²/(2vᵢ)) for
//! the profile used.
//!
//! That formula is the method's own; [`multipole_comparison`] sets it next to an independent
//! physical answer, the total transmittance of the thin-slab multipole (Donner and Jensen 2005,
//! [`Medium::multipole_td`]), for the medium a profile was fitted to.

use std::io::Write;

use glam::Vec3;

use super::{MeasureError, Quantity};
use crate::gpu::GpuContext;
use crate::gpu::readback::read_texture_f32;
use crate::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use crate::scene::camera::Camera;
use crate::scene::light::{Light, LightKind};
use crate::scene::procedural::{SlabFace, slab, slab_face_uv};
use crate::skin::dipole::Medium;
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
    /// The slab's thickness d, mm.
    pub thickness_mm: f64,
    /// Light out of the front face at its centre over light into the lit face at its centre,
    /// red, green, blue.
    pub measured: [f64; 3],
    /// Σ wᵢ exp(−d²/2vᵢ) per channel; 0 when the slab was lit from the front (nothing should
    /// pass).
    pub analytic: [f64; 3],
}

/// The transmitted fraction of a profile through thickness d: Σ wᵢ·exp(−d²/(2vᵢ)).
pub fn analytic_transmission(profile: &Profile, thickness_mm: f64) -> [f64; 3] {
    let mut t = [0.0; 3];
    for g in &profile.gaussians {
        let f = (-thickness_mm * thickness_mm / (2.0 * g.variance_mm2)).exp();
        for (tc, w) in t.iter_mut().zip(g.weight) {
            *tc += w * f;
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
    let (irr, _) = read_texture_f32(ctx, &renderer.irradiance().output)?;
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

/// Writes [`CSV_HEADER`] and one line per row (fractions to 6 decimals).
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

/// Pole pairs of the multipole sums: converged to better than 1e-9 for the slabs compared here
/// (0.5 to 4 mm of skin1; [`Medium::multipole_td`]).
pub const MULTIPOLE_PAIRS: usize = 10;

/// One slab thickness: what the method transmits against what the thin-slab multipole does.
#[derive(Clone, Copy, Debug)]
pub struct SlabTransmittance {
    /// The slab's thickness d, mm.
    pub thickness_mm: f64,
    /// The method's transmitted fraction as the GPU measured it ([`measure_transmission`]).
    pub measured: [f64; 3],
    /// Σ wᵢ·exp(−d²/(2vᵢ)) of the profile: what the translucent shadow maps are meant to pass.
    pub method: [f64; 3],
    /// The multipole's total diffuse transmittance ∫ 2πr T(r) dr of a slab of the medium, d thick:
    /// the share of light a uniformly lit back face sends out of the front face.
    pub multipole: [f64; 3],
    /// Whether the multipole describes this slab in this channel: the slab is at least one
    /// transport mean free path thick ([`Medium::source_depth_mm`]); in a thinner one its
    /// transmittance is negative, no answer at all.
    pub multipole_valid: [bool; 3],
}

impl SlabTransmittance {
    /// The method's formula over the multipole's transmittance, per channel (NaN where the
    /// multipole does not describe the slab).
    pub fn ratio(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| {
            if self.multipole_valid[c] {
                self.method[c] / self.multipole[c]
            } else {
                f64::NAN
            }
        })
    }
}

/// The measured rows next to the multipole transmittance of `medium` (the medium the profile was
/// fitted to) at the same thicknesses.
pub fn compare_with_multipole(rows: &[TransmissionRow], medium: &Medium) -> Vec<SlabTransmittance> {
    rows.iter()
        .map(|r| SlabTransmittance {
            thickness_mm: r.thickness_mm,
            measured: r.measured,
            method: r.analytic,
            multipole: medium.multipole_td(r.thickness_mm, MULTIPOLE_PAIRS),
            multipole_valid: medium.source_depth_mm().map(|z| r.thickness_mm >= z),
        })
        .collect()
}

/// [`compare_with_multipole`] of the formula alone (no GPU): `measured` is the formula too.
pub fn multipole_comparison(
    profile: &Profile,
    medium: &Medium,
    thicknesses_mm: &[f64],
) -> Vec<SlabTransmittance> {
    let rows: Vec<_> = thicknesses_mm
        .iter()
        .map(|&d| {
            let t = analytic_transmission(profile, d);
            TransmissionRow {
                thickness_mm: d,
                measured: t,
                analytic: t,
            }
        })
        .collect();
    compare_with_multipole(&rows, medium)
}

/// The method's transmittance over the multipole's for skin1 (the six-Gaussian fit of the
/// dipole, [`Profile::preset`]), per slab of [`MULTIPOLE_SLABS_MM`] and channel, as
/// docs/ACCURACY.md tabulates it; NaN where the slab is thinner than one transport mean free path
/// (the multipole has no answer there).
pub const SKIN1_METHOD_OVER_MULTIPOLE: [[f64; 3]; 4] = [
    [f64::NAN, f64::NAN, f64::NAN],
    [f64::NAN, 0.2824, 0.1649],
    [0.4878, 0.2306, 0.1275],
    [0.4024, 0.1924, 0.0924],
];

/// The slabs of [`SKIN1_METHOD_OVER_MULTIPOLE`], mm.
pub const MULTIPOLE_SLABS_MM: [f64; 4] = [0.5, 1.0, 2.0, 4.0];

#[cfg(test)]
mod tests {
    use super::*;

    /// How far a ratio may be from the documented one.
    const BOUND: f64 = 0.02;

    /// Whether every slab and channel of `profile` is within [`BOUND`] of the table (and the
    /// multipole's answer missing exactly where the table has none); the worst relative gap.
    fn matches_table(profile: &Profile) -> (bool, f64) {
        let rows = multipole_comparison(profile, &Medium::skin1(), &MULTIPOLE_SLABS_MM);
        let (mut ok, mut worst) = (true, 0.0f64);
        for (row, doc) in rows.iter().zip(SKIN1_METHOD_OVER_MULTIPOLE) {
            let ratio = row.ratio();
            for c in 0..3 {
                if doc[c].is_nan() {
                    ok &= ratio[c].is_nan() && row.multipole[c] < 0.0;
                    continue;
                }
                let gap = (ratio[c] / doc[c] - 1.0).abs();
                worst = worst.max(gap);
                ok &= gap <= BOUND;
            }
        }
        (ok, worst)
    }

    /// Σ wᵢ exp(−d²/2vᵢ) of skin1 against the thin-slab multipole's total transmittance ∫ 2πr T dr
    /// of the medium skin1 was fitted to, 0.5 to 4 mm: 0.09 to 0.49 of it where the multipole
    /// holds (d ≥ 1/σt′). Measured: the table to its 4 digits. With every variance doubled the
    /// ratios move by +28 to +600% (red at 2 mm: 0.488 → 0.626), halved by −28 to −91% (red at
    /// 2 mm: 0.351); the 2% bound holds neither.
    #[test]
    fn skin1_transmits_the_documented_share_of_the_multipoles_light() {
        let skin1 = Profile::preset("skin1").unwrap();
        let (ok, worst) = matches_table(&skin1);
        assert!(ok, "skin1 against the table: worst gap {worst:.4}");
        for k in [2.0, 0.5] {
            let mut wrong = skin1.clone();
            for g in &mut wrong.gaussians {
                g.variance_mm2 *= k;
            }
            let (ok, worst) = matches_table(&wrong);
            assert!(!ok && worst > 0.15, "variances × {k}: worst gap {worst:.4}");
        }
    }

    /// In a slab thinner than one transport mean free path the multipole's real source lies past
    /// the far face: its transmittance is negative, and the comparison says so.
    #[test]
    fn the_multipole_has_no_answer_for_slabs_thinner_than_a_mean_free_path() {
        let rows =
            multipole_comparison(&Profile::preset("skin1").unwrap(), &Medium::skin1(), &[0.5]);
        assert_eq!(rows[0].multipole_valid, [false; 3]);
        assert!(rows[0].multipole.iter().all(|&t| t < 0.0));
    }
}
