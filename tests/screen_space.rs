//! Screen-space scattering (`--method ssss`) against the profile it stands for: the impulse
//! response on a flat patch seen head-on and tilted, energy, and the rule that keeps light from
//! crossing a step in depth.

mod common;

use common::gpu;
use dermis::measure::profile::{
    MeasureOptions, measure, patch_camera, screen_space_impulse_settings,
};
use dermis::render::{ScatterMethod, SkinRenderer};
use dermis::scene::mesh::Model;
use dermis::scene::procedural::flat_patch;
use dermis::skin::profile::Profile;

fn screen_space(tilt_deg: f32, size: u32) -> MeasureOptions {
    MeasureOptions {
        method: ScatterMethod::ScreenSpace,
        tilt_deg,
        size,
        ..MeasureOptions::default()
    }
}

/// Head-on the screen-space chain is the profile: within 1% energy-weighted error per channel
/// from 0.2 to 8 mm and within 1% in total energy (measured on lavapipe: 0.34 / 0.21 / 0.17% and
/// totals 0.997 / 0.998 / 0.999 of R's).
#[test]
fn flat_patch_head_on_matches_the_profile() {
    let ctx = gpu();
    let profile = Profile::skin();
    let m = measure(&ctx, &profile, &screen_space(0.0, 512)).unwrap();
    common::assert_measurement_matches(&m, &profile, 0.01, 0.01, "screen space, head-on");
    for c in 0..3 {
        let ratio = m.sigma_u_mm[c] / m.sigma_v_mm[c];
        assert!(
            (ratio - 1.0).abs() < 0.01,
            "channel {c}: σx/σy = {ratio:.4}"
        );
    }
}

/// Tilted 60°, a pixel covers twice as many mm of surface along the tilt: the slope correction
/// must keep the spread round in mm of surface (without it σ along the tilt would be doubled).
#[test]
fn tilted_patch_keeps_the_spread_round_in_mm() {
    let ctx = gpu();
    let m = measure(&ctx, &Profile::skin(), &screen_space(60.0, 512)).unwrap();
    let err = m.energy_weighted_error(0.2, 8.0);
    eprintln!(
        "ssss tilted 60°: error {err:?}, σx {:?}, σy {:?}, mm/px {} × {}",
        m.sigma_u_mm, m.sigma_v_mm, m.mm_per_texel_u, m.mm_per_texel_v
    );
    assert!(
        m.mm_per_texel_v > 1.8 * m.mm_per_texel_u,
        "the tilt should stretch a pixel along y: {} vs {}",
        m.mm_per_texel_v,
        m.mm_per_texel_u
    );
    for c in 0..3 {
        let ratio = m.sigma_u_mm[c] / m.sigma_v_mm[c];
        assert!(
            (ratio - 1.0).abs() < 0.03,
            "channel {c}: σx/σy = {ratio:.4}"
        );
        assert!(
            err[c] < 0.02,
            "channel {c}: energy-weighted error {:.4}",
            err[c]
        );
    }
}

/// A profile that is not skin (written by the test) goes through unchanged.
#[test]
fn another_profile_matches_too() {
    let ctx = gpu();
    let profile = Profile::from_toml_str(
        r#"
name = "test-two"
[[gaussian]]
variance_mm2 = 0.05
weight = [0.3, 0.5, 0.7]
[[gaussian]]
variance_mm2 = 1.5
weight = [0.6, 0.3, 0.1]
"#,
        "test profile",
    )
    .unwrap();
    let m = measure(&ctx, &profile, &screen_space(0.0, 384)).unwrap();
    common::assert_measurement_matches(&m, &profile, 0.01, 0.01, "screen space");
}

/// Two surfaces that only look adjacent: a patch at z = 0 over the left half of the image, a
/// second 10 mm behind it. Light put into the front patch 0.5 mm from its edge must stay on it
/// (the blurs follow the surface), though half the red profile's reach lies across the edge.
#[test]
fn light_does_not_cross_a_step_in_depth() {
    let ctx = gpu();
    let n = 256u32;
    let mm_per_px = 0.05f32;
    let mut front = flat_patch(20.0, 4, 1.0);
    for v in &mut front.primitives[0].vertices {
        v.position[0] -= 10.0;
    }
    let mut back = flat_patch(60.0, 4, 1.0);
    for v in &mut back.primitives[0].vertices {
        v.position[2] -= 10.0;
    }
    let mut model: Model = front.clone();
    model.primitives.extend(back.primitives);
    let camera = patch_camera(mm_per_px, n, 0.0);
    let distance = camera.eye.z;
    let settings = screen_space_impulse_settings(n);
    let profile = Profile::skin();
    let mut r = SkinRenderer::new(&ctx, &model, &profile, settings).unwrap();
    // Column 117's centre is 0.525 mm left of the front patch's edge (between columns 127, 128).
    let pixel = [117, n / 2];
    let value = 1.0 / (mm_per_px * mm_per_px);
    let (scattered, depth) = r
        .screen_space_scattered(&ctx, &camera, &[], Some((pixel, value)))
        .unwrap();
    let front_depth = depth[(pixel[1] * n + pixel[0]) as usize];
    assert!(
        (front_depth - distance).abs() < 0.01 * distance,
        "front depth {front_depth}"
    );
    let (mut on_front, mut on_back) = ([0.0f64; 3], [0.0f64; 3]);
    let area = (mm_per_px * mm_per_px) as f64;
    for (k, d) in depth.iter().enumerate() {
        let sum = if (d - front_depth).abs() < 1.0 {
            &mut on_front
        } else {
            &mut on_back
        };
        for c in 0..3 {
            sum[c] += scattered[4 * k + c] as f64 * area;
        }
    }
    eprintln!("energy on the front patch {on_front:?}, behind the step {on_back:?}");
    for c in 0..3 {
        let total = on_front[c] + on_back[c];
        assert!(
            on_back[c] < 0.01 * total,
            "channel {c}: {:.4} of the light crossed a 10 mm step",
            on_back[c] / total
        );
        // Energy is kept: what would have crossed stays on the front patch.
        let expected = profile.total()[c];
        assert!(
            (total - expected).abs() < 0.02 * expected,
            "channel {c}: total {total:.4} vs {expected:.4}"
        );
    }
}

/// The blurs' layers carry each pixel's depth code beside its light, and the taps tell skin from
/// background by it: after the camera moves, no pixel may keep what an earlier frame left there
/// (skin's code where the background now shows), in the frame or in a debug view of a Gaussian
/// (unpacked from its layer). Both must be what a renderer that never saw the first view draws,
/// to the byte.
#[test]
fn a_moved_camera_leaves_nothing_of_the_last_view() {
    use dermis::render::{DebugView, RenderSettings};
    use dermis::scene::camera::Camera;
    use dermis::scene::light::Light;
    use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
    let ctx = gpu();
    let model = builtin_head(HeadDetail::COARSE);
    let settings = RenderSettings {
        width: 256,
        height: 256,
        irradiance_size: 512,
        shadow_size: 256,
        mm_per_unit: HEAD_MM_PER_UNIT,
        method: ScatterMethod::ScreenSpace,
        ..RenderSettings::default()
    };
    let (min, max) = dermis::render::model_bounds(&model);
    let first = Camera::framing(min, max, 1.0);
    // A third of the head's width to the side: much of the first view's skin is background now.
    let shift = glam::Vec3::X * (max.x - min.x) / 3.0;
    let moved = Camera {
        eye: first.eye + shift,
        target: first.target + shift,
        ..first
    };
    let lights = [Light::default_key()];
    let profile = Profile::skin();
    for view in [
        DebugView::Final,
        DebugView::Gaussian(1),
        DebugView::Gaussian(6),
    ] {
        let mut fresh = SkinRenderer::new(&ctx, &model, &profile, settings.clone()).unwrap();
        let expected = fresh.render_image(&ctx, &moved, &lights, view).unwrap();
        let mut r = SkinRenderer::new(&ctx, &model, &profile, settings.clone()).unwrap();
        r.render_image(&ctx, &first, &lights, DebugView::Final)
            .unwrap();
        let got = r.render_image(&ctx, &moved, &lights, view).unwrap();
        let differing = expected
            .chunks_exact(4)
            .zip(got.chunks_exact(4))
            .filter(|(a, b)| a != b)
            .count();
        // Pixels unlike the corner's (the background).
        let lit = expected
            .chunks_exact(4)
            .filter(|p| p[..3] != expected[..3])
            .count();
        eprintln!("{view:?}: {lit} pixels lit, {differing} differ");
        assert!(lit > 256 * 256 / 20, "{view:?}: only {lit} pixels lit");
        assert_eq!(differing, 0, "{view:?}: {differing} pixels differ");
    }
}

/// Screen space's blurs with their taps spaced by their sources' widths (`BlurTaps::Strided`:
/// at 0.05 mm a pixel Gaussian 6's taps are 12 pixels apart) against the unit taps: the measured
/// profile differs by at most 0.05% per channel head-on and tilted 60° (energy-weighted over
/// 0.2–8 mm, lavapipe, at the default 10⁻⁴: 0.025 / 0.015 / 0.019% head-on, 0.045 / 0.039 /
/// 0.013% tilted; bound 0.1%), and its error against R(r) is no larger than the unit taps' but
/// for rounding (0.017 / 0.021 / 0.019% against 0.034 / 0.027 / 0.035% head-on, 0.313 / 0.350 /
/// 0.671% against 0.333 / 0.347 / 0.669% tilted; bound: the unit taps' plus 0.005%).
#[test]
fn strided_taps_keep_the_screen_space_profile() {
    use dermis::render::gaussian_chain::BlurTaps;
    let ctx = gpu();
    let profile = Profile::skin();
    let strided = BlurTaps::Strided {
        texel_radius: BlurTaps::AUTO_TEXEL_RADIUS,
        tolerance_digits: BlurTaps::STRIDE_TOLERANCE_DIGITS,
    };
    let unit_taps = BlurTaps::Columns {
        texel_radius: BlurTaps::AUTO_TEXEL_RADIUS,
    };
    for tilt in [0.0, 60.0] {
        let at = |blur_taps| {
            let opts = MeasureOptions {
                blur_taps,
                ..screen_space(tilt, 512)
            };
            measure(&ctx, &profile, &opts).unwrap()
        };
        let (unit, apart) = (at(unit_taps), at(strided));
        let (e_unit, e_apart) = (
            unit.energy_weighted_error(0.2, 8.0),
            apart.energy_weighted_error(0.2, 8.0),
        );
        for c in 0..3 {
            let d = common::profile_difference(&unit, &apart, c);
            eprintln!(
                "tilt {tilt}°, channel {c}: strided against unit taps {:.3}%; against R {:.3}% (unit {:.3}%)",
                100.0 * d,
                100.0 * e_apart[c],
                100.0 * e_unit[c]
            );
            assert!(d < 1e-3, "tilt {tilt}°, channel {c}: {d}");
            assert!(
                e_apart[c] < e_unit[c] + 5e-5,
                "tilt {tilt}°, channel {c}: error {} against the unit taps' {}",
                e_apart[c],
                e_unit[c]
            );
        }
    }
}
