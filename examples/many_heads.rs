//! Several instances in one frame: the built-in head three times, each with its own transform
//! and its own diffusion profile, drawn one after another into one colour target and one depth
//! buffer (they hide each other where they overlap).
//!
//! ```sh
//! cargo run --release --example many_heads -- heads.png
//! ```

use dermis::gpu::{AdapterChoice, GpuContext, read_texture_rgba8};
use dermis::render::{Background, DebugView, RenderSettings, SkinRenderer, Target, model_bounds};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;
use glam::{Mat4, Quat, Vec3};

/// The default skin with every Gaussian's variance times `k` (light travels further for k > 1).
fn scaled_skin(k: f64, name: &str) -> Profile {
    let mut p = Profile::skin();
    for g in &mut p.gaussians {
        g.variance_mm2 *= k;
    }
    p.name = name.into();
    p
}

/// Three heads side by side as sRGB RGBA8 rows of `width`×`height`.
pub fn render_heads(width: u32, height: u32) -> Result<Vec<u8>, Box<dyn std::error::Error>> {
    let ctx = GpuContext::headless(&AdapterChoice::from_env_or(None))?;
    let model = builtin_head(HeadDetail::COARSE);
    let (min, max) = model_bounds(&model);
    let (center, extent) = ((min + max) * 0.5, max - min);
    let settings = RenderSettings {
        width,
        height,
        irradiance_size: 512,
        mm_per_unit: HEAD_MM_PER_UNIT,
        ..RenderSettings::default()
    };
    let heads = [
        (scaled_skin(0.5, "thin skin"), -1.1, 0.5, 0.9),
        (Profile::skin(), 0.0, 0.0, 1.0),
        (scaled_skin(4.0, "wax-like skin"), 1.1, -0.5, 0.9),
    ];
    let mut renderers = Vec::new();
    for (profile, x, turn, scale) in heads {
        let mut r = SkinRenderer::new(&ctx, &model, &profile, settings.clone())?;
        // About the head's own centre: turned, scaled, moved along x.
        r.set_transform(
            Mat4::from_translation(center + Vec3::new(x * extent.x, 0.0, 0.0))
                * Mat4::from_scale_rotation_translation(
                    Vec3::splat(scale),
                    Quat::from_rotation_y(turn),
                    Vec3::ZERO,
                )
                * Mat4::from_translation(-center),
        )?;
        renderers.push(r);
    }
    let camera = Camera {
        eye: center + Vec3::new(0.0, 0.1 * extent.y, 4.2 * extent.x),
        target: center,
        up: Vec3::Y,
        fov_y_deg: 30.0,
        near: 0.5 * extent.x,
        far: 20.0 * extent.x,
    };
    let view = renderers[0].camera_view(&camera);
    let lights = [Light::default_key()];

    // One colour target and one depth buffer for all of them.
    let texture = |format, label| {
        ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    let color = texture(dermis::render::OUTPUT_FORMAT, "frame");
    let depth = texture(wgpu::TextureFormat::Depth32Float, "depth");
    let (color_view, depth_view) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    clear_depth(&mut encoder, &depth_view);
    for (i, r) in renderers.iter_mut().enumerate() {
        let background = if i == 0 {
            Background::Clear(wgpu::Color {
                r: 0.02,
                g: 0.02,
                b: 0.025,
                a: 1.0,
            })
        } else {
            Background::Keep
        };
        let target = Target {
            color: Some(&color_view),
            background,
            depth: Some(&depth_view),
        };
        r.draw(&ctx, &mut encoder, &view, &lights, DebugView::Final, target)?;
    }
    ctx.queue.submit([encoder.finish()]);
    Ok(read_texture_rgba8(&ctx, &color)?)
}

fn clear_depth(encoder: &mut wgpu::CommandEncoder, depth: &wgpu::TextureView) {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("clear depth"),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
}

#[allow(dead_code)] // when a test includes this file for `render_heads`
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "heads.png".into());
    let (w, h) = (960, 400);
    let rgba = render_heads(w, h)?;
    image::save_buffer(&out, &rgba, w, h, image::ColorType::Rgba8)?;
    println!("wrote {out}");
    Ok(())
}
