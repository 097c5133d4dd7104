//! dermis as a library: the built-in head rendered to a PNG, without a window.
//!
//! ```sh
//! cargo run --release --example headless -- head.png
//! ```

use dermis::gpu::{AdapterChoice, GpuContext};
use dermis::render::{DebugView, RenderSettings, SkinRenderer, model_bounds};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

/// One frame of the built-in head under the default key light, as sRGB RGBA8 rows.
pub fn render_head(width: u32, height: u32) -> Result<Vec<u8>, Box<dyn std::error::Error>> {
    // Any adapter that can run the renderer (WGPU_ADAPTER_NAME picks one).
    let ctx = GpuContext::headless(&AdapterChoice::from_env_or(None))?;
    let head = builtin_head(HeadDetail::COARSE);
    let settings = RenderSettings {
        width,
        height,
        irradiance_size: 1024,
        mm_per_unit: HEAD_MM_PER_UNIT, // every blur width is in millimetres
        ..RenderSettings::default()
    };
    let mut renderer = SkinRenderer::new(&ctx, &head, &Profile::skin(), settings)?;
    let (min, max) = model_bounds(&head);
    let camera = Camera::framing(min, max, width as f32 / height as f32);
    let lights = [Light::default_key()];
    Ok(renderer.render_image(&ctx, &camera, &lights, DebugView::Final)?)
}

#[allow(dead_code)] // when a test includes this file for `render_head`
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "head.png".into());
    let (w, h) = (640, 480);
    let rgba = render_head(w, h)?;
    image::save_buffer(&out, &rgba, w, h, image::ColorType::Rgba8)?;
    println!("wrote {out}");
    Ok(())
}
