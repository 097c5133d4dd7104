//! `dermis measure-transmission`: the translucent-shadow-map check of SKIN-TECHNIQUE.md. The
//! measuring is [`crate::measure::transmission`]'s; this prints each thickness's row and writes
//! them as CSV (its header [`crate::measure::transmission::CSV_HEADER`]).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::measure_error;
use super::render_cmd::open_gpu;
use super::scene_args::{check_output_path, load_profile};
use crate::measure::transmission::{measure_transmission, write_csv};
use crate::render::ScatterMethod;

#[derive(Args, Debug, Clone)]
pub struct TransmissionArgs {
    /// Diffusion profile file (TOML); default: the built-in skin profile.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,
    /// Slab thickness in mm, or a comma-separated list (`1,2,4`) for one row each.
    #[arg(
        long,
        value_name = "MM[,MM...]",
        value_delimiter = ',',
        required = true
    )]
    pub thickness: Vec<f32>,
    /// Atlas side in texels.
    #[arg(long = "irradiance-size", default_value_t = 512)]
    pub irradiance_size: u32,
    /// GPU adapter (part of its name).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Which method renders the slab: tsd or ssss (both take the light through from the same
    /// translucent shadow maps).
    #[arg(long, value_name = "METHOD", default_value = "tsd")]
    pub method: ScatterMethod,
    /// Output CSV with the header `thickness_mm,red,green,blue,analytic_red,analytic_green,analytic_blue`.
    #[arg(long, value_name = "CSV")]
    pub out: PathBuf,
}

pub fn run(args: &TransmissionArgs) -> Result<()> {
    check_output_path(&args.out, "--out")?;
    let profile = load_profile(args.profile.as_deref())?;
    let ctx = open_gpu(&args.adapter)?;
    let mut rows = Vec::new();
    for &t in &args.thickness {
        eprintln!("slab {t} mm, lit from behind…");
        let row = measure_transmission(&ctx, &profile, t, args.irradiance_size, false, args.method)
            .map_err(measure_error)?;
        println!(
            "{t} mm: transmitted red {:.4} (analytic {:.4}), green {:.4} ({:.4}), blue {:.4} ({:.4})",
            row.measured[0],
            row.analytic[0],
            row.measured[1],
            row.analytic[1],
            row.measured[2],
            row.analytic[2]
        );
        rows.push(row);
    }
    crate::io::write_text_atomic(&args.out, |f| write_csv(&rows, f))
        .with_context(|| format!("writing --out {}", args.out.display()))?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
