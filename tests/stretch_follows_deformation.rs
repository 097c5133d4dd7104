//! Issue 15, "stretch follows deformation": the stretch maps are redone from the mesh the GPU
//! deforms. `measure-profile --morph-stretch-u 2`: a flat patch built at rest (0.05 mm per texel
//! both ways, 512² atlas) with one morph target, `stretch_u`, that makes it twice as long along u;
//! the pose `stretch_u = 1` goes through `SkinRenderer::set_pose`, a frame deforms the mesh, and
//! the impulse is measured with the deformed spacing (0.1 mm per texel along u).
//!
//! Measured on lavapipe (llvmpipe 15, cargo test's profile, about 17 s) — σu/σv per channel
//! (red, green, blue):
//! - morphed to 2×, stretch maps on: 0.999995, 1.000020, 1.000003;
//! - morphed to 2×, stretch maps off: 1.999960, 1.999972, 1.999969;
//! - back at rest (weight 0, same renderer): σu, σv and the totals equal the unrigged patch's
//!   exactly (relative difference 0; σu/σv 1.0000 both).
//!
//! Why the first assertion catches a stale stretch map: if the frame after `set_pose` moved the
//! mesh but did not redo the stretch maps, they would still say 0.05 mm per texel along u (the
//! rest). The chain would then blur as many texels along u as along v, and each texel along u now
//! spans 0.1 mm of the deformed surface, so the spread along u would be twice as wide in mm:
//! σu/σv ≈ 2 with the stretch maps on (what the stretch-off case measures), far outside the 2%
//! of the first assertion. Checked once by hand: with the frame's `record_stretch` removed from
//! `SkinRenderer::encode_frame` the stretch-on figures were 1.999966, 2.000008, 2.000023 and this
//! test failed at its first assertion; the same happens, with the same figures, if no frame is
//! drawn after `set_pose` at all (the mesh not deformed, the stretch maps the rest patch's).

mod common;

use common::gpu;
use dermis::measure::profile::{MeasureOptions, Measurement, measure, measure_posed};
use dermis::measure::{MeasureError, Quantity};
use dermis::skin::profile::Profile;

fn ratios(m: &Measurement) -> [f64; 3] {
    [0, 1, 2].map(|c| m.sigma_u_mm[c] / m.sigma_v_mm[c])
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-30)
}

#[test]
fn stretch_maps_follow_a_morph_that_stretches_the_patch() {
    let ctx = gpu();
    let profile = Profile::skin();
    let morphed = MeasureOptions {
        morph_stretch_u: Some(2.0),
        ..MeasureOptions::default()
    };

    // One renderer: posed at 2×, then back at rest.
    let posed = measure_posed(&ctx, &profile, &morphed, &[1.0, 0.0]).unwrap();
    let (stretched, back) = (&posed[0], &posed[1]);
    assert!(rel(stretched.mm_per_texel_u, 0.1) < 1e-6);
    assert!(rel(stretched.mm_per_texel_v, 0.05) < 1e-6);
    let on = ratios(stretched);
    eprintln!("morphed 2×, stretch maps on: σu/σv = {on:.6?}");
    for (c, r) in on.iter().enumerate() {
        assert!(
            (r - 1.0).abs() < 0.02,
            "channel {c}: σu/σv = {r:.4} with the stretch maps on, after a morph to 2× along u; \
             ≈ 2 means the stretch maps were not redone from the deformed mesh"
        );
    }
    let err = stretched.energy_weighted_error(0.2, 8.0);
    assert!(
        err.iter().all(|&e| e < 0.03),
        "morphed patch, stretch maps on: error against R(r) {err:?}"
    );

    let off = measure(
        &ctx,
        &profile,
        &MeasureOptions {
            stretch: false,
            ..morphed.clone()
        },
    )
    .unwrap();
    let off = ratios(&off);
    eprintln!("morphed 2×, stretch maps off: σu/σv = {off:.6?}");
    for (c, r) in off.iter().enumerate() {
        // Without them the blur is as wide in texels along u and v, so twice as wide in mm along u.
        assert!(
            (1.8..=2.2).contains(r),
            "channel {c}: σu/σv = {r:.4} without the stretch maps should be ≈ 2"
        );
    }

    // Back at rest, the rigged patch measures as the unrigged one does today.
    let unrigged = measure(&ctx, &profile, &MeasureOptions::default()).unwrap();
    assert!(rel(back.mm_per_texel_u, unrigged.mm_per_texel_u) < 1e-9);
    eprintln!(
        "at rest: σu/σv = {:.4?}, unrigged {:.4?}",
        ratios(back),
        ratios(&unrigged)
    );
    for c in 0..3 {
        for (what, a, b) in [
            ("σu", back.sigma_u_mm[c], unrigged.sigma_u_mm[c]),
            ("σv", back.sigma_v_mm[c], unrigged.sigma_v_mm[c]),
            ("total", back.total[c], unrigged.total[c]),
            (
                "analytic total",
                back.analytic_total[c],
                unrigged.analytic_total[c],
            ),
        ] {
            eprintln!(
                "channel {c} {what}: at rest {a:.6}, unrigged {b:.6} (rel {:.2e})",
                rel(a, b)
            );
            assert!(
                rel(a, b) < 1e-3,
                "channel {c}: {what} back at rest {a} differs from the unrigged patch's {b}"
            );
        }
    }
}

/// The library says what was wrong as a typed error, in words without the command line's options
/// (`dermis measure-profile` puts those back: cli::measure_error).
#[test]
fn morph_stretch_rejects_what_it_cannot_measure() {
    let ctx = gpu();
    let profile = Profile::skin();
    let is = |e: &MeasureError, what: &str| {
        let text = e.to_string();
        assert!(!text.contains("--"), "{what}: {text}");
        eprintln!("{what}: {text}");
    };
    let e = measure(
        &ctx,
        &profile,
        &MeasureOptions {
            morph_stretch_u: Some(0.0),
            ..MeasureOptions::default()
        },
    )
    .unwrap_err();
    is(&e, "K = 0");
    assert!(matches!(
        e,
        MeasureError::OutOfRange {
            quantity: Quantity::MorphStretchU,
            ..
        }
    ));
    let e = measure(
        &ctx,
        &profile,
        &MeasureOptions {
            morph_stretch_u: Some(2.0),
            stretch_u: 2.0,
            ..MeasureOptions::default()
        },
    )
    .unwrap_err();
    is(&e, "with a UV stretch");
    assert!(matches!(e, MeasureError::MorphWithStretch));
    let e = measure(
        &ctx,
        &profile,
        &MeasureOptions {
            morph_stretch_u: Some(2.0),
            method: dermis::render::ScatterMethod::ScreenSpace,
            ..MeasureOptions::default()
        },
    )
    .unwrap_err();
    is(&e, "screen space");
    assert!(matches!(e, MeasureError::StretchInScreenSpace));
    let e = measure_posed(&ctx, &profile, &MeasureOptions::default(), &[1.0]).unwrap_err();
    is(&e, "posed without a morph");
    assert!(matches!(e, MeasureError::PosedWithoutMorph));
}
