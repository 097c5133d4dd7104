//! Diffusion profiles as data: a name and a list of Gaussians, each with one variance shared by the
//! three colour channels and one weight per channel, `R(r) = Σ wᵢ G(vᵢ, r)`.
//!
//! File form (TOML; other tools and tests write exactly this):
//! ```toml
//! name = "skin"
//! [[gaussian]]
//! variance_mm2 = 0.0064
//! weight = [0.233, 0.455, 0.649]   # red, green, blue
//! ```
//!
//! Validation: at least one Gaussian; variances positive, finite and strictly increasing (the blur
//! chain makes Gaussian i from Gaussian i − 1 by the increment, which must be positive); weights
//! finite and non-negative, three per Gaussian. Every message names the file, the line and the value.
//!
//! Weights are **not normalised** on load: a profile's per-channel total `Σ wᵢ` is the share of the
//! light that comes back out, and a physical profile fitted to a dipole carries its diffuse albedo
//! (below 1) there. The built-in skin profile sums to 1 per channel because its colour comes from the
//! albedo texture instead.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use super::gaussian::{gaussian, gaussian_energy_within};

/// One term of a sum-of-Gaussians profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gaussian {
    /// Variance in mm², shared by the three channels.
    pub variance_mm2: f64,
    /// Weight per channel (red, green, blue), dimensionless.
    pub weight: [f64; 3],
}

/// A diffusion profile `R(r) = Σ wᵢ G(vᵢ, r)` per channel, Gaussians sorted by increasing variance.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Shown in plots, logs and the file's `name` key.
    pub name: String,
    /// The terms, variances strictly increasing (what the blur chain needs).
    pub gaussians: Vec<Gaussian>,
}

/// Why a profile could not be read, parsed, found or written.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be opened or read.
    #[error("cannot read profile {path}: {source}")]
    Read {
        /// The profile file.
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// A problem with the content of a profile file; `file` names the file (or other source).
    #[error("{file} line {line}: {message}")]
    Invalid {
        /// The file, or whatever `source` the text was parsed under.
        file: String,
        /// 1-based line of the problem.
        line: usize,
        /// What is wrong, naming the key and the value.
        message: String,
    },
    /// [`Profile::preset`] was given a name not in [`PRESETS`].
    #[error("unknown profile preset `{name}`; known presets: {known}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// Writing the profile file failed.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

/// Names accepted by [`Profile::preset`].
pub const PRESETS: [&str; 3] = ["skin", "skin1", "skin2"];

/// Radius (mm) up to which the dipole presets are fitted.
pub const PRESET_FIT_RADIUS_MM: f64 = 16.0;

impl Profile {
    /// The six-Gaussian, three-layer skin profile of d'Eon and Luebke (SKIN-TECHNIQUE.md).
    /// Each channel sums to 1.000: it only spreads light.
    pub fn skin() -> Profile {
        const TABLE: [(f64, [f64; 3]); 6] = [
            (0.0064, [0.233, 0.455, 0.649]),
            (0.0484, [0.100, 0.336, 0.344]),
            (0.187, [0.118, 0.198, 0.0]),
            (0.567, [0.113, 0.007, 0.007]),
            (1.99, [0.358, 0.004, 0.0]),
            (7.41, [0.078, 0.0, 0.0]),
        ];
        Profile {
            name: "skin".to_string(),
            gaussians: TABLE
                .iter()
                .map(|&(variance_mm2, weight)| Gaussian {
                    variance_mm2,
                    weight,
                })
                .collect(),
        }
    }

    /// A built-in profile: `skin` (the default), `skin1` and `skin2` (six-Gaussian fits of the
    /// classic dipole with Jensen et al.'s measured skin1 and skin2; fitted once, then cached).
    pub fn preset(name: &str) -> Result<Profile, ProfileError> {
        static SKIN1: OnceLock<Profile> = OnceLock::new();
        static SKIN2: OnceLock<Profile> = OnceLock::new();
        let fitted = |medium: super::dipole::Medium, name: &str| {
            let mut p = super::fit::fit_medium(&medium, 6, PRESET_FIT_RADIUS_MM).profile;
            p.name = name.to_string();
            p
        };
        match name {
            "skin" => Ok(Profile::skin()),
            "skin1" => Ok(SKIN1
                .get_or_init(|| fitted(super::dipole::Medium::skin1(), "skin1"))
                .clone()),
            "skin2" => Ok(SKIN2
                .get_or_init(|| fitted(super::dipole::Medium::skin2(), "skin2"))
                .clone()),
            _ => Err(ProfileError::UnknownPreset {
                name: name.to_string(),
                known: PRESETS.join(", "),
            }),
        }
    }

    /// Read and validate a profile file.
    pub fn load(path: &Path) -> Result<Profile, ProfileError> {
        use crate::io::{SmallTextError, read_small_text};
        let text = read_small_text(path, 1 << 20).map_err(|e| match e {
            SmallTextError::Read(source) => ProfileError::Read {
                path: path.to_path_buf(),
                source,
            },
            SmallTextError::NotUtf8 { byte, line } => ProfileError::Invalid {
                file: path.display().to_string(),
                line,
                message: format!(
                    "byte {byte} is not UTF-8 text; a profile is a TOML file, which must be UTF-8"
                ),
            },
        })?;
        Profile::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse and validate a profile; `source` names the file in error messages.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Profile, ProfileError> {
        let invalid = |offset: usize, message: String| ProfileError::Invalid {
            file: source.to_string(),
            line: line_of(text, offset),
            message,
        };
        if text.trim().is_empty() {
            return Err(invalid(
                0,
                "the file is empty; a profile needs `name = \"...\"` and at least one \
                 [[gaussian]] table with variance_mm2 and weight = [red, green, blue]"
                    .to_string(),
            ));
        }
        let raw: RawProfile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            // toml's own words, on one line, with the offending line quoted so the key is named.
            let message = e
                .message()
                .trim()
                .replace('\n', "; ")
                .replace("expected f64", "expected a number");
            let quoted = text
                .lines()
                .nth(line_of(text, offset) - 1)
                .unwrap_or("")
                .trim();
            if quoted.is_empty() {
                invalid(offset, message)
            } else {
                invalid(offset, format!("{message}, in `{quoted}`"))
            }
        })?;
        if raw.gaussian.is_empty() {
            return Err(invalid(
                text.len(),
                "no [[gaussian]] table; a profile needs at least one".to_string(),
            ));
        }
        let mut gaussians = Vec::with_capacity(raw.gaussian.len());
        let mut previous: Option<f64> = None;
        for (index, g) in raw.gaussian.iter().enumerate() {
            let number = index + 1;
            let v = *g.variance_mm2.get_ref();
            let at = g.variance_mm2.span().start;
            if !v.is_finite() {
                return Err(invalid(
                    at,
                    format!("variance_mm2 = {v} (gaussian {number}) must be a finite number"),
                ));
            }
            if v <= 0.0 {
                return Err(invalid(
                    at,
                    format!("variance_mm2 = {v} (gaussian {number}) must be positive"),
                ));
            }
            if let Some(p) = previous
                && v <= p
            {
                return Err(invalid(
                    at,
                    format!(
                        "variance_mm2 = {v} (gaussian {number}) must be larger than the previous \
                         one ({p}); list the Gaussians by increasing variance"
                    ),
                ));
            }
            previous = Some(v);
            let list = g.weight.get_ref();
            if list.len() != 3 {
                return Err(invalid(
                    g.weight.span().start,
                    format!(
                        "weight has {} values (gaussian {number}); it needs 3: [red, green, blue]",
                        list.len()
                    ),
                ));
            }
            let mut weight = [0.0; 3];
            for (c, w) in list.iter().enumerate() {
                let value = *w.get_ref();
                let channel = ["red", "green", "blue"][c];
                if !value.is_finite() || value < 0.0 {
                    return Err(invalid(
                        w.span().start,
                        format!(
                            "weight {channel} = {value} (gaussian {number}) must be a finite, \
                             non-negative number"
                        ),
                    ));
                }
                weight[c] = value;
            }
            gaussians.push(Gaussian {
                variance_mm2: v,
                weight,
            });
        }
        Ok(Profile {
            name: raw.name,
            gaussians,
        })
    }

    /// The file form of the module docs, exactly: `name = "..."`, then one `[[gaussian]]` table per
    /// Gaussian with `variance_mm2` and `weight = [r, g, b]   # red, green, blue`. No other
    /// comments, so that tools comparing text see only the data. [`Profile::from_toml_str`] reads it
    /// back exactly (floats are written in Rust's shortest round-trip form).
    pub fn to_toml(&self) -> String {
        let mut s = format!("name = {}\n", toml_string(&self.name));
        for g in &self.gaussians {
            s.push_str("\n[[gaussian]]\n");
            s.push_str(&format!("variance_mm2 = {}\n", toml_float(g.variance_mm2)));
            s.push_str(&format!(
                "weight = [{}, {}, {}]   # red, green, blue\n",
                toml_float(g.weight[0]),
                toml_float(g.weight[1]),
                toml_float(g.weight[2])
            ));
        }
        s
    }

    /// Write [`Profile::to_toml`] to `path` atomically.
    pub fn save(&self, path: &Path) -> Result<(), ProfileError> {
        crate::io::write_bytes_atomic(path, self.to_toml().as_bytes())?;
        Ok(())
    }

    /// `R(r)` per channel, in mm⁻².
    pub fn eval(&self, r_mm: f64) -> [f64; 3] {
        let mut out = [0.0; 3];
        for g in &self.gaussians {
            let k = gaussian(g.variance_mm2, r_mm);
            for (o, w) in out.iter_mut().zip(g.weight) {
                *o += w * k;
            }
        }
        out
    }

    /// `∫ 2πr R(r) dr = Σ wᵢ` per channel.
    pub fn total(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        for g in &self.gaussians {
            for (o, w) in out.iter_mut().zip(g.weight) {
                *o += w;
            }
        }
        out
    }

    /// Energy inside radius `r`, `∫₀^r 2πs R(s) ds`, per channel (not divided by the total).
    pub fn energy_within(&self, r_mm: f64) -> [f64; 3] {
        let mut out = [0.0; 3];
        for g in &self.gaussians {
            let e = gaussian_energy_within(g.variance_mm2, r_mm);
            for (o, w) in out.iter_mut().zip(g.weight) {
                *o += w * e;
            }
        }
        out
    }

    /// `Δvᵢ = vᵢ − vᵢ₋₁` (mm²) with `v₀ = 0`: the variances the blur chain adds at each step.
    pub fn variance_increments(&self) -> Vec<f64> {
        let v: Vec<f64> = self.gaussians.iter().map(|g| g.variance_mm2).collect();
        super::gaussian::variance_increments(&v)
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    name: String,
    #[serde(default)]
    gaussian: Vec<RawGaussian>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGaussian {
    variance_mm2: toml::Spanned<f64>,
    weight: toml::Spanned<Vec<toml::Spanned<f64>>>,
}

fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A TOML float that reads back as a float (never as an integer) and round-trips exactly:
/// positional notation between 1e-4 and 1e15, exponent notation (`3.2e-7`) outside.
fn toml_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".to_string();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    let a = x.abs();
    let s = if a != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    };
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
