//! The visibility buffer rasterised in compute (`--visibility compute`) against the thin raster
//! pass it replaces, both under the compute composite: the buffers value by value (which triangle
//! of which draw each pixel sees), then the images they shade. The built-in head (skin, and the
//! eyes and teeth whose back faces are culled) with both methods, and the scan.
//!
//! The two rasterisers decide coverage differently only where a pixel centre lies on or within
//! float rounding of an edge: the raster pipeline snaps corners to sub-pixel fixed point and
//! breaks ties by the top-left rule, the compute one evaluates the edges in float and gives a
//! centre exactly on an edge to the larger value. Such pixels see one of two neighbouring
//! triangles, which share the edge, so the shading barely moves. The last tests show that the
//! bounds catch a real change (the camera turned a tenth of a degree) and that frames the
//! compute rasteriser cannot draw (the near plane cutting the model) go to the raster pass.

mod common;

use common::compare::{hdr_difference, model_flip};
use common::gpu;
use dermis::gpu::GpuContext;
use dermis::gpu::readback::read_layer_bytes;
use dermis::render::{
    CompositeMode, DebugView, RenderSettings, ScatterMethod, SkinRenderer, VisibilityMode,
};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::mesh::Model;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

const W: u32 = 320;
const H: u32 = 240;
/// Of the pixels either buffer covers, the share whose values may differ. Measured on lavapipe:
/// 0.43% on the built-in head (56 of 12,922 pixels: 119,104 triangles, so many edges a pixel),
/// 0.053% on the scan; the bound is three times the worst. The camera turned 0.1° moves 21%.
const VALUE_SHARE: f64 = 0.013;
/// The linear images: mean difference over mean value, and the share of pixels more than 1%
/// apart (measured at most 0.016% and 0.054%, the built-in head's silhouette pixels that one
/// rasteriser gave the background); bounds three times. Final images: mean FLIP over the model
/// (measured at most 0.0005) within issue 17's bound.
const HDR_BOUND: f64 = 5e-4;
const FAR_BOUND: f64 = 1.6e-3;
const FLIP_BOUND: f32 = 0.01;

struct Frame {
    image: Vec<u8>,
    linear: Vec<f32>,
    values: Vec<u32>,
}

fn settings(mm_per_unit: f32, method: ScatterMethod, visibility: VisibilityMode) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        irradiance_size: 512,
        shadow_size: 512,
        mm_per_unit,
        method,
        composite: CompositeMode::Compute,
        visibility,
        ..RenderSettings::default()
    }
}

fn render(ctx: &GpuContext, model: &Model, settings: RenderSettings, camera: &Camera) -> Frame {
    let visibility = settings.visibility;
    let mut r = SkinRenderer::new(ctx, model, &Profile::skin(), settings).unwrap();
    assert!(
        r.composite_in_compute(),
        "adapter {} cannot shade through a visibility buffer (no primitive indices)",
        ctx.describe()
    );
    let image = r
        .render_image(ctx, camera, &[Light::default_key()], DebugView::Final)
        .unwrap();
    assert_eq!(
        r.visibility_in_compute(),
        visibility == VisibilityMode::Compute,
        "the visibility buffer was not made as asked ({visibility})"
    );
    let (linear, _) = dermis::gpu::readback::read_texture_f32(ctx, r.hdr_texture()).unwrap();
    let texture = r.visibility_buffer().expect("a visibility buffer");
    let values = bytemuck::pod_collect_to_vec(&read_layer_bytes(ctx, texture, 0).unwrap());
    Frame {
        image,
        linear,
        values,
    }
}

/// Of the pixels either buffer covers: how many, and the share whose values differ.
fn value_difference(a: &[u32], b: &[u32]) -> (usize, f64) {
    assert_eq!(a.len(), b.len());
    let covered = a.iter().zip(b).filter(|(x, y)| **x != 0 || **y != 0);
    let (n, off) = covered.fold((0usize, 0usize), |(n, off), (x, y)| {
        (n + 1, off + (x != y) as usize)
    });
    (n, off as f64 / n.max(1) as f64)
}

fn framing(model: &Model) -> Camera {
    let (min, max) = dermis::render::model_bounds(model);
    Camera::framing(min, max, W as f32 / H as f32)
}

/// Both rasterisers on `model`; the differences (values, linear, far, FLIP), printed.
fn compare(
    ctx: &GpuContext,
    label: &str,
    model: &Model,
    mm: f32,
    method: ScatterMethod,
    camera: &Camera,
) -> (f64, f64, f64, f32) {
    let raster = render(
        ctx,
        model,
        settings(mm, method, VisibilityMode::Raster),
        camera,
    );
    let compute = render(
        ctx,
        model,
        settings(mm, method, VisibilityMode::Compute),
        camera,
    );
    let (covered, values) = value_difference(&raster.values, &compute.values);
    let (linear, far) = hdr_difference(&raster.linear, &compute.linear);
    let flip = model_flip(W, H, &raster.image, &compute.image);
    eprintln!(
        "{label}: {covered} pixels covered, {:.3}% of values differ; linear image {:.4}% apart, \
         {:.3}% of pixels over 1%; mean FLIP {flip:.5}",
        values * 100.0,
        linear * 100.0,
        far * 100.0
    );
    assert!(
        covered > 10_000,
        "{label}: {covered} pixels covered: nothing drawn"
    );
    (values, linear, far, flip)
}

fn assert_within(label: &str, (values, linear, far, flip): (f64, f64, f64, f32)) {
    assert!(
        values <= VALUE_SHARE,
        "{label}: {:.3}% of the visibility values differ (bound {:.3}%)",
        values * 100.0,
        VALUE_SHARE * 100.0
    );
    assert!(
        linear <= HDR_BOUND && far <= FAR_BOUND,
        "{label}: linear images {:.4}% apart, {:.3}% of pixels over 1% (bounds {:.4}%, {:.3}%)",
        linear * 100.0,
        far * 100.0,
        HDR_BOUND * 100.0,
        FAR_BOUND * 100.0
    );
    assert!(
        flip <= FLIP_BOUND,
        "{label}: mean FLIP {flip:.5} over the model (bound {FLIP_BOUND})"
    );
}

#[test]
fn compute_visibility_matches_the_raster_pass() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let camera = framing(&head);
    for method in [ScatterMethod::TextureSpace, ScatterMethod::ScreenSpace] {
        let label = format!("built-in head, {}", method.key());
        let d = compare(&ctx, &label, &head, HEAD_MM_PER_UNIT, method, &camera);
        assert_within(&label, d);
    }
    let scan = common::lee_perry_smith();
    let camera = framing(&scan);
    let label = "Lee Perry-Smith, tsd";
    let d = compare(
        &ctx,
        label,
        &scan,
        common::LPS_MM_PER_UNIT,
        ScatterMethod::TextureSpace,
        &camera,
    );
    assert_within(label, d);
}

#[test]
fn the_bounds_catch_the_camera_turned_a_tenth_of_a_degree() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let camera = framing(&head);
    let mut turned = camera.clone();
    let turn = glam::Quat::from_rotation_y(0.1f32.to_radians());
    turned.eye = camera.target + turn * (camera.eye - camera.target);
    let mm = HEAD_MM_PER_UNIT;
    let tsd = ScatterMethod::TextureSpace;
    let a = render(
        &ctx,
        &head,
        settings(mm, tsd, VisibilityMode::Raster),
        &camera,
    );
    let b = render(
        &ctx,
        &head,
        settings(mm, tsd, VisibilityMode::Compute),
        &turned,
    );
    let (_, values) = value_difference(&a.values, &b.values);
    eprintln!(
        "camera turned 0.1°: {:.3}% of values differ",
        values * 100.0
    );
    assert!(
        values > 10.0 * VALUE_SHARE,
        "turning the camera by 0.1° moved only {:.3}% of the visibility values: the bound \
         ({:.3}%) would not catch it",
        values * 100.0,
        VALUE_SHARE * 100.0
    );
}

#[test]
fn a_near_plane_through_the_model_takes_the_raster_pass() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let mut camera = framing(&head);
    // The eye inside the bounding sphere, half its radius from the centre (the box's), looking
    // at the face from within the head: the near plane cuts the sphere.
    let (min, max) = dermis::render::model_bounds(&head);
    let (center, radius) = ((min + max) * 0.5, (max - min).length() * 0.5);
    camera.eye = center + (camera.eye - camera.target).normalize() * 0.5 * radius;
    camera.target = center;
    camera.near = 0.01;
    let s = settings(
        HEAD_MM_PER_UNIT,
        ScatterMethod::TextureSpace,
        VisibilityMode::Compute,
    );
    let mut r = SkinRenderer::new(&ctx, &head, &Profile::skin(), s).unwrap();
    r.render_image(&ctx, &camera, &[Light::default_key()], DebugView::Final)
        .unwrap();
    assert!(
        !r.visibility_in_compute(),
        "a frame whose near plane cuts the model was rasterised in compute"
    );
    // Framed as usual, the same renderer rasterises in compute.
    r.render_image(
        &ctx,
        &framing(&head),
        &[Light::default_key()],
        DebugView::Final,
    )
    .unwrap();
    assert!(r.visibility_in_compute());
}

/// The compute rasteriser's value words are cleared by no command: the resolve zeroes each word
/// it reads, for the next frame. A frame after another, from a camera moved back (every depth
/// farther, fewer pixels covered), must hold exactly what a fresh renderer's first frame holds:
/// a word left from the first frame would win the atomic max (its depth nearer) and keep that
/// frame's triangle at its pixel.
#[test]
fn a_later_frame_keeps_nothing_of_the_last() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::COARSE);
    let near = framing(&head);
    let mut far = near.clone();
    far.eye = near.target + (near.eye - near.target) * 2.0;
    let settings = || {
        settings(
            HEAD_MM_PER_UNIT,
            ScatterMethod::TextureSpace,
            VisibilityMode::Compute,
        )
    };
    let mut r = SkinRenderer::new(&ctx, &head, &Profile::skin(), settings()).unwrap();
    for camera in [&near, &far] {
        r.render_image(&ctx, camera, &[Light::default_key()], DebugView::Final)
            .unwrap();
        assert!(r.visibility_in_compute(), "the frame took the raster pass");
    }
    let texture = r.visibility_buffer().expect("a visibility buffer");
    let later: Vec<u32> =
        bytemuck::pod_collect_to_vec(&read_layer_bytes(&ctx, texture, 0).unwrap());
    let fresh = render(&ctx, &head, settings(), &far);
    let differing = later
        .iter()
        .zip(&fresh.values)
        .filter(|(a, b)| a != b)
        .count();
    let covered = fresh.values.iter().filter(|v| **v != 0).count();
    assert!(
        covered > 1000,
        "the far camera sees only {covered} pixels of the head"
    );
    assert_eq!(
        differing,
        0,
        "{differing} of {} pixels of the second frame's visibility buffer differ from a fresh \
         renderer's ({covered} covered): the first frame's words were left",
        later.len()
    );
}
