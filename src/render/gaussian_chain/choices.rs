//! The chain's choices of method: how a blur reads its taps ([`BlurTaps`]) and which Gaussians
//! are blurred at half resolution ([`WideGaussians`]).

/// How a blur step reads its taps: one texel per invocation loading every tap from the texture
/// (`blur`), runs of 256 texels per workgroup read once into workgroup memory (`blur_tiled`), per
/// step by its width, that with pairs of taps read by one bilinear sample, or that with every
/// half-resolution v step per texel (the default): [`crate::render::RenderSettings::blur_taps`].
/// The loads give the same result; the bilinear pairs the same to the sampler's weights. The
/// `dermis` command reads `DERMIS_BLUR=texel|tiled|auto|auto:R|linear|linear:R|columns|columns:R`
/// into it, for benchmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlurTaps {
    /// Every tap loaded from the texture by each invocation.
    PerTexel,
    /// Runs of texels read once into workgroup memory.
    Tiled,
    /// Per step: per texel where the step's nominal radius (4σ at the atlas's mean texel size)
    /// is at most `texel_radius` texels, tiled where it is wider (on the H100 the per-texel
    /// kernel is the faster for narrow blurs, the tiled one for wide ones; 8 measured best of
    /// 8, 16, 32 on the H100: docs/PERFORMANCE.md).
    Auto {
        /// The widest nominal radius, in texels, blurred per texel.
        texel_radius: u32,
    },
    /// As [`BlurTaps::Auto`], but the per-texel steps at the atlas's resolution read taps j and
    /// j + 1 as one bilinear sample at their weights' centroid (`blur_linear`: half the reads;
    /// the sampler's weights are the hardware's, 8 fractional bits on most GPUs, so the
    /// variance is exact only to that). The half-resolution steps (storage buffers) keep the
    /// loads.
    Linear {
        /// The widest nominal radius, in texels, blurred per texel.
        texel_radius: u32,
    },
    /// As [`BlurTaps::Linear`], but every half-resolution v step per texel, however wide: the
    /// tiled kernel reads a column of words into workgroup memory, one row apart each (the v
    /// steps of the widest Gaussian the slowest of the chain), where a texel an invocation
    /// reads its taps as rows of neighbouring invocations.
    Columns {
        /// The widest nominal radius, in texels, blurred per texel (the u steps, and the v
        /// steps at the atlas's resolution).
        texel_radius: u32,
    },
    /// As [`BlurTaps::Columns`], and the half-resolution blurs per texel take their taps as far
    /// apart as their source's width allows ([`crate::skin::kernel::tap_stride`]: the Gaussian
    /// before, already blurred, is smooth over a few texels): the taps of [`BlurKernel::exact`]
    /// of σ/s, s texels apart, so the variance is σ² exactly, with the unit taps' accuracy
    /// (tests/skin_kernel.rs); on the scan at 2048² Gaussian 6's 33 taps become 17. Screen
    /// space's blurs space theirs the same way, per pixel.
    ///
    /// [`BlurKernel::exact`]: crate::skin::kernel::BlurKernel::exact
    Strided {
        /// The widest nominal radius, in taps, blurred per texel (the u steps, and the v steps
        /// at the atlas's resolution).
        texel_radius: u32,
        /// The tolerance of the spacing, 10^−digits
        /// ([`crate::skin::kernel::TAP_STRIDE_TOLERANCE`] at the default 4).
        tolerance_digits: u32,
    },
}

/// The default: [`BlurTaps::Strided`] at the default radius and tolerance (on the H200, Lee
/// Perry-Smith at 2048², the chain 1.005 ms with [`BlurTaps::Auto`]'s loads, 0.890 with bilinear
/// pairs; on the H100 0.619 with [`BlurTaps::Linear`], 0.605 with the half-resolution v steps per
/// texel ([`BlurTaps::Columns`]); on the H200 0.602 with those, 0.555 with their taps spaced at
/// 10⁻⁶, 0.543 at 10⁻⁴, the built-in head's 1.092 → 0.908 → 0.832, screen space's frame 0.928 →
/// 0.912 → 0.908; docs/PERFORMANCE.md, ninth round).
impl Default for BlurTaps {
    fn default() -> Self {
        BlurTaps::Strided {
            texel_radius: Self::AUTO_TEXEL_RADIUS,
            tolerance_digits: Self::STRIDE_TOLERANCE_DIGITS,
        }
    }
}

impl BlurTaps {
    /// Texels per workgroup along the blur (blur_tiled's TILE).
    pub(super) const TILE: u32 = 256;
    /// [`BlurTaps::Auto`]'s default widest per-texel radius.
    pub const AUTO_TEXEL_RADIUS: u32 = 8;
    /// [`BlurTaps::Strided`]'s default tolerance, 10⁻⁴
    /// ([`crate::skin::kernel::TAP_STRIDE_TOLERANCE`]).
    pub const STRIDE_TOLERANCE_DIGITS: u32 = 4;

    /// `DERMIS_BLUR=texel|tiled|auto|auto:R|linear|linear:R|columns|columns:R|strided|strided:R`
    /// or `strided:R:D` (D: the spacing's tolerance 10^−D; R: the widest
    /// per-texel radius),
    /// else the default (the command line's switch; the library itself reads no environment).
    pub fn from_env() -> Self {
        let radius = |r: &str| r.parse().unwrap_or(Self::AUTO_TEXEL_RADIUS);
        match std::env::var("DERMIS_BLUR").as_deref() {
            Ok("texel") => BlurTaps::PerTexel,
            Ok("tiled") => BlurTaps::Tiled,
            Ok("auto") => BlurTaps::Auto {
                texel_radius: Self::AUTO_TEXEL_RADIUS,
            },
            Ok("linear") => BlurTaps::Linear {
                texel_radius: Self::AUTO_TEXEL_RADIUS,
            },
            Ok(v) if v.starts_with("auto:") => BlurTaps::Auto {
                texel_radius: radius(&v[5..]),
            },
            Ok(v) if v.starts_with("linear:") => BlurTaps::Linear {
                texel_radius: radius(&v[7..]),
            },
            Ok("columns") => BlurTaps::Columns {
                texel_radius: Self::AUTO_TEXEL_RADIUS,
            },
            Ok(v) if v.starts_with("columns:") => BlurTaps::Columns {
                texel_radius: radius(&v[8..]),
            },
            Ok("strided") => BlurTaps::Strided {
                texel_radius: Self::AUTO_TEXEL_RADIUS,
                tolerance_digits: Self::STRIDE_TOLERANCE_DIGITS,
            },
            Ok(v) if v.starts_with("strided:") => {
                let mut parts = v[8..].split(':');
                BlurTaps::Strided {
                    texel_radius: radius(parts.next().unwrap_or("")),
                    tolerance_digits: parts
                        .next()
                        .and_then(|d| d.parse().ok())
                        .unwrap_or(Self::STRIDE_TOLERANCE_DIGITS),
                }
            }
            _ => BlurTaps::default(),
        }
    }

    /// Whether a step of nominal radius `radius` texels is blurred per texel.
    pub(super) fn per_texel(self, radius: f32) -> bool {
        match self {
            BlurTaps::PerTexel => true,
            BlurTaps::Tiled => false,
            BlurTaps::Auto { texel_radius }
            | BlurTaps::Linear { texel_radius }
            | BlurTaps::Columns { texel_radius }
            | BlurTaps::Strided { texel_radius, .. } => radius <= texel_radius as f32,
        }
    }

    /// Whether the per-texel steps at the atlas's resolution sample pairs of taps bilinearly.
    pub(super) fn linear(self) -> bool {
        matches!(
            self,
            BlurTaps::Linear { .. } | BlurTaps::Columns { .. } | BlurTaps::Strided { .. }
        )
    }

    /// Whether every half-resolution v step is blurred per texel ([`BlurTaps::Columns`]).
    pub(super) fn columns_per_texel(self) -> bool {
        matches!(self, BlurTaps::Columns { .. } | BlurTaps::Strided { .. })
    }

    /// The tolerance by which the wide blurs space their taps by their sources' widths
    /// ([`BlurTaps::Strided`]: the chain's half-resolution blurs, and screen space's), if they
    /// do.
    pub fn stride_tolerance(self) -> Option<f64> {
        match self {
            BlurTaps::Strided {
                tolerance_digits, ..
            } => Some(10f64.powi(-(tolerance_digits as i32))),
            _ => None,
        }
    }
}

/// Whether the chain blurs its wide Gaussians at half the atlas's resolution
/// ([`crate::render::RenderSettings::wide_gaussians`]). A wide Gaussian varies little over a texel, so a
/// quarter of the texels hold it; each of its blurs then reads a quarter of the texels with half
/// the taps. The composite samples those layers at half resolution as it samples the others, with
/// the Gaussian's variance exact at the atlas texels' centres (the resampling's variance is left
/// out of the first half-resolution blur: gaussian_chain/half_words.wgsl). The `dermis` command
/// reads `DERMIS_WIDE=full|half|half:R` into it, for benchmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WideGaussians {
    /// Every Gaussian at the atlas's resolution.
    Full,
    /// That Gaussian and all after it at half resolution, from the first one whose source (the
    /// Gaussian before it: the layer brought down to half resolution) is resolved, its 4σ at the
    /// atlas's mean texel size at least `from_radius` atlas texels, and whose own increment has
    /// room for the variance the resampling adds (σ² at least twice it: 2 atlas texels²). An
    /// atlas of odd side stays at full resolution.
    Half {
        /// The 4σ, in atlas texels, the Gaussian brought down must reach.
        from_radius: u32,
    },
}

impl Default for WideGaussians {
    fn default() -> Self {
        WideGaussians::Half {
            from_radius: Self::FROM_RADIUS,
        }
    }
}

impl WideGaussians {
    /// [`WideGaussians::Half`]'s default: a source of σ at least 1.25 atlas texels. Measured on
    /// lavapipe (`measure-profile` at texel sizes that put each Gaussian's source at the
    /// threshold), the profile at half resolution differs from the full-resolution chain's by at
    /// most 0.1% (energy-weighted, any channel) from a source of 4σ = 4.8 texels up, and by 1.3–2%
    /// from sources of 2.8–2.9; on the Lee Perry-Smith head at 2048² it puts Gaussians 4–6 at
    /// half resolution (docs/PERFORMANCE.md, sixth round).
    pub const FROM_RADIUS: u32 = 5;

    /// Variance, in atlas texels², that going down to half resolution and reading the layer at
    /// the atlas texels' centres adds along each axis (half.rs's `RESAMPLING_VARIANCE`, ¼ half
    /// texel²): the first half-resolution increment must exceed twice this.
    const RESAMPLING_TEXELS2: f32 = 1.0;

    /// `DERMIS_WIDE=full|half|half:R`, else the default (the command line's switch; the library
    /// itself reads no environment).
    pub fn from_env() -> Self {
        match std::env::var("DERMIS_WIDE").as_deref() {
            Ok("full") => WideGaussians::Full,
            Ok(v) if v.starts_with("half:") => match v[5..].parse() {
                Ok(from_radius) => WideGaussians::Half { from_radius },
                Err(_) => WideGaussians::default(),
            },
            _ => WideGaussians::default(),
        }
    }

    /// The first of the Gaussians whose increments have standard deviations `sigmas_mm` that
    /// goes to half resolution on a `size`² atlas of `nominal_mm_per_texel`, if any (see
    /// [`WideGaussians::Half`]).
    pub fn first_half(
        self,
        sigmas_mm: &[f32],
        size: u32,
        nominal_mm_per_texel: f32,
    ) -> Option<usize> {
        let WideGaussians::Half { from_radius } = self else {
            return None;
        };
        if size % 2 != 0 || size < 32 {
            return None;
        }
        // Gaussian k's source has the variance of the increments before it (the irradiance, 0).
        let mut source_variance = 0.0f32;
        sigmas_mm.iter().position(|&s| {
            let source = nominal_radius(source_variance.sqrt(), nominal_mm_per_texel);
            let increment = s / nominal_mm_per_texel.max(1e-6);
            source_variance += s * s;
            source >= from_radius as f32 && increment * increment >= 2.0 * Self::RESAMPLING_TEXELS2
        })
    }
}

/// A blur's nominal radius, in texels: 4σ of `sigma_mm` at `mm_per_texel` (what [`BlurTaps`]
/// and [`WideGaussians`] decide by).
pub(super) fn nominal_radius(sigma_mm: f32, mm_per_texel: f32) -> f32 {
    4.0 * sigma_mm / mm_per_texel.max(1e-6)
}

#[cfg(test)]
mod tests {
    use super::WideGaussians;

    /// The built-in skin profile's increments (σ mm) on a 0.3 mm atlas texel: σ is 0.27, 0.68,
    /// 1.24, 2.05, 3.98 and 7.76 texels; the Gaussians themselves have 4σ of 1.07, 2.93, 5.77,
    /// 10.0, 18.8 and 36.3 texels.
    const SIGMAS: [f32; 6] = [0.08, 0.2049, 0.3724, 0.6164, 1.1929, 2.3281];

    #[test]
    fn half_resolution_starts_after_the_first_resolved_gaussian() {
        let half = |r| WideGaussians::Half { from_radius: r };
        // From 5: Gaussian 3 (5.77) is the first source that reaches it, so Gaussian 4 on.
        assert_eq!(half(5).first_half(&SIGMAS, 2048, 0.3), Some(3));
        assert_eq!(half(8).first_half(&SIGMAS, 2048, 0.3), Some(4));
        assert_eq!(half(16).first_half(&SIGMAS, 2048, 0.3), Some(5));
        // Gaussian 6 (36.3) is the source of none.
        assert_eq!(half(32).first_half(&SIGMAS, 2048, 0.3), None);
        // Every source resolved enough: the increments decide (σ² ≥ 2 texels² first at 4).
        assert_eq!(half(0).first_half(&SIGMAS, 2048, 0.3), Some(3));
        // A finer texel (0.05 mm): Gaussian 1's 4σ is 6.4 texels, so Gaussian 2 on.
        assert_eq!(half(5).first_half(&SIGMAS, 2048, 0.05), Some(1));
        assert_eq!(WideGaussians::Full.first_half(&SIGMAS, 2048, 0.3), None);
        // An atlas of odd side, or too small to halve, stays at full resolution.
        assert_eq!(half(8).first_half(&SIGMAS, 2047, 0.3), None);
        assert_eq!(half(8).first_half(&SIGMAS, 16, 0.3), None);
    }
}
