//! Golden-image comparison for GPU tests, after wgpu's `tests/src/image.rs`: a rendered image is
//! compared with `tests/golden/{name}.png` by the FLIP perceptual metric (NVIDIA, nv-flip), its
//! mean taken over the foreground (pixels that are not the background in either image), and a
//! failure leaves `{name}-actual.png` and `{name}-difference.png` (the FLIP error map, magma colour
//! map: black is no visible difference, yellow-white is a large one) beside the reference.
//!
//! References are (re)made with an environment variable, as blade does:
//! - `DERMIS_BLESS=1 cargo test ...` rewrites every reference the run touches;
//! - `DERMIS_BLESS=missing cargo test ...` (any value other than `1`, `0` or empty) writes only the
//!   references that do not exist yet and compares the rest.
//!
//! Images are 8-bit sRGB-encoded RGBA, rows top to bottom, tightly packed (what a readback of an
//! `Rgba8UnormSrgb` target gives once the row padding is removed). Alpha is ignored: FLIP compares
//! colour.

use std::fmt;
use std::path::{Path, PathBuf};

/// Mean FLIP error over the foreground above which two images count as different; the 99th
/// percentile over the foreground must also stay under [`P99_FLIP_THRESHOLD`] (scaled alike when
/// a caller passes another threshold). Measured on the built-in head's golden frame
/// (tests/render_golden.rs, `the_golden_threshold_tells_scattering_on_from_off`), mean / 99th
/// percentile: random ±1 LSB noise on every channel 0.013 / 0.029; the translucent shadow maps off
/// (front-lit: little changes) 0.001 / 0.024; the stretch correction off 0.010 / 0.100; the
/// profile's variances ×2 0.014 / 0.114; scattering off 0.023 / 0.178. The mean alone cannot tell
/// scattering on from off above noise; the percentile can. Lavapipe renders deterministically;
/// another driver may need its own goldens.
pub const DEFAULT_FLIP_THRESHOLD: f32 = 0.05;
/// The 99th percentile of FLIP over the foreground above which two images differ (with
/// [`DEFAULT_FLIP_THRESHOLD`]).
pub const P99_FLIP_THRESHOLD: f32 = 0.06;

/// The environment variable that turns comparison into writing references.
pub const BLESS_ENV: &str = "DERMIS_BLESS";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlessMode {
    /// Compare; a missing reference is a failure.
    Off,
    /// Write references that are missing; compare the others.
    Missing,
    /// Overwrite every reference without comparing.
    All,
}

impl BlessMode {
    /// `DERMIS_BLESS`: unset, empty or `0` → `Off`; `1` → `All`; anything else → `Missing`.
    pub fn from_env() -> BlessMode {
        match std::env::var(BLESS_ENV) {
            Err(_) => BlessMode::Off,
            Ok(v) => match v.trim() {
                "" | "0" => BlessMode::Off,
                "1" => BlessMode::All,
                _ => BlessMode::Missing,
            },
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum GoldenOutcome {
    /// The image matched its reference; `mean_error` is the mean FLIP error (0 = identical).
    Matched { mean_error: f32 },
    /// The reference was written from this image.
    Blessed { reference: PathBuf },
}

#[derive(Clone, Debug, PartialEq)]
pub enum GoldenFailure {
    /// The pixel buffer does not hold width × height RGBA8 pixels.
    BadImage {
        name: String,
        width: u32,
        height: u32,
        len: usize,
    },
    MissingReference {
        reference: PathBuf,
    },
    /// The reference cannot be read or decoded, or an output cannot be written.
    Io {
        path: PathBuf,
        message: String,
    },
    SizeMismatch {
        reference: PathBuf,
        expected: (u32, u32),
        actual: (u32, u32),
        actual_path: PathBuf,
    },
    TooDifferent {
        reference: PathBuf,
        mean_error: f32,
        p99_error: f32,
        threshold: f32,
        actual_path: PathBuf,
        difference_path: PathBuf,
    },
}

impl fmt::Display for GoldenFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GoldenFailure::BadImage {
                name,
                width,
                height,
                len,
            } => write!(
                f,
                "golden image '{name}': {len} bytes given for {width}×{height} RGBA8, which needs {}",
                *width as usize * *height as usize * 4
            ),
            GoldenFailure::MissingReference { reference } => write!(
                f,
                "no reference image {}; render it once, look at it, and create it with\n    \
                 {BLESS_ENV}=1 cargo test ...\n(or {BLESS_ENV}=missing to write only missing ones)",
                reference.display()
            ),
            GoldenFailure::Io { path, message } => write!(f, "{}: {message}", path.display()),
            GoldenFailure::SizeMismatch {
                reference,
                expected,
                actual,
                actual_path,
            } => write!(
                f,
                "{} is {}×{} but the image is {}×{}; the image is in {}. If the new size is \
                 intended, rebless with {BLESS_ENV}=1",
                reference.display(),
                expected.0,
                expected.1,
                actual.0,
                actual.1,
                actual_path.display()
            ),
            GoldenFailure::TooDifferent {
                reference,
                mean_error,
                p99_error,
                threshold,
                actual_path,
                difference_path,
            } => write!(
                f,
                "image differs from {}: FLIP over the model, mean {mean_error:.5} (threshold \
                 {threshold}), 99th percentile {p99_error:.4} (threshold {})\n  \
                 actual:     {}\n  difference: {}\nIf the change is intended, rebless with \
                 {BLESS_ENV}=1",
                reference.display(),
                P99_FLIP_THRESHOLD * threshold / DEFAULT_FLIP_THRESHOLD,
                actual_path.display(),
                difference_path.display()
            ),
        }
    }
}

impl std::error::Error for GoldenFailure {}

/// `tests/golden/` of this crate.
pub fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("golden")
}

/// Compares `rgba8` with `tests/golden/{name}.png` (blessing as `DERMIS_BLESS` says) and panics
/// with the error, the threshold and the paths of the written files if it differs.
pub fn assert_golden(name: &str, width: u32, height: u32, rgba8: &[u8], threshold: f32) {
    assert_golden_in(&golden_dir(), name, width, height, rgba8, threshold);
}

/// [`assert_golden`] with the reference folder given.
pub fn assert_golden_in(
    dir: &Path,
    name: &str,
    width: u32,
    height: u32,
    rgba8: &[u8],
    threshold: f32,
) {
    match compare_golden(
        dir,
        name,
        width,
        height,
        rgba8,
        threshold,
        BlessMode::from_env(),
    ) {
        Ok(GoldenOutcome::Matched { mean_error }) => {
            eprintln!("golden '{name}': mean FLIP error {mean_error:.5} ≤ {threshold}");
        }
        Ok(GoldenOutcome::Blessed { reference }) => {
            eprintln!("golden '{name}': wrote {}", reference.display());
        }
        Err(failure) => panic!("golden '{name}': {failure}"),
    }
}

/// The paths of the reference and of the files a failure leaves beside it.
pub fn golden_paths(dir: &Path, name: &str) -> (PathBuf, PathBuf, PathBuf) {
    (
        dir.join(format!("{name}.png")),
        dir.join(format!("{name}-actual.png")),
        dir.join(format!("{name}-difference.png")),
    )
}

pub fn compare_golden(
    dir: &Path,
    name: &str,
    width: u32,
    height: u32,
    rgba8: &[u8],
    threshold: f32,
    bless: BlessMode,
) -> Result<GoldenOutcome, GoldenFailure> {
    if width == 0 || height == 0 || rgba8.len() != width as usize * height as usize * 4 {
        return Err(GoldenFailure::BadImage {
            name: name.to_string(),
            width,
            height,
            len: rgba8.len(),
        });
    }
    let (reference, actual_path, difference_path) = golden_paths(dir, name);
    let exists = reference.is_file();
    if bless == BlessMode::All || (bless == BlessMode::Missing && !exists) {
        write_png(&reference, width, height, rgba8, false)?;
        remove_stale(&[&actual_path, &difference_path])?;
        return Ok(GoldenOutcome::Blessed { reference });
    }
    if !exists {
        return Err(GoldenFailure::MissingReference { reference });
    }

    let expected = image::open(&reference)
        .map_err(|e| GoldenFailure::Io {
            path: reference.clone(),
            message: format!("cannot read the reference image: {e}"),
        })?
        .into_rgb8();
    if expected.dimensions() != (width, height) {
        write_png(&actual_path, width, height, rgba8, false)?;
        return Err(GoldenFailure::SizeMismatch {
            reference,
            expected: expected.dimensions(),
            actual: (width, height),
            actual_path,
        });
    }

    let rgb: Vec<u8> = rgba8
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let error_map = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(width, height, expected.as_raw()),
        nv_flip::FlipImageRgb8::with_data(width, height, &rgb),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    // Over the model, not the frame: most of a frame is background, whose zero error would water
    // a real change down.
    let errors = error_map.to_vec();
    let mean_error = foreground_mean(&errors, expected.as_raw(), &rgb);
    let p99_error = foreground_percentile(&errors, expected.as_raw(), &rgb, 0.99);
    let p99_threshold = P99_FLIP_THRESHOLD * threshold / DEFAULT_FLIP_THRESHOLD;
    if mean_error.is_nan() || mean_error > threshold || p99_error > p99_threshold {
        let visual = error_map.apply_color_lut(&nv_flip::magma_lut());
        write_png(&actual_path, width, height, rgba8, false)?;
        write_png(&difference_path, width, height, &visual.to_vec(), true)?;
        return Err(GoldenFailure::TooDifferent {
            reference,
            mean_error,
            p99_error,
            threshold,
            actual_path,
            difference_path,
        });
    }
    remove_stale(&[&actual_path, &difference_path])?;
    Ok(GoldenOutcome::Matched { mean_error })
}

fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    data: &[u8],
    rgb: bool,
) -> Result<(), GoldenFailure> {
    let io_err = |message: String| GoldenFailure::Io {
        path: path.to_path_buf(),
        message,
    };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| io_err(format!("cannot create the folder: {e}")))?;
    }
    let written = if rgb {
        dermis::io::save_png_rgb8(path, width, height, data)
    } else {
        dermis::io::save_png_rgba8(path, width, height, data)
    };
    written.map_err(|e| io_err(e.to_string()))
}

fn remove_stale(paths: &[&Path]) -> Result<(), GoldenFailure> {
    for path in paths {
        match std::fs::remove_file(path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(GoldenFailure::Io {
                    path: path.to_path_buf(),
                    message: format!("cannot remove a stale output: {e}"),
                });
            }
        }
    }
    Ok(())
}

/// The mean of `errors` (one per pixel) over the pixels where either RGB image differs from the
/// background (the first image's top-left pixel) by more than 12 levels summed; over all pixels
/// where there is no such pixel.
pub fn foreground_mean(errors: &[f32], a_rgb: &[u8], b_rgb: &[u8]) -> f32 {
    let bg = [a_rgb[0] as i32, a_rgb[1] as i32, a_rgb[2] as i32];
    let differs = |p: &[u8]| (0..3).map(|c| (p[c] as i32 - bg[c]).abs()).sum::<i32>() > 12;
    let (mut sum, mut n) = (0.0f64, 0usize);
    for ((e, a), b) in errors
        .iter()
        .zip(a_rgb.chunks_exact(3))
        .zip(b_rgb.chunks_exact(3))
    {
        if differs(a) || differs(b) {
            sum += *e as f64;
            n += 1;
        }
    }
    if n == 0 {
        return errors.iter().map(|&e| e as f64).sum::<f64>() as f32 / errors.len().max(1) as f32;
    }
    (sum / n as f64) as f32
}

/// `px` (RGBA8) with a fixed pseudo-random ±1 on every colour channel (a small LCG, so that the
/// tests are reproducible): a quarter of the values down, a quarter up, alpha untouched.
pub fn lsb_noise(px: &[u8]) -> Vec<u8> {
    let mut state = 0x2545_f491_u32;
    px.iter()
        .enumerate()
        .map(|(i, &v)| {
            if i % 4 == 3 {
                return v;
            }
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            match state >> 30 {
                0 => v.saturating_sub(1),
                1 => v.saturating_add(1),
                _ => v,
            }
        })
        .collect()
}

/// The `q` quantile of `errors` over the same foreground as [`foreground_mean`].
pub fn foreground_percentile(errors: &[f32], a_rgb: &[u8], b_rgb: &[u8], q: f32) -> f32 {
    let bg = [a_rgb[0] as i32, a_rgb[1] as i32, a_rgb[2] as i32];
    let differs = |p: &[u8]| (0..3).map(|c| (p[c] as i32 - bg[c]).abs()).sum::<i32>() > 12;
    let mut fg: Vec<f32> = errors
        .iter()
        .zip(a_rgb.chunks_exact(3).zip(b_rgb.chunks_exact(3)))
        .filter(|(_, (a, b))| differs(a) || differs(b))
        .map(|(e, _)| *e)
        .collect();
    if fg.is_empty() {
        fg = errors.to_vec();
    }
    fg.sort_by(|a, b| a.total_cmp(b));
    fg.get(((fg.len().max(1) - 1) as f32 * q) as usize)
        .copied()
        .unwrap_or(0.0)
}

/// The FLIP map between two RGBA8 images of `width`×`height` (alpha ignored).
pub fn flip_image(width: u32, height: u32, a: &[u8], b: &[u8]) -> nv_flip::FlipImageFloat {
    let rgb = |img: &[u8]| -> Vec<u8> {
        img.chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    };
    nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(width, height, &rgb(a)),
        nv_flip::FlipImageRgb8::with_data(width, height, &rgb(b)),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    )
}

/// Mean FLIP error between two RGBA8 images of `width`×`height` (alpha ignored).
pub fn mean_flip(width: u32, height: u32, a: &[u8], b: &[u8]) -> f32 {
    nv_flip::FlipPool::from_image(&flip_image(width, height, a, b)).mean()
}
