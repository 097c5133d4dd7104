//! `dermis reference`: the exact object-space answer on the CPU, and how far the GPU's result is
//! from it, texture space or screen space (docs/ACCURACY.md explains the method and the numbers).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::render_cmd::{RenderOptions, open_gpu};
use super::scene_args::{SceneArgs, check_output_path, describe_extent};
use crate::reference::convolve::Quadrature;
use crate::reference::stats::ErrorStats;
use crate::reference::{self, ReferenceOptions, Report, Setup};
use crate::render::ScatterMethod;

#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Example:\n  dermis reference --irradiance-size 1024 --samples 20000 --compare-stretch \\\n      \
    --out report.json --error-image error.png\n\n\
    --width and --height are the image size of --method ssss (and of its view, the scene's \
    camera); the error image's panels are --image-size square."
)]
pub struct ReferenceArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub render: RenderOptions,
    /// Points, drawn uniformly by area over the skin, where the exitance is computed on the CPU
    /// and compared with the GPU's.
    #[arg(long, default_value_t = 20_000)]
    pub samples: usize,
    /// Seed of the sample points.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Refine the convolution's quadrature: every sub-triangle spacing divided by this (its cost
    /// grows with the square). 1: σ/2 per Gaussian, at most 0.4 mm.
    #[arg(long, default_value_t = 1.0)]
    pub quadrature: f32,
    /// Also run the GPU chain with the stretch correction the other way (on if --no-stretch is
    /// given, off otherwise) and report both.
    #[arg(long = "compare-stretch")]
    pub compare_stretch: bool,
    /// Measure both methods (tsd and ssss) against the same reference (overrides --method).
    /// Screen space has values only where the scene's camera sees the skin.
    #[arg(long = "compare-methods")]
    pub compare_methods: bool,
    /// The report (JSON), written atomically.
    #[arg(long, value_name = "JSON")]
    pub out: PathBuf,
    /// A picture of the error (PNG): the atlas and the head, one row per stretch setting.
    #[arg(long = "error-image", value_name = "PNG")]
    pub error_image: Option<PathBuf>,
    /// The same picture against the reference computed from the GPU's own irradiance atlas: the
    /// error of the diffusion alone (no shadow-map or irradiance-sampling differences).
    #[arg(long = "diffusion-error-image", value_name = "PNG")]
    pub diffusion_error_image: Option<PathBuf>,
    /// Relative error (%) at the ends of the error image's colour scale.
    #[arg(long = "error-scale", value_name = "PERCENT", default_value_t = 10.0)]
    pub error_scale: f64,
    /// Also write every sample point as CSV: position (mm), atlas UV, the geometric and the shading normal, the kinds of place
    /// (shadow edge, seam, fold), both references, both irradiances and the GPU's result for each
    /// stretch setting.
    #[arg(long = "points-csv", value_name = "CSV")]
    pub points_csv: Option<PathBuf>,
    /// Side of each panel of the error image, pixels.
    #[arg(long = "image-size", default_value_t = 512)]
    pub image_size: u32,
}

fn percent(x: f64) -> String {
    if x.is_finite() {
        format!("{:.2}%", 100.0 * x)
    } else {
        "n/a".into()
    }
}

fn line(name: &str, s: &ErrorStats) -> String {
    format!(
        "  {name:<34} RMS r/g/b {} {} {}   p95 {} {} {}   max {} {} {}   ({} points)",
        percent(s.red.rms),
        percent(s.green.rms),
        percent(s.blue.rms),
        percent(s.red.p95),
        percent(s.green.p95),
        percent(s.blue.p95),
        percent(s.red.max),
        percent(s.green.max),
        percent(s.blue.max),
        s.points
    )
}

pub fn run(args: &ReferenceArgs) -> Result<()> {
    check_output_path(&args.out, "--out")?;
    if let Some(p) = &args.error_image {
        check_output_path(p, "--error-image")?;
    }
    if let Some(p) = &args.points_csv {
        check_output_path(p, "--points-csv")?;
    }
    if let Some(p) = &args.diffusion_error_image {
        check_output_path(p, "--diffusion-error-image")?;
    }
    if args.samples == 0 {
        bail!("--samples 0: give at least one sample point");
    }
    if !(args.quadrature.is_finite() && args.quadrature >= 0.25 && args.quadrature <= 16.0) {
        bail!(
            "--quadrature {}: use a refinement factor between 0.25 and 16",
            args.quadrature
        );
    }
    if !(args.error_scale.is_finite() && args.error_scale > 0.0) {
        bail!(
            "--error-scale {}: must be a positive percentage",
            args.error_scale
        );
    }
    if !(16..=4096).contains(&args.image_size) {
        bail!("--image-size {}: use 16 to 4096 pixels", args.image_size);
    }
    if args.render.no_sss {
        bail!("--no-sss: the reference measures the scattering; leave it on");
    }
    let scene = args.scene.load()?;
    eprintln!("{}", describe_extent(&scene));
    let environment = scene.environment.as_ref().map(|e| e.settings());
    if !scene.model.primitives.iter().any(|p| p.has_uv) {
        bail!(
            "{}: no primitive has texture coordinates, so nothing is scattered in the atlas and \
             there is nothing to compare; give a model with UVs",
            scene.label
        );
    }
    let settings = args.render.settings(&scene)?;
    let ctx = open_gpu(&args.render.adapter)?;
    let texture_space = args.compare_methods || settings.method == ScatterMethod::TextureSpace;
    let mut stretch = Vec::new();
    if texture_space {
        stretch.push(settings.stretch);
        if args.compare_stretch {
            stretch.push(!settings.stretch);
        }
    }
    let view = scene.camera_for(settings.width as f32 / settings.height as f32);
    let screen_space =
        (args.compare_methods || settings.method == ScatterMethod::ScreenSpace).then_some(&view);
    eprintln!(
        "GPU: scattering passes at irradiance {}² (texture space with stretch {:?}{})…",
        settings.irradiance_size,
        stretch,
        if screen_space.is_some() {
            format!("; screen space at {}×{}", settings.width, settings.height)
        } else {
            String::new()
        }
    );
    let gpu = reference::run_gpu(
        &ctx,
        &scene.model,
        &scene.profile,
        &settings,
        &scene.lights,
        &stretch,
        screen_space,
        environment.as_ref(),
    )?;
    drop(ctx);
    eprintln!("GPU: {:.1} s", gpu.seconds);

    let setup = Setup {
        model: &scene.model,
        profile: &scene.profile,
        lights: &scene.lights,
        settings: &settings,
        environment: environment.as_ref(),
    };
    if let Some(env) = &environment {
        eprintln!(
            "environment '{}': its light at every vertex by {} rays on the CPU…",
            env.light.name,
            crate::reference::environment::RAYS
        );
    }
    let options = ReferenceOptions {
        samples: args.samples,
        seed: args.seed,
        quadrature: Quadrature::default().refined(args.quadrature),
        ..ReferenceOptions::default()
    };
    let edge_radius =
        reference::shadow_edge_radius_mm(gpu.shadow_texel_mm, gpu.nominal_mm_per_texel);
    let bar = indicatif::ProgressBar::new(args.samples as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "reference {bar:40} {pos}/{len} points {elapsed}/{eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let reference = reference::compute_reference(
        &setup,
        Some(&gpu.irradiance),
        edge_radius,
        &options,
        Some(&bar),
    );
    bar.finish_and_clear();
    eprintln!(
        "reference: {} points over {:.0} mm² of skin, {:.2e} integrand evaluations, {:.1} s",
        reference.points.len(),
        reference.surface_area_mm2,
        reference.evaluations as f64,
        reference.seconds
    );
    let comparisons: Vec<_> = gpu
        .runs
        .iter()
        .map(|run| reference::compare(&reference, run))
        .collect();
    let report = Report::new(
        &scene.label,
        &setup,
        &options,
        &gpu,
        &reference,
        &comparisons,
    );

    if let Some(irr) = &report.irradiance_gpu_vs_cpu {
        println!("irradiance, GPU atlas against CPU (ray-cast shadows):");
        println!(
            "{}",
            line("away from shadow edges", &irr.away_from_shadow_edges)
        );
        println!("{}", line("all points", &irr.all));
    }
    for (run, c) in report.runs.iter().zip(&comparisons) {
        println!(
            "GPU diffuse, {} ({} of {} points have a value):",
            c.label,
            run.points_with_values,
            reference.points.len()
        );
        for (name, split) in [
            ("CPU", Some(&run.against_cpu_irradiance)),
            ("GPU", run.against_gpu_irradiance.as_ref()),
        ] {
            let Some(s) = split else { continue };
            println!("  against the reference from the {name} irradiance:");
            println!("{}", line("  all points", &s.all));
            println!(
                "{}",
                line("  away from shadow edges", &s.away_from_shadow_edges)
            );
            println!("{}", line("    smooth skin", &s.smooth));
            println!("{}", line("    near seams", &s.near_seams));
            println!("{}", line("    folds (thin parts, creases)", &s.folds));
        }
    }

    let json = serde_json::to_vec_pretty(&report).context("encoding the report")?;
    crate::io::write_bytes_atomic(&args.out, &json)
        .with_context(|| format!("writing --out {}", args.out.display()))?;
    eprintln!("wrote {}", args.out.display());
    if let Some(path) = &args.points_csv {
        let text = reference::points_csv(&reference, &comparisons);
        crate::io::write_bytes_atomic(path, text.as_bytes())
            .with_context(|| format!("writing --points-csv {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    let camera = scene.camera_for(1.0);
    for (path, against_gpu, name) in [
        (&args.error_image, false, "--error-image"),
        (&args.diffusion_error_image, true, "--diffusion-error-image"),
    ] {
        let Some(path) = path else { continue };
        let (w, h, rgb) = reference::error_image(
            &scene.model,
            &camera,
            &gpu,
            &reference,
            &comparisons,
            against_gpu,
            args.image_size,
            args.error_scale / 100.0,
        );
        crate::io::save_png_rgb8(path, w, h, &rgb)
            .with_context(|| format!("writing {name} {}", path.display()))?;
        eprintln!(
            "wrote {} (rows: {}; colour: −{e}% blue … +{e}% red, GPU against the {} reference)",
            path.display(),
            comparisons
                .iter()
                .map(|c| c.label.as_str())
                .collect::<Vec<_>>()
                .join(", then "),
            if against_gpu {
                "GPU-irradiance"
            } else {
                "CPU-irradiance"
            },
            e = args.error_scale
        );
    }
    Ok(())
}
