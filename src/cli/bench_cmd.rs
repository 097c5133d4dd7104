//! `dermis bench`: warm up, then render N frames with the key light turning a little each frame
//! (so nothing can be cached), and report per-pass GPU time from timestamp queries (median, p95),
//! the whole frame's GPU time, the CPU time to encode a frame, the bytes each pass must move at
//! least and the bandwidth that implies, and fps.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;

use super::render_cmd::{RenderOptions, open_gpu};
use super::scene_args::{SceneArgs, check_output_path};
use crate::measure::traffic::FrameTextures;
use crate::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use crate::scene::light::{Light, LightKind};
use crate::scene::spec::describe_extent;

#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Environment switches, for experiments (render and measure-profile read the last \
two too):\n  DERMIS_TIME_STEPS=1          time each step of the Gaussian chain as its own pass\n  \
DERMIS_WIDE=full|half|half:R  the wide Gaussians at full or half resolution (half after the first \
Gaussian whose 4σ reaches R atlas texels; default half:5)\n  \
DERMIS_BLUR=texel|tiled|auto|auto:R|linear|linear:R|columns|columns:R|strided|strided:R|strided:R:D  \
the blurs' kernels (columns:8: per texel up to a nominal radius of 8 texels, its pairs of taps by one \
bilinear sample at the atlas's resolution; tiled past it, but for the half-resolution v steps, all \
per texel; strided: that, with the half-resolution blurs' and screen space's taps as far apart as \
their sources' widths allow, to a tolerance of 10^-D, default 4; default strided)"
)]
pub struct BenchArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub render: RenderOptions,
    /// Frames measured after the warm-up.
    #[arg(long, default_value_t = 200)]
    pub frames: u32,
    /// Frames rendered first and not measured.
    #[arg(long, default_value_t = 20)]
    pub warmup: u32,
    /// Also write the report as JSON (for scripts).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Keep the lights still and turn the camera instead: shadows, irradiance and the Gaussian
    /// chain are then reused from the previous frame (a rigid head under fixed lights).
    #[arg(long = "static-light")]
    pub static_light: bool,
    /// Measure every combination of these irradiance sizes and screen sizes instead of one
    /// configuration, e.g. `--sweep` for 512,1024,2048,4096 × 720p,1080p,4K.
    #[arg(long)]
    pub sweep: bool,
    /// Measure both methods (tsd and ssss) at the same settings, one after the other, and print
    /// them side by side (overrides --method).
    #[arg(long = "compare-methods")]
    pub compare_methods: bool,
    /// Play the model's animation clip (the first, or --animation; the built-in head's `talk`)
    /// at 60 frames a second, so that the mesh deforms every frame: skinning and morphing, the
    /// atlas, the stretch maps and the shadows are redone each frame.
    #[arg(long)]
    pub animate: bool,
    /// The clip --animate plays, by name or index.
    #[arg(long, value_name = "NAME|INDEX", requires = "animate")]
    pub animation: Option<String>,
    /// Measure this adapter's ceilings instead of a frame: storage-texture writes of the
    /// frame's formats, a texture copied and a blur's loads through the shader, storage buffers
    /// read and written, a fragment shader's fill, each over a grid of --irradiance-size² (the
    /// atlas's 2048² by default; 1024² is a half-resolution layer's: the rates a pass's floor
    /// is set against on this card); --frames passes each, the median.
    #[arg(long, conflicts_with_all = ["sweep", "compare_methods", "animate", "static_light"])]
    pub ceilings: bool,
}

#[derive(Serialize, Debug, Clone)]
pub struct Stat {
    pub median_ms: f64,
    pub p95_ms: f64,
}

#[derive(Serialize, Debug, Clone)]
pub struct PassReport {
    pub name: String,
    pub gpu: Stat,
    /// The fewest bytes this pass must read and write (see
    /// [`FrameTextures::pass_floor_bytes`]).
    pub floor_bytes: f64,
    /// floor_bytes over the median time.
    pub achieved_gb_per_s: f64,
}

#[derive(Serialize, Debug, Clone)]
pub struct BenchReport {
    pub adapter: String,
    pub model: String,
    /// tsd or ssss.
    pub method: String,
    /// Anti-aliasing of the final image: none or fxaa.
    pub anti_aliasing: String,
    /// Where the composite shaded: compute (the visibility buffer) or raster.
    pub composite: String,
    /// Where the shadow maps were rasterised: compute or raster.
    pub shadow_maps: String,
    /// What made the visibility buffer of the last frame: compute, raster, or none (the raster
    /// composite).
    pub visibility: String,
    pub width: u32,
    pub height: u32,
    pub irradiance_size: u32,
    pub shadow_size: u32,
    pub gaussians: usize,
    /// How many of the last Gaussians the chain blurred at half resolution (0: none).
    pub half_resolution_gaussians: usize,
    pub frames: u32,
    /// Lights held still (lighting reused from frame to frame) rather than turning.
    pub static_light: bool,
    /// The mesh deformed every frame (--animate).
    pub animated: bool,
    pub timestamps: bool,
    pub passes: Vec<PassReport>,
    /// First pass start to last pass end, from timestamps (0 without them).
    pub frame_gpu: Stat,
    /// Submit to idle, wall clock.
    pub frame_wall: Stat,
    /// Recording and finishing the command buffer on the CPU, each frame after the GPU went idle
    /// (the frames timed on the GPU).
    pub cpu_encode: Stat,
    /// The same with frames submitted back to back, at most [`IN_FLIGHT`] unfinished (as a host
    /// records a frame while the GPU draws the last), timestamps off.
    pub cpu_encode_in_flight: Stat,
    pub fps: f64,
    /// The environment lighting the model ("none" without one).
    pub environment: String,
    /// Once per environment and mesh, on the CPU, seconds: prefiltering its specular (and the
    /// projection source), and the mesh's occlusion by rays with the atlas baked again.
    pub environment_prefilter_s: f64,
    pub environment_occlusion_s: f64,
}

fn stat(mut v: Vec<f64>) -> Stat {
    if v.is_empty() {
        return Stat {
            median_ms: 0.0,
            p95_ms: 0.0,
        };
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    Stat {
        median_ms: at(0.5),
        p95_ms: at(0.95),
    }
}

/// Frames a host keeps unfinished while it records the next (the in-flight encode figure).
pub const IN_FLIGHT: usize = 2;

/// Runs one configuration.
pub fn bench_once(
    ctx: &crate::gpu::GpuContext,
    scene: &crate::scene::spec::Scene,
    settings: RenderSettings,
    frames: u32,
    warmup: u32,
    static_light: bool,
    animate: Option<usize>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<BenchReport> {
    let mut renderer = SkinRenderer::new(ctx, &scene.model, &scene.profile, settings.clone())?;
    super::render_cmd::note_composite(&renderer);
    // DERMIS_TIME_STEPS=1: the Gaussian chain's steps timed one by one.
    renderer
        .timer()
        .time_steps(std::env::var("DERMIS_TIME_STEPS").is_ok_and(|v| v == "1"));
    let (mut prefilter_s, mut occlusion_s) = (0.0, 0.0);
    if let Some(env) = &scene.environment {
        let t0 = std::time::Instant::now();
        let settings = env.settings();
        prefilter_s = t0.elapsed().as_secs_f64();
        let t1 = std::time::Instant::now();
        renderer.set_environment(ctx, Some(settings));
        ctx.wait_idle()?;
        occlusion_s = t1.elapsed().as_secs_f64();
    }
    let camera = scene.camera_for(settings.width as f32 / settings.height as f32);
    let base = scene.lights.clone();
    let shadow_layers = base.iter().filter(|l| l.casts_shadow).count();
    let target = renderer.output_texture().create_view(&Default::default());
    let (mut per_pass, mut frame_gpu, mut frame_wall, mut encode) = (
        Vec::<(String, Vec<f64>)>::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let total = warmup + frames;
    let started = Instant::now();
    let mut measured_wall = 0.0;
    // Frame f's camera and lights: the first light turned a little each frame, so that shadows
    // and irradiance must be redone; or, with static lights, the camera turned about its target.
    let frame_inputs = |f: u32| {
        let a = 0.002 * f as f32;
        let mut camera = camera.clone();
        if static_light {
            camera.eye =
                camera.target + glam::Quat::from_rotation_y(a) * (camera.eye - camera.target);
        }
        let lights: Vec<Light> = base
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let mut l = l.clone();
                if i == 0 && !static_light {
                    let turn = glam::Quat::from_rotation_y(a);
                    match &mut l.kind {
                        LightKind::Directional { from } => *from = turn * *from,
                        // A spot key light turns about its target.
                        LightKind::Spot {
                            position, target, ..
                        } => *position = *target + turn * (*position - *target),
                        LightKind::Point { position, .. } => *position = turn * *position,
                    }
                }
                l
            })
            .collect();
        (camera, lights)
    };
    // Frame f recorded and finished: the command buffer and the CPU time it took.
    let record = |renderer: &mut SkinRenderer, f: u32| -> Result<(wgpu::CommandBuffer, f64)> {
        let (camera, lights) = frame_inputs(f);
        let t0 = Instant::now();
        if let (Some(clip), Some(rig)) = (animate, scene.model.rig.as_deref()) {
            let mut pose = rig.rest_pose();
            rig.sample(clip, rig.wrap_time(clip, f as f32 / 60.0, true), &mut pose);
            renderer.set_pose(ctx, &pose);
        }
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("bench frame"),
            });
        renderer.encode_frame(ctx, &mut enc, &camera, &lights, DebugView::Final, &target)?;
        let cmd = ctx.checked("recording a bench frame", || enc.finish())?;
        Ok((cmd, t0.elapsed().as_secs_f64() * 1e3))
    };
    for f in 0..total {
        let (cmd, t_enc) = record(&mut renderer, f)?;
        let t1 = Instant::now();
        ctx.queue.submit([cmd]);
        let (passes, gpu_ms) = renderer.timer().read_frame(ctx)?;
        ctx.wait_idle()?;
        let t_wall = t1.elapsed().as_secs_f64() * 1e3;
        if f >= warmup {
            measured_wall += t_enc + t_wall;
            encode.push(t_enc);
            frame_wall.push(t_wall);
            frame_gpu.push(gpu_ms);
            // A pass drawn several times in a frame (one shadow layer per light) counts as their sum.
            let mut frame: Vec<(&str, f64)> = Vec::new();
            for (name, ms) in passes {
                match frame.iter_mut().find(|(n, _)| *n == name) {
                    Some((_, t)) => *t += ms,
                    None => frame.push((name, ms)),
                }
            }
            for (name, ms) in frame {
                match per_pass.iter_mut().find(|(n, _)| n == name) {
                    Some((_, v)) => v.push(ms),
                    None => per_pass.push((name.to_string(), vec![ms])),
                }
            }
        }
        if let Some(p) = progress {
            p.inc(1);
        }
    }
    let _ = started;
    // The CPU side as a host that records a frame while the GPU draws the last one sees it: the
    // same frames again, submitted back to back with at most IN_FLIGHT unfinished, timestamps
    // off (the loop above waits for each frame, so it records with cold caches).
    let timestamps = renderer.timer().enabled();
    *renderer.timer() = crate::gpu::timing::PassTimer::disabled();
    let mut in_flight = std::collections::VecDeque::new();
    let mut encode_in_flight = Vec::new();
    for f in 0..total {
        let (cmd, t_enc) = record(&mut renderer, f)?;
        in_flight.push_back(ctx.queue.submit([cmd]));
        if in_flight.len() > IN_FLIGHT
            && let Some(oldest) = in_flight.pop_front()
        {
            ctx.device
                .poll(wgpu::PollType::Wait {
                    submission_index: Some(oldest),
                    timeout: None,
                })
                .map_err(|e| anyhow::anyhow!("waiting for a bench frame: {e}"))?;
        }
        if f >= warmup {
            encode_in_flight.push(t_enc);
        }
    }
    ctx.wait_idle()?;
    let gaussians = renderer.gaussian_count();
    let textures = FrameTextures::of_renderer(&renderer, shadow_layers);
    let passes = per_pass
        .into_iter()
        .map(|(name, v)| {
            let gpu = stat(v);
            let floor = textures.pass_floor_bytes(&name);
            let achieved = if gpu.median_ms > 0.0 {
                floor / (gpu.median_ms * 1e-3) / 1e9
            } else {
                0.0
            };
            PassReport {
                name,
                gpu,
                floor_bytes: floor,
                achieved_gb_per_s: achieved,
            }
        })
        .collect();
    Ok(BenchReport {
        adapter: ctx.describe(),
        model: scene.label.clone(),
        method: settings.method.key().to_string(),
        anti_aliasing: settings.anti_aliasing.key().to_string(),
        composite: place(renderer.composite_in_compute()),
        shadow_maps: place(renderer.shadow_maps_in_compute()),
        visibility: match renderer.composite_in_compute() {
            true => place(renderer.visibility_in_compute()),
            false => "none".to_string(),
        },
        width: settings.width,
        height: settings.height,
        irradiance_size: settings.irradiance_size,
        shadow_size: settings.shadow_size,
        gaussians,
        half_resolution_gaussians: renderer
            .chain()
            .first_half_resolution()
            .map_or(0, |first| gaussians - first),
        frames,
        static_light,
        animated: animate.is_some(),
        timestamps,
        passes,
        frame_gpu: stat(frame_gpu),
        frame_wall: stat(frame_wall),
        cpu_encode: stat(encode),
        cpu_encode_in_flight: stat(encode_in_flight),
        fps: frames as f64 / (measured_wall * 1e-3).max(1e-9),
        environment: scene
            .environment
            .as_ref()
            .map_or("none".to_string(), |e| e.environment.name.clone()),
        environment_prefilter_s: prefilter_s,
        environment_occlusion_s: occlusion_s,
    })
}

/// Where a pass made both ways ran, as the report names it.
fn place(in_compute: bool) -> String {
    if in_compute { "compute" } else { "raster" }.to_string()
}

fn print_report(r: &BenchReport) {
    println!(
        "{} — {} ({}, aa {}, {} composite, {} shadow maps, {} visibility) at {}×{}, irradiance {}², shadow {}², {} Gaussians ({} at half resolution), {} frames",
        r.adapter,
        r.model,
        r.method,
        r.anti_aliasing,
        r.composite,
        r.shadow_maps,
        r.visibility,
        r.width,
        r.height,
        r.irradiance_size,
        r.shadow_size,
        r.gaussians,
        r.half_resolution_gaussians,
        r.frames
    );
    if !r.timestamps {
        println!("  this adapter has no timestamp queries: wall-clock times only");
    }
    if r.animated {
        println!(
            "  animated: the mesh is skinned and morphed every frame, and its atlas, stretch maps and shadows redone"
        );
    }
    if r.environment != "none" {
        println!(
            "  environment '{}': prefiltered in {:.2} s, mesh occlusion and atlas in {:.2} s (once)",
            r.environment, r.environment_prefilter_s, r.environment_occlusion_s
        );
    }
    println!(
        "  {:<22} {:>10} {:>10} {:>12} {:>10}",
        "pass", "median ms", "p95 ms", "floor MB", "GB/s"
    );
    for p in &r.passes {
        println!(
            "  {:<22} {:>10.4} {:>10.4} {:>12.1} {:>10.1}",
            p.name,
            p.gpu.median_ms,
            p.gpu.p95_ms,
            p.floor_bytes / 1e6,
            p.achieved_gb_per_s
        );
    }
    println!(
        "  frame GPU {:.4} ms (p95 {:.4}); wall {:.3} ms; CPU encode {:.4} ms (p95 {:.4}), {:.4} with frames in flight (p95 {:.4}); {:.0} fps",
        r.frame_gpu.median_ms,
        r.frame_gpu.p95_ms,
        r.frame_wall.median_ms,
        r.cpu_encode.median_ms,
        r.cpu_encode.p95_ms,
        r.cpu_encode_in_flight.median_ms,
        r.cpu_encode_in_flight.p95_ms,
        r.fps
    );
}

/// The methods side by side, per configuration (reports come in pairs: tsd, then ssss).
fn print_comparison(reports: &[BenchReport]) {
    println!(
        "\n  {:<24} {:>14} {:>14} {:>10}",
        "median frame GPU ms", "tsd", "ssss", "ssss/tsd"
    );
    for pair in reports.chunks_exact(2) {
        let (t, s) = (&pair[0], &pair[1]);
        let ratio = if t.frame_gpu.median_ms > 0.0 {
            s.frame_gpu.median_ms / t.frame_gpu.median_ms
        } else {
            0.0
        };
        println!(
            "  {:<24} {:>14.4} {:>14.4} {:>10.2}",
            format!("{}×{}, atlas {}²", t.width, t.height, t.irradiance_size),
            t.frame_gpu.median_ms,
            s.frame_gpu.median_ms,
            ratio
        );
    }
}

pub fn run(args: &BenchArgs) -> Result<()> {
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    if let Some(j) = &args.json {
        check_output_path(j, "--json")?;
    }
    if args.ceilings {
        return run_ceilings(args);
    }
    let scene = args.scene.load()?;
    eprintln!("{}", describe_extent(&scene));
    let base = args.render.settings(&scene)?;
    let animate = if args.animate {
        let motion = super::motion_args::MotionArgs {
            time: Some(0.0),
            animation: args.animation.clone(),
            morphs: Vec::new(),
        };
        motion
            .clip(&scene.model)
            .map_err(|e| anyhow::anyhow!("--animate: {e}"))?
    } else {
        None
    };
    let ctx = open_gpu(&args.render.adapter)?;
    let configs: Vec<RenderSettings> = if args.sweep {
        let mut v = Vec::new();
        for n in [512, 1024, 2048, 4096] {
            for (w, h) in [(1280, 720), (1920, 1080), (3840, 2160)] {
                v.push(RenderSettings {
                    irradiance_size: n,
                    width: w,
                    height: h,
                    ..base.clone()
                });
            }
        }
        v
    } else {
        vec![base]
    };
    let configs: Vec<RenderSettings> = if args.compare_methods {
        configs
            .into_iter()
            .flat_map(|s| {
                ScatterMethod::ALL.map(|method| RenderSettings {
                    method,
                    ..s.clone()
                })
            })
            .collect()
    } else {
        configs
    };
    let bar =
        indicatif::ProgressBar::new(((args.frames + args.warmup) as usize * configs.len()) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames {elapsed}/{eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut reports = Vec::new();
    for s in configs {
        let r = bench_once(
            &ctx,
            &scene,
            s,
            args.frames,
            args.warmup,
            args.static_light,
            animate,
            Some(&bar),
        )?;
        bar.suspend(|| print_report(&r));
        reports.push(r);
    }
    bar.finish_and_clear();
    if args.compare_methods {
        print_comparison(&reports);
    }
    if let Some(path) = &args.json {
        let text = if reports.len() == 1 {
            serde_json::to_string_pretty(&reports[0])?
        } else {
            serde_json::to_string_pretty(&reports)?
        };
        crate::io::write_bytes_atomic(path, text.as_bytes())
            .with_context(|| format!("writing --json {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// `dermis bench --ceilings`: the adapter's ceilings, printed (and written as JSON with --json).
fn run_ceilings(args: &BenchArgs) -> Result<()> {
    use crate::measure::ceilings;
    let side = args.render.irradiance_size;
    if !side.is_multiple_of(ceilings::SIDE_STEP) {
        bail!(
            "--irradiance-size {side}: the ceilings' grid side must be a multiple of {}",
            ceilings::SIDE_STEP
        );
    }
    let ctx = open_gpu(&args.render.adapter)?;
    eprintln!(
        "measuring the ceilings of {} over a {side}² grid, {} passes each…",
        ctx.describe(),
        args.frames
    );
    let found = ceilings::measure(&ctx, args.frames, side).context("measuring the ceilings")?;
    println!("{}", ctx.describe());
    println!(
        "  {:<36} {:>10} {:>12} {:>10} {:>12}",
        "path", "median ms", "Gtexel/s", "TB/s", "Gload/s"
    );
    for c in &found {
        println!(
            "  {:<36} {:>10.4} {:>12.1} {:>10.3} {:>12.1}",
            c.path,
            c.median_ms,
            c.gtexels_per_s(),
            c.tb_per_s(),
            c.gloads_per_s()
        );
    }
    if let Some(path) = &args.json {
        #[derive(Serialize)]
        struct Report<'a> {
            adapter: String,
            size: u32,
            passes: u32,
            ceilings: &'a [ceilings::Ceiling],
        }
        let report = Report {
            adapter: ctx.describe(),
            size: side,
            passes: args.frames,
            ceilings: &found,
        };
        crate::io::write_bytes_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())
            .with_context(|| format!("writing --json {}", path.display()))?;
    }
    Ok(())
}
