//! The brightest parts of an environment taken out as directional lights, for its diffuse light.
//!
//! Nine spherical harmonics blur a small bright source (the sun, a studio softbox) over the whole
//! hemisphere, and one occlusion number per point cannot say which source a fold hides. So the
//! sources are taken out: texels brighter than [`THRESHOLD`] times the panorama's mean luminance,
//! grouped into connected regions (wrapping round the azimuth), the most energetic first, each
//! carrying at least [`MIN_SHARE`] of the panorama's energy. Each region becomes a directional light
//! from its energy-weighted mean direction whose irradiance at normal incidence is what the region
//! gives above the panorama's mean, `Σ (L − L')·dω / π` with `L' = L·Ȳ/Y`; the harmonics get the
//! rest, `L'` (so a source's texels are left at the mean luminance Ȳ of the sky). The lights then cast shadow maps (and translucent shadow maps) like any other, and
//! add to the diffuse only: the specular keeps the whole prefiltered panorama, sources included.

use glam::Vec3;

use crate::scene::environment::{Environment, direction};

/// A texel is part of a source when its luminance is this many times the panorama's mean.
pub const THRESHOLD: f64 = 5.0;
/// A source must carry this share of the panorama's energy (∫ Y dω) to become a light.
pub const MIN_SHARE: f64 = 0.02;

/// A source, in the panorama's own frame (before any rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Source {
    /// Unit direction toward the source.
    pub direction: Vec3,
    /// Irradiance at normal incidence, linear RGB (units of the lights).
    pub irradiance: [f32; 3],
    /// Its share of the panorama's energy.
    pub share: f64,
}

fn luminance(c: [f32; 3]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

/// Up to `max` sources of `env`, and the panorama with their light above the threshold taken out.
pub fn extract(env: &Environment, max: usize) -> (Vec<Source>, Environment) {
    let (w, h) = (env.width as usize, env.height as usize);
    let mut total = 0.0;
    for y in 0..h {
        let dw = env.texel_solid_angle(y as u32);
        total += env.texels[y * w..(y + 1) * w]
            .iter()
            .map(|t| luminance(*t) * dw)
            .sum::<f64>();
    }
    let mean = total / (4.0 * std::f64::consts::PI);
    let threshold = THRESHOLD * mean;
    let bright: Vec<bool> = env
        .texels
        .iter()
        .map(|t| luminance(*t) > threshold)
        .collect();
    // Connected regions (4-neighbours, x wraps) by flood fill.
    let mut region = vec![u32::MAX; w * h];
    let mut regions: Vec<(Vec3, [f64; 3], f64, Vec<usize>)> = Vec::new();
    for start in 0..w * h {
        if !bright[start] || region[start] != u32::MAX {
            continue;
        }
        let id = regions.len() as u32;
        let (mut dir, mut rgb, mut energy, mut members) =
            (Vec3::ZERO, [0.0f64; 3], 0.0, Vec::new());
        let mut stack = vec![start];
        region[start] = id;
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            let dw = env.texel_solid_angle(y as u32);
            let t = env.texels[i];
            let excess = 1.0 - (mean / luminance(t)).min(1.0);
            let d = direction((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let e = luminance(t) * excess * dw;
            dir += d * e as f32;
            for c in 0..3 {
                rgb[c] += t[c] as f64 * excess * dw;
            }
            energy += e;
            members.push(i);
            let mut visit = |j: usize| {
                if bright[j] && region[j] == u32::MAX {
                    region[j] = id;
                    stack.push(j);
                }
            };
            visit(y * w + (x + 1) % w);
            visit(y * w + (x + w - 1) % w);
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        regions.push((dir, rgb, energy, members));
    }
    regions.sort_by(|a, b| b.2.total_cmp(&a.2));
    let mut rest = env.clone();
    let mut sources = Vec::new();
    for (dir, rgb, energy, members) in regions.into_iter().take(max) {
        let share = energy / total.max(1e-30);
        if share < MIN_SHARE {
            break;
        }
        for i in members {
            let t = rest.texels[i];
            let keep = (mean / luminance(t)).min(1.0) as f32;
            rest.texels[i] = t.map(|c| c * keep);
        }
        sources.push(Source {
            direction: dir.normalize_or(Vec3::Y),
            irradiance: rgb.map(|c| (c / std::f64::consts::PI) as f32),
            share,
        });
    }
    rest.name = env.name.clone();
    (sources, rest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_sky_has_no_sources() {
        let (s, rest) = extract(&Environment::uniform([1.0; 3]), 3);
        assert!(s.is_empty());
        assert_eq!(rest.texels, Environment::uniform([1.0; 3]).texels);
    }
}
