//! Command-line subcommands, in the library so that tests can call them directly and the binary
//! stays a thin dispatcher.

pub mod bench_cmd;
pub mod lut_cmd;
pub mod measure_cmd;
pub mod motion_args;
pub mod profile_cmd;
pub mod reference_cmd;
pub mod render_cmd;
pub mod scene_args;
pub mod transmission_cmd;
pub mod view_cmd;

use crate::gpu::GpuError;

/// `dermis adapters`: every adapter wgpu finds, with backend and type.
pub fn adapters() -> anyhow::Result<()> {
    let list = crate::gpu::list_adapters();
    if list.is_empty() {
        return Err(GpuError::NoAdapter {
            which: String::new(),
        }
        .into());
    }
    for info in list {
        println!(
            "{}\t{:?}\t{:?}\tdriver: {} {}",
            info.name, info.backend, info.device_type, info.driver, info.driver_info
        );
    }
    Ok(())
}

/// The error and its causes on one line each, without repeating a cause its parent already quotes.
pub fn describe_error(err: &anyhow::Error) -> String {
    let mut text = err.to_string();
    // The renderer names its settings by field; say which option sets it.
    if let Some(crate::render::RenderError::Setting { setting, .. }) = err
        .chain()
        .find_map(|c| c.downcast_ref::<crate::render::RenderError>())
    {
        text.push_str(&format!(" (set by {})", setting_option(setting)));
    }
    for cause in err.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str("\n  caused by: ");
            text.push_str(&c);
        }
    }
    text
}

/// The command-line option that sets a `RenderSettings` field.
pub fn setting_option(setting: &str) -> String {
    match setting {
        "width, height" => "--width and --height".into(),
        "mix" | "lut_size" | "ambient_sky" | "ambient_ground" | "background" => {
            format!("the scene or viewer settings ({setting})")
        }
        field => format!("--{}", field.replace('_', "-")),
    }
}

/// 2 when no usable GPU adapter was found (so scripts can tell), 1 for every other failure.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    err.chain()
        .find_map(|c| c.downcast_ref::<GpuError>())
        .or_else(|| {
            err.chain()
                .find_map(|c| c.downcast_ref::<crate::render::RenderError>())
                .and_then(|r| match r {
                    crate::render::RenderError::Gpu(g) => Some(g),
                    _ => None,
                })
        })
        .map(|g| g.exit_code() as u8)
        .unwrap_or(1)
}
