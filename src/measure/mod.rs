//! The reference checks of SKIN-TECHNIQUE.md as library functions: each runs the renderer's own
//! GPU passes on a scene whose right answer is known and returns the numbers, for the commands
//! (`dermis measure-profile`, `measure-transmission`, `reference`) to print and for tests to hold
//! to bounds.
//!
//! - [`profile`]: an impulse through the scattering chain on a flat patch, binned radially against
//!   the profile's R(r).
//! - [`transmission`]: a slab lit from behind through the translucent shadow maps, against
//!   Σ wᵢ·exp(−d²/(2vᵢ)), and that formula against the thin-slab multipole's transmittance.
//! - [`reference`]: the GPU's result on any model against the exact object-space convolution on
//!   the CPU ([`crate::reference`] holds the machinery).
//! - [`traffic`]: the fewest bytes each pass of a frame moves, from its textures' formats and
//!   extents (the floors `dermis bench` sets its times against).
//!
//! Errors are [`MeasureError`]; they name the quantity that was wrong, not how a command line
//! spells it (the commands add that).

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
        quantity: Quantity,
        value: String,
        expected: &'static str,
    },
    #[error(
        "a morph-target stretch builds the patch at rest (stretch 1) and stretches it on the GPU; \
         it cannot be combined with a stretch of the patch itself"
    )]
    MorphWithStretch,
    #[error(
        "a stretch along u (of the patch or by a morph target) is for texture-space scattering: \
         a UV stretch does not reach screen space; tilt the patch instead"
    )]
    StretchInScreenSpace,
    #[error("a tilt is for screen-space scattering (the atlas has no view)")]
    TiltInTextureSpace,
    #[error("a posed measurement needs a morph-target stretch (MeasureOptions::morph_stretch_u)")]
    PosedWithoutMorph,
    #[error("posing the patch: {0}")]
    Pose(String),
    #[error("the renderer did not take the patch's rig (no deformation pass)")]
    NoDeformation,
    #[error("the slab's lit face received no light (irradiance {irradiance:?}); this is a bug")]
    NoEntryLight { irradiance: [f32; 4] },
    #[error("the reference measures the scattering; turn it on in the settings")]
    ScatteringOff,
    #[error(
        "{model}: no primitive has texture coordinates, so nothing is scattered in the atlas and \
         there is nothing to compare; give a model with UVs"
    )]
    NoTextureCoordinates { model: String },
    #[error(transparent)]
    Render(#[from] RenderError),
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
