//! Helpers shared by the integration tests; each test binary uses only some of them.
#![allow(dead_code)]

pub mod compare;
pub mod display;
pub mod flat;
pub mod golden;

use std::path::PathBuf;

use dermis::gpu::{AdapterChoice, GpuContext};
use dermis::scene::load::{LoadOptions, load_model};
use dermis::scene::mesh::Model;

/// The names in a directory, sorted (to see that a failed command left nothing behind).
pub fn listing(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The adapter the environment picks (lavapipe in CI).
pub fn gpu() -> GpuContext {
    GpuContext::headless(&AdapterChoice::from_env_or(None)).expect("a GPU adapter (lavapipe in CI)")
}

/// The folder that environment variable `var` names, or `../shared/assets/{folder}` beside the
/// repository.
pub fn shared_assets(var: &str, folder: &str) -> PathBuf {
    std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/assets")
            .join(folder)
    })
}

/// A Khronos glTF sample, `rel` under `DERMIS_GLTF_SAMPLES_DIR` (or ../shared/assets/gltf-samples),
/// or a failure that says where it was looked for.
pub fn gltf_sample(rel: &str) -> PathBuf {
    let p = shared_assets("DERMIS_GLTF_SAMPLES_DIR", "gltf-samples").join(rel);
    assert!(
        p.is_file(),
        "{} is missing: the Khronos samples live in ../shared/assets/gltf-samples (or set DERMIS_GLTF_SAMPLES_DIR)",
        p.display()
    );
    p
}

/// A sample through the glTF loader and `finalize`: several have no UVs, which `load_model`
/// refuses (texture-space diffusion needs an atlas); the renderer draws them without scattering.
pub fn load_gltf_sample(rel: &str) -> Model {
    let p = gltf_sample(rel);
    let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut model =
        dermis::scene::gltf_loader::load_gltf(&p, &bytes).unwrap_or_else(|e| panic!("{rel}: {e}"));
    model.finalize();
    model
}

/// `DERMIS_LPS_DIR`, or `../shared/assets/lee-perry-smith` beside the repository.
pub fn lps_dir() -> PathBuf {
    shared_assets("DERMIS_LPS_DIR", "lee-perry-smith")
}

/// The Lee Perry-Smith head with its albedo, normal and specular maps (V flipped, as its README says).
pub fn lee_perry_smith() -> Model {
    let d = lps_dir();
    let opts = LoadOptions {
        flip_v: true,
        albedo: Some(d.join("Map-COL.jpg")),
        normal_map: Some(d.join("Infinite-Level_02_Tangent_SmoothUV.jpg")),
        specular_map: Some(d.join("Map-SPEC.jpg")),
        ..LoadOptions::default()
    };
    load_model(&d.join("LeePerrySmith.glb"), &opts)
        .expect("the Lee Perry-Smith head (DERMIS_LPS_DIR)")
}

/// 1 mm of the Lee Perry-Smith head per unit, from its README.
pub const LPS_MM_PER_UNIT: f32 = 50.35;

/// How far measurement `b` is from `a` in channel `c`: Σ r|b − a| / Σ r·a over 0.2–8 mm (the
/// energy-weighted difference `measure-profile` reports against R(r), here between two runs).
pub fn profile_difference(
    a: &dermis::measure::profile::Measurement,
    b: &dermis::measure::profile::Measurement,
    c: usize,
) -> f64 {
    b.energy_weighted_difference(a, 0.2, 8.0)[c]
}

/// A measured impulse response (measure-profile) against the profile it came from: the
/// energy-weighted error from 0.2 to 8 mm under `error_bound` and the total energy within
/// `total_bound` per channel, and for the built-in profile the red row at 1 mm (R = 0.0439 mm⁻²)
/// within `error_bound` too.
pub fn assert_measurement_matches(
    m: &dermis::measure::profile::Measurement,
    profile: &dermis::skin::profile::Profile,
    error_bound: f64,
    total_bound: f64,
    what: &str,
) {
    let err = m.energy_weighted_error(0.2, 8.0);
    eprintln!(
        "{what}, {}: energy-weighted error {err:?}, total {:?} vs {:?}",
        profile.name, m.total, m.analytic_total
    );
    for c in 0..3 {
        assert!(
            err[c] < error_bound,
            "{what}, {} channel {c}: energy-weighted error {:.4} ≥ {error_bound}",
            profile.name,
            err[c]
        );
        let expected = profile.total()[c];
        if expected > 0.0 {
            let rel = (m.total[c] - expected).abs() / expected;
            assert!(
                rel < total_bound,
                "{what}, {} channel {c}: total {:.5} vs {expected:.5} ({:.2}%)",
                profile.name,
                m.total[c],
                rel * 100.0
            );
        }
    }
    // The rows are R(r) itself, in mm⁻²: at r = 1 mm the built-in profile's red is 0.0439.
    if profile.name == "skin" {
        let row = m
            .rows
            .iter()
            .min_by(|a, b| (a.r_mm - 1.0).abs().total_cmp(&(b.r_mm - 1.0).abs()))
            .unwrap();
        let expected = profile.eval(row.r_mm)[0];
        assert!(
            (row.measured[0] - expected).abs() < error_bound * expected,
            "{what}: R({:.3}) red {} vs {expected}",
            row.r_mm,
            row.measured[0]
        );
    }
}

/// Standard base64 with padding (for glTF data URIs written by the tests).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            out.push(if i <= c.len() {
                A[(n >> (18 - 6 * i) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    out
}

/// `DERMIS_ENVIRONMENTS_DIR`, or `../shared/assets/environments` beside the repository (the HDR
/// panoramas: studio_small_03_1k.hdr, venice_sunset_1k.hdr, potsdamer_platz_1k.hdr).
pub fn environments_dir() -> PathBuf {
    shared_assets("DERMIS_ENVIRONMENTS_DIR", "environments")
}

/// One of the shared panoramas, or a failure that says where it was looked for.
pub fn shared_environment(file: &str) -> PathBuf {
    let p = environments_dir().join(file);
    assert!(
        p.is_file(),
        "{} is missing: the HDR panoramas live in ../shared/assets/environments (or set DERMIS_ENVIRONMENTS_DIR)",
        p.display()
    );
    p
}
