//! Helpers shared by the integration tests; each test binary uses only some of them.
#![allow(dead_code)]

pub mod golden;

use std::path::PathBuf;

use dermis::gpu::{AdapterChoice, GpuContext};
use dermis::scene::load::{LoadOptions, load_model};
use dermis::scene::mesh::Model;

/// The adapter the environment picks (lavapipe in CI).
pub fn gpu() -> GpuContext {
    GpuContext::headless(&AdapterChoice::from_env_or(None)).expect("a GPU adapter (lavapipe in CI)")
}

/// `DERMIS_LPS_DIR`, or `../shared/assets/lee-perry-smith` beside the repository.
pub fn lps_dir() -> PathBuf {
    std::env::var_os("DERMIS_LPS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../shared/assets/lee-perry-smith"
            ))
        })
}

/// The Lee Perry-Smith head with its albedo, normal and specular maps (V flipped, as its README says).
pub fn lee_perry_smith() -> Model {
    let d = lps_dir();
    let opts = LoadOptions {
        flip_v: true,
        albedo: Some(d.join("Map-COL.jpg")),
        normal_map: Some(d.join("Infinite-Level_02_Tangent_SmoothUV.jpg")),
        specular_map: Some(d.join("Map-SPEC.jpg")),
    };
    load_model(&d.join("LeePerrySmith.glb"), &opts)
        .expect("the Lee Perry-Smith head (DERMIS_LPS_DIR)")
}

/// 1 mm of the Lee Perry-Smith head per unit, from its README.
pub const LPS_MM_PER_UNIT: f32 = 50.35;
