//! `dermis lut --out DIR`: bake the Beckmann and ρdt tables and write them as float files to load
//! (`.dlut`, see `crate::skin::lut`) and as PNGs to look at.
//!
//! Files, all in DIR (created if missing):
//! - `beckmann.dlut`, `rho_dt.dlut`: the tables, `f32`, grid `x = i/(W−1)`, `m = (j+1)/H`;
//! - `beckmann.png`, `rho_dt.png`: the tables as images (x to the right, roughness downwards;
//!   Beckmann as `P^0.1`, stretched to black..white);
//! - `beckmann_plot.png`, `rho_dt_plot.png`: curves over x for m = 0.1, 0.2, 0.3, 0.5, 1.
//!
//! Every file is written atomically; if any write fails, the files this run created (and DIR, if
//! this run created it and it is left empty) are removed again, so a failed run leaves nothing.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use crate::skin::lut::{PngMapping, Table, bake_beckmann, bake_rho_dt};
use crate::skin::plot::plot_table_titled;

#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct LutArgs {
    /// Directory to write the tables into (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Columns (N·H or cosθ, 0..1) and, unless --rows is given, rows (roughness m, 1/N..1).
    #[arg(long, value_name = "N", default_value_t = 256)]
    pub size: u32,
    /// Roughness rows, if different from --size.
    #[arg(long, value_name = "N")]
    pub rows: Option<u32>,
    /// Write only the float tables, no PNGs.
    #[arg(long)]
    pub no_png: bool,
}

/// Largest accepted table side: 8192² floats are 256 MiB.
pub const MAX_SIZE: u32 = 8192;

/// Run `dermis lut`, printing the files written to stdout.
pub fn run(args: &LutArgs) -> Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    run_with_output(args, &mut lock).map(|_| ())
}

/// Run `dermis lut`, printing to `out`; returns the files written.
pub fn run_with_output(args: &LutArgs, out: &mut dyn Write) -> Result<Vec<PathBuf>> {
    let (width, height) = (args.size, args.rows.unwrap_or(args.size));
    for (flag, n) in [("--size", width), ("--rows", height)] {
        if !(2..=MAX_SIZE).contains(&n) {
            bail!("{flag} {n}: a table side must be between 2 and {MAX_SIZE}");
        }
    }
    let dir = &args.out;
    if dir.exists() && !dir.is_dir() {
        bail!("--out {}: exists and is not a directory", dir.display());
    }
    // Bake first: nothing touches the disk until both tables exist.
    let (beckmann, rho_dt) = rayon::join(
        || bake_beckmann(width, height),
        || bake_rho_dt(width, height),
    );

    let created_dir = !dir.exists();
    if created_dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create directory {}: {e}", dir.display()))?;
    }
    let mut written: Vec<PathBuf> = Vec::new();
    let mut created: Vec<PathBuf> = Vec::new();
    let result = write_all(
        dir,
        &beckmann,
        &rho_dt,
        !args.no_png,
        &mut written,
        &mut created,
    );
    if let Err(e) = result {
        for p in &created {
            let _ = std::fs::remove_file(p);
        }
        if created_dir {
            let _ = std::fs::remove_dir(dir);
        }
        return Err(e);
    }
    for p in &written {
        writeln!(out, "wrote {}", p.display())?;
    }
    writeln!(
        out,
        "tables: {width} × {height}, columns x = i/{}, rows m = (j+1)/{height}",
        width - 1
    )?;
    Ok(written)
}

fn write_all(
    dir: &Path,
    beckmann: &Table,
    rho_dt: &Table,
    png: bool,
    written: &mut Vec<PathBuf>,
    created: &mut Vec<PathBuf>,
) -> Result<()> {
    let mut step = |name: &str, write: &dyn Fn(&Path) -> Result<()>| -> Result<()> {
        let path = dir.join(name);
        let existed = path.exists();
        write(&path)?;
        if !existed {
            created.push(path.clone());
        }
        written.push(path);
        Ok(())
    };
    step("beckmann.dlut", &|p| Ok(beckmann.save(p)?))?;
    step("rho_dt.dlut", &|p| Ok(rho_dt.save(p)?))?;
    if png {
        step("beckmann.png", &|p| {
            Ok(beckmann.save_png(p, PngMapping::Power(0.1))?)
        })?;
        step("rho_dt.png", &|p| {
            Ok(rho_dt.save_png(p, PngMapping::Linear)?)
        })?;
        step("beckmann_plot.png", &|p| {
            Ok(plot_table_titled(beckmann, "beckmann P", "N.H", p)?)
        })?;
        step("rho_dt_plot.png", &|p| {
            Ok(plot_table_titled(rho_dt, "rho_dt", "cos theta", p)?)
        })?;
    }
    Ok(())
}
