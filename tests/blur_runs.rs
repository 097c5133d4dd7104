//! The chain's runs of four texels (`BlurTaps::Runs`, blur_runs.wgsl) against the kernel that
//! blurs a texel an invocation (`BlurTaps::PerTexel`): the runs read each tap once for four
//! texels but take every texel's pairs in the same order with the same weights, so every
//! Gaussian layer, at the atlas's resolution and at half, must be the same to the bit. The
//! built-in head's stretched charts give every texel its own width; an atlas of 516 texels
//! (half resolution 258, not a multiple of four) has runs that end past the layers' edges.

mod common;

use common::gpu;
use dermis::gpu::readback::read_layer_bytes;
use dermis::render::gaussian_chain::BlurTaps;
use dermis::render::{RenderSettings, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

const N: u32 = 516;

/// Every Gaussian layer of the chain after one lit frame's atlas, as the bytes of its texels
/// (full-resolution layers first, then the half-resolution ones), and the first at half.
fn layers(taps: BlurTaps) -> (Vec<Vec<u8>>, Option<usize>) {
    let ctx = gpu();
    let model = builtin_head(HeadDetail::COARSE);
    let settings = RenderSettings {
        width: 16,
        height: 16,
        irradiance_size: N,
        shadow_size: 256,
        mm_per_unit: HEAD_MM_PER_UNIT,
        blur_taps: taps,
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).unwrap();
    let (min, max) = dermis::render::model_bounds(&model);
    let camera = Camera::framing(min, max, 1.0);
    r.diffuse_atlas(&ctx, &camera, &[Light::default_key()])
        .unwrap();
    let chain = r.chain();
    let first = chain.first_half_resolution();
    let layers = (0..chain.count())
        .map(|i| match first {
            Some(f) if i >= f => {
                read_layer_bytes(&ctx, chain.half_gaussians().unwrap(), (i - f) as u32)
            }
            _ => read_layer_bytes(&ctx, &chain.gaussians, i as u32),
        })
        .map(Result::unwrap)
        .collect();
    (layers, first)
}

#[test]
fn runs_of_four_texels_blur_as_a_texel_an_invocation() {
    let (texel, first) = layers(BlurTaps::PerTexel);
    let (runs, first_runs) = layers(BlurTaps::Runs {
        texel_radius: u32::MAX,
    });
    assert_eq!(first, first_runs);
    let first = first.expect("the 516² atlas has Gaussians at half resolution");
    assert!(first >= 1, "the first Gaussian at half resolution: {first}");
    for (i, (a, b)) in texel.iter().zip(&runs).enumerate() {
        assert_eq!(a.len(), b.len());
        let a: Vec<u16> = bytemuck::pod_collect_to_vec(a);
        let b: Vec<u16> = bytemuck::pod_collect_to_vec(b);
        // Red (the first of each texel's four halves) above zero.
        let lit = a
            .iter()
            .step_by(4)
            .filter(|&&h| h != 0 && h < 0x8000)
            .count();
        let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        eprintln!(
            "Gaussian {}: {lit} of {} texels lit, {differing} halves differ",
            i + 1,
            a.len() / 4
        );
        // The layer holds the blurred light, not zeros the two could agree on trivially.
        assert!(lit > a.len() / 40, "Gaussian {}: only {lit} lit", i + 1);
        assert_eq!(
            differing,
            0,
            "Gaussian {}: {differing} halves differ",
            i + 1
        );
    }
}
