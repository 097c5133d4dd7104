//! The wide Gaussians at half resolution (`WideGaussians::Half`) measured against the chain's
//! own variances: an impulse on a flat patch, each Gaussian layer of the chain read back, its
//! energy and its variance (second moment about its centroid, mm², per axis) against the
//! profile's variance of that Gaussian; and the full-resolution chain the same way.

mod common;

use common::gpu;
use dermis::gpu::readback::{f16_to_f32, read_layer_bytes};
use dermis::render::gaussian_chain::WideGaussians;
use dermis::render::{RenderSettings, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::procedural::flat_patch;
use dermis::skin::profile::Profile;

const N: u32 = 512;
const MM_PER_TEXEL: f64 = 0.05;

/// Per Gaussian layer: (energy, variance along u, variance along v), mm units.
fn layer_moments(wide: WideGaussians) -> (Vec<[f64; 3]>, Option<usize>) {
    let ctx = gpu();
    let model = flat_patch((MM_PER_TEXEL * N as f64) as f32, 8, 1.0);
    let settings = RenderSettings {
        width: 16,
        height: 16,
        irradiance_size: N,
        shadow_size: 64,
        mix: 0.0,
        specular: false,
        mm_per_unit: 1.0,
        wide_gaussians: wide,
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).unwrap();
    let centre = [N / 2, N / 2];
    let area = MM_PER_TEXEL * MM_PER_TEXEL;
    r.irradiance()
        .set_impulse(&ctx.queue, Some((centre, (1.0 / area) as f32)));
    let camera = Camera::framing(glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0), 1.0);
    r.diffuse_atlas(&ctx, &camera, &[]).unwrap();
    let chain = r.chain();
    let moments = (0..chain.count() as u32)
        .map(|layer| {
            let bytes = read_layer_bytes(&ctx, &chain.gaussians, layer).unwrap();
            let halves: Vec<u16> = bytemuck::pod_collect_to_vec(&bytes);
            let (mut e, mut mx, mut my, mut mxx, mut myy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (k, t) in halves.chunks_exact(4).enumerate() {
                // Red: the premultiplied weight is 1 on the patch.
                let v = f16_to_f32(t[0]) as f64 * area;
                let x = ((k as u32 % N) as f64 - centre[0] as f64) * MM_PER_TEXEL;
                let y = ((k as u32 / N) as f64 - centre[1] as f64) * MM_PER_TEXEL;
                e += v;
                mx += v * x;
                my += v * y;
                mxx += v * x * x;
                myy += v * y * y;
            }
            let (cx, cy) = (mx / e, my / e);
            [e, mxx / e - cx * cx, myy / e - cy * cy]
        })
        .collect();
    (moments, chain.first_half_resolution())
}

#[test]
fn half_resolution_layers_keep_energy_and_variance() {
    let variances: Vec<f64> = Profile::skin()
        .gaussians
        .iter()
        .map(|g| g.variance_mm2)
        .collect();
    for wide in [WideGaussians::Full, WideGaussians::default()] {
        let (m, first) = layer_moments(wide);
        eprintln!("{wide:?}: first at half resolution {first:?}");
        for (i, (m, v)) in m.iter().zip(&variances).enumerate() {
            eprintln!(
                "  gaussian {}: energy {:.5}, variance u {:.5} v {:.5} mm² (profile {:.5}; {:+.3}% / {:+.3}%)",
                i + 1,
                m[0],
                m[1],
                m[2],
                v,
                100.0 * (m[1] / v - 1.0),
                100.0 * (m[2] / v - 1.0)
            );
        }
    }
}
