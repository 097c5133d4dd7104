//! The shadow maps rasterised in compute (`--shadow-maps compute`) against the raster pipeline's,
//! layer by layer and in the images they light: a directional, a spot and a point light (its six
//! cube faces) on the built-in head.
//!
//! Per layer, over the texels either rasteriser covered: the share whose depths differ by more
//! than DEPTH_TOLERANCE (coverage at the triangles' edges, the slope of the depth bias), and of
//! the texels both gave an entry, the share whose atlas UV or distance differ. Then the images:
//! linear and final, as tests/visibility.rs compares its two paths. The last test shows that the
//! bounds catch a real change: the key light turned by a quarter of a degree.

mod common;

use common::compare::{hdr_difference, model_flip};
use common::gpu;
use dermis::gpu::GpuContext;
use dermis::gpu::readback::read_layer_bytes;
use dermis::render::{DebugView, RenderSettings, ShadowMapMode, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::{Light, LightKind};
use dermis::scene::mesh::Model;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;
use glam::Vec3;

const W: u32 = 256;
const H: u32 = 192;
/// Depths (of a range three bounding radii deep) further apart than this count as differing.
const DEPTH_TOLERANCE: f32 = 1e-4;
/// The share of covered texels whose depths may differ, and of entries that may differ (in
/// presence, UV by more than 2/65535, or distance by more than 1e-4 of itself). Measured on
/// lavapipe: depths at most 0.078% (the key light's layer: 45 of 57,750 texels, at the triangles'
/// edges); entries at most 0.489% (282 of 57,519, the same layer), where they were 0.061% while
/// the compute rasteriser took the entry of the triangle whose biased depth won, as the raster
/// pipeline does: it now keeps the surface nearest the light by its distance, without the depth
/// bias, in the pass that keeps the depth (shadow_compute.wgsl), and the two choices part where
/// two surfaces lie within the bias of each other (silhouettes, creases). The bounds are about
/// three times the measured shares.
const DEPTH_SHARE: f64 = 0.0025;
const ENTRY_SHARE: f64 = 0.015;
/// The images: linear (mean difference over mean value, share of pixels over 1%), measured
/// 0.0087% and 0.242% (0.0003% and 0.012% with the biased choice of entries, above), bounds
/// about three times; final, measured mean FLIP 0.0009 (0.00005) against issue 17's bound of
/// 0.01.
const HDR_BOUND: f64 = 2.5e-4;
const FAR_BOUND: f64 = 7e-3;
const FLIP_BOUND: f32 = 0.01;

fn settings(shadow_maps: ShadowMapMode) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        irradiance_size: 512,
        shadow_size: 512,
        mm_per_unit: HEAD_MM_PER_UNIT,
        shadow_maps,
        ..RenderSettings::default()
    }
}

/// The key light, a spot from the right and a point light behind and above (six layers).
fn lights(key_turn_deg: f32) -> Vec<Light> {
    let mut key = Light::default_key();
    if let LightKind::Directional { from } = &mut key.kind {
        *from = glam::Quat::from_rotation_y(key_turn_deg.to_radians()) * *from;
    }
    let spot = Light {
        kind: LightKind::Spot {
            position: Vec3::new(2.5, 0.6, 1.2),
            target: Vec3::ZERO,
            cone_deg: 30.0,
        },
        color: [0.9, 0.95, 1.0],
        intensity: 1.5,
        casts_shadow: true,
    };
    let point = Light {
        kind: LightKind::Point {
            position: Vec3::new(-0.4, 1.6, -1.8),
            reference_distance: 2.0,
        },
        color: [1.0; 3],
        intensity: 2.0,
        casts_shadow: true,
    };
    vec![key, spot, point]
}

struct Frame {
    image: Vec<u8>,
    linear: Vec<f32>,
    /// Per layer: the depths and the translucent entries (UV word, distance bits).
    layers: Vec<(Vec<f32>, Vec<[u32; 2]>)>,
}

fn render(ctx: &GpuContext, head: &Model, mode: ShadowMapMode, lights: &[Light]) -> Frame {
    let (min, max) = dermis::render::model_bounds(head);
    let camera = Camera::framing(min, max, W as f32 / H as f32);
    let mut r = SkinRenderer::new(ctx, head, &Profile::skin(), settings(mode)).unwrap();
    assert_eq!(
        r.shadow_maps_in_compute(),
        mode == ShadowMapMode::Compute,
        "the renderer did not rasterise the shadow maps as asked ({mode})"
    );
    let image = r
        .render_image(ctx, &camera, lights, DebugView::Final)
        .unwrap();
    let (linear, _) = dermis::gpu::readback::read_texture_f32(ctx, r.hdr_texture()).unwrap();
    let maps = r.shadow_maps();
    // The frame reads the compute rasteriser's depth words; the layers are written on demand.
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    maps.resolve_depths(&mut enc);
    ctx.queue.submit([enc.finish()]);
    let used: usize = lights.iter().map(Light::shadow_layers).sum();
    let layers = (0..used as u32)
        .map(|i| {
            let depth =
                bytemuck::pod_collect_to_vec(&read_layer_bytes(ctx, maps.texture(), i).unwrap());
            let tsm = bytemuck::pod_collect_to_vec(&read_layer_bytes(ctx, maps.tsm(), i).unwrap());
            (depth, tsm)
        })
        .collect();
    Frame {
        image,
        linear,
        layers,
    }
}

const NO_ENTRY: u32 = u32::MAX;

/// One layer of two rasterisers: (covered texels, share of them whose depth differs, entries
/// either gave, share of them that differ).
fn layer_difference(
    a: &(Vec<f32>, Vec<[u32; 2]>),
    b: &(Vec<f32>, Vec<[u32; 2]>),
) -> (usize, f64, usize, f64) {
    let (mut covered, mut depth_off, mut entries, mut entry_off) = (0usize, 0usize, 0usize, 0usize);
    for i in 0..a.0.len() {
        let (da, db) = (a.0[i], b.0[i]);
        if da < 1.0 || db < 1.0 {
            covered += 1;
            if (da - db).abs() > DEPTH_TOLERANCE {
                depth_off += 1;
            }
        }
        // Entries as the readers see them: none where the depth is 1 (the compute rasteriser
        // leaves those texels of the translucent layer uncleared).
        let seen = |e: [u32; 2], d: f32| if d < 1.0 { e } else { [NO_ENTRY, 0] };
        let (ea, eb) = (seen(a.1[i], da), seen(b.1[i], db));
        if ea[0] == NO_ENTRY && eb[0] == NO_ENTRY {
            continue;
        }
        entries += 1;
        let same = ea[0] != NO_ENTRY && eb[0] != NO_ENTRY && {
            let uv = |w: u32| [(w & 0xffff) as i32, (w >> 16) as i32];
            let (ua, ub) = (uv(ea[0]), uv(eb[0]));
            let (ta, tb) = (f32::from_bits(ea[1]), f32::from_bits(eb[1]));
            (ua[0] - ub[0]).abs() <= 2
                && (ua[1] - ub[1]).abs() <= 2
                && (ta - tb).abs() <= 1e-4 * ta.abs().max(tb.abs())
        };
        if !same {
            entry_off += 1;
        }
    }
    let share = |n: usize, of: usize| n as f64 / of.max(1) as f64;
    (
        covered,
        share(depth_off, covered),
        entries,
        share(entry_off, entries),
    )
}

/// The worst layer's shares (depth, entries) between two frames, each layer printed.
fn worst_layer(label: &str, a: &Frame, b: &Frame) -> (f64, f64) {
    assert_eq!(a.layers.len(), b.layers.len());
    let (mut depth, mut entry) = (0.0f64, 0.0f64);
    for (i, (la, lb)) in a.layers.iter().zip(&b.layers).enumerate() {
        // A layer the renderer did not draw (a point light's face that misses the head): the
        // raster layer is as it was made (zeros), the compute rasteriser's words hold nothing
        // (depth 1). Neither rasteriser made anything to compare.
        let undrawn = |l: &(Vec<f32>, Vec<[u32; 2]>)| l.0.iter().all(|d| *d == 0.0 || *d == 1.0);
        if undrawn(la) && undrawn(lb) {
            eprintln!("{label}, layer {i}: not drawn");
            continue;
        }
        let (covered, d, entries, e) = layer_difference(la, lb);
        eprintln!(
            "{label}, layer {i}: {covered} texels covered, {:.3}% of depths differ; {entries} entries, {:.3}% differ",
            d * 100.0,
            e * 100.0
        );
        depth = depth.max(d);
        entry = entry.max(e);
    }
    (depth, entry)
}

#[test]
fn compute_shadow_maps_match_the_raster_pipelines() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let lights = lights(0.0);
    let raster = render(&ctx, &head, ShadowMapMode::Raster, &lights);
    let compute = render(&ctx, &head, ShadowMapMode::Compute, &lights);
    assert_eq!(
        raster.layers.len(),
        8,
        "a directional, a spot and a point light's six faces"
    );
    // Every layer that sees the head holds something (the point light's faces that miss it may not).
    let covered: Vec<usize> = compute
        .layers
        .iter()
        .map(|l| l.0.iter().filter(|d| **d < 1.0).count())
        .collect();
    assert!(
        covered[0] > 10_000 && covered[1] > 1_000,
        "the key light's and the spot's layers cover {} and {} texels: nothing was rasterised",
        covered[0],
        covered[1]
    );
    let (depth, entry) = worst_layer("compute against raster", &raster, &compute);
    assert!(
        depth <= DEPTH_SHARE && entry <= ENTRY_SHARE,
        "compute against raster: the worst layer's depths differ at {:.3}% of its texels, its \
         entries at {:.3}% (bounds {}%, {}%)",
        depth * 100.0,
        entry * 100.0,
        DEPTH_SHARE * 100.0,
        ENTRY_SHARE * 100.0
    );
    let (relative, far) = hdr_difference(&raster.linear, &compute.linear);
    let flip = model_flip(W, H, &raster.image, &compute.image);
    eprintln!(
        "images: linear {:.4}% apart, {:.3}% of pixels over 1%; final mean FLIP {flip:.5}",
        relative * 100.0,
        far * 100.0
    );
    assert!(
        relative <= HDR_BOUND && far <= FAR_BOUND && flip <= FLIP_BOUND,
        "the image lit by the compute shadow maps is {:.4}% from the raster one's ({:.3}% of \
         pixels over 1%, mean FLIP {flip:.4}; bounds {}%, {}%, {FLIP_BOUND})",
        relative * 100.0,
        far * 100.0,
        HDR_BOUND * 100.0,
        FAR_BOUND * 100.0
    );
}

/// The bounds tell a real change: the key light turned by a quarter of a degree moves its
/// layer's depths, and the image, far past them.
#[test]
fn the_bounds_tell_a_quarter_degree() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::default());
    let raster = render(&ctx, &head, ShadowMapMode::Raster, &lights(0.0));
    let turned = render(&ctx, &head, ShadowMapMode::Compute, &lights(0.25));
    let (covered, depth, _, _) = layer_difference(&raster.layers[0], &turned.layers[0]);
    let (relative, far) = hdr_difference(&raster.linear, &turned.linear);
    eprintln!(
        "key light turned 0.25°: {:.2}% of its layer's {covered} texels differ; linear image {:.4}% apart, {:.3}% of pixels over 1%",
        depth * 100.0,
        relative * 100.0,
        far * 100.0
    );
    assert!(
        depth > 10.0 * DEPTH_SHARE && relative > 10.0 * HDR_BOUND && far > 10.0 * FAR_BOUND,
        "a quarter-degree turn moved only {:.3}% of the layer's depths, the linear image by \
         {:.4}% ({:.3}% of pixels over 1%)",
        depth * 100.0,
        relative * 100.0,
        far * 100.0
    );
}

/// The compute rasteriser leaves its translucent layer uncleared where nothing was drawn (the
/// readers take a depth of 1 as no entry): a frame after another, with the key light moved so
/// that the silhouettes move, lights the head as a renderer that never drew the first frame.
/// Measured on lavapipe: no pixel differs; read without the depth check (the stale entries of the
/// first frame taken for entries), 44 of 49,152 did.
#[test]
fn a_later_frame_reads_no_entry_an_earlier_one_left() {
    let ctx = gpu();
    let head = builtin_head(HeadDetail::COARSE);
    let (min, max) = dermis::render::model_bounds(&head);
    let camera = Camera::framing(min, max, W as f32 / H as f32);
    let key_only = |turn| lights(turn)[..1].to_vec();
    let linear = |r: &mut SkinRenderer, turn: f32| {
        r.render_image(&ctx, &camera, &key_only(turn), DebugView::Final)
            .unwrap();
        dermis::gpu::readback::read_texture_f32(&ctx, r.hdr_texture())
            .unwrap()
            .0
    };
    let mode = ShadowMapMode::Compute;
    let mut reused = SkinRenderer::new(&ctx, &head, &Profile::skin(), settings(mode)).unwrap();
    assert!(reused.shadow_maps_in_compute());
    // The key light from behind the head's left, then from its right: the light through the ears
    // and nose comes from the translucent layer.
    linear(&mut reused, 150.0);
    let after = linear(&mut reused, -150.0);
    let mut fresh = SkinRenderer::new(&ctx, &head, &Profile::skin(), settings(mode)).unwrap();
    let alone = linear(&mut fresh, -150.0);
    let differ = after
        .chunks_exact(4)
        .zip(alone.chunks_exact(4))
        .filter(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 1e-4 * (1.0 + b[c].abs())))
        .count();
    eprintln!("{differ} pixels differ between the later frame and a fresh renderer's");
    assert_eq!(differ, 0, "a later frame read entries an earlier one left");
}
