//! `dermis bench` on whatever adapter CI has (lavapipe): a smoke test of the report, not a timing.

mod common;

use std::process::{Command, Output};

use dermis::measure::traffic::FrameTextures;
use dermis::render::{RenderSettings, ScatterMethod, SkinRenderer};
use dermis::scene::procedural::{HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

/// `dermis bench` at a tiny size with `extra` options and a JSON report; the process output and
/// the parsed report.
fn run_bench(extra: &[&str]) -> (Output, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let o = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .args(["bench", "--width", "96", "--height", "64"])
        .args([
            "--irradiance-size",
            "128",
            "--shadow-size",
            "128",
            "--warmup",
            "1",
        ])
        .args(extra)
        .args(["--json", json.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "bench failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let report = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    (o, report)
}

fn pass_names(report: &serde_json::Value) -> Vec<&str> {
    report["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect()
}

/// Every pass named is timed, with a floor, and p95 ≥ median.
fn assert_passes_timed(report: &serde_json::Value, expected: &[&str]) {
    let names = pass_names(report);
    for want in expected {
        assert!(names.contains(want), "pass {want} missing from {names:?}");
    }
    for p in report["passes"].as_array().unwrap() {
        let ms = p["gpu"]["median_ms"].as_f64().unwrap();
        assert!(
            ms > 0.0 && p["gpu"]["p95_ms"].as_f64().unwrap() >= ms,
            "{p}"
        );
        assert!(p["floor_bytes"].as_f64().unwrap() > 0.0, "{p}");
    }
    assert!(report["frame_gpu"]["median_ms"].as_f64().unwrap() > 0.0);
}

#[test]
fn bench_writes_json_with_every_pass_named_and_timed() {
    let (o, report) = run_bench(&["--frames", "4"]);
    assert_eq!(report["frames"], 4);
    assert_eq!(report["width"], 96);
    assert_eq!(report["method"], "tsd");
    assert!(report["fps"].as_f64().unwrap() > 0.0);
    assert!(report["cpu_encode"]["median_ms"].as_f64().unwrap() > 0.0);
    assert!(
        report["cpu_encode_in_flight"]["median_ms"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(report["frame_wall"]["median_ms"].as_f64().unwrap() > 0.0);
    if report["timestamps"].as_bool().unwrap() {
        assert_passes_timed(
            &report,
            &[
                "shadow depth",
                "shadow tsm",
                "irradiance",
                "gaussian chain",
                "depth prepass",
                "composite",
                "tonemap + fxaa", // FXAA is on by default: the tone map is timed with it
            ],
        );
    } else {
        let said = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stderr),
            String::from_utf8_lossy(&o.stdout)
        );
        assert!(said.contains("no timestamp"), "{said}");
    }
}

#[test]
fn bench_with_static_lights_reuses_the_lit_atlases() {
    let (_, report) = run_bench(&["--frames", "3", "--static-light"]);
    assert_eq!(report["static_light"], true);
    if report["timestamps"].as_bool().unwrap() {
        let names = pass_names(&report);
        // Only the screen passes run once the lights stand still.
        assert!(
            !names.contains(&"gaussian chain") && !names.contains(&"irradiance"),
            "{names:?}"
        );
        assert!(names.contains(&"composite"), "{names:?}");
    }
}

/// `--compare-methods`: the same settings under both methods, tsd then ssss, each with its own
/// passes, and a side-by-side table.
#[test]
fn bench_compares_both_methods_at_the_same_settings() {
    let (o, report) = run_bench(&["--frames", "2", "--compare-methods"]);
    let reports = report.as_array().expect("one report per method");
    assert_eq!(reports.len(), 2);
    assert_eq!(reports[0]["method"], "tsd");
    assert_eq!(reports[1]["method"], "ssss");
    for key in [
        "width",
        "height",
        "irradiance_size",
        "shadow_size",
        "gaussians",
    ] {
        assert_eq!(reports[0][key], reports[1][key], "{key}");
    }
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("ssss/tsd"), "{stdout}");
    if reports[1]["timestamps"].as_bool().unwrap() {
        assert_passes_timed(
            &reports[1],
            &[
                "irradiance",
                "composite",
                "screen-space blur",
                "screen-space combine",
                "tonemap + fxaa",
            ],
        );
        assert!(!pass_names(&reports[1]).contains(&"gaussian chain"));
    }
}

/// Every shadow layer is timed, not only the first: with two shadowed lights the frame's
/// timestamps hold two "shadow depth" and two "shadow tsm" passes (the bench sums them).
#[test]
fn every_shadow_layer_is_timed() {
    use dermis::render::{DebugView, RenderSettings, SkinRenderer};
    use dermis::scene::light::Light;
    let ctx = dermis::gpu::GpuContext::headless(&dermis::gpu::AdapterChoice::from_env_or(None))
        .expect("a GPU adapter");
    if !ctx.timestamps {
        eprintln!("this adapter has no timestamp queries; nothing to count");
        return;
    }
    let head =
        dermis::scene::procedural::builtin_head(dermis::scene::procedural::HeadDetail::COARSE);
    let settings = RenderSettings {
        width: 64,
        height: 64,
        irradiance_size: 128,
        shadow_size: 128,
        mm_per_unit: dermis::scene::procedural::HEAD_MM_PER_UNIT,
        ..RenderSettings::default()
    };
    let mut r = SkinRenderer::new(
        &ctx,
        &head,
        &dermis::skin::profile::Profile::skin(),
        settings,
    )
    .unwrap();
    let lights = [
        Light::default_key(),
        "directional from=1,0.2,-1 intensity=1"
            .parse::<Light>()
            .unwrap(),
    ];
    let (lo, hi) = dermis::render::model_bounds(&head);
    let camera = dermis::scene::camera::Camera::framing(lo, hi, 1.0);
    r.render_image(&ctx, &camera, &lights, DebugView::Final)
        .unwrap();
    let names: Vec<&str> = r
        .timer()
        .read(&ctx)
        .unwrap()
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    for pass in ["shadow depth", "shadow tsm"] {
        assert_eq!(
            names.iter().filter(|n| **n == pass).count(),
            2,
            "{pass} in {names:?}"
        );
    }
}

/// The floors' description of a frame's textures (the passes' format constants and the settings'
/// sizes) is what the renderer really creates, wherever the renderer shows its textures: the
/// atlas, the irradiance, both chains' layers, HDR and output.
#[test]
fn bench_floors_describe_the_textures_the_renderer_creates() {
    let ctx = common::gpu();
    let head = builtin_head(HeadDetail::default());
    for method in ScatterMethod::ALL {
        let settings = RenderSettings {
            width: 96,
            height: 64,
            irradiance_size: 128,
            shadow_size: 128,
            method,
            ..RenderSettings::default()
        };
        let r = SkinRenderer::new(&ctx, &head, &Profile::skin(), settings.clone()).unwrap();
        let real = FrameTextures::of_renderer(&r, 2);
        let mut described = FrameTextures::for_settings(
            &settings,
            r.gaussian_count(),
            2,
            dermis::render::OUTPUT_FORMAT,
        );
        // How many Gaussians go to half resolution depends on the model's texel size, which
        // the settings alone do not give: the chain says.
        let full = r
            .chain()
            .first_half_resolution()
            .unwrap_or(r.gaussian_count());
        let half = (r.gaussian_count() - full) as u32;
        described.gaussians.layers = full as u32;
        described.half_words.layers = half;
        described.half_gaussians.layers = half;
        assert_eq!(real, described, "{method}");
        assert_eq!(
            (real.gaussians.layers + real.half_gaussians.layers) as usize,
            Profile::skin().gaussians.len()
        );
    }
}

/// `dermis bench --ceilings`: every path timed over a grid of `--irradiance-size`² and its rates
/// consistent with its time (the rates are what docs/PERFORMANCE.md divides the passes' traffic
/// by); a side the probes cannot cover is refused, naming it.
#[test]
fn ceilings_time_every_path() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("ceilings.json");
    let ceilings = |side: &str| {
        Command::new(env!("CARGO_BIN_EXE_dermis"))
            .args([
                "bench",
                "--ceilings",
                "--frames",
                "2",
                "--irradiance-size",
                side,
            ])
            .args(["--json", json.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let o = ceilings("256");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    let ceilings_found = report["ceilings"].as_array().unwrap();
    assert_eq!(report["size"], 256);
    assert_eq!(ceilings_found.len(), 13, "{report}");
    for c in ceilings_found {
        let path = c["path"].as_str().unwrap();
        assert!(text.contains(path), "{path} not printed:\n{text}");
        let ms = c["median_ms"].as_f64().unwrap();
        assert!(ms > 0.0, "{c}");
        assert_eq!(c["texels"], 256 * 256, "{c}");
        assert!(c["bytes"].as_u64().unwrap() >= 4 * 256 * 256, "{c}");
    }
    std::fs::remove_file(&json).unwrap();
    let o = ceilings("200");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--irradiance-size 200"),
        "{err}"
    );
    assert!(!json.exists(), "a refused run wrote {}", json.display());
}
