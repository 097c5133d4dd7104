//! The CPU side of a frame, recorded without the GPU (issue 17, 2026-12-24): the built-in head,
//! light turning, the compute composite, 64² targets; the median time of encode_frame and of
//! finish() over N frames (`SUBMIT=1`: each submitted and waited for, as `dermis bench` does;
//! `SCOPE=1`: finish inside error scopes, as the bench does). Copied into examples/ to run:
//! `cargo run --release --example encode_probe -- 400`.

use dermis::gpu::{AdapterChoice, GpuContext};
use dermis::render::{CompositeMode, DebugView, RenderSettings, SkinRenderer, model_bounds};
use dermis::scene::camera::Camera;
use dermis::scene::light::{Light, LightKind};
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;
use std::time::Instant;

fn main() {
    let ctx = GpuContext::headless(&AdapterChoice::from_env_or(None)).unwrap();
    let head = builtin_head(HeadDetail::COARSE);
    let settings = RenderSettings {
        width: 64,
        height: 64,
        irradiance_size: 64,
        shadow_size: 64,
        mm_per_unit: HEAD_MM_PER_UNIT,
        composite: CompositeMode::Compute,
        anti_aliasing: dermis::render::AntiAliasing::None,
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(&ctx, &head, &Profile::skin(), settings).unwrap();
    eprintln!("compute composite {}", r.composite_in_compute());
    let (min, max) = model_bounds(&head);
    let camera = Camera::framing(min, max, 1.0);
    let target = r.output_texture().create_view(&Default::default());
    let n: usize = std::env::args().nth(1).map_or(2000, |a| a.parse().unwrap());
    let (mut enc_t, mut fin_t) = (Vec::new(), Vec::new());
    for f in 0..n {
        let mut l = Light::default_key();
        if let LightKind::Directional { from } = &mut l.kind {
            *from = glam::Quat::from_rotation_y(0.002 * f as f32) * *from;
        }
        let t0 = Instant::now();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        r.encode_frame(&ctx, &mut enc, &camera, &[l], DebugView::Final, &target)
            .unwrap();
        let t1 = Instant::now();
        let cmd = if std::env::var("SCOPE").is_ok() {
            ctx.checked("x", || enc.finish()).unwrap()
        } else {
            enc.finish()
        };
        let t2 = Instant::now();
        if std::env::var("SUBMIT").is_ok() {
            ctx.queue.submit([cmd]);
            let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
        } else {
            drop(cmd);
        }
        if f % 50 == 49 {
            let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
        }
        enc_t.push((t1 - t0).as_secs_f64() * 1e3);
        fin_t.push((t2 - t1).as_secs_f64() * 1e3);
    }
    enc_t.sort_by(f64::total_cmp);
    fin_t.sort_by(f64::total_cmp);
    println!(
        "encode median {:.4} ms, finish median {:.4} ms",
        enc_t[n / 2],
        fin_t[n / 2]
    );
}
