//! The CPU side of the bench's frame (issue 17): the scan (or the built-in head without
//! `MODEL`), the bench's lights with the first turning, every pass in compute, timestamps on;
//! `encode_frame` and `finish()` (inside the bench's error scope) timed apart, median over N
//! frames recorded back to back and dropped (`SUBMIT=1`: each submitted and waited for).
use dermis::gpu::{AdapterChoice, GpuContext};
use dermis::render::*;
use dermis::scene::light::{Light, LightKind};
use std::time::Instant;

fn main() {
    let ctx = GpuContext::headless(&AdapterChoice::from_env_or(None)).unwrap();
    let model = match std::env::var("MODEL") {
        Ok(dir) => {
            let d = std::path::Path::new(&dir);
            let opts = dermis::scene::load::LoadOptions {
                flip_v: true,
                albedo: Some(d.join("Map-COL.jpg")),
                normal_map: Some(d.join("Infinite-Level_02_Tangent_SmoothUV.jpg")),
                specular_map: Some(d.join("Map-SPEC.jpg")),
                materials: Vec::new(),
            };
            dermis::scene::load::load_model(&d.join("LeePerrySmith.glb"), &opts).unwrap()
        }
        Err(_) => dermis::scene::procedural::builtin_head(Default::default()),
    };
    let method = if std::env::var("SSSS").is_ok() {
        ScatterMethod::ScreenSpace
    } else {
        ScatterMethod::TextureSpace
    };
    let full = std::env::var("SMALL").is_err();
    let settings = RenderSettings {
        width: if full { 1920 } else { 64 },
        height: if full { 1080 } else { 64 },
        irradiance_size: if full { 2048 } else { 64 },
        shadow_size: if full { 2048 } else { 64 },
        mm_per_unit: 50.35,
        method,
        composite: CompositeMode::Compute,
        shadow_maps: ShadowMapMode::Compute,
        visibility: VisibilityMode::Compute,
        anti_aliasing: AntiAliasing::None,
        ..RenderSettings::default()
    };
    let mut b_settings = settings.clone();
    match std::env::var("VARIANT").as_deref() {
        Ok("nosss") => b_settings.sss = false,
        Ok("ssss") => b_settings.method = ScatterMethod::ScreenSpace,
        Ok("rastershadow") => b_settings.shadow_maps = ShadowMapMode::Raster,
        Ok("rastervis") => b_settings.visibility = VisibilityMode::Raster,
        _ => {}
    }
    let mut rs = [
        SkinRenderer::new(
            &ctx,
            &model,
            &dermis::skin::profile::Profile::skin(),
            settings,
        )
        .unwrap(),
        SkinRenderer::new(
            &ctx,
            &model,
            &dermis::skin::profile::Profile::skin(),
            b_settings,
        )
        .unwrap(),
    ];
    let (min, max) = model_bounds(&model);
    let camera = dermis::scene::camera::Camera::framing(min, max, 1.0);
    let targets: Vec<_> = rs
        .iter()
        .map(|r| r.output_texture().create_view(&Default::default()))
        .collect();
    let n: usize = std::env::args().nth(1).map_or(2000, |a| a.parse().unwrap());
    let base = Light::preset("key");
    let (mut enc_t, mut fin_t) = ([Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
    let submit = std::env::var("SUBMIT").is_ok();
    for f in 0..n + 50 {
        for (which, r) in rs.iter_mut().enumerate() {
            let target = &targets[which];
            let lights: Vec<Light> = base
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    let mut l = l.clone();
                    if i == 0 {
                        if let LightKind::Directional { from } = &mut l.kind {
                            *from = glam::Quat::from_rotation_y(0.002 * f as f32) * *from;
                        }
                    }
                    l
                })
                .collect();
            let t0 = Instant::now();
            if which == 1 && std::env::var("NOTIMER").is_ok() {
                *r.timer() = dermis::gpu::timing::PassTimer::disabled();
            }
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            r.encode_frame(&ctx, &mut enc, &camera, &lights, DebugView::Final, target)
                .unwrap();
            let t1 = Instant::now();
            let cmd = ctx.checked("x", || enc.finish()).unwrap();
            let t2 = Instant::now();
            if submit {
                ctx.queue.submit([cmd]);
                let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
            } else {
                drop(cmd);
                if f % 50 == 49 {
                    let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
                }
            }
            if f >= 50 {
                enc_t[which].push((t1 - t0).as_secs_f64() * 1e3);
                fin_t[which].push((t2 - t1).as_secs_f64() * 1e3);
            }
        }
    }
    for w in 0..2 {
        let (e, fi) = (&mut enc_t[w], &mut fin_t[w]);
        e.sort_by(f64::total_cmp);
        fi.sort_by(f64::total_cmp);
        println!(
            "{}: encode median {:.4} ms (p25 {:.4}), finish median {:.4} ms (p25 {:.4})",
            ["A", "B"][w],
            e[n / 2],
            e[n / 4],
            fi[n / 2],
            fi[n / 4]
        );
    }
}
