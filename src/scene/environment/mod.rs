//! Environments: the light arriving from every direction, as an equirectangular panorama of linear
//! radiance (a Radiance `.hdr` or an OpenEXR `.exr` file, or the built-in studio).
//!
//! Directions (the head faces +Z, +Y is up): a panorama column `u ∈ [0, 1)` is the azimuth
//! `φ = 2π(u − ½)`, a row `v ∈ [0, 1]` the polar angle `θ = πv` from +Y (the first row is the
//! zenith), and `d = (sinθ sinφ, cosθ, −sinθ cosφ)`. So the centre of the image is −Z, what a
//! camera in front of the head sees behind it, and `u = ¾` is +X.
//!
//! Radiance units: a panorama of uniform radiance `L` lights a white Lambertian surface to show
//! radiance `L` (the convention of the lights: see [`super::light`]).

#![warn(missing_docs)]

mod studio;

use std::path::{Path, PathBuf};

use glam::Vec3;

pub use studio::studio;

/// Widest panorama accepted (8192 × 4096 is 400 MB of f32 RGB).
pub const MAX_WIDTH: u32 = 8192;

/// A panorama of linear RGB radiance, row-major from the zenith row down.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// The file's stem (`studio` and `uniform` for the built-in ones); for messages and the viewer.
    pub name: String,
    /// Texels per row (azimuth); 2 × `height` for a proper panorama.
    pub width: u32,
    /// Rows (polar angle, zenith first).
    pub height: u32,
    /// `width·height` linear RGB radiances (finite and non-negative in a loaded file);
    /// `texels[y·width + x]`.
    pub texels: Vec<[f32; 3]>,
}

/// Why an environment file cannot be used; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    /// The file is missing, not a regular file, or unreadable.
    #[error("panorama {path}: cannot read it: {source}")]
    Read {
        /// The environment file.
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// Not a Radiance `.hdr` or OpenEXR `.exr` image, or one that fails to decode.
    #[error("panorama {path}: not a readable .hdr or .exr panorama: {message}")]
    Decode {
        /// The environment file.
        path: PathBuf,
        /// What is wrong (the decoder's error, or the format found).
        message: String,
    },
    /// Smaller than 4 × 2 or larger than [`MAX_WIDTH`] in either direction.
    #[error(
        "panorama {path}: {width}×{height} pixels; a panorama must be at least 4×2 and at most {MAX_WIDTH} wide"
    )]
    Size {
        /// The environment file.
        path: PathBuf,
        /// Its width in pixels.
        width: u32,
        /// Its height in pixels.
        height: u32,
    },
    /// Some pixels are NaN, infinite or negative.
    #[error(
        "panorama {path}: {count} pixels are not finite radiances (NaN, infinite or negative; the first at x={x}, y={y}); fix the file"
    )]
    NotFinite {
        /// The environment file.
        path: PathBuf,
        /// How many pixels are bad.
        count: usize,
        /// Column of the first bad pixel (from 0, left).
        x: u32,
        /// Row of the first bad pixel (from 0, top).
        y: u32,
    },
}

impl Environment {
    /// A panorama of one radiance everywhere (the white furnace).
    pub fn uniform(radiance: [f32; 3]) -> Environment {
        Environment {
            name: "uniform".into(),
            width: 8,
            height: 4,
            texels: vec![radiance; 32],
        }
    }

    /// Evaluates `f(direction)` at each texel centre.
    pub fn from_fn(name: &str, width: u32, height: u32, f: impl Fn(Vec3) -> [f32; 3]) -> Self {
        let mut texels = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let u = (x as f32 + 0.5) / width as f32;
                let v = (y as f32 + 0.5) / height as f32;
                texels.push(f(direction(u, v)));
            }
        }
        Environment {
            name: name.into(),
            width,
            height,
            texels,
        }
    }

    /// Reads a `.hdr` or `.exr` panorama. A panorama that is not 2:1 is used all the same, with
    /// a warning in `warnings` (it is stretched over the sphere).
    pub fn load(path: &Path) -> Result<(Environment, Vec<String>), EnvironmentError> {
        let meta = std::fs::metadata(path).map_err(|source| EnvironmentError::Read {
            path: path.into(),
            source,
        })?;
        if !meta.is_file() {
            return Err(EnvironmentError::Read {
                path: path.into(),
                source: std::io::Error::other("not a regular file"),
            });
        }
        let decode = |message: String| EnvironmentError::Decode {
            path: path.into(),
            message,
        };
        let read_error = |source| EnvironmentError::Read {
            path: path.into(),
            source,
        };
        let mut reader = image::ImageReader::open(path)
            .map_err(read_error)?
            .with_guessed_format()
            .map_err(read_error)?;
        match reader.format() {
            Some(image::ImageFormat::Hdr) | Some(image::ImageFormat::OpenExr) => {}
            Some(other) => {
                return Err(decode(format!(
                    "it is {other:?}; use a Radiance .hdr or an OpenEXR .exr of linear radiance"
                )));
            }
            None => return Err(decode("not an image format dermis knows".into())),
        }
        let mut limits = image::Limits::default();
        limits.max_alloc = Some(2 << 30);
        reader.limits(limits);
        // The header first: a size out of range is refused before the pixels are decoded.
        let decoder = reader.into_decoder().map_err(|e| decode(e.to_string()))?;
        let (w, h) = image::ImageDecoder::dimensions(&decoder);
        if !(4..=MAX_WIDTH).contains(&w) || h < 2 || h > MAX_WIDTH {
            return Err(EnvironmentError::Size {
                path: path.into(),
                width: w,
                height: h,
            });
        }
        let image =
            image::DynamicImage::from_decoder(decoder).map_err(|e| decode(e.to_string()))?;
        let rgb = image.into_rgb32f();
        let (width, height) = rgb.dimensions();
        let texels: Vec<[f32; 3]> = rgb.pixels().map(|p| p.0).collect();
        let bad = |t: &[f32; 3]| t.iter().any(|c| !c.is_finite() || *c < 0.0);
        let count = texels.iter().filter(|t| bad(t)).count();
        if count > 0 {
            let first = texels.iter().position(bad).unwrap_or(0) as u32;
            return Err(EnvironmentError::NotFinite {
                path: path.into(),
                count,
                x: first % width,
                y: first / width,
            });
        }
        let mut warnings = Vec::new();
        if width != 2 * height {
            warnings.push(format!(
                "{}: {width}×{height} is not 2:1; used as an equirectangular panorama all the same (stretched over the sphere)",
                path.display()
            ));
        }
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "environment".into());
        Ok((
            Environment {
                name,
                width,
                height,
                texels,
            },
            warnings,
        ))
    }

    /// Radiance at texel (x, y), x wrapping round, y clamped.
    pub fn texel(&self, x: i64, y: i64) -> [f32; 3] {
        let x = x.rem_euclid(self.width as i64) as u32;
        let y = y.clamp(0, self.height as i64 - 1) as u32;
        self.texels[(y * self.width + x) as usize]
    }

    /// Nearest-texel radiance arriving from `d` (unit).
    pub fn radiance(&self, d: Vec3) -> [f32; 3] {
        let (u, v) = uv_of(d);
        self.texel(
            (u * self.width as f32).floor() as i64,
            (v * self.height as f32).floor() as i64,
        )
    }

    /// Solid angle of a texel of row `y` (sr).
    pub fn texel_solid_angle(&self, y: u32) -> f64 {
        row_solid_angle(self.width, self.height, y)
    }

    /// A smaller panorama of the same energy: each texel the solid-angle-weighted mean of the
    /// texels it covers. `width` must divide the panorama's width (and the height likewise) or
    /// the nearest texels are taken.
    pub fn downsampled(&self, width: u32, height: u32) -> Environment {
        if width >= self.width || height >= self.height {
            return self.clone();
        }
        let mut texels = vec![[0.0f32; 3]; (width * height) as usize];
        for y in 0..height {
            let y0 = (y as u64 * self.height as u64 / height as u64) as u32;
            let y1 = (((y + 1) as u64 * self.height as u64 / height as u64) as u32).max(y0 + 1);
            for x in 0..width {
                let x0 = (x as u64 * self.width as u64 / width as u64) as u32;
                let x1 = (((x + 1) as u64 * self.width as u64 / width as u64) as u32).max(x0 + 1);
                let mut sum = [0.0f64; 3];
                let mut wsum = 0.0f64;
                for sy in y0..y1 {
                    let w = self.texel_solid_angle(sy);
                    for sx in x0..x1 {
                        let t = self.texels[(sy * self.width + sx) as usize];
                        for c in 0..3 {
                            sum[c] += w * t[c] as f64;
                        }
                        wsum += w;
                    }
                }
                texels[(y * width + x) as usize] =
                    std::array::from_fn(|c| (sum[c] / wsum.max(1e-30)) as f32);
            }
        }
        Environment {
            name: self.name.clone(),
            width,
            height,
            texels,
        }
    }

    /// ∫ L dω / 4π per channel: the mean radiance over the sphere.
    pub fn mean_radiance(&self) -> [f64; 3] {
        let mut sum = [0.0f64; 3];
        for y in 0..self.height {
            let w = self.texel_solid_angle(y);
            for x in 0..self.width {
                let t = self.texels[(y * self.width + x) as usize];
                for c in 0..3 {
                    sum[c] += w * t[c] as f64;
                }
            }
        }
        sum.map(|s| s / (4.0 * std::f64::consts::PI))
    }
}

/// Exact solid angle of one texel in row `y` of a `width`×`height` panorama.
pub fn row_solid_angle(width: u32, height: u32, y: u32) -> f64 {
    let pi = std::f64::consts::PI;
    let t0 = pi * y as f64 / height as f64;
    let t1 = pi * (y + 1) as f64 / height as f64;
    (t0.cos() - t1.cos()) * 2.0 * pi / width as f64
}

/// The unit direction of panorama coordinates (u, v) (see the module docs).
pub fn direction(u: f32, v: f32) -> Vec3 {
    let phi = std::f32::consts::TAU * (u - 0.5);
    let theta = std::f32::consts::PI * v;
    let (st, ct) = theta.sin_cos();
    Vec3::new(st * phi.sin(), ct, -st * phi.cos())
}

/// Panorama coordinates of the unit direction `d`: u in [0, 1), v in [0, 1].
pub fn uv_of(d: Vec3) -> (f32, f32) {
    let u = 0.5 + d.x.atan2(-d.z) / std::f32::consts::TAU;
    let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
    (u.rem_euclid(1.0), v)
}

/// Turns a world direction into the panorama's frame for an environment rotated by
/// `rotate_deg` about +Y (a positive angle turns the panorama counter-clockwise seen from above).
pub fn unrotate(d: Vec3, rotate_deg: f32) -> Vec3 {
    glam::Quat::from_rotation_y(-rotate_deg.to_radians()) * d
}

/// Which environment lights a scene, as the command line and scene files name it.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum EnvironmentChoice {
    /// Only the lights (and a scene file's hemisphere `[ambient]`, if any).
    None,
    /// The built-in procedural studio.
    #[default]
    Studio,
    /// A panorama file.
    File(PathBuf),
}

impl std::str::FromStr for EnvironmentChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "" => Err("--env needs a value: none, studio or a .hdr/.exr file".into()),
            "none" => Ok(EnvironmentChoice::None),
            "studio" => Ok(EnvironmentChoice::Studio),
            other => Ok(EnvironmentChoice::File(PathBuf::from(other))),
        }
    }
}

impl std::fmt::Display for EnvironmentChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EnvironmentChoice::None => f.write_str("none"),
            EnvironmentChoice::Studio => f.write_str("studio"),
            EnvironmentChoice::File(p) => write!(f, "{}", p.display()),
        }
    }
}

impl EnvironmentChoice {
    /// The panorama, or `None` for [`EnvironmentChoice::None`]; warnings go to `warn`.
    pub fn load(
        &self,
        warn: &mut dyn FnMut(String),
    ) -> Result<Option<Environment>, EnvironmentError> {
        Ok(match self {
            EnvironmentChoice::None => None,
            EnvironmentChoice::Studio => Some(studio()),
            EnvironmentChoice::File(path) => {
                let (env, warnings) = Environment::load(path)?;
                warnings.into_iter().for_each(&mut *warn);
                Some(env)
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_and_coordinates_invert() {
        for &(u, v) in &[(0.1f32, 0.2f32), (0.5, 0.5), (0.75, 0.3), (0.9, 0.8)] {
            let (u2, v2) = uv_of(direction(u, v));
            assert!(
                (u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5,
                "{u},{v} -> {u2},{v2}"
            );
        }
        assert!((direction(0.5, 0.5) - Vec3::NEG_Z).length() < 1e-6);
        assert!((direction(0.75, 0.5) - Vec3::X).length() < 1e-6);
        assert!((direction(0.3, 0.0) - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn solid_angles_cover_the_sphere() {
        let total: f64 = (0..64).map(|y| 128.0 * row_solid_angle(128, 64, y)).sum();
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-9);
    }

    #[test]
    fn downsampling_keeps_the_mean_radiance() {
        let env = studio();
        let small = env.downsampled(64, 32);
        let (a, b) = (env.mean_radiance(), small.mean_radiance());
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() < 1e-4 * a[c].max(1e-3),
                "{a:?} vs {b:?}"
            );
        }
    }
}
