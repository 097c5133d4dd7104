//! Plots of profiles and tables (PNG, via plotters' bitmap backend).
//!
//! plotters is built without a font feature here, and its fallback font panics when asked to draw
//! text, so these plots carry no text at all: axes are implied by grid lines, which are drawn at
//! every millimetre (x) and every decade (log y). The image is rendered into an RGB buffer and
//! written atomically through `crate::io`.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::lut::Table;
use super::profile::Profile;

const WIDTH: u32 = 960;
const HEIGHT: u32 = 640;

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("cannot draw the plot {path}: {message}")]
    Draw { path: PathBuf, message: String },
    #[error("nothing to plot for {path}: {message}")]
    Empty { path: PathBuf, message: String },
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

const CHANNEL_COLOURS: [RGBColor; 3] = [RGBColor(220, 30, 30), RGBColor(20, 160, 40), RGBColor(30, 60, 220)];

/// Plot `r·R(r)` per channel (mm⁻¹; red, green, blue lines) against r in mm (linear x, log y),
/// with `target` (a physical profile, R(r) per channel) dashed where one is given. Grid lines: one
/// per mm, one per decade.
pub fn plot_profile(
    profile: &Profile,
    target: Option<&dyn Fn(f64) -> [f64; 3]>,
    path: &Path,
) -> Result<(), PlotError> {
    let widest = profile.gaussians.iter().map(|g| g.variance_mm2).fold(0.0, f64::max);
    let r_max = (4.0 * widest.sqrt()).clamp(2.0, 16.0).ceil();
    let samples = 600;
    let rs: Vec<f64> = (1..=samples).map(|k| r_max * k as f64 / samples as f64).collect();
    let curve = |f: &dyn Fn(f64) -> [f64; 3], c: usize| -> Vec<(f64, f64)> {
        rs.iter().map(|&r| (r, r * f(r)[c])).collect()
    };
    let fit_curves: Vec<Vec<(f64, f64)>> = (0..3).map(|c| curve(&|r| profile.eval(r), c)).collect();
    let target_curves: Vec<Vec<(f64, f64)>> = match target {
        Some(t) => (0..3).map(|c| curve(t, c)).collect(),
        None => Vec::new(),
    };
    let y_hi = fit_curves
        .iter()
        .chain(&target_curves)
        .flatten()
        .map(|p| p.1)
        .filter(|y| y.is_finite())
        .fold(0.0, f64::max);
    if y_hi <= 0.0 {
        return Err(PlotError::Empty {
            path: path.to_path_buf(),
            message: format!("profile `{}` is zero everywhere", profile.name),
        });
    }
    let y_hi = 10f64.powf(y_hi.log10().ceil());
    let y_lo = y_hi * 1e-5;
    let mut lines: Vec<(Vec<(f64, f64)>, ShapeStyle, bool)> = Vec::new();
    for c in 0..3 {
        lines.push((fit_curves[c].clone(), CHANNEL_COLOURS[c].stroke_width(2), false));
        if let Some(t) = target_curves.get(c) {
            lines.push((t.clone(), CHANNEL_COLOURS[c].mix(0.8).stroke_width(2), true));
        }
    }
    draw_lines(path, (0.0, r_max), (y_lo, y_hi), true, 1.0, &lines)
}

/// Plot a table as curves over x (N·H or cosθ), one per roughness m ∈ {0.1, 0.2, 0.3, 0.5, 1}
/// (nearest row), coloured from blue (smooth) to red (rough). Log y when the table spans more than
/// three decades (Beckmann), linear otherwise (ρdt). Grid lines every 0.1 in x.
pub fn plot_table(table: &Table, path: &Path) -> Result<(), PlotError> {
    if table.width < 2 || table.height < 2 || table.data.len() != (table.width * table.height) as usize {
        return Err(PlotError::Empty {
            path: path.to_path_buf(),
            message: format!("table of {}×{} with {} values", table.width, table.height, table.data.len()),
        });
    }
    let ms = [0.1, 0.2, 0.3, 0.5, 1.0];
    let mut curves = Vec::new();
    for &m in &ms {
        let j = ((m * table.height as f64).round() as i64 - 1).clamp(0, table.height as i64 - 1) as u32;
        let pts: Vec<(f64, f64)> = (0..table.width)
            .map(|i| (table.x_of_column(i), table.get(i, j) as f64))
            .collect();
        curves.push(pts);
    }
    let values = curves.iter().flatten().map(|p| p.1).filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !(hi.is_finite() && lo.is_finite()) {
        return Err(PlotError::Empty { path: path.to_path_buf(), message: "no finite values".to_string() });
    }
    let log_y = lo >= 0.0 && hi > 0.0 && hi > 1e3 * lo.max(hi * 1e-12);
    let (y_lo, y_hi) = if log_y {
        (10f64.powf((hi * 1e-8).log10().floor()), 10f64.powf(hi.log10().ceil()))
    } else {
        let pad = 0.05 * (hi - lo).max(1e-6);
        (lo - pad, hi + pad)
    };
    let lines: Vec<(Vec<(f64, f64)>, ShapeStyle, bool)> = curves
        .into_iter()
        .enumerate()
        .map(|(k, pts)| {
            let t = k as f64 / (ms.len() - 1) as f64;
            let colour = RGBColor((40.0 + 200.0 * t) as u8, 60, (240.0 - 200.0 * t) as u8);
            (pts, colour.stroke_width(2), false)
        })
        .collect();
    draw_lines(path, (0.0, 1.0), (y_lo, y_hi), log_y, 0.1, &lines)
}

fn draw_lines(
    path: &Path,
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
    log_y: bool,
    x_grid: f64,
    lines: &[(Vec<(f64, f64)>, ShapeStyle, bool)],
) -> Result<(), PlotError> {
    let mut buf = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw { path: path.to_path_buf(), message: e.to_string() };
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        // Log y is done by hand (log10 of the values) so both scales share one chart type.
        let ty = |y: f64| if log_y { y.max(y_lo).log10() } else { y };
        let (cy_lo, cy_hi) = (ty(y_lo), ty(y_hi));
        let mut chart = ChartBuilder::on(&root)
            .margin(24)
            .build_cartesian_2d(x_lo..x_hi, cy_lo..cy_hi)
            .map_err(|e| draw_err(&e))?;
        let grid = RGBColor(210, 210, 210);
        let mut x = x_lo;
        while x <= x_hi + 1e-9 {
            chart
                .draw_series(LineSeries::new([(x, cy_lo), (x, cy_hi)], grid))
                .map_err(|e| draw_err(&e))?;
            x += x_grid;
        }
        let y_lines: Vec<f64> = if log_y {
            (cy_lo.ceil() as i32..=cy_hi.floor() as i32).map(f64::from).collect()
        } else {
            (0..=10).map(|k| cy_lo + (cy_hi - cy_lo) * k as f64 / 10.0).collect()
        };
        for y in y_lines {
            chart
                .draw_series(LineSeries::new([(x_lo, y), (x_hi, y)], grid))
                .map_err(|e| draw_err(&e))?;
        }
        let frame = [(x_lo, cy_lo), (x_hi, cy_lo), (x_hi, cy_hi), (x_lo, cy_hi), (x_lo, cy_lo)];
        chart.draw_series(LineSeries::new(frame, BLACK)).map_err(|e| draw_err(&e))?;
        for (pts, style, dashed) in lines {
            let mapped: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|&(x, y)| (x, ty(y).clamp(cy_lo, cy_hi)))
                .collect();
            if *dashed {
                chart
                    .draw_series(DashedLineSeries::new(mapped, 10, 6, *style))
                    .map_err(|e| draw_err(&e))?;
            } else {
                chart
                    .draw_series(LineSeries::new(mapped, *style))
                    .map_err(|e| draw_err(&e))?;
            }
        }
        root.present().map_err(|e| draw_err(&e))?;
    }
    crate::io::save_png_rgb8(path, WIDTH, HEIGHT, &buf)?;
    Ok(())
}
