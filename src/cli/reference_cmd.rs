//! `dermis reference`: the exact object-space answer on the CPU, and how far the GPU's result is
//! from it, texture space or screen space (docs/ACCURACY.md explains the method and the numbers).
//! The check is [`crate::measure::reference::check`]; this poses the model as the motion options
//! say, prints the check's progress and results, and writes the report and the pictures.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::measure_error;
use super::motion_args::MotionArgs;
use super::render_cmd::{RenderOptions, open_gpu};
use super::scene_args::{SceneArgs, check_output_path};
use crate::measure::reference::{
    CheckOptions, CheckScene, FrameRecord, Progress, check, report_json,
};
use crate::reference::stats::ErrorStats;
use crate::reference::{self, GpuAtlases, Reference};
use crate::render::environment::EnvironmentSettings;
use crate::scene::animation::motion::parse_morph;
use crate::scene::animation::{Pose, posed_model};
use crate::scene::mesh::Model;
use crate::scene::spec::describe_extent;

#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Example:\n  dermis reference --irradiance-size 1024 --samples 20000 --compare-stretch \\\n      \
    --out report.json --error-image error.png\n\n\
    --width and --height are the image size of --method ssss (and of its view, the scene's \
    camera); the error image's panels are --image-size square.\n\n\
    With --time, --animation or --morph both the CPU reference and the GPU measure one frame of \
    the moving model: the CPU deformation (Rig::deform) of that pose, taken as a static mesh. The \
    GPU's own deformation pass is not what is measured here; tests/deform_gpu.rs holds it to \
    Rig::deform within 2e-7 of the model's size. The report's \"pose\" says which frame."
)]
pub struct ReferenceArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub render: RenderOptions,
    #[command(flatten)]
    pub motion: MotionArgs,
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

/// The record of the frame that `pose` draws, from the motion options that chose it.
fn frame_record(
    motion: &MotionArgs,
    model: &Model,
    posed: &Model,
    pose: &Pose,
    mm_per_unit: f32,
) -> Result<FrameRecord> {
    let clip_index = motion.clip(model)?;
    let mut morphs = BTreeMap::new();
    for m in &motion.morphs {
        let (name, w) = parse_morph(m)?;
        morphs.insert(name.to_string(), w);
    }
    FrameRecord::new(
        model,
        posed,
        pose,
        mm_per_unit,
        motion.time,
        clip_index,
        morphs,
    )
    .context("a pose was given for a model without a rig")
}

/// The check's progress on stderr, the reference's points on a progress bar.
#[derive(Default)]
struct Printed {
    bar: std::sync::OnceLock<indicatif::ProgressBar>,
}

impl Progress for Printed {
    fn gpu_started(
        &self,
        irradiance_size: u32,
        stretch: &[bool],
        screen_space: Option<(u32, u32)>,
    ) {
        eprintln!(
            "GPU: scattering passes at irradiance {}² (texture space with stretch {:?}{})…",
            irradiance_size,
            stretch,
            match screen_space {
                Some((w, h)) => format!("; screen space at {w}×{h}"),
                None => String::new(),
            }
        );
    }

    fn gpu_finished(&self, gpu: &GpuAtlases) {
        eprintln!("GPU: {:.1} s", gpu.seconds);
    }

    fn reference_started(&self, points: usize, environment: Option<&EnvironmentSettings>) {
        if let Some(env) = environment {
            eprintln!(
                "environment '{}': its light at every vertex by {} rays on the CPU…",
                env.light.name,
                crate::reference::environment::RAYS
            );
        }
        let bar = indicatif::ProgressBar::new(points as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "reference {bar:40} {pos}/{len} points {elapsed}/{eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let _ = self.bar.set(bar);
    }

    fn point_done(&self) {
        if let Some(bar) = self.bar.get() {
            bar.inc(1);
        }
    }

    fn reference_finished(&self, reference: &Reference) {
        if let Some(bar) = self.bar.get() {
            bar.finish_and_clear();
        }
        eprintln!(
            "reference: {} points over {:.0} mm² of skin, {:.2e} integrand evaluations, {:.1} s",
            reference.points.len(),
            reference.surface_area_mm2,
            reference.evaluations as f64,
            reference.seconds
        );
    }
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
    let options = CheckOptions {
        samples: args.samples,
        seed: args.seed,
        quadrature: args.quadrature,
        compare_stretch: args.compare_stretch,
        compare_methods: args.compare_methods,
    };
    options.check().map_err(measure_error)?;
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
    let settings = args.render.settings(&scene)?;
    // One frame of a moving model, measured as the static mesh the CPU deformation gives (the
    // GPU's deformation is tested on its own, tests/deform_gpu.rs).
    let (posed, frame) = match args.motion.pose(&scene.model)? {
        Some(pose) => {
            let posed = posed_model(&scene.model, &pose);
            let frame = frame_record(
                &args.motion,
                &scene.model,
                &posed,
                &pose,
                settings.mm_per_unit,
            )?;
            eprintln!(
                "pose: clip {} at {} s, morphs {:?}; vertices moved up to {:.2} mm",
                frame.clip.as_deref().unwrap_or("none"),
                frame
                    .clip_time_s
                    .map_or_else(|| "-".to_string(), |t| format!("{t:.3}")),
                frame.morphs,
                frame.max_displacement_mm
            );
            (Some(posed), Some(frame))
        }
        None => (None, None),
    };
    let model = posed.as_ref().unwrap_or(&scene.model);
    let environment = scene.environment.as_ref().map(|e| e.settings());
    let view = scene.camera_for(settings.width as f32 / settings.height as f32);
    let check_scene = CheckScene {
        label: &scene.label,
        model,
        profile: &scene.profile,
        lights: &scene.lights,
        settings: &settings,
        environment: environment.as_ref(),
        view: &view,
    };
    // The model must have UVs before a GPU is opened for it.
    if !model.primitives.iter().any(|p| p.has_uv) {
        return Err(measure_error(
            crate::measure::MeasureError::NoTextureCoordinates {
                model: scene.label.clone(),
            },
        ));
    }
    let ctx = open_gpu(&args.render.adapter)?;
    let progress = Printed::default();
    let result = check(&ctx, &check_scene, &options, &progress).map_err(measure_error)?;
    drop(ctx);
    let (gpu, reference, comparisons, report) = (
        &result.gpu,
        &result.reference,
        &result.comparisons,
        &result.report,
    );

    if let Some(irr) = &report.irradiance_gpu_vs_cpu {
        println!("irradiance, GPU atlas against CPU (ray-cast shadows):");
        println!(
            "{}",
            line("away from shadow edges", &irr.away_from_shadow_edges)
        );
        println!("{}", line("all points", &irr.all));
    }
    for (run, c) in report.runs.iter().zip(comparisons) {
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

    let json = report_json(report, frame.as_ref()).context("encoding the report")?;
    crate::io::write_bytes_atomic(&args.out, &json)
        .with_context(|| format!("writing --out {}", args.out.display()))?;
    eprintln!("wrote {}", args.out.display());
    if let Some(path) = &args.points_csv {
        let text = reference::points_csv(reference, comparisons);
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
            model,
            &camera,
            gpu,
            reference,
            comparisons,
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
