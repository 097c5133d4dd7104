//! The reference checks of SKIN-TECHNIQUE.md as library functions: each runs the renderer's own
//! GPU passes on a scene whose right answer is known and returns the numbers, for the commands
//! (`dermis measure-profile`, `measure-transmission`, `reference`) to print and for tests to hold
//! to bounds.
//!
//! - [`profile`]: an impulse through the scattering chain on a flat patch, binned radially against
//!   the profile's R(r).
//! - [`transmission`]: a slab lit from behind through the translucent shadow maps, against
//!   Σ wᵢ·exp(−d²/(2vᵢ)), and that formula against the thin-slab multipole's transmittance.
//! - [`mod@reference`]: the GPU's result on any model against the exact object-space convolution on
//!   the CPU ([`crate::reference`] holds the machinery).
//! - [`ceilings`]: what the adapter's memory paths reach (storage-texture writes, loads, storage
//!   buffers, the fragment fill), the rates the floors are divided by.
//! - [`traffic`]: the fewest bytes each pass of a frame moves, from its textures' formats and
//!   extents (the floors `dermis bench` sets its times against).
//!
//! Errors are [`MeasureError`]; they name the quantity that was wrong, not how a command line
//! spells it (the commands add that).

#![warn(missing_docs)]

pub mod ceilings;
pub mod profile;
pub mod reference;
pub mod traffic;
pub mod transmission;

use crate::gpu::GpuError;
use crate::render::RenderError;

/// A number a measurement takes, as its errors name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// mm of surface per texel (or per pixel at the centre, screen space).
    MmPerTexel,
    /// The patch's stretch along u.
    StretchU,
    /// The morph target's stretch along u at weight 1.
    MorphStretchU,
    /// Atlas (or image) side, texels.
    Size,
    /// The patch's tilt from head-on, degrees.
    Tilt,
    /// A slab's thickness, mm.
    Thickness,
    /// Sample points of the object-space reference.
    Samples,
    /// Refinement factor of the reference's quadrature.
    Quadrature,
}

impl Quantity {
    /// The quantity in words.
    pub fn describe(self) -> &'static str {
        match self {
            Quantity::MmPerTexel => "mm per texel",
            Quantity::StretchU => "stretch along u",
            Quantity::MorphStretchU => "morph-target stretch along u",
            Quantity::Size => "atlas side",
            Quantity::Tilt => "tilt",
            Quantity::Thickness => "slab thickness",
            Quantity::Samples => "sample points",
            Quantity::Quadrature => "quadrature refinement",
        }
    }
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.describe())
    }
}

/// What went wrong in a measurement.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    /// A number outside what the measurement accepts; `expected` says what it accepts.
    #[error("{quantity} {value}: {expected}")]
    OutOfRange {
        /// Which number.
        quantity: Quantity,
        /// The value given, as it was formatted.
        value: String,
        /// The accepted range in words (`"must be between 0 and 1"`).
        expected: &'static str,
    },
    /// A morph-target stretch and a stretch of the patch were both asked for; they exclude each
    /// other.
    #[error(
        "a morph-target stretch builds the patch at rest (stretch 1) and stretches it on the GPU; \
         it cannot be combined with a stretch of the patch itself"
    )]
    MorphWithStretch,
    /// A UV stretch was asked of a screen-space measurement, where it has no effect.
    #[error(
        "a stretch along u (of the patch or by a morph target) is for texture-space scattering: \
         a UV stretch does not reach screen space; tilt the patch instead"
    )]
    StretchInScreenSpace,
    /// A tilt was asked of a texture-space measurement, which has no view to tilt.
    #[error("a tilt is for screen-space scattering (the atlas has no view)")]
    TiltInTextureSpace,
    /// The two-region measurement takes a flat, unstretched, untilted patch.
    #[error("the profile-region measurement takes a flat patch: no stretch, tilt or morph")]
    RegionsNeedAFlatPatch,
    /// [`profile::measure_posed`] was called without [`profile::MeasureOptions::morph_stretch_u`].
    #[error("a posed measurement needs a morph-target stretch (MeasureOptions::morph_stretch_u)")]
    PosedWithoutMorph,
    /// The rig refused the morph weight (its message).
    #[error("posing the patch: {0}")]
    Pose(String),
    /// The patch has no rig, or the renderer built no deformation pass for it.
    #[error("the renderer did not take the patch's rig (no deformation pass)")]
    NoDeformation,
    /// The slab's lit face has no irradiance at its centre in the atlas (red or alpha not above
    /// 0): the setup is broken, not the scattering.
    #[error("the slab's lit face received no light (irradiance {irradiance:?}); this is a bug")]
    NoEntryLight {
        /// The irradiance atlas texel read there, RGBA (linear).
        irradiance: [f32; 4],
    },
    /// The reference compares the scattering, and the settings have it off
    /// ([`crate::render::RenderSettings::sss`]).
    #[error("the reference measures the scattering; turn it on in the settings")]
    ScatteringOff,
    /// The model has no UVs, so there is no atlas to scatter in.
    #[error(
        "{model}: no primitive has texture coordinates, so nothing is scattered in the atlas and \
         there is nothing to compare; give a model with UVs"
    )]
    NoTextureCoordinates {
        /// The model's label, as the caller named it.
        model: String,
    },
    /// The renderer failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The device failed (creation, readback).
    #[error(transparent)]
    Gpu(#[from] GpuError),
}

impl MeasureError {
    pub(crate) fn out_of_range(
        quantity: Quantity,
        value: impl std::fmt::Display,
        expected: &'static str,
    ) -> MeasureError {
        MeasureError::OutOfRange {
            quantity,
            value: value.to_string(),
            expected,
        }
    }
}
