//! The built-in studio (`--env studio`): a dim room with a few soft round area lights and a
//! darker floor, made by the code so that a fresh clone needs no download.
//!
//! The lights, as seen from the head (facing +Z, +Y up), each a disc with a soft rim:
//! - key: upper front left, beside the default key light, radiance 2.5, 16° radius;
//! - fill: front right, low, radiance 1.2, 22° radius;
//! - rim: behind and above, radiance 3.0, 10° radius (it outlines the head and the ears);
//! - top: a broad dim panel overhead, radiance 0.35, 35° radius.
//!
//! Walls are 0.03 (slightly warm), the floor (below the horizon) 0.05.

use glam::Vec3;

use super::Environment;

struct SoftDisc {
    toward: Vec3,
    radius_deg: f32,
    radiance: [f32; 3],
}

const WIDTH: u32 = 512;
const HEIGHT: u32 = 256;

fn discs() -> [SoftDisc; 4] {
    [
        SoftDisc {
            toward: Vec3::new(-0.62, 0.5, 0.6),
            radius_deg: 16.0,
            radiance: [2.5, 2.45, 2.35],
        },
        SoftDisc {
            toward: Vec3::new(0.8, 0.1, 0.6),
            radius_deg: 22.0,
            radiance: [1.15, 1.2, 1.3],
        },
        SoftDisc {
            toward: Vec3::new(0.1, 0.55, -0.83),
            radius_deg: 10.0,
            radiance: [3.0, 3.0, 3.0],
        },
        SoftDisc {
            toward: Vec3::new(0.0, 1.0, 0.15),
            radius_deg: 35.0,
            radiance: [0.35, 0.35, 0.35],
        },
    ]
}

/// Radiance of the studio arriving from the unit direction `d`.
pub fn studio_radiance(d: Vec3) -> [f32; 3] {
    let mut out = if d.y < -0.02 {
        [0.05, 0.048, 0.045]
    } else {
        [0.032, 0.03, 0.028]
    };
    for disc in discs() {
        let angle = d
            .dot(disc.toward.normalize())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        // Full radiance inside 70% of the radius, fading to 0 at the rim.
        let w = 1.0 - smoothstep(0.7 * disc.radius_deg, disc.radius_deg, angle);
        for c in 0..3 {
            out[c] += w * disc.radiance[c];
        }
    }
    out
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The studio as a 512×256 panorama.
pub fn studio() -> Environment {
    Environment::from_fn("studio", WIDTH, HEIGHT, studio_radiance)
}
