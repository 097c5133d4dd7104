//! Image-based lighting in plain Rust: the light of an [`Environment`] made ready for the GPU.
//!
//! - [`sh`]: the diffuse part. Nine spherical-harmonic coefficients per channel, projected once
//!   per environment and rotation and convolved with the cosine, so that the irradiance at a normal
//!   is one dot product; a second set carries the share that the specular layer reflects, so the
//!   light entering the skin is conserved exactly as it is for the lights.
//! - [`prefilter`]: the specular part. The panorama blurred by the Beckmann lobe at a few
//!   roughnesses (one layer each), to be read along the reflected direction and scaled by the
//!   Kelemen/Szirmay-Kalos lobe's directional albedo, `1 − ρdt(N·V, m)` (the split sum).
//! - [`occlusion`]: how much of the sky each vertex sees, by rays against the mesh, once per mesh.
//!
//! [`Environment`]: crate::scene::environment::Environment

pub mod occlusion;
pub mod prefilter;
pub mod sh;

use std::sync::Arc;

use crate::scene::environment::Environment;

/// An environment with the parts the renderer needs that cost time to make: its prefiltered
/// specular levels and a small copy for the spherical-harmonic projection. Rotation, intensity
/// and roughness are applied per frame.
#[derive(Debug)]
pub struct EnvironmentLight {
    pub name: String,
    /// For the projection (rotation changes reproject it): at most 256 × 128.
    pub projection_source: Environment,
    pub specular: prefilter::Prefiltered,
    /// What the camera sees behind the model: the panorama, at most 2048 × 1024.
    pub background: Environment,
}

impl EnvironmentLight {
    pub fn new(env: &Environment) -> Arc<EnvironmentLight> {
        Arc::new(EnvironmentLight {
            name: env.name.clone(),
            projection_source: env.downsampled(256, 128),
            specular: prefilter::Prefiltered::new(env),
            background: env.downsampled(2048, 1024),
        })
    }

    /// The irradiance coefficients for a rotation (degrees about +Y), intensity and roughness.
    pub fn irradiance(&self, rotate_deg: f32, intensity: f32, roughness: f64) -> sh::Irradiance {
        let radiance = sh::project(&self.projection_source, rotate_deg).scaled(intensity as f64);
        sh::Irradiance::from_radiance(&radiance, roughness)
    }
}
