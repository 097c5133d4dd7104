//! `dermis measure-profile`: the impulse-response check of SKIN-TECHNIQUE.md. The measuring is
//! [`crate::measure::profile`]'s; this reads the options, prints what it returns and writes the
//! radial profile next to the analytic R(r) as CSV (its header [`crate::measure::profile::CSV_HEADER`]).
//!
//! `--method ssss` measures the screen-space chain (`--mm-per-texel` is then mm per pixel at the
//! centre, `--tilt` tilts the patch); `--morph-stretch-u K` stretches the patch on the GPU by a
//! morph target before the impulse.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::measure_error;
use super::render_cmd::open_gpu;
use super::scene_args::{check_output_path, load_profile};
use crate::measure::profile::{MeasureOptions, measure};
use crate::render::ScatterMethod;

#[derive(Args, Debug, Clone)]
pub struct MeasureArgs {
    /// Diffusion profile file (TOML); default: the built-in skin profile.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,
    /// Millimetres of surface per texel along v (along u it is this times --stretch-u). The
    /// default resolves the narrowest Gaussian (σ 0.08 mm).
    #[arg(long = "mm-per-texel", default_value_t = 0.05)]
    pub mm_per_texel: f32,
    /// Stretch the patch along u by this factor (its texels cover K times more mm along u); with
    /// the stretch maps on, the measured spread must stay round in mm.
    #[arg(long = "stretch-u", default_value_t = 1.0)]
    pub stretch_u: f32,
    /// Stretch the patch along u by this factor through a morph target instead: the patch is
    /// built at rest (stretch 1) with a rig whose target `stretch_u` makes it K times longer
    /// along u, posed at weight 1 on the GPU (the stretch maps must follow the deformation).
    /// The spread is measured with the deformed spacing. Not with --stretch-u or --method ssss.
    #[arg(long = "morph-stretch-u", value_name = "K")]
    pub morph_stretch_u: Option<f32>,
    /// Atlas side in texels. The patch must hold the widest Gaussian (out to 8 mm and beyond).
    #[arg(long = "size", default_value_t = 512)]
    pub size: u32,
    /// Blur with the nominal texel size instead of the stretch maps.
    #[arg(long = "no-stretch")]
    pub no_stretch: bool,
    /// Which method spreads the impulse: tsd (the atlas chain) or ssss (the screen-space chain;
    /// then --mm-per-texel is mm per pixel at the centre of the image and --size its side).
    #[arg(long, value_name = "METHOD", default_value = "tsd")]
    pub method: ScatterMethod,
    /// ssss only: view the patch tilted by this many degrees about the image's horizontal axis
    /// (0: head-on). The blur's slope correction must keep the spread round in mm of surface.
    #[arg(long, default_value_t = 0.0, value_name = "DEGREES")]
    pub tilt: f32,
    /// GPU adapter (part of its name).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Output CSV with the header `r_mm,red,green,blue,analytic_red,analytic_green,analytic_blue`.
    #[arg(long, value_name = "CSV")]
    pub out: PathBuf,
}

pub fn run(args: &MeasureArgs) -> Result<()> {
    check_output_path(&args.out, "--out")?;
    let profile = load_profile(args.profile.as_deref())?;
    let ctx = open_gpu(&args.adapter)?;
    let opts = MeasureOptions {
        mm_per_texel: args.mm_per_texel,
        stretch_u: args.stretch_u,
        size: args.size,
        stretch: !args.no_stretch,
        method: args.method,
        tilt_deg: args.tilt,
        morph_stretch_u: args.morph_stretch_u,
        // Benchmark switches, as `dermis bench` reads them.
        wide_gaussians: crate::render::gaussian_chain::WideGaussians::from_env(),
        blur_taps: crate::render::gaussian_chain::BlurTaps::from_env(),
    };
    match opts.method {
        ScatterMethod::TextureSpace => eprintln!(
            "measuring profile '{}' on a {}² patch, {} × {} mm per texel (u × v{}), stretch maps {}…",
            profile.name,
            opts.size,
            opts.mm_per_texel * opts.stretch_u * opts.morph_stretch_u.unwrap_or(1.0),
            opts.mm_per_texel,
            if opts.morph_stretch_u.is_some() {
                ", stretched by a morph target on the GPU"
            } else {
                ""
            },
            if opts.stretch { "on" } else { "off" }
        ),
        ScatterMethod::ScreenSpace => eprintln!(
            "measuring profile '{}' in screen space: {}² pixels, {} mm per pixel at the centre, patch tilted {}°…",
            profile.name, opts.size, opts.mm_per_texel, opts.tilt_deg
        ),
    }
    let m = measure(&ctx, &profile, &opts).map_err(measure_error)?;
    crate::io::write_text_atomic(&args.out, |f| m.write_csv(f))
        .with_context(|| format!("writing --out {}", args.out.display()))?;
    let err = m.energy_weighted_error(0.2, 8.0);
    println!(
        "energy-weighted error Σr|measured−R|/ΣrR, 0.2–8 mm: red {:.2}%, green {:.2}%, blue {:.2}%",
        err[0] * 100.0,
        err[1] * 100.0,
        err[2] * 100.0
    );
    println!(
        "total energy measured / analytic: red {:.4}/{:.4}, green {:.4}/{:.4}, blue {:.4}/{:.4}",
        m.total[0],
        m.analytic_total[0],
        m.total[1],
        m.analytic_total[1],
        m.total[2],
        m.analytic_total[2]
    );
    println!(
        "spread σu/σv (mm): red {:.3}/{:.3}, green {:.3}/{:.3}, blue {:.3}/{:.3}",
        m.sigma_u_mm[0],
        m.sigma_v_mm[0],
        m.sigma_u_mm[1],
        m.sigma_v_mm[1],
        m.sigma_u_mm[2],
        m.sigma_v_mm[2]
    );
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
