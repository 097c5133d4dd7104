//! Translucent shadow maps on the GPU, for both methods: the light through a slab follows Σ wᵢ·exp(−d²/(2vᵢ)) of the
//! profile used, a front-lit slab passes nothing through, and back-lit ears glow red.

mod common;

use common::golden::{DEFAULT_FLIP_THRESHOLD, assert_golden};
use common::gpu;
use dermis::gpu::GpuContext;
use dermis::measure::transmission::{
    MULTIPOLE_SLABS_MM, SKIN1_METHOD_OVER_MULTIPOLE, compare_with_multipole, measure_transmission,
};
use dermis::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::mesh::Model;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head, head_landmarks};
use dermis::skin::dipole::Medium;
use dermis::skin::profile::Profile;
use glam::Vec3;

fn test_profile() -> Profile {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("thin.toml");
    std::fs::write(
        &path,
        "name = \"translucent\"\n\
         [[gaussian]]\nvariance_mm2 = 0.05\nweight = [0.2, 0.4, 0.5]\n\
         [[gaussian]]\nvariance_mm2 = 0.8\nweight = [0.3, 0.3, 0.2]\n\
         [[gaussian]]\nvariance_mm2 = 3.0\nweight = [0.3, 0.2, 0.1]\n\
         [[gaussian]]\nvariance_mm2 = 12.0\nweight = [0.2, 0.1, 0.0]\n",
    )
    .unwrap();
    Profile::load(&path).unwrap()
}

/// Both methods take the light through the slab from the same translucent shadow maps.
fn check_slabs(profile: &Profile) {
    let ctx = gpu();
    for (method, d) in ScatterMethod::ALL
        .into_iter()
        .flat_map(|m| [0.5f32, 1.0, 2.0, 4.0].map(|d| (m, d)))
    {
        let row = measure_transmission(&ctx, profile, d, 512, false, method).unwrap();
        for c in 0..3 {
            let (m, a) = (row.measured[c], row.analytic[c]);
            let ok = if a < 0.04 {
                (m - a).abs() <= 0.002
            } else {
                (m - a).abs() <= 0.05 * a
            };
            assert!(
                ok,
                "{method}, {} d = {d} mm channel {c}: measured {m:.5}, Σ wᵢ exp(−d²/2vᵢ) = {a:.5}",
                profile.name
            );
        }
        eprintln!(
            "{method}, {} d = {d}: {:?} vs {:?}",
            profile.name, row.measured, row.analytic
        );
    }
}

#[test]
fn slab_transmission_follows_the_builtin_profile() {
    check_slabs(&Profile::skin());
}

#[test]
fn slab_transmission_follows_a_profile_written_by_the_test() {
    check_slabs(&test_profile());
}

/// The light the GPU takes through slabs of skin1, against the thin-slab multipole's total
/// transmittance of the medium skin1 was fitted to (docs/ACCURACY.md, "Translucency against the
/// multipole"): the documented share of it wherever the multipole holds (d ≥ 1/σt′), within 1%.
/// Measured on lavapipe: within 0.2% of the table in every such slab and channel (blue at 4 mm,
/// 2.5e-4 of the light, included). Variances wrong by 2× would move these ratios by 28 to 600%.
#[test]
fn slab_transmission_is_the_documented_share_of_the_multipoles() {
    let ctx = gpu();
    let skin1 = Profile::preset("skin1").unwrap();
    let rows: Vec<_> = MULTIPOLE_SLABS_MM
        .iter()
        .map(|&d| {
            measure_transmission(
                &ctx,
                &skin1,
                d as f32,
                512,
                false,
                ScatterMethod::TextureSpace,
            )
            .unwrap()
        })
        .collect();
    let compared = compare_with_multipole(&rows, &Medium::skin1());
    for (row, doc) in compared.iter().zip(SKIN1_METHOD_OVER_MULTIPOLE) {
        for (c, &doc) in doc.iter().enumerate() {
            eprintln!(
                "d = {} mm channel {c}: measured {:.5}, formula {:.5}, multipole {:.5}, measured/multipole {:.4} (table {:.4})",
                row.thickness_mm,
                row.measured[c],
                row.method[c],
                row.multipole[c],
                row.measured[c] / row.multipole[c],
                doc
            );
            assert_eq!(row.multipole_valid[c], !doc.is_nan());
            if doc.is_nan() {
                continue;
            }
            let gap = (row.measured[c] / row.multipole[c] / doc - 1.0).abs();
            assert!(
                gap <= 0.01,
                "d = {} mm channel {c}: measured/multipole {:.4}, documented {:.4}",
                row.thickness_mm,
                row.measured[c] / row.multipole[c],
                doc
            );
        }
    }
}

#[test]
fn a_front_lit_slab_transmits_nothing() {
    let ctx = gpu();
    for method in ScatterMethod::ALL {
        let row = measure_transmission(&ctx, &Profile::skin(), 1.0, 512, true, method).unwrap();
        assert!(
            row.measured.iter().all(|&m| m.abs() < 1e-6),
            "{method}: front-lit slab transmitted {:?}",
            row.measured
        );
    }
}

const W: u32 = 320;
const H: u32 = 240;

fn render_backlit(
    ctx: &GpuContext,
    model: &Model,
    mm_per_unit: f32,
    tsm: bool,
    method: ScatterMethod,
) -> (Vec<u8>, Camera) {
    let (min, max) = dermis::render::model_bounds(model);
    let camera = Camera::framing(min, max, W as f32 / H as f32);
    let settings = RenderSettings {
        width: W,
        height: H,
        irradiance_size: 512,
        shadow_size: 512,
        tsm,
        mm_per_unit,
        method,
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(ctx, model, &Profile::skin(), settings).unwrap();
    (
        r.render_image(ctx, &camera, &Light::preset("backlit"), DebugView::Final)
            .unwrap(),
        camera,
    )
}

#[test]
fn backlit_ears_glow_red_with_translucent_shadow_maps() {
    check_backlit_ears(ScatterMethod::TextureSpace, "builtin-head-backlit");
}

/// Screen-space scattering takes the light through the ear from the same translucent shadow
/// maps, with the unblurred irradiance where it entered (the atlas Gaussians are not there).
#[test]
fn backlit_ears_glow_red_with_screen_space_scattering() {
    check_backlit_ears(ScatterMethod::ScreenSpace, "builtin-head-backlit-ssss");
}

fn check_backlit_ears(method: ScatterMethod, golden: &str) {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let (on, camera) = render_backlit(&ctx, &head, HEAD_MM_PER_UNIT, true, method);
    let (off, _) = render_backlit(&ctx, &head, HEAD_MM_PER_UNIT, false, method);
    // The +X ear faces the default camera; its centre, in model units, projected to a pixel.
    let ear = Vec3::from(head_landmarks().ear_centre) / HEAD_MM_PER_UNIT;
    let clip = camera.view_projection(W as f32 / H as f32) * ear.extend(1.0);
    let (px, py) = (
        ((clip.x / clip.w) * 0.5 + 0.5) * W as f32,
        (0.5 - (clip.y / clip.w) * 0.5) * H as f32,
    );
    // The ear's neighbourhood (±14 px, about ±2.5 cm): the rim and helix, where the light crosses
    // the least skin, light up.
    let mean = |img: &[u8]| {
        let mut sum = [0.0f64; 3];
        let mut n = 0.0;
        for y in (py as i32 - 14)..=(py as i32 + 14) {
            for x in (px as i32 - 14)..=(px as i32 + 14) {
                let k = ((y as u32 * W + x as u32) * 4) as usize;
                for c in 0..3 {
                    sum[c] += img[k + c] as f64;
                }
                n += 1.0;
            }
        }
        sum.map(|v| v / n)
    };
    let (m_on, m_off) = (mean(&on), mean(&off));
    eprintln!("{method}: ear at pixel ({px:.0}, {py:.0}): with TSM {m_on:?}, without {m_off:?}");
    // Measured: red +14.1, green +0.3 (sRGB levels, mean over the window).
    let (dr, dg) = (m_on[0] - m_off[0], m_on[1] - m_off[1]);
    assert!(
        dr > 5.0,
        "ear not brighter with TSM: red {:.1} vs {:.1}",
        m_on[0],
        m_off[0]
    );
    assert!(
        dr > 3.0 * dg.max(0.0),
        "the light through the ear is not red: red +{dr:.2}, green +{dg:.2}"
    );
    let (rg_on, rg_off) = (m_on[0] / m_on[1].max(1.0), m_off[0] / m_off[1].max(1.0));
    assert!(
        rg_on > 1.03 * rg_off,
        "ear not redder with TSM: R/G {rg_on:.3} vs {rg_off:.3}"
    );
    assert_golden(golden, W, H, &on, DEFAULT_FLIP_THRESHOLD);
}

#[test]
fn backlit_lee_perry_smith_head() {
    let ctx = gpu();
    let model = common::lee_perry_smith();
    let (on, _) = render_backlit(
        &ctx,
        &model,
        common::LPS_MM_PER_UNIT,
        true,
        ScatterMethod::TextureSpace,
    );
    let (off, _) = render_backlit(
        &ctx,
        &model,
        common::LPS_MM_PER_UNIT,
        false,
        ScatterMethod::TextureSpace,
    );
    // Somewhere (the ears) light comes through: total red rises, and more than green does.
    let sum = |img: &[u8], c: usize| img.chunks_exact(4).map(|p| p[c] as f64).sum::<f64>();
    let (dr, dg) = (sum(&on, 0) - sum(&off, 0), sum(&on, 1) - sum(&off, 1));
    eprintln!("Lee Perry-Smith back-lit: red +{dr:.0}, green +{dg:.0}");
    assert!(
        dr > 2000.0 && dr > 2.0 * dg.max(0.0),
        "no red light through the head: red +{dr:.0}, green +{dg:.0}"
    );
    assert_golden("lee-perry-smith-backlit", W, H, &on, DEFAULT_FLIP_THRESHOLD);
}
