//! Golden images of moving models (issue 15): the built-in head at rest and smiling with its jaw
//! open, and the skinned CesiumMan at two moments of its walk, all through the GPU's deformation
//! (mean FLIP under `DEFAULT_FLIP_THRESHOLD`; re-bless with `DERMIS_BLESS=1`). Each pair is also
//! compared with itself: the two images of a pair differ by more than the threshold, so a golden
//! cannot pass for the wrong pose.

mod common;

use common::golden::{DEFAULT_FLIP_THRESHOLD, assert_golden};
use dermis::gpu::GpuContext;
use dermis::render::{DebugView, RenderSettings, SkinRenderer};
use dermis::scene::animation::Pose;
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::mesh::Model;
use dermis::skin::profile::Profile;

const W: u32 = 320;
const H: u32 = 320;

fn settings(mm_per_unit: f32) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        irradiance_size: 512,
        shadow_size: 512,
        mm_per_unit,
        ..RenderSettings::default()
    }
}

/// Renders `model` in each pose with one renderer and camera.
fn render_poses(
    ctx: &GpuContext,
    model: &Model,
    s: RenderSettings,
    camera: &Camera,
    poses: &[Pose],
) -> Vec<Vec<u8>> {
    let mut r = SkinRenderer::new(ctx, model, &Profile::skin(), s).unwrap();
    let lights = [Light::default_key()];
    poses
        .iter()
        .map(|p| {
            assert!(r.set_pose(ctx, p), "{}: nothing moves", model.name);
            r.render_image(ctx, camera, &lights, DebugView::Final)
                .unwrap()
        })
        .collect()
}

fn mean_flip(a: &[u8], b: &[u8]) -> f32 {
    common::golden::mean_flip(W, H, a, b)
}

#[test]
fn builtin_head_at_rest_and_smiling() {
    let ctx = common::gpu();
    let model =
        dermis::scene::procedural::builtin_head(dermis::scene::procedural::HeadDetail::COARSE);
    let rig = model.rig.as_deref().unwrap();
    let rest = rig.rest_pose();
    let mut smile = rig.rest_pose();
    rig.set_morph(&mut smile, "smile", 1.0).unwrap();
    rig.set_morph(&mut smile, "jaw_open", 0.6).unwrap();
    let s = settings(dermis::scene::procedural::HEAD_MM_PER_UNIT);
    // Close on the mouth, from the front and a little to the side (about 0.3 mm a pixel).
    let lip = glam::Vec3::from(dermis::scene::procedural::head_landmarks().lower_lip)
        / dermis::scene::procedural::HEAD_MM_PER_UNIT;
    let (min, max) = dermis::render::model_bounds(&model);
    let mut camera = Camera::framing(min, max, 1.0);
    camera.target = lip + glam::Vec3::new(0.0, 0.15, 0.0);
    camera.eye = camera.target + glam::Vec3::new(0.9, 0.2, 2.6);
    camera.fov_y_deg = 20.0;
    let images = render_poses(&ctx, &model, s, &camera, &[rest, smile]);
    assert_golden(
        "builtin-head-rest-face",
        W,
        H,
        &images[0],
        DEFAULT_FLIP_THRESHOLD,
    );
    assert_golden(
        "builtin-head-smiling",
        W,
        H,
        &images[1],
        DEFAULT_FLIP_THRESHOLD,
    );
    let between = mean_flip(&images[0], &images[1]);
    eprintln!("rest against smiling: mean FLIP {between:.4}");
    assert!(
        between > 2.0 * DEFAULT_FLIP_THRESHOLD,
        "the smile changes the image by only {between:.4} mean FLIP"
    );
}

#[test]
fn cesium_man_at_two_moments_of_its_walk() {
    let ctx = common::gpu();
    let path = common::gltf_sample("CesiumMan/glTF-Binary/CesiumMan.glb");
    let model = dermis::scene::load::load_model(&path, &Default::default()).unwrap();
    let rig = model.rig.as_deref().expect("CesiumMan is skinned");
    let poses: Vec<Pose> = [0.3f32, 1.2]
        .iter()
        .map(|&t| {
            let mut p = rig.rest_pose();
            rig.sample(0, rig.wrap_time(0, t, false), &mut p);
            p
        })
        .collect();
    let (min, max) = dermis::render::model_bounds(&model);
    let camera = Camera::framing(min, max, 1.0);
    let images = render_poses(&ctx, &model, settings(1000.0), &camera, &poses);
    let between = mean_flip(&images[0], &images[1]);
    eprintln!("CesiumMan 0.3 s against 1.2 s: mean FLIP {between:.4}");
    assert!(
        between > 1.5 * DEFAULT_FLIP_THRESHOLD,
        "two moments of the walk differ by only {between:.4} mean FLIP"
    );
    assert_golden("cesium-man-0.3s", W, H, &images[0], DEFAULT_FLIP_THRESHOLD);
    assert_golden("cesium-man-1.2s", W, H, &images[1], DEFAULT_FLIP_THRESHOLD);
}
