//! The texture-space diffusion chain on the GPU (lavapipe in CI), measured against the analytic
//! profile: an impulse on a flat patch must come back as R(r), the stretch maps must keep the
//! spread round in mm on a stretched atlas, the blurs must keep energy, and a seam must not show.

use dermis::measure::profile::{MeasureOptions, measure};
mod common;

use common::gpu;
use dermis::render::{DebugView, RenderSettings, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::{Light, LightKind};
use dermis::scene::procedural::{flat_patch, uv_sphere};
use dermis::skin::profile::Profile;
use glam::Vec3;

/// A profile unlike the built-in one: four Gaussians, other variances, weights that do not sum
/// to 1, written as a file the way users write them.
fn other_profile() -> Profile {
    let text = r#"
name = "wax-like"
[[gaussian]]
variance_mm2 = 0.02
weight = [0.10, 0.30, 0.50]
[[gaussian]]
variance_mm2 = 0.25
weight = [0.20, 0.25, 0.20]
[[gaussian]]
variance_mm2 = 1.2
weight = [0.30, 0.15, 0.05]
[[gaussian]]
variance_mm2 = 4.0
weight = [0.25, 0.05, 0.0]
"#;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wax.toml");
    std::fs::write(&path, text).unwrap();
    Profile::load(&path).expect("the test profile loads")
}

fn check_profile(profile: &Profile) {
    let m = measure(&gpu(), profile, &MeasureOptions::default()).unwrap();
    common::assert_measurement_matches(&m, profile, 0.03, 0.02, "texture space");
}

#[test]
fn measured_profile_matches_the_builtin_skin_profile() {
    check_profile(&Profile::skin());
}

#[test]
fn measured_profile_matches_a_profile_written_by_the_test() {
    check_profile(&other_profile());
}

/// A live profile change (`SkinRenderer::set_profile`, what the viewer's physiology sliders do):
/// a renderer built with the built-in profile, then given the wax-like one, scatters with the
/// wax-like one as put on its chain (measured through the GPU chain within the bounds a freshly
/// built renderer is held to), no longer with the built-in one, and reports the error of putting
/// it there.
#[test]
fn a_swapped_profile_is_the_one_that_scatters() {
    let wax = other_profile();
    let (m, on_chain, error) = dermis::measure::profile::measure_after_swap(
        &gpu(),
        &Profile::skin(),
        &wax,
        &MeasureOptions::default(),
    )
    .unwrap();
    // The chain's Gaussians were chosen for the built-in profile: the wax-like one, of another
    // shape, is off on them, and the renderer says by how much. Checked here on a finer grid
    // (4000 cells on 0-16 mm against the fit's 384, whose 0.042 mm cells resolve the narrowest
    // Gaussian, σ = 0.08 mm, to about 2% of the error: measured 0.8%, 1.2%, 2.0%).
    let cells = 4000;
    let ours: Vec<f64> = (0..3)
        .map(|c| {
            let (mut num, mut den) = (0.0, 0.0);
            for k in 0..cells {
                let r = (k as f64 + 0.5) * 16.0 / cells as f64;
                let want = wax.eval(r)[c];
                num += r * (on_chain.eval(r)[c] - want).abs();
                den += r * want;
            }
            num / den
        })
        .collect();
    eprintln!(
        "wax-like profile put on the built-in profile's chain: error {error:?} (this test: {ours:?})"
    );
    for c in 0..3 {
        assert!(
            (error[c] - ours[c]).abs() < 0.03 * ours[c],
            "the reported error {error:?} is not the profile's own {ours:?}"
        );
    }
    common::assert_measurement_matches(&m, &on_chain, 0.03, 0.02, "after a swap");
    let skin = Profile::skin();
    let against_old = m.energy_weighted_error_against(0.2, 8.0, |r| skin.eval(r));
    assert!(
        against_old.iter().all(|&e| e > 0.1),
        "the swapped renderer still scatters like the built-in profile: {against_old:?}"
    );
}

#[test]
fn stretch_maps_keep_the_spread_round_on_a_stretched_atlas() {
    let ctx = gpu();
    let opts = MeasureOptions {
        stretch_u: 2.0,
        ..MeasureOptions::default()
    };
    let on = measure(&ctx, &Profile::skin(), &opts).unwrap();
    let off = measure(
        &ctx,
        &Profile::skin(),
        &MeasureOptions {
            stretch: false,
            ..opts.clone()
        },
    )
    .unwrap();
    for c in 0..3 {
        let ratio_on = on.sigma_u_mm[c] / on.sigma_v_mm[c];
        let ratio_off = off.sigma_u_mm[c] / off.sigma_v_mm[c];
        eprintln!("channel {c}: σu/σv with stretch {ratio_on:.4}, without {ratio_off:.4}");
        assert!(
            (ratio_on - 1.0).abs() < 0.03,
            "channel {c}: with stretch maps σu/σv = {ratio_on:.4}"
        );
        // Without them the blur is as wide in texels along u and v, so twice as wide in mm along u.
        assert!(
            ratio_off > 1.5,
            "channel {c}: without stretch maps σu/σv = {ratio_off:.4} should be ≈ 2"
        );
    }
    let err = on.energy_weighted_error(0.2, 8.0);
    assert!(
        err.iter().all(|&e| e < 0.03),
        "stretched patch with stretch maps: error {err:?}"
    );
}

#[test]
fn blurs_keep_the_irradiance_energy() {
    // A narrow spot on a white flat patch, far from the patch's borders: with albedo 1, mix 0 and
    // no specular, Σ wᵢ·Gaussianᵢ over the atlas must hold the irradiance's total (weights sum to 1).
    let ctx = gpu();
    let n = 512;
    let model = flat_patch(0.05 * n as f32, 8, 1.0);
    let settings = RenderSettings {
        width: 16,
        height: 16,
        irradiance_size: n,
        shadow_size: 256,
        mix: 0.0,
        specular: false,
        mm_per_unit: 1.0,
        ambient_sky: [0.0; 3],
        ambient_ground: [0.0; 3],
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).unwrap();
    let spot = Light {
        kind: LightKind::Spot {
            position: Vec3::new(0.0, 0.0, 50.0),
            target: Vec3::ZERO,
            cone_deg: 6.0,
        },
        color: [1.0; 3],
        intensity: 1.0,
        casts_shadow: false,
    };
    let camera = Camera::framing(Vec3::splat(-13.0), Vec3::splat(13.0), 1.0);
    let sum = r.diffuse_atlas(&ctx, &camera, &[spot]).unwrap();
    let (irr, _) = dermis::gpu::readback::read_texture_f32(&ctx, &r.irradiance().output).unwrap();
    for c in 0..3 {
        let before: f64 = irr.chunks_exact(4).map(|t| t[c] as f64).sum();
        let after: f64 = sum.chunks_exact(4).map(|t| t[c] as f64).sum();
        eprintln!("channel {c}: irradiance total {before:.3}, after the chain {after:.3}");
        assert!(
            before > 100.0,
            "the spot lit too little of the patch: {before}"
        );
        assert!(
            (after - before).abs() < 0.01 * before,
            "channel {c}: {after} vs {before}"
        );
    }
}

#[test]
fn a_uniformly_lit_sphere_shows_no_seam() {
    // White sphere, camera looking straight at the seam (−Z). Lit uniformly (hemisphere light),
    // then also by a directional light across the seam so that brightness varies smoothly there:
    // every pixel across the seam must be within 2% of its neighbours' mean in both.
    let ctx = gpu();
    let radius = 30.0;
    let model = uv_sphere(radius, 96, 48);
    let (w, h) = (256u32, 256u32);
    let settings = RenderSettings {
        width: w,
        height: h,
        irradiance_size: 512,
        shadow_size: 256,
        specular: false,
        mm_per_unit: 1.0,
        ambient_sky: [0.6; 3],
        ambient_ground: [0.6; 3],
        background: [0.0; 3],
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).unwrap();
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, -4.0 * radius),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 30.0,
        near: radius,
        far: 8.0 * radius,
    };
    let across = Light {
        kind: LightKind::Directional {
            from: Vec3::new(0.7, 0.2, -1.0).normalize(),
        },
        color: [1.0; 3],
        intensity: 1.5,
        casts_shadow: true,
    };
    for lights in [vec![], vec![across]] {
        let img = r
            .render_image(&ctx, &camera, &lights, DebugView::Final)
            .unwrap();
        let lum = |x: u32, y: u32| {
            let k = ((y * w + x) * 4) as usize;
            0.2126 * img[k] as f64 + 0.7152 * img[k + 1] as f64 + 0.0722 * img[k + 2] as f64
        };
        let (cx, cy) = (w / 2, h / 2);
        assert!(
            lum(cx, cy) > 60.0,
            "the sphere is not lit at the centre: {}",
            lum(cx, cy)
        );
        let mut worst = 0.0f64;
        for y in (cy - 40..=cy + 40).step_by(4) {
            for x in cx - 12..=cx + 12 {
                let neighbours = 0.5 * (lum(x - 3, y) + lum(x + 3, y));
                let dev = (lum(x, y) - neighbours).abs() / neighbours;
                worst = worst.max(dev);
            }
        }
        eprintln!("largest deviation across the seam: {:.3}%", worst * 100.0);
        assert!(
            worst < 0.02,
            "a seam shows: a pixel differs by {:.2}% from its neighbours",
            worst * 100.0
        );
    }
}
