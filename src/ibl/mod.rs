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

#![warn(missing_docs)]

pub mod extract;
pub mod occlusion;
pub mod prefilter;
pub mod sh;

use std::sync::Arc;

use crate::scene::environment::Environment;

/// At most this many sources are taken out of a panorama as lights.
pub const MAX_SOURCES: usize = 3;

/// An environment with the parts the renderer needs that cost time to make: its prefiltered
/// specular levels, its brightest sources taken out as lights ([`extract`]) and a small copy of
/// the rest for the spherical-harmonic projection. Rotation, intensity and roughness are applied
/// per frame.
#[derive(Debug)]
pub struct EnvironmentLight {
    /// The environment's [`Environment::name`].
    pub name: String,
    /// For the projection (rotation changes reproject it): at most 256 × 128, the sources'
    /// light above the threshold taken out.
    pub projection_source: Environment,
    /// The brightest sources, the most energetic first (at most [`MAX_SOURCES`]).
    pub sources: Vec<extract::Source>,
    /// The panorama blurred by the Beckmann lobe, one layer per
    /// [`prefilter::ROUGHNESS_LEVELS`] entry.
    pub specular: prefilter::Prefiltered,
    /// What the camera sees behind the model: the panorama, at most 2048 × 1024.
    pub background: Environment,
}

impl EnvironmentLight {
    /// Extracts the sources and prefilters the specular (the costly part: once per environment,
    /// not per frame).
    pub fn new(env: &Environment) -> Arc<EnvironmentLight> {
        let (sources, rest) = extract::extract(&env.downsampled(256, 128), MAX_SOURCES);
        Arc::new(EnvironmentLight {
            name: env.name.clone(),
            projection_source: rest,
            sources,
            specular: prefilter::Prefiltered::new(env),
            background: env.downsampled(2048, 1024),
        })
    }

    /// The irradiance coefficients for a rotation (degrees about +Y), intensity and roughness,
    /// when the first `as_lights` sources are drawn as lights (the others go back into the
    /// harmonics).
    pub fn irradiance(
        &self,
        rotate_deg: f32,
        intensity: f32,
        roughness: f64,
        as_lights: usize,
    ) -> sh::Irradiance {
        let mut radiance = sh::project(&self.projection_source, rotate_deg);
        let rot = glam::Quat::from_rotation_y(rotate_deg.to_radians());
        for s in self.sources.iter().skip(as_lights) {
            // A source of irradiance E at normal incidence is radiance π·E·δ(ω − d).
            let y = sh::basis(rot * s.direction);
            for (c, y) in radiance.0.iter_mut().zip(y) {
                for k in 0..3 {
                    c[k] += std::f64::consts::PI * s.irradiance[k] as f64 * y;
                }
            }
        }
        sh::Irradiance::from_radiance(&radiance.scaled(intensity as f64), roughness)
    }

    /// Source `i` as a directional light (world frame), casting shadows.
    pub fn source_light(
        &self,
        i: usize,
        rotate_deg: f32,
        intensity: f32,
    ) -> crate::scene::light::Light {
        let s = &self.sources[i];
        let from = glam::Quat::from_rotation_y(rotate_deg.to_radians()) * s.direction;
        crate::scene::light::Light {
            kind: crate::scene::light::LightKind::Directional { from },
            color: s.irradiance.map(|c| c * intensity),
            intensity: 1.0,
            casts_shadow: true,
        }
    }
}
