//! `dermis view`: the interactive viewer, and its scripted form (`--frames N --screenshot FILE`).

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};
use clap::{Args, Parser};

use super::render_cmd::RenderOptions;
use super::scene_args::{SceneArgs, check_output_path};
use crate::render::DebugView;
use crate::scene::spec::describe_extent;
use crate::viewer::settings::{PanelSettings, ViewerConfig, default_config_path};

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// --width and --height give the size of the 3D view; the window adds the panel beside it.
    #[command(flatten)]
    pub render: RenderOptions,
    /// --animation, --time and --morph say where the timeline starts.
    #[command(flatten)]
    pub motion: super::motion_args::MotionArgs,
    /// Play the animation clip (--animation's, else the first), looping. In a scripted run
    /// (--frames) each frame advances it by 1/60 s. --animation alone plays too, unless --time
    /// holds it at one moment.
    #[arg(long)]
    pub animate: bool,
    /// Render N frames in the window, then exit (for scripts and tests). Such a run neither reads
    /// nor writes the saved settings unless --config names a file.
    #[arg(long, value_name = "N")]
    pub frames: Option<u32>,
    /// With --frames: save the 3D view of the last frame to this PNG (written atomically).
    #[arg(long, value_name = "PNG", requires = "frames")]
    pub screenshot: Option<PathBuf>,
    /// Wait for the display's refresh (on) or draw as fast as possible (off).
    /// Default: the saved setting, else on.
    #[arg(long, value_name = "on|off", value_parser = parse_on_off)]
    pub vsync: Option<bool>,
    /// Settings file the viewer reads at start and keeps the panel's settings in. Default:
    /// viewer.toml in the user's configuration folder (on Linux ~/.config/dermis/).
    /// Options given on the command line win over saved settings.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// For tests: after FRAME frames, ask the window for W×H pixels.
    #[arg(long = "resize-at", hide = true, num_args = 2, value_names = ["FRAME", "WxH"])]
    pub resize_at: Option<Vec<String>>,
    /// For tests and debugging: after FRAME frames, destroy the GPU device as a driver reset
    /// would lose it; the viewer makes a new one and goes on (docs/ROBUSTNESS.md).
    #[arg(
        long = "lose-device-at-frame",
        hide = true,
        value_name = "FRAME",
        value_parser = clap::value_parser!(u32).range(1..)
    )]
    pub lose_device_at_frame: Option<u32>,
}

fn parse_on_off(s: &str) -> Result<bool, String> {
    match s.to_ascii_lowercase().as_str() {
        "on" | "true" | "yes" | "1" => Ok(true),
        "off" | "false" | "no" | "0" => Ok(false),
        _ => Err(format!("'{s}': use on or off")),
    }
}

/// `FRAME WxH` of `--resize-at`.
fn parse_resize(
    values: &Option<Vec<String>>,
) -> Result<Option<(u32, winit::dpi::PhysicalSize<u32>)>> {
    let Some(v) = values else { return Ok(None) };
    let bad = || {
        anyhow!(
            "--resize-at {}: give FRAME WxH, e.g. --resize-at 10 480x360",
            v.join(" ")
        )
    };
    let [frame, size] = v.as_slice() else {
        return Err(bad());
    };
    let frame: u32 = frame.parse().map_err(|_| bad())?;
    let (w, h) = size.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if frame == 0 || w == 0 || h == 0 {
        return Err(bad());
    }
    Ok(Some((frame, winit::dpi::PhysicalSize::new(w, h))))
}

/// The render options as they are when none is given.
#[derive(Parser)]
struct OptionDefaults {
    #[command(flatten)]
    render: RenderOptions,
}

fn default_options() -> Result<RenderOptions> {
    OptionDefaults::try_parse_from(["dermis"])
        .map(|d| d.render)
        .map_err(|e| anyhow!("internal: the render options have no defaults: {e}"))
}

pub fn run(args: &ViewArgs) -> Result<()> {
    if let Some(p) = &args.screenshot {
        check_output_path(p, "--screenshot")?;
    }
    if args.frames == Some(0) {
        bail!("--frames 0: give at least 1 frame");
    }
    let resize_at = parse_resize(&args.resize_at)?;
    let mut scene = args.scene.load()?;
    eprintln!("{}", describe_extent(&scene));
    let timeline = crate::viewer::timeline::Timeline::for_view(
        &scene.model,
        &args.motion.motion(),
        args.animate,
        args.frames.is_some(),
    )?;
    let settings = args.render.settings(&scene)?;
    let defaults = default_options()?.settings(&scene)?;

    // What the command line says, and what it would say with no options: a saved setting gives
    // way only to an option that was changed from its default.
    let mut cli_panel = PanelSettings::from_render(&settings, args.render.debug_view);
    let default_panel = PanelSettings::from_render(&defaults, DebugView::Final);
    cli_panel.profile_file = args.scene.profile.clone();
    if let Some(v) = args.vsync {
        cli_panel.vsync = v;
    }
    let config_path = match (&args.config, args.frames) {
        (Some(p), _) => Some(p.clone()),
        (None, None) => default_config_path(),
        (None, Some(_)) => None,
    };
    let mut messages = Vec::new();
    let saved = match &config_path {
        Some(p) => match ViewerConfig::load(p) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("warning: {e}");
                messages.push(e.to_string());
                None
            }
        },
        None => None,
    };
    let scene_gives_lights =
        !args.scene.lights.is_empty() || args.scene.scene.is_some() || args.scene.preset.is_some();
    let reset_lights = scene.lights.clone();
    let panel = match &saved {
        Some(c) => {
            let mut panel = PanelSettings::overridden_by(&c.panel, &cli_panel, &default_panel);
            if let Some(v) = args.vsync {
                panel.vsync = v;
            }
            if !scene_gives_lights && !c.lights.is_empty() {
                let (lights, warnings) = c.parsed_lights();
                let file = config_path.as_deref().unwrap_or(Path::new("viewer.toml"));
                messages.extend(
                    warnings
                        .into_iter()
                        .map(|w| format!("viewer settings {}: {w}", file.display())),
                );
                if !lights.is_empty() {
                    scene.lights = lights;
                }
            }
            panel
        }
        None => cli_panel.clone(),
    };
    crate::viewer::run(crate::viewer::ViewerOptions {
        settings,
        panel,
        reset_panel: cli_panel,
        reset_lights,
        adapter: args.render.adapter.clone(),
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        resize_at,
        config_path,
        messages,
        scene_profile_file: args.scene.profile.clone(),
        lose_device_at: args.lose_device_at_frame,
        timeline,
        scene,
    })
}
