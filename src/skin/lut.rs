//! Precomputed specular tables: Beckmann `P(N·H, m)` and `ρdt(cosθ, m)`, baked on the CPU (rayon)
//! and stored as `f32`.
//!
//! Grid convention (the GPU samples by it): column `i` ↔ `x_i = i / (W − 1)` (N·H for Beckmann,
//! cosθ for ρdt; 0 and 1 both included), row `j` ↔ `m_j = (j + 1) / H` (roughness in (0, 1]: the
//! first row is `1/H`, the last `m = 1`). Data is row-major, row `j` = roughness.
//!
//! `ρdt(cosθ, m) = 1 − (1/π) ∫ f(L, V) cosθ_L dω_L` over the hemisphere, with ρs = 1, F0 = 0.028,
//! V at angle θ from N and `f = P·F/|L+V|²` the KSK BRDF of [`super::brdf`]. With a specular
//! intensity ρs the light left for the diffuse term is `1 − ρs·(1 − ρdt)`: that is what the GPU
//! computes from this table, on the way in (N·L) and on the way out (N·V).
//!
//! The 1/π: `P` (as published, and as the Beckmann table stores it) has no 1/π, so `f` is π times
//! the radiometric BRDF, matching a renderer whose light terms are `E·(N·L)` without 1/π (Lambert
//! is `albedo·E·(N·L)`). The share of light the specular reflects is the radiometric integral, hence
//! the 1/π. The published table (GPU Gems 3, `computeRhodtTex`) leaves it out: its ρdt is 0.91
//! instead of 0.97 at normal incidence (more reflected than Fresnel's 2.8% allows) and goes
//! negative at grazing angles (−0.25 at cosθ = 0.1, m = 0.1). See [`specular_integral_gpu_gems`].
//!
//! Quadrature of ρdt: the integral is rewritten over the half vector and the Beckmann lobe is
//! integrated out by `u = tanθ_h / m` (`P sinθ_h dθ_h = u e^(−u²) du / cosθ_h`), a deterministic
//! importance sampling, so a row of `m = 1/512` is as easy as `m = 1`. The region where
//! `cosθ_L > 0` is known in closed form (`θ_h < π/4 + θ/2`, and whole circles in φ for
//! `θ_h < π/4 − θ/2`), so the u-range is split there and each φ-range ends exactly on the horizon.
//! The φ-integral is then exact (a polynomial in cos φ plus `1/(H·V)`, both with closed forms), and
//! only u is numerical: 12 Gauss–Legendre nodes on each of the two pieces. Against a converged
//! reference the table is within 3e-6 everywhere at 512²; `tests/skin_tables.rs` checks it against
//! an independent quadrature. Both 512² tables bake in about 0.2 s on 2 cores.
//!
//! File format (`.dlut`): little-endian, magic `b"DLUT"`, `u32` version = 1, `u32` width, `u32`
//! height, then `width·height` `f32`, row-major.

use std::f64::consts::{FRAC_PI_4, PI};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::brdf::{F0_SKIN, beckmann};

/// A 2D float table over (x, m) by the grid convention of the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Columns (samples of x), at least 2.
    pub width: u32,
    /// Rows (roughness levels), at least 2.
    pub height: u32,
    /// `width·height` values, row-major: `data[j·width + i]` is column `i` of row `j`.
    pub data: Vec<f32>,
}

/// Why a `.dlut` table could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum LutError {
    /// The file could not be opened or read.
    #[error("cannot read table {path}: {source}")]
    Read {
        /// The table file.
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The first four bytes are not `DLUT`.
    #[error("{path} is not a dermis table: it starts with {found:?}, expected \"DLUT\"")]
    BadMagic {
        /// The table file.
        path: PathBuf,
        /// Its first (up to) four bytes.
        found: Vec<u8>,
    },
    /// A format version other than 1.
    #[error("{path}: table version {found} is not supported (this build reads version 1)")]
    BadVersion {
        /// The table file.
        path: PathBuf,
        /// The version in its header.
        found: u32,
    },
    /// The file size does not match its header's width and height (or the header is cut short,
    /// then width and height are 0).
    #[error(
        "{path} is truncated or padded: a {width}×{height} table needs {expected} bytes, the file has {found}; bake it again with `dermis lut`"
    )]
    BadLength {
        /// The table file.
        path: PathBuf,
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
        /// Bytes the header calls for: 16 + 4·width·height.
        expected: u64,
        /// Bytes the file has.
        found: u64,
    },
    /// Width or height below 2 (the grid convention needs two columns and two rows).
    #[error("{path}: table size {width}×{height} is invalid (both must be at least 2)")]
    BadSize {
        /// The table file.
        path: PathBuf,
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
    },
    /// Writing the table or its PNG failed.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

/// How [`Table::save_png`] maps values to gray levels (after mapping: min → black, max → white).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PngMapping {
    /// The values as they are.
    Linear,
    /// `t^p` (the published Beckmann texture used p = 0.1), for tables spanning many decades.
    Power(f64),
}

const MAGIC: &[u8; 4] = b"DLUT";
const VERSION: u32 = 1;
const HEADER_BYTES: u64 = 16;

impl Table {
    /// `x_i = i / (W − 1)`.
    pub fn x_of_column(&self, i: u32) -> f64 {
        i as f64 / (self.width - 1).max(1) as f64
    }

    /// `m_j = (j + 1) / H`.
    pub fn m_of_row(&self, j: u32) -> f64 {
        (j + 1) as f64 / self.height as f64
    }

    /// The value at column `i`, row `j` (no interpolation; panics out of range).
    pub fn get(&self, i: u32, j: u32) -> f32 {
        self.data[(j * self.width + i) as usize]
    }

    /// Bilinear sample at `(x, m)` by the grid convention, clamped to the table's edges (so
    /// `m < 1/H` reads the first row).
    pub fn sample(&self, x: f64, m: f64) -> f32 {
        let fx = (x * (self.width - 1) as f64).clamp(0.0, (self.width - 1) as f64);
        let fy = (m * self.height as f64 - 1.0).clamp(0.0, (self.height - 1) as f64);
        let (i0, j0) = (fx.floor() as u32, fy.floor() as u32);
        let (i1, j1) = ((i0 + 1).min(self.width - 1), (j0 + 1).min(self.height - 1));
        let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
        let lerp = |a: f32, b: f32, t: f64| a as f64 + (b as f64 - a as f64) * t;
        let top = lerp(self.get(i0, j0), self.get(i1, j0), tx);
        let bottom = lerp(self.get(i0, j1), self.get(i1, j1), tx);
        (top + (bottom - top) * ty) as f32
    }

    /// The `.dlut` bytes (see the module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER_BYTES as usize + 4 * self.data.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&self.width.to_le_bytes());
        out.extend_from_slice(&self.height.to_le_bytes());
        for v in &self.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Parse `.dlut` bytes; `path` names the source in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Table, LutError> {
        let path_buf = || path.to_path_buf();
        if bytes.len() < 4 || &bytes[..4] != MAGIC {
            return Err(LutError::BadMagic {
                path: path_buf(),
                found: bytes[..bytes.len().min(4)].to_vec(),
            });
        }
        if (bytes.len() as u64) < HEADER_BYTES {
            return Err(LutError::BadLength {
                path: path_buf(),
                width: 0,
                height: 0,
                expected: HEADER_BYTES,
                found: bytes.len() as u64,
            });
        }
        let word =
            |k: usize| u32::from_le_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
        let version = word(4);
        if version != VERSION {
            return Err(LutError::BadVersion {
                path: path_buf(),
                found: version,
            });
        }
        let (width, height) = (word(8), word(12));
        if width < 2 || height < 2 {
            return Err(LutError::BadSize {
                path: path_buf(),
                width,
                height,
            });
        }
        let expected = HEADER_BYTES + 4 * width as u64 * height as u64;
        if bytes.len() as u64 != expected {
            return Err(LutError::BadLength {
                path: path_buf(),
                width,
                height,
                expected,
                found: bytes.len() as u64,
            });
        }
        let data = bytes[HEADER_BYTES as usize..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        Ok(Table {
            width,
            height,
            data,
        })
    }

    /// Write the `.dlut` file atomically.
    pub fn save(&self, path: &Path) -> Result<(), LutError> {
        crate::io::write_bytes_atomic(path, &self.to_bytes())?;
        Ok(())
    }

    /// Read a `.dlut` file ([`Table::from_bytes`] checks it).
    pub fn load(path: &Path) -> Result<Table, LutError> {
        let bytes = std::fs::read(path).map_err(|source| LutError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Table::from_bytes(&bytes, path)
    }

    /// A grayscale PNG to look at (not to load): image row `j` is table row `j`, so roughness grows
    /// downwards and x to the right. Values are mapped by `mapping`, then stretched min → black,
    /// max → white. `dermis lut` uses `Power(0.1)` for Beckmann and `Linear` for ρdt.
    pub fn save_png(&self, path: &Path, mapping: PngMapping) -> Result<(), LutError> {
        let map = |v: f32| -> f64 {
            let v = (v as f64).max(0.0);
            match mapping {
                PngMapping::Linear => v,
                PngMapping::Power(p) => v.powf(p),
            }
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in &self.data {
            let t = map(v);
            if t.is_finite() {
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
        let span = if hi > lo { hi - lo } else { 1.0 };
        let rgb: Vec<u8> = self
            .data
            .iter()
            .flat_map(|&v| {
                let t = ((map(v) - lo) / span).clamp(0.0, 1.0);
                let g = (t * 255.0).round() as u8;
                [g, g, g]
            })
            .collect();
        crate::io::save_png_rgb8(path, self.width, self.height, &rgb)?;
        Ok(())
    }
}

fn bake(width: u32, height: u32, entry: impl Fn(f64, f64) -> f64 + Sync) -> Table {
    let (width, height) = (width.max(2), height.max(2));
    let mut data = vec![0.0f32; (width * height) as usize];
    data.par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(j, row)| {
            let m = (j + 1) as f64 / height as f64;
            for (i, out) in row.iter_mut().enumerate() {
                let x = i as f64 / (width - 1) as f64;
                *out = entry(x, m) as f32;
            }
        });
    Table {
        width,
        height,
        data,
    }
}

/// `P(N·H, m)` itself (no 0.5·P^0.1 encoding). Sizes below 2 are raised to 2.
pub fn bake_beckmann(width: u32, height: u32) -> Table {
    bake(width, height, beckmann)
}

/// `ρdt(cosθ, m)` with ρs = 1 and F0 = [`F0_SKIN`]. Sizes below 2 are raised to 2.
pub fn bake_rho_dt(width: u32, height: u32) -> Table {
    let q = Quadrature::new();
    bake(width, height, |c, m| rho_dt_with(&q, c, m))
}

/// One entry of the ρdt table, computed directly.
pub fn rho_dt(cos_theta: f64, m: f64) -> f64 {
    rho_dt_with(&Quadrature::new(), cos_theta, m)
}

/// The radiometric directional albedo of the specular, `(1/π) ∫ f cosθ_L dω_L = 1 − ρdt`.
pub fn specular_albedo(cos_theta: f64, m: f64) -> f64 {
    1.0 - rho_dt(cos_theta, m)
}

/// Beyond `u = tanθ_h / m = 4.5` the lobe holds `∫ u e^(−u²) du = e^(−20.25)/2 < 1e-9` of the energy.
const U_CUT: f64 = 4.5;
/// Gauss–Legendre nodes per u-segment (two segments per entry).
const U_NODES: usize = 12;

struct Quadrature {
    u: Vec<(f64, f64)>,
}

impl Quadrature {
    fn new() -> Quadrature {
        Quadrature {
            u: gauss_legendre(U_NODES),
        }
    }
}

/// `ρdt = 1 − (1/π) ∫ f cosθ_L dω_L`: the 1/π turns the renderer's `f` (GPU Gems scaling, `P` without
/// 1/π) into a radiometric BRDF, whose cosine-weighted integral is the reflected share of the
/// light. Without it, the table goes negative at grazing angles (see the module docs).
fn rho_dt_with(q: &Quadrature, cos_theta: f64, m: f64) -> f64 {
    1.0 - specular_integral(q, cos_theta, m) / PI
}

/// `∫ f(L, V) cosθ_L dω_L` with the renderer's `f = P·F/|L+V|²` (ρs = 1, F0 = [`F0_SKIN`]).
///
/// Over the half vector, `f cosθ_L dω_L = P F cosθ_L / (H·V) dω_h` (`dω_L = 4 (H·V) dω_h` and
/// `|L+V|² = 4 (H·V)²`), and with `u = tanθ_h / m`, `P sinθ_h dθ_h = u e^(−u²) du / cosθ_h`, so
///
/// `∫ f cosθ_L dω_L = 2 ∫ du u e^(−u²) ∫₀^φ0 dφ F(h) (2 − k/h)`, `h = H·V = a cos φ + b`,
///
/// with `a = sinθ_h sinθ`, `b = cosθ_h cosθ`, `k = cosθ / cosθ_h` and φ measured from the plane of
/// V (symmetric, hence the 2). `F(h)(2 − k/h) = S(h) − k/h` where
/// `S(h) = 2F(h) − k (1 − F0) ((1 − h)⁵ − 1)/h` is a polynomial of degree 5 in h, so in cos φ: its
/// φ-integral is exact through the moments `∫₀^φ0 cosⁿφ dφ`, and `∫₀^φ0 dφ / (b + a cos φ)` has a
/// closed form. Only the u-integral is numerical (Gauss–Legendre, split where rings stop being
/// whole circles).
fn specular_integral(q: &Quadrature, cos_theta: f64, m: f64) -> f64 {
    let cv = cos_theta.clamp(0.0, 1.0);
    let sv = (1.0 - cv * cv).sqrt();
    let theta_v = cv.acos();
    let m = m.max(1e-6);
    // θ_h below `split`: every φ keeps L above the horizon; above `max`: none does.
    let u_of = |theta_h: f64| {
        if theta_h >= 0.5 * PI - 1e-12 {
            f64::INFINITY
        } else {
            theta_h.tan() / m
        }
    };
    let u_split = u_of(FRAC_PI_4 - 0.5 * theta_v).min(U_CUT);
    let u_max = u_of(FRAC_PI_4 + 0.5 * theta_v).min(U_CUT);

    let inner = |u: f64, whole: bool| -> f64 {
        let t = m * u;
        let ch = 1.0 / (1.0 + t * t).sqrt();
        let sh = t * ch;
        let (a, b, k) = (sh * sv, ch * cv, cv / ch);
        // cosθ_L > 0 ⟺ h > cosθ / (2 cosθ_h) ⟺ cos φ > c0.
        let c0 = if a > 1e-300 { (0.5 * k - b) / a } else { -1.0 };
        let whole = whole || c0 <= -1.0 + 1e-12;
        if !whole && c0 >= 1.0 {
            return 0.0;
        }
        let (phi0, cos0, sin0) = if whole {
            (PI, -1.0, 0.0)
        } else {
            (c0.acos(), c0, (1.0 - c0 * c0).sqrt())
        };
        let poly = s_polynomial(a, b, k);
        // ∫₀^φ0 cosⁿφ dφ = cosⁿ⁻¹φ0 sinφ0 / n + (n − 1)/n · ∫₀^φ0 cosⁿ⁻²φ dφ.
        let mut moment = [0.0; 6];
        moment[0] = phi0;
        moment[1] = sin0;
        let mut cos_pow = cos0; // cosⁿ⁻¹φ0
        for n in 2..6 {
            moment[n] = cos_pow * sin0 / n as f64 + (n - 1) as f64 / n as f64 * moment[n - 2];
            cos_pow *= cos0;
        }
        let smooth: f64 = poly.iter().zip(&moment).map(|(c, i)| c * i).sum();
        let reciprocal = if whole {
            if b > a {
                PI / ((b - a) * (b + a)).sqrt()
            } else {
                0.0
            }
        } else {
            reciprocal_integral(a, b, ((1.0 - c0) / (1.0 + c0)).sqrt())
        };
        smooth - k * reciprocal
    };
    if u_max <= 0.0 {
        return 0.0;
    }
    // Whole rings: plain Gauss–Legendre in u on [0, u_split].
    let half = 0.5 * u_split;
    let whole: f64 =
        q.u.iter()
            .map(|&(x, w)| {
                let u = half * (x + 1.0);
                w * u * (-u * u).exp() * inner(u, true)
            })
            .sum::<f64>()
            * half;
    // Partial rings: φ0 leaves π like √(u − u_split), so the integrand has a square-root edge
    // there; `u = u_split + (u_max − u_split) s²` makes it smooth in s.
    let span = u_max - u_split;
    let partial: f64 = if span > 0.0 {
        q.u.iter()
            .map(|&(x, w)| {
                let s = 0.5 * (x + 1.0);
                let u = u_split + span * s * s;
                w * s * u * (-u * u).exp() * inner(u, false)
            })
            .sum::<f64>()
            * span
    } else {
        0.0
    };
    2.0 * (whole + partial)
}

/// Coefficients in `c = cos φ` (constant first) of
/// `S(h) = 2F(h) − k (1 − F0) ((1 − h)⁵ − 1)/h` at `h = a c + b`, with Schlick's `F`.
fn s_polynomial(a: f64, b: f64, k: f64) -> [f64; 6] {
    let g = 1.0 - F0_SKIN;
    // (1 − h)⁵ = (d − a c)⁵ with d = 1 − b, binomially.
    let d = 1.0 - b;
    let binomial = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0];
    let mut out = [0.0; 6];
    let (mut d_pow, mut a_pow) = ([1.0; 6], [1.0; 6]);
    for j in 1..6 {
        d_pow[j] = d_pow[j - 1] * d;
        a_pow[j] = a_pow[j - 1] * -a;
    }
    for j in 0..6 {
        out[j] = 2.0 * g * binomial[j] * d_pow[5 - j] * a_pow[j];
    }
    out[0] += 2.0 * F0_SKIN;
    // ((1 − h)⁵ − 1)/h = −5 + 10h − 10h² + 5h³ − h⁴, by Horner on polynomials in c.
    let mut q = [0.0; 6];
    for coefficient in [-1.0, 5.0, -10.0, 10.0, -5.0] {
        // q ← q·(b + a c) + coefficient
        let mut next = [0.0; 6];
        for n in 0..5 {
            next[n] += q[n] * b;
            next[n + 1] += q[n] * a;
        }
        next[0] += coefficient;
        q = next;
    }
    for n in 0..6 {
        out[n] -= k * g * q[n];
    }
    out
}

/// `∫ f(L, V) cosθ_L dω_L` of the renderer's `f` (GPU Gems scaling; divide by π for the
/// radiometric albedo), by the same quadrature as the table.
pub fn specular_integral_gpu_gems(cos_theta: f64, m: f64) -> f64 {
    specular_integral(&Quadrature::new(), cos_theta, m)
}

/// `∫₀^φ0 dφ / (b + a cos φ)` for `a ≥ 0`, `b ≥ 0`, `b + a cos φ > 0` on the range, with
/// `tan_half = tan(φ0 / 2)`: `2/(a+b) · atan(√k T)/√k` with `k = (b − a)/(b + a)` (atanh for k < 0).
fn reciprocal_integral(a: f64, b: f64, tan_half: f64) -> f64 {
    let sum = a + b;
    if sum <= 0.0 {
        return 0.0;
    }
    let k = (b - a) / sum;
    let t = tan_half;
    let shape = if k.abs() < 1e-9 {
        t * (1.0 - k * t * t / 3.0)
    } else if k > 0.0 {
        let r = k.sqrt();
        (r * t).atan() / r
    } else {
        let r = (-k).sqrt();
        (r * t).min(1.0 - 1e-16).atanh() / r
    };
    2.0 / sum * shape
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the Legendre recurrence).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let mut x = (PI * (k as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for l in 2..=n {
                let p2 = ((2 * l - 1) as f64 * x * p1 - (l - 1) as f64 * p0) / l as f64;
                p0 = p1;
                p1 = p2;
            }
            let p = if n == 0 { 1.0 } else { p1 };
            dp = n as f64 * (x * p - p0) / (x * x - 1.0);
            let dx = p / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}
