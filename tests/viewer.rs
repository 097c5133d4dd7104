//! The interactive viewer: the panel's settings against the renderer's (no window), and a real
//! window under X11 (Xvfb in CI) that renders, resizes and saves a screenshot of the head, and
//! that goes on after its GPU device is lost.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

mod common;
use common::display::{Display, display_or_skip};

use dermis::render::{DebugView, PassMode, RenderSettings, ScatterMethod};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::viewer::orbit::{self, OrbitCamera};
use dermis::viewer::settings::{PanelSettings, ViewerConfig, needs_rebuild};
use glam::Vec3;

/// A panel with every setting moved away from its default.
fn changed_panel() -> PanelSettings {
    PanelSettings {
        method: ScatterMethod::ScreenSpace,
        anti_aliasing: dermis::render::AntiAliasing::Fxaa,
        sss: false,
        stretch: false,
        tsm: false,
        specular: false,
        mix: 0.25,
        rho_s: 0.4,
        roughness: 0.55,
        exposure: 2.5,
        irradiance_size: 512,
        shadow_size: 1024,
        composite: PassMode::Raster,
        shadow_maps: PassMode::Compute,
        visibility: PassMode::Raster,
        profile_preset: "skin2".to_string(),
        profile_file: None,
        physiology: Some(dermis::viewer::physiology::preset("type4")),
        view: DebugView::Gaussian(3),
        thumbnails: true,
        vsync: false,
        show_panel: false,
        show_timings: false,
    }
}

#[test]
fn panel_settings_map_onto_render_settings() {
    let base = RenderSettings {
        width: 640,
        height: 360,
        mm_per_unit: 42.0,
        ambient_sky: [0.3, 0.2, 0.1],
        lut_size: 128,
        ..RenderSettings::default()
    };
    let panel = changed_panel();
    let s = panel.apply_to(&base);
    // Every switch and slider of the panel reaches the renderer...
    assert!(!s.sss && !s.stretch && !s.tsm && !s.specular);
    assert_eq!(s.method, ScatterMethod::ScreenSpace);
    assert_eq!(
        (s.mix, s.rho_s, s.roughness, s.exposure),
        (0.25, 0.4, 0.55, 2.5)
    );
    assert_eq!((s.irradiance_size, s.shadow_size), (512, 1024));
    assert_eq!(
        (s.composite, s.shadow_maps, s.visibility),
        (PassMode::Raster, PassMode::Compute, PassMode::Raster)
    );
    // ...and what the panel does not control is kept.
    assert_eq!(
        (s.width, s.height, s.mm_per_unit, s.lut_size),
        (640, 360, 42.0, 128)
    );
    assert_eq!(s.ambient_sky, [0.3, 0.2, 0.1]);
    assert_eq!(s.ambient_ground, base.ambient_ground);
    assert_eq!(s.background, base.background);

    // Switching each term back on reaches the renderer one by one.
    for (name, set) in [
        (
            "sss",
            (|p: &mut PanelSettings| p.sss = true) as fn(&mut PanelSettings),
        ),
        ("stretch", |p| p.stretch = true),
        ("tsm", |p| p.tsm = true),
        ("specular", |p| p.specular = true),
    ] {
        let mut p = panel.clone();
        set(&mut p);
        let r = p.apply_to(&base);
        let on = match name {
            "sss" => r.sss,
            "stretch" => r.stretch,
            "tsm" => r.tsm,
            _ => r.specular,
        };
        assert!(
            on,
            "{name} switched on in the panel but not in the renderer's settings"
        );
    }

    // Out-of-range slider values are clamped to what the renderer accepts.
    let wild = PanelSettings {
        mix: 3.0,
        roughness: 0.0,
        rho_s: -1.0,
        exposure: 0.0,
        ..panel.clone()
    };
    let r = wild.apply_to(&base);
    assert_eq!(r.mix, 1.0);
    assert!(r.roughness > 0.0 && r.rho_s == 0.0 && r.exposure > 0.0);

    // The panel read from the renderer's settings gives them back.
    let from = PanelSettings::from_render(&s, DebugView::Specular);
    assert_eq!(from.apply_to(&s), s);
    assert_eq!(from.view, DebugView::Specular);

    // Only sizes and the scale need a new renderer; the rest goes into the running one.
    assert!(
        needs_rebuild(&base, &s),
        "a new irradiance size needs a new renderer"
    );
    let mix_only = PanelSettings {
        mix: 0.9,
        ..PanelSettings::from_render(&base, DebugView::Final)
    }
    .apply_to(&base);
    assert!(!needs_rebuild(&base, &mix_only));
    assert!(needs_rebuild(
        &base,
        &RenderSettings {
            mm_per_unit: 1.0,
            ..base.clone()
        }
    ));
    assert!(needs_rebuild(
        &base,
        &RenderSettings {
            shadow_size: 4096,
            ..base.clone()
        }
    ));
}

#[test]
fn command_line_options_win_over_saved_settings() {
    let defaults = PanelSettings::from_render(&RenderSettings::default(), DebugView::Final);
    let saved = changed_panel();
    // A command line that changes only the irradiance size and the view.
    let cli = PanelSettings {
        irradiance_size: 256,
        view: DebugView::Irradiance,
        ..defaults.clone()
    };
    let merged = PanelSettings::overridden_by(&saved, &cli, &defaults);
    assert_eq!(merged.irradiance_size, 256);
    assert_eq!(merged.view, DebugView::Irradiance);
    // Everything else keeps what was saved.
    assert_eq!(
        PanelSettings {
            irradiance_size: 512,
            view: DebugView::Gaussian(3),
            ..merged
        },
        saved
    );
}

#[test]
fn settings_file_round_trips_and_tolerates_missing_keys() {
    let lights = vec![
        Light::backlit(),
        "spot pos=1,2,3 at=0,0.5,0 cone=25 color=1,0.5,0.25 intensity=7 shadow=off"
            .parse::<Light>()
            .unwrap(),
    ];
    let config = ViewerConfig::with_lights(changed_panel(), &lights);
    let text = config.to_toml();
    let back = ViewerConfig::from_toml(&text, Path::new("viewer.toml")).unwrap();
    assert_eq!(back, config);
    let (parsed, warnings) = back.parsed_lights();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(parsed, lights);

    // An older or hand-written file with a few keys: the rest are defaults.
    let partial = ViewerConfig::from_toml(
        "[panel]\nmix = 0.75\nview = \"gaussian:2\"\n",
        Path::new("v.toml"),
    )
    .unwrap();
    assert_eq!(partial.panel.mix, 0.75);
    assert_eq!(partial.panel.view, DebugView::Gaussian(2));
    assert_eq!(
        partial.panel.irradiance_size,
        PanelSettings::default().irradiance_size
    );

    // A broken file is an error that names it.
    let err = ViewerConfig::from_toml("[panel]\nview = \"sideways\"\n", Path::new("bad.toml"))
        .unwrap_err();
    assert!(err.to_string().contains("bad.toml"), "{err}");

    // Saving writes the file (and its folder) atomically; loading a missing file is no error.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub").join("viewer.toml");
    assert!(ViewerConfig::load(&path).unwrap().is_none());
    config.save(&path).unwrap();
    assert_eq!(ViewerConfig::load(&path).unwrap(), Some(config));
}

/// What the command line refuses the settings file may not give either: the same checks (a NaN,
/// a shadow map of 100000², ...), each refusal naming the file and the key.
#[test]
fn settings_file_values_are_checked_as_the_command_line_checks_them() {
    let file = Path::new("/home/someone/.config/dermis/viewer.toml");
    for (text, key, rule) in [
        (
            "[panel]\nexposure = nan\n",
            "exposure",
            dermis::ranges::exposure(f32::NAN),
        ),
        (
            "[panel]\nroughness = nan\n",
            "roughness",
            dermis::ranges::roughness(f32::NAN),
        ),
        ("[panel]\nmix = nan\n", "mix", dermis::ranges::mix(f32::NAN)),
        (
            "[panel]\nrho_s = -0.5\n",
            "rho_s",
            dermis::ranges::rho_s(-0.5),
        ),
        (
            "[panel]\nshadow_size = 100000\n",
            "shadow_size",
            dermis::ranges::shadow_size(100000),
        ),
        (
            "[panel]\nshadow_size = 16\n",
            "shadow_size",
            dermis::ranges::shadow_size(16),
        ),
        (
            "[panel]\nirradiance_size = 0\n",
            "irradiance_size",
            dermis::ranges::irradiance_size(0),
        ),
    ] {
        let rule = rule.expect_err("the command line refuses this value");
        let err = match ViewerConfig::from_toml(text, file) {
            Ok(c) => panic!("{text:?} was taken: {c:?}"),
            Err(e) => e.to_string(),
        };
        assert!(
            err.contains(&file.display().to_string()) && err.contains(&format!("{key} = ")),
            "{text:?}: {err}"
        );
        assert!(
            err.contains(rule),
            "{text:?}: {err} (the command line says '{rule}')"
        );
    }
    // The values the command line takes are taken.
    let edge = "[panel]\nshadow_size = 64\nirradiance_size = 8192\nroughness = 1.0\nmix = 0.0\n";
    assert!(ViewerConfig::from_toml(edge, file).is_ok());

    // A saved light goes through the `--light` parser: a NaN intensity is left out, with a word.
    let config = ViewerConfig::from_toml(
        "lights = [\"directional from=0,0,1 intensity=nan\"]\n",
        file,
    )
    .unwrap();
    let (lights, warnings) = config.parsed_lights();
    assert!(lights.is_empty(), "{lights:?}");
    assert!(
        warnings.len() == 1 && warnings[0].contains("intensity"),
        "{warnings:?}"
    );
}

#[test]
fn orbit_camera_reproduces_turns_and_clips() {
    let cam = Camera::framing(
        Vec3::new(-1.0, -1.2, -1.0),
        Vec3::new(1.0, 1.2, 1.0),
        16.0 / 9.0,
    );
    let mut orbit = OrbitCamera::from_camera(&cam, Vec3::ZERO, 1.8);
    let c = orbit.camera();
    assert!(
        (c.eye - cam.eye).length() < 1e-4,
        "{:?} vs {:?}",
        c.eye,
        cam.eye
    );
    assert!(c.near > 0.0 && c.far > (c.eye.length() + 1.8));
    let d0 = orbit.distance;
    orbit.zoom(0.5);
    assert!((orbit.distance - 0.5 * d0).abs() < 1e-5);
    orbit.orbit(10_000.0, 10_000.0);
    assert!(
        orbit.pitch.abs() < std::f32::consts::FRAC_PI_2,
        "the pitch stays short of the pole"
    );
    let target = orbit.target;
    orbit.pan(100.0, 0.0, 500.0);
    assert!((orbit.target - target).length() > 0.0);

    // Dragging the key light sideways by half a turn puts it behind the head.
    let mut key = Light::default_key();
    let front = OrbitCamera::from_camera(&cam, Vec3::ZERO, 1.8);
    orbit::drag_light(
        &mut key,
        &front,
        std::f32::consts::PI / orbit::ORBIT_PER_PIXEL,
        0.0,
    );
    assert!(key.direction_to_light(Vec3::ZERO).z < 0.0, "{key}");
    let (az, el) = orbit::azimuth_elevation(Vec3::new(0.0, 0.0, 1.0));
    assert_eq!((az, el), (0.0, 0.0));
    assert!((orbit::from_azimuth_elevation(90.0, 0.0) - Vec3::X).length() < 1e-6);
}

#[test]
fn screenshot_names_carry_the_time() {
    assert_eq!(dermis::viewer::utc_stamp(0), "19700101-000000");
    assert_eq!(dermis::viewer::utc_stamp(1_700_000_000), "20231114-221320");
    assert_eq!(dermis::viewer::utc_stamp(951_782_400), "20000229-000000");
    let dir = tempfile::tempdir().unwrap();
    let first = dermis::viewer::timestamped_name(dir.path(), 0);
    assert_eq!(first.file_name().unwrap(), "dermis-19700101-000000.png");
    std::fs::write(&first, b"x").unwrap();
    let second = dermis::viewer::timestamped_name(dir.path(), 0);
    assert_eq!(second.file_name().unwrap(), "dermis-19700101-000000-2.png");
}

#[test]
fn view_refuses_bad_scripted_options() {
    let out = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args(["view", "--screenshot", "x.png"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--frames"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args(["view", "--frames", "0"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("at least 1"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `dermis view` on `display`.
fn view_command(display: &Display) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dermis"));
    cmd.arg("view")
        .env("DISPLAY", &display.name)
        .stdin(Stdio::null());
    if display.xvfb.is_some() {
        cmd.env_remove("WAYLAND_DISPLAY");
    }
    cmd
}

/// `view` scripted for `frames` frames at 320×240 with 256² atlases, a screenshot to `shot` and
/// settings in `config`.
fn small_view(display: &Display, frames: u32, shot: &Path, config: &Path) -> Command {
    let mut cmd = view_command(display);
    cmd.args(["--frames", &frames.to_string(), "--screenshot"])
        .arg(shot)
        .args(["--width", "320", "--height", "240"])
        .args([
            "--irradiance-size",
            "256",
            "--shadow-size",
            "256",
            "--config",
        ])
        .arg(config);
    cmd
}

/// The screenshot at `shot`, checked to be a render of the head: not black, and more than 30%
/// skin-coloured pixels in the middle third.
fn head_screenshot(shot: &Path, what: &str) -> image::RgbaImage {
    let img = image::open(shot)
        .unwrap_or_else(|e| panic!("{}: {e}", shot.display()))
        .to_rgba8();
    let mean = mean_level(&img);
    assert!(
        mean > 10.0,
        "{what}: the screenshot is black (mean {mean:.1})"
    );
    let skin = skin_share_in_middle(&img);
    assert!(
        skin > 0.3,
        "{what}: only {:.0}% skin-coloured pixels in the middle third",
        skin * 100.0
    );
    img
}

/// Runs `cmd`, fails the test unless it exits 0; its stderr.
fn run_ok(cmd: &mut Command) -> String {
    let t0 = Instant::now();
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "dermis view failed ({}):\n{stderr}",
        out.status
    );
    eprintln!(
        "dermis view took {:.1} s:\n{stderr}",
        t0.elapsed().as_secs_f32()
    );
    stderr
}

/// Mean of the RGB channels over the image.
fn mean_level(img: &image::RgbaImage) -> f64 {
    let (w, h) = img.dimensions();
    img.pixels()
        .map(|p| (p.0[0] as f64 + p.0[1] as f64 + p.0[2] as f64) / 3.0)
        .sum::<f64>()
        / (w * h).max(1) as f64
}

/// Share of pixels in the middle third of the image that look like lit skin: red above green
/// above blue, not dark, not grey.
fn skin_share_in_middle(img: &image::RgbaImage) -> f32 {
    let (w, h) = img.dimensions();
    let (mut skin, mut total) = (0u32, 0u32);
    for y in h / 3..2 * h / 3 {
        for x in w / 3..2 * w / 3 {
            let [r, g, b, _] = img.get_pixel(x, y).0;
            let (r, g, b) = (r as i32, g as i32, b as i32);
            total += 1;
            if r > 60 && r > g && g > b && r - b > 20 {
                skin += 1;
            }
        }
    }
    skin as f32 / total.max(1) as f32
}

#[test]
fn window_renders_resizes_and_saves_the_head() {
    let Some(display) = display_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.png");
    let config = dir.path().join("viewer.toml");
    // Saved settings that turn the thumbnails on, so that they are drawn too.
    std::fs::write(&config, "[panel]\nthumbnails = true\n").unwrap();
    let stderr =
        run_ok(small_view(&display, 20, &shot, &config).args(["--resize-at", "8", "480x300"]));
    let img = head_screenshot(&shot, "after the resize");
    let (w, h) = img.dimensions();
    // The window was made 480×300: the 3D view is its full height, beside the panel.
    assert!(stderr.contains("resized to 480×300"), "{stderr}");
    assert_eq!(h, 300, "the screenshot is the 3D view after the resize");
    assert!(w > 32 && w < 480, "3D view {w}×{h} beside the panel");

    // The run kept its settings: the command line's atlas size, the saved thumbnails.
    let saved = ViewerConfig::load(&config)
        .unwrap()
        .expect("settings written");
    assert!(saved.panel.thumbnails);
    assert_eq!(saved.panel.irradiance_size, 256);
    assert_eq!(saved.lights.len(), 1, "{:?}", saved.lights);
}

/// Skin from physiology in the window (issue 18): saved settings with the sliders on make the
/// first frame fit the profile to the physiology (its own six Gaussians, a new renderer); the
/// run waits for the fit, draws the head with it, and keeps the parameters.
#[test]
fn window_renders_skin_from_physiology() {
    let Some(display) = display_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.png");
    let config = dir.path().join("viewer.toml");
    std::fs::write(
        &config,
        "[panel.physiology]\nmelanin = 0.05\neumelanin_share = 0.7\nhemoglobin = 0.01\n\
         oxygenation = 0.75\n",
    )
    .unwrap();
    let stderr = run_ok(small_view(&display, 6, &shot, &config).env("RUST_LOG", "dermis=info"));
    assert!(
        stderr.contains("profile from physiology (renderer rebuilt): reflectance #"),
        "{stderr}"
    );
    head_screenshot(&shot, "skin from physiology");
    let saved = ViewerConfig::load(&config)
        .unwrap()
        .expect("settings written");
    let p = saved.panel.physiology.expect("the physiology is kept");
    assert_eq!((p.melanin, p.hemoglobin), (0.05, 0.01));
}

/// `view --method ssss`: the window draws the head with screen-space scattering (thumbnails on,
/// so the screen-space Gaussians are drawn too) and keeps the method in the settings file.
#[test]
fn window_shows_screen_space_scattering() {
    let Some(display) = display_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.png");
    let config = dir.path().join("viewer.toml");
    std::fs::write(&config, "[panel]\nthumbnails = true\n").unwrap();
    run_ok(small_view(&display, 6, &shot, &config).args(["--method", "ssss"]));
    head_screenshot(&shot, "screen-space scattering");
    let saved = ViewerConfig::load(&config)
        .unwrap()
        .expect("settings written");
    assert_eq!(saved.panel.method, ScatterMethod::ScreenSpace);
}

#[test]
fn window_recreates_a_lost_device_and_goes_on() {
    let Some(display) = display_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("viewer.toml");
    // Thumbnails on: they too are made again on the new device.
    std::fs::write(&config, "[panel]\nthumbnails = true\n").unwrap();
    let run =
        |shot: &Path, extra: &[&str]| run_ok(small_view(&display, 10, shot, &config).args(extra));
    let lost_shot = dir.path().join("lost.png");
    let stderr = run(&lost_shot, &["--lose-device-at-frame", "3"]);
    // The real loss path ran: destroy(), wgpu's device-lost callback, a new device.
    assert!(
        stderr.contains("destroying the GPU device after frame 3"),
        "{stderr}"
    );
    assert!(stderr.contains("was lost: Destroyed"), "{stderr}");
    assert!(stderr.contains("GPU device recreated on"), "{stderr}");
    assert!(stderr.contains("rendered 10 frames"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");

    let img = head_screenshot(&lost_shot, "after the new device");
    assert_eq!(img.dimensions(), (320, 240));

    // The same camera, lights and settings as a run that kept its device: the same image.
    let kept_shot = dir.path().join("kept.png");
    run(&kept_shot, &[]);
    let kept = image::open(&kept_shot).unwrap().to_rgba8();
    assert_eq!(kept.dimensions(), img.dimensions());
    let differ = img
        .pixels()
        .zip(kept.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(x, y)| x.abs_diff(y) > 2))
        .count();
    assert!(
        differ * 100 < (320 * 240) as usize,
        "{differ} pixels differ from the run that kept its device"
    );
}
