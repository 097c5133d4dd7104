//! A layered, spectral skin model driven by physiology (issue #18), after Donner and Jensen 2006,
//! "A Spectral BSSRDF for Shading Human Skin" (EGSR): four parameters — melanin, the eumelanin
//! share of it, haemoglobin, and blood oxygenation — give each wavelength's optics of two layers,
//! the layers give a radial diffusion profile R(r, λ) and a total diffuse reflectance Rd(λ), and
//! the spectra integrate to linear sRGB profiles that [`fit_gaussians`] turns into a [`Profile`].
//!
//! # Layers and optics (λ in nm, coefficients in mm⁻¹)
//! - **Epidermis**, a slab [`EPIDERMIS_THICKNESS_MM`] = 0.25 mm thick:
//!   `σa,epi = C_m (β σa,em + (1 − β) σa,pm) + (1 − C_m) σa,base`, with eumelanin
//!   `σa,em = 6.6·10¹⁰ λ^−3.33`, pheomelanin `σa,pm = 2.9·10¹⁴ λ^−4.75` and the melanin-free,
//!   blood-free baseline `σa,base = 0.0244 + 8.53 e^−(λ−154)/66.2`.
//! - **Dermis**, semi-infinite (a dermis 1–4 mm thick over fat is optically infinite wherever
//!   blood absorbs; in the deep red its diffusion length reaches ~2.5 mm, and a semi-infinite
//!   layer is what the paper's dipole describes):
//!   `σa,derm = C_h (γ σa,oxy + (1 − γ) σa,deoxy) + (1 − C_h) σa,base`, with whole blood's
//!   `σa = ln(10) ε · 150 g/L / 64 500 g/mol` cm⁻¹ from Prahl's molar extinction ε (cm⁻¹/M), i.e.
//!   `σa [mm⁻¹] = ln(10) · ε · 150 / 64 500 / 10` (`data/spectra/hemoglobin_prahl.csv`, linear
//!   interpolation on its 2 nm grid).
//! - **Scattering**, reduced (anisotropy folded in, `σs′ = σs(1 − g)`): epidermis
//!   `σs′ = 14.74 λ^−0.22 + 2.2·10¹¹ λ^−4`, dermis half of that ([`DERMIS_SCATTERING_FACTOR`]).
//! - Index of refraction [`ETA`] = 1.4 in both layers, air above.
//!
//! What was verified and how (the paper's text itself was not reachable; its numbers were checked
//! against its cited source and against three independent public implementations of the paper —
//! the pbrt skin integrator of `damlaren/pbrt-skin-bssrdf`, the pbrt-v2 skin material of Yifan Wu,
//! and a skin-parameter script — which agree with each other wherever they overlap):
//! - baseline: identical to S. L. Jacques, "Skin optics", OMLC News Jan 1998
//!   (`0.244 + 85.3 exp(−(λ−154)/66.2)` cm⁻¹) converted to mm⁻¹ — verified at the source;
//! - eumelanin: Jacques (same page) gives the melanosome `µa = 6.6·10¹¹ λ^−3.33` **cm⁻¹**, so
//!   **6.6·10¹⁰ mm⁻¹**; the implementations use 6.6·10¹⁰ in mm⁻¹. Issue #18 as quoted wrote
//!   6.6·10¹¹ mm⁻¹ (a cm⁻¹ value with mm⁻¹ units, ten times too absorbing);
//! - pheomelanin: **2.9·10¹⁴ λ^−4.75 mm⁻¹** in all three implementations (the 2.9·10¹⁵ is
//!   the same unit slip); its primary source was not found — unverified beyond them;
//! - σs′: `14.74 λ^−0.22 + 2.2·10¹¹ λ^−4` mm⁻¹ and the dermis at 50 % of it, as in the
//!   implementations; the Rayleigh term is close to Jacques' dermal `2·10¹² λ^−4` cm⁻¹
//!   (= 2·10¹¹ mm⁻¹), the λ^−0.22 Mie term's source was not found — unverified beyond them;
//! - oxygenation γ = 0.75, η = 1.4, epidermis 0.25 mm: the paper's values in the implementations
//!   (damlaren: `GAMMA = 0.75`, `eta = 1.4`, `epiThickness = 0.25`); γ is a parameter here;
//! - whole blood 150 g/L and 64 500 g/mol: Prahl's own recipe on the OMLC haemoglobin page.
//!
//! # Combining the layers (Donner and Jensen 2005)
//! Each layer's profiles are diffusion multipoles; the layered reflectance is, in the 2D Fourier
//! (order-0 Hankel) domain, `R̂ = R̂₁⁺ + T̂₁⁺ R̂₂ T̂₁⁻ / (1 − R̂₂ R̂₁⁻)`: the epidermis lit from above
//! (R₁⁺, T₁⁺), its reflectance and transmittance for light coming back up from the dermis (R₁⁻,
//! T₁⁻), and the dermis dipole R₂. Boundaries: the skin surface has `A = (1 + Fdr)/(1 − Fdr)` with
//! dipole.rs's Fdr at η = 1.4 (A = 3.25); the epidermis–dermis interface joins equal indices, so
//! it reflects nothing: `A = 1` (zb = 2D) on both sides of it. The epidermis slab therefore has
//! different boundaries on its faces (zb = 2·3.25·D above, 2D below; swapped for R₁⁻, T₁⁻), which
//! dipole.rs's symmetric multipole does not cover; the multipole here places the poles as Donner and
//! Jensen 2005 do for two boundaries: `z_{r,i} = 2i(d + zb₁ + zb₂) + zr`,
//! `z_{v,i} = 2i(d + zb₁ + zb₂) − zr − 2zb₁`.
//!
//! Representation: every pole `z(1 + σtr δ)e^{−σtr δ}/δ³` has the exact Hankel transform
//! `2π sgn(z) e^{−|z|√(σtr² + k²)}`, and the poles of a slab are evenly spaced, so each layer's
//! transform is a geometric series summed in closed form — the infinite multipole, exact, a few
//! exponentials per frequency. The combination is therefore exact in frequency space; only the
//! way back to R(r) is numerical: the first pole pair of R₁⁺ (the sharp peak at r → 0) and a
//! reference pole with the combination's total and the dermis' σtr are added in closed form, and
//! the rest is an inverse Hankel transform by the trapezoid rule, Δk = 0.1 mm⁻¹ (its ring aliases
//! sit at 2π/Δk ≈ 63 mm, where every profile is < 10⁻¹³ of its peak), up to k where the
//! integrand is below e⁻³⁶ of its start. The reference makes the integrand vanish at k = 0, which
//! removes the trapezoid's O(Δk²) offset, and the O(Δk⁴) one is subtracted; the rest is a few
//! 10⁻⁸ mm⁻². Tested against dipole.rs's real-space multipole (slab R and T, within 2·10⁻⁸ mm⁻²)
//! and a Gaussian's transform pair.
//!
//! # Total reflectance: diffusion is not accurate enough here, so it is transported exactly
//! Against a Monte Carlo random walk through the same two layers (tests/skin_physio.rs), the
//! diffusion total above is too bright per sRGB channel: +1.3, +3.2, +7.6 % for `type1`, +9.1,
//! +14.2, +21.8 % for `type4`, +21, +32, +37 % for `type6`, +40 % at C_m = 0.4. The cause is the
//! albedo, not the layering or the boundary: for a homogeneous half-space at η = 1.4 the classic
//! dipole is +39 % at α′ = 0.2, +36 % at 0.5, +9.6 % at 0.9 and −1.5 % at 0.99 against the same
//! random walk (test `diffusion_error_is_the_albedo`), and melanin brings the epidermis' albedo
//! σs′/σt′ down to 0.5–0.7 across the visible for `type6` and 0.1–0.45 at C_m = 0.4. The walk
//! matched Chandrasekhar's exact H-function reflectance of an index-matched half-space to 0.1 %
//! (prototype check; the adding–doubling below is tested against it). The boundary term of the
//! dipole is `e^{−2σtr zb}`, small at low albedo, so no choice of Fdr removes the excess.
//!
//! So Rd(λ) is computed by **adding–doubling** (the plane-parallel radiative transfer solution of
//! the same two layers: isotropic scattering with σs′, Fresnel at the surface, index-matched
//! interface, collimated normal incidence; 4 + 4 Gauss–Legendre streams split at the critical
//! angle): converged to 10⁻⁴, within 0.02 % of Chandrasekhar and within the random walk's noise
//! at every albedo tested (per channel −0.2 to +0.7 % for the four skins above, standard errors
//! 0.3–1 %). The radial profile keeps the Donner–Jensen shape and is scaled
//! per wavelength to that total: `R(r, λ) = R_DJ(r, λ) · Rd_AD(λ) / Rd_DJ(λ)`. Both totals are
//! available ([`SpectralSkin::rd_spectrum`], [`SpectralSkin::rd_diffusion_spectrum`]).
//!
//! Normalisation: every reflectance here is per unit power that *enters* the skin (the specular
//! Fresnel reflection of the incident light, 2.8 % at normal incidence, is the renderer's specular
//! term and ρdt factor, not part of Rd).
//!
//! # Colour
//! Spectra are sampled at 380–780 nm every 5 nm and integrated under D65 (see [`spectral`]). Five
//! nanometres is the CIE's own table grid, and the narrowest features here, haemoglobin's Q bands
//! at 542 and 576 nm, are ~20 nm wide: halving the step to 2.5 nm (CIE functions interpolated
//! linearly) changes a skin colour by less than 0.2 % (unit test `five_nm_sampling_is_enough`).
//!
//! # Fitting and timing
//! [`SpectralSkin::fit`] runs [`fit_gaussians`] (Nelder–Mead over shared variances) on the sRGB
//! profile on [0, 16 mm], refines the variances by a coordinate search (the Nelder–Mead can stop
//! with a Gaussian at σ = 32 mm on these profiles) and scales each channel's weights to sum to
//! exactly that channel's total; [`SpectralSkin::fit_on`] keeps given variances (the renderer's chain) and only solves the
//! non-negative weights, for live sliders. Measured (release build, one thread of the 2-core build
//! machine, `type1`/`type3`/`type6`): `spectral_profile` 3.8 ms (81 adding–doubling totals), the
//! profile machinery on first use 13 ms, `fit_on` the renderer's six variances 17–19 ms (384
//! profile samples on the fit grid) — 34–36 ms from parameters to profile; `fit(6)` 90–320 ms
//! (Nelder–Mead, then the variance polish). Details in docs/PHYSIOLOGY.md.
//!
//! # Code layout
//! This file holds the public types ([`Physiology`], [`SpectralSkin`], [`PhysioFit`]) and the
//! ranges and constants; `optics.rs` the chromophore spectra and each layer's coefficients,
//! `layers.rs` the multipoles in Hankel space, their combination and the radial profiles,
//! `hankel.rs` J₀ and the inverse transform's step, `transport.rs` the adding–doubling totals,
//! `fit.rs` the Gaussian fits. Everything public is re-exported here.
//!
//! [`spectral`]: super::spectral
//! [`fit_gaussians`]: super::fit::fit_gaussians

// Matrix, stream and channel loops read clearest with indices.
#![allow(clippy::needless_range_loop)]

mod fit;
mod hankel;
mod layers;
mod optics;
mod transport;

pub use hankel::bessel_j0;
pub use optics::{
    LayerOptics, baseline_absorption, epidermis_reduced_scattering, eumelanin_absorption,
    hemoglobin_absorption, pheomelanin_absorption,
};

use super::profile::Profile;
use super::spectral::{self, SAMPLES};
use layers::{Layered, ProfileCache};
use std::sync::OnceLock;

/// Epidermis thickness, mm.
pub const EPIDERMIS_THICKNESS_MM: f64 = 0.25;
/// Index of refraction of both layers (air outside).
pub const ETA: f64 = 1.4;
/// Haemoglobin concentration of whole blood, g/L (Prahl's recipe).
pub const BLOOD_HEMOGLOBIN_G_PER_L: f64 = 150.0;
/// Molar mass of haemoglobin, g/mol (Prahl's recipe).
pub const HEMOGLOBIN_G_PER_MOL: f64 = 64_500.0;
/// The dermis' reduced scattering as a share of the epidermis'.
pub const DERMIS_SCATTERING_FACTOR: f64 = 0.5;
/// Radius (mm) over which profiles are fitted.
pub const FIT_RADIUS_MM: f64 = 16.0;

/// Physical range of C_m, the epidermis' melanosome volume fraction (Donner–Jensen 2006 vary it
/// over 0–0.5; Jacques 1998 measures 1.3–6.3 % light, 11–16 % moderately pigmented, 18–43 %
/// darkly pigmented adults).
pub const MELANIN_RANGE: [f64; 2] = [0.0, 0.5];
/// Range of β, the eumelanin share of the melanin (the rest is pheomelanin).
pub const EUMELANIN_SHARE_RANGE: [f64; 2] = [0.0, 1.0];
/// Range of C_h, the dermis' whole-blood volume fraction. The paper's own range could not be
/// checked; 0.1 is 50 times Jacques' average dermal blood fraction (0.2 %) and covers flushed
/// skin.
pub const HEMOGLOBIN_RANGE: [f64; 2] = [0.0, 0.1];
/// Range of γ, the oxygenated share of the haemoglobin.
pub const OXYGENATION_RANGE: [f64; 2] = [0.0, 1.0];

/// Names accepted by [`Physiology::preset`], light to dark.
pub const PRESETS: [&str; 6] = ["type1", "type2", "type3", "type4", "type5", "type6"];

/// The four physiological parameters of the model (serialised by these field names: the viewer's
/// settings file keeps them).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Physiology {
    /// C_m: volume fraction of melanosomes in the epidermis, 0..=0.5.
    pub melanin: f64,
    /// β: eumelanin share of the melanin (1 − β is pheomelanin), 0..=1.
    pub eumelanin_share: f64,
    /// C_h: volume fraction of whole blood in the dermis, 0..=0.1.
    pub hemoglobin: f64,
    /// γ: oxygenated share of the haemoglobin, 0..=1.
    pub oxygenation: f64,
}

/// Why a [`Physiology`] was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhysioError {
    /// A parameter is NaN, infinite or outside its physical range.
    #[error("{parameter} = {value} must be a number in {min}..={max} ({meaning})")]
    OutOfRange {
        /// The field name.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// What the parameter is.
        meaning: &'static str,
    },
    /// [`Physiology::preset`] was given a name not in [`PRESETS`].
    #[error("unknown physiology preset `{name}`; known presets: {known}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
}

impl Physiology {
    /// A preset, light to dark: `type1` … `type6`, one per skin-colour class of the individual
    /// typology angle ITA° = atan((L* − 50)/b*) (Chardon et al. 1991, with Del Bino et al.
    /// 2006's "dark" class; CIELAB under D65), the colorimetric counterpart of Fitzpatrick I–VI:
    /// very light > 55°, light 41–55°, intermediate 28–41°, tan 10–28°, brown −30–10°, dark
    /// < −30°. Each preset's C_m puts this model's Rd at a point inside its class (65°, 48°, 34.5°,
    /// 19°, −10°, −60°; solved by bisection, rounded). The fractions agree with Jacques 1998's
    /// measured melanosome fractions once those are scaled from the 60 µm epidermis his µa.mel
    /// assumes to this model's 0.25 mm at equal melanin per unit area (× 0.24): light adults
    /// 1.3–6.3 % → 0.003–0.015, moderately pigmented 11–16 % → 0.026–0.038, darkly pigmented
    /// 18–43 % → 0.043–0.10. The rest is common to all: β = 0.74, the eumelanin share Del Bino et
    /// al. 2015 found "largely irrespective of skin tone" (71.8–78.9 %); C_h = 0.015; γ = 0.75
    /// (the paper's oxygenation). C_m above ~0.1, up to the paper's 0.5, is darker than any of
    /// these classes' centres in this model.
    pub fn preset(name: &str) -> Result<Physiology, PhysioError> {
        let melanin = match name {
            "type1" => 0.0075,
            "type2" => 0.0135,
            "type3" => 0.018,
            "type4" => 0.024,
            "type5" => 0.036,
            "type6" => 0.09,
            _ => {
                return Err(PhysioError::UnknownPreset {
                    name: name.to_string(),
                    known: PRESETS.join(", "),
                });
            }
        };
        Ok(Physiology {
            melanin,
            eumelanin_share: 0.74,
            hemoglobin: 0.015,
            oxygenation: 0.75,
        })
    }

    /// Checks every parameter against its physical range; the error names the parameter, its
    /// value and the range.
    pub fn validate(&self) -> Result<(), PhysioError> {
        let check = |parameter, value: f64, [min, max]: [f64; 2], meaning| {
            if value.is_finite() && (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(PhysioError::OutOfRange {
                    parameter,
                    value,
                    min,
                    max,
                    meaning,
                })
            }
        };
        check(
            "melanin",
            self.melanin,
            MELANIN_RANGE,
            "C_m, the volume fraction of melanosomes in the epidermis",
        )?;
        check(
            "eumelanin_share",
            self.eumelanin_share,
            EUMELANIN_SHARE_RANGE,
            "β, the eumelanin share of the melanin",
        )?;
        check(
            "hemoglobin",
            self.hemoglobin,
            HEMOGLOBIN_RANGE,
            "C_h, the volume fraction of blood in the dermis",
        )?;
        check(
            "oxygenation",
            self.oxygenation,
            OXYGENATION_RANGE,
            "γ, the oxygenated share of the haemoglobin",
        )
    }

    /// Total diffuse reflectance at one wavelength (adding–doubling; per unit entering power).
    pub fn rd(&self, lambda_nm: f64) -> f64 {
        let (e, d) = (self.epidermis(lambda_nm), self.dermis(lambda_nm));
        let (st1, st2) = (e.sigma_a + e.sigma_s_prime, d.sigma_a + d.sigma_s_prime);
        transport::skin_rd(
            e.sigma_s_prime / st1,
            st1 * EPIDERMIS_THICKNESS_MM,
            d.sigma_s_prime / st2,
        )
    }

    /// The spectral model of this skin (validates first).
    pub fn spectral_profile(&self) -> Result<SpectralSkin, PhysioError> {
        self.validate()?;
        Ok(SpectralSkin::new(*self))
    }
}

/// Adding–doubling total diffuse reflectance (per unit entering power, normal incidence) of a
/// slab of albedo `slab_albedo` and optical depth `slab_optical_depth` (both in σt′ = σa + σs′,
/// isotropic scattering) over a half-space of albedo `half_space_albedo`, index [`ETA`] in both,
/// a Fresnel surface to air: the transport [`Physiology::rd`] uses, for any two such layers.
pub fn adding_doubling_rd(
    slab_albedo: f64,
    slab_optical_depth: f64,
    half_space_albedo: f64,
) -> f64 {
    transport::skin_rd(slab_albedo, slab_optical_depth, half_space_albedo)
}

/// The result of [`SpectralSkin::fit`] / [`SpectralSkin::fit_on`].
#[derive(Debug, Clone)]
pub struct PhysioFit {
    /// The fitted profile; each channel's weights sum exactly to `total_linear` (the channel's
    /// total diffuse reflectance).
    pub profile: Profile,
    /// Energy-weighted relative L1 error per channel, `Σ r|fit − target| / Σ r·target` on the fit
    /// grid (as [`fit_gaussians`](super::fit::fit_gaussians) reports it), after the weights were
    /// rescaled.
    pub error: [f64; 3],
    /// Linear sRGB of the total diffuse reflectance.
    pub total_linear: [f64; 3],
    /// 8-bit gamma-encoded sRGB of the total diffuse reflectance.
    pub total_srgb8: [u8; 3],
}

/// The spectral model of one [`Physiology`]: per-wavelength optics, totals and profiles, and
/// their sRGB integrals. Totals are computed on construction (3.8 ms); the profile machinery on
/// the first profile query (13 ms; release timings).
pub struct SpectralSkin {
    physiology: Physiology,
    epidermis: [LayerOptics; SAMPLES],
    dermis: [LayerOptics; SAMPLES],
    rd: [f64; SAMPLES],
    rd_diffusion: [f64; SAMPLES],
    rgb_total: [f64; 3],
    profile: OnceLock<ProfileCache>,
}

impl std::fmt::Debug for SpectralSkin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectralSkin")
            .field("physiology", &self.physiology)
            .field("rgb_total", &self.rgb_total)
            .finish_non_exhaustive()
    }
}

impl SpectralSkin {
    fn new(physiology: Physiology) -> SpectralSkin {
        let lambdas = spectral::wavelengths_nm();
        let epidermis = lambdas.map(|l| physiology.epidermis(l));
        let dermis = lambdas.map(|l| physiology.dermis(l));
        let rd = std::array::from_fn(|i| physiology.rd(lambdas[i]));
        let rd_diffusion = std::array::from_fn(|i| Layered::new(epidermis[i], dermis[i]).total());
        let rgb_total = spectral::spectrum_to_linear_srgb(&rd);
        SpectralSkin {
            physiology,
            epidermis,
            dermis,
            rd,
            rd_diffusion,
            rgb_total,
            profile: OnceLock::new(),
        }
    }

    /// The parameters this model was made from.
    pub fn physiology(&self) -> Physiology {
        self.physiology
    }

    /// The sample wavelengths, nm (380–780 every 5).
    pub fn wavelengths_nm(&self) -> [f64; SAMPLES] {
        spectral::wavelengths_nm()
    }

    /// Total diffuse reflectance at any wavelength (computed anew; the samples are in
    /// [`SpectralSkin::rd_spectrum`]).
    pub fn rd(&self, lambda_nm: f64) -> f64 {
        self.physiology.rd(lambda_nm)
    }

    /// Total diffuse reflectance at the sample wavelengths (adding–doubling).
    pub fn rd_spectrum(&self) -> &[f64; SAMPLES] {
        &self.rd
    }

    /// The Donner–Jensen diffusion model's own total at the sample wavelengths (brighter than
    /// transport; see the module docs).
    pub fn rd_diffusion_spectrum(&self) -> &[f64; SAMPLES] {
        &self.rd_diffusion
    }

    /// σa of the epidermis at the sample wavelengths, mm⁻¹.
    pub fn absorption_epidermis(&self) -> [f64; SAMPLES] {
        self.epidermis.map(|o| o.sigma_a)
    }

    /// σa of the dermis at the sample wavelengths, mm⁻¹.
    pub fn absorption_dermis(&self) -> [f64; SAMPLES] {
        self.dermis.map(|o| o.sigma_a)
    }

    /// σs′ of the epidermis at the sample wavelengths, mm⁻¹ (the dermis has half).
    pub fn scattering_epidermis(&self) -> [f64; SAMPLES] {
        self.epidermis.map(|o| o.sigma_s_prime)
    }

    /// Linear sRGB of the total diffuse reflectance.
    pub fn rgb_total(&self) -> [f64; 3] {
        self.rgb_total
    }

    /// 8-bit gamma-encoded sRGB of the total diffuse reflectance.
    pub fn srgb8_total(&self) -> [u8; 3] {
        spectral::linear_to_srgb8(self.rgb_total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_nm_sampling_is_enough() {
        // 2.5 nm: CIE functions and D65 interpolated linearly, Rd computed at every 2.5 nm.
        let p = Physiology::preset("type2").unwrap();
        let skin = p.spectral_profile().unwrap();
        let coarse = skin.rgb_total();
        let w = spectral::xyz_weights();
        let mut xyz = [0.0; 3];
        for i in 0..(2 * SAMPLES - 1) {
            let lambda = 380.0 + 2.5 * i as f64;
            let (a, f) = (i / 2, if i % 2 == 1 { 0.5 } else { 0.0 });
            let b = (a + 1).min(SAMPLES - 1);
            let rd = p.rd(lambda);
            for c in 0..3 {
                let wc = (1.0 - f) * w[a][c] + f * w[b][c];
                xyz[c] += 0.5 * wc * rd;
            }
        }
        let fine = spectral::xyz_to_linear_srgb(xyz);
        for c in 0..3 {
            let rel = (fine[c] - coarse[c]).abs() / coarse[c];
            assert!(rel < 2e-3, "channel {c}: 5 nm {coarse:?}, 2.5 nm {fine:?}");
        }
    }
}
