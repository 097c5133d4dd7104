//! Deterministic hash-based noise: the built-in scene must be identical on every machine and run,
//! so nothing here touches a random number generator.

use glam::DVec3;

/// A well-mixed 64-bit hash of an integer lattice point (splitmix64 finaliser).
pub(crate) fn hash3(x: i64, y: i64, z: i64, seed: u64) -> u64 {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (z as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ seed.wrapping_mul(0xD6E8_FEB8_6659_FD93);
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^ (h >> 31)
}

/// Uniform in [0, 1) from a hash.
pub(crate) fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

pub(crate) fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// An axis-aligned 2D Gaussian bump of height 1 centred on (cx, cy).
pub(crate) fn g2(x: f64, y: f64, cx: f64, cy: f64, sx: f64, sy: f64) -> f64 {
    let a = (x - cx) / sx;
    let b = (y - cy) / sy;
    (-0.5 * (a * a + b * b)).exp()
}

/// How much of a feature of size `feature_mm` a map whose texels span `footprint_mm` can hold:
/// 1 from three texels per feature up, 0 at one and a half (below Nyquist), so details the map
/// cannot hold fade out instead of aliasing into speckle.
pub(crate) fn resolvable(feature_mm: f64, footprint_mm: f64) -> f64 {
    smoothstep(1.5, 3.0, feature_mm / footprint_mm.max(1e-9))
}

/// A Gaussian groove profile exp(−d²/2σ²) pre-filtered for texels of `footprint_mm`: widened
/// by the texel's box (variance f²/12) and lowered to keep its cross-section area, so a line
/// thinner than a texel stays a faint line instead of breaking into dashes.
pub(crate) fn groove(d: f64, sigma: f64, footprint_mm: f64) -> f64 {
    let wide = (sigma * sigma + footprint_mm * footprint_mm / 12.0).sqrt();
    sigma / wide * (-0.5 * (d / wide).powi(2)).exp()
}

/// Trilinear value noise with a C1 fade, in [0, 1], one lattice cell per unit of `p`.
pub(crate) fn value_noise(p: DVec3, seed: u64) -> f64 {
    let f = p.floor();
    let (ix, iy, iz) = (f.x as i64, f.y as i64, f.z as i64);
    let d = p - f;
    let w = d * d * (DVec3::splat(3.0) - 2.0 * d);
    let c = |dx: i64, dy: i64, dz: i64| unit(hash3(ix + dx, iy + dy, iz + dz, seed));
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let x00 = lerp(c(0, 0, 0), c(1, 0, 0), w.x);
    let x10 = lerp(c(0, 1, 0), c(1, 1, 0), w.x);
    let x01 = lerp(c(0, 0, 1), c(1, 0, 1), w.x);
    let x11 = lerp(c(0, 1, 1), c(1, 1, 1), w.x);
    lerp(lerp(x00, x10, w.y), lerp(x01, x11, w.y), w.z)
}

/// Fractal sum of `octaves` value-noise layers, normalised back to [0, 1].
pub(crate) fn fbm(p: DVec3, octaves: u32, seed: u64) -> f64 {
    fbm_filtered(p, octaves, seed, 0.0)
}

/// [`fbm`] for a map whose texels span `footprint` lattice cells of `p`: octaves too fine for
/// the map fade to their mean (0.5) instead of aliasing. The normalisation keeps the full sum's,
/// so a filtered octave lowers the contrast rather than rescaling the others.
pub(crate) fn fbm_filtered(p: DVec3, octaves: u32, seed: u64, footprint: f64) -> f64 {
    let (mut sum, mut amp, mut norm, mut q) = (0.0, 1.0, 0.0, p);
    let mut cell = 1.0;
    for o in 0..octaves {
        let keep = if footprint > 0.0 {
            resolvable(cell, footprint)
        } else {
            1.0
        };
        let n = value_noise(q, seed.wrapping_add(o as u64 * 7919));
        sum += amp * (0.5 + keep * (n - 0.5));
        norm += amp;
        cell /= 2.03;
        amp *= 0.5;
        // An irrational-ish rotation-free offset keeps octaves from sharing lattice planes.
        q = q * 2.03 + DVec3::new(17.1, 5.3, 11.7);
    }
    sum / norm
}

/// Sum of smooth pits centred on one jittered point per lattice cell (a cheap Worley variant that
/// only looks at the 8 cells nearest to `p`, enough because a pit is narrower than half a cell).
/// `p` is in cell units; returns the pit depth in [0, 1] (1 = centre of a full-depth pit).
pub(crate) fn pits(p: DVec3, radius: f64, seed: u64) -> f64 {
    let base = (p - DVec3::splat(0.5)).floor();
    let mut depth: f64 = 0.0;
    for dz in 0..2 {
        for dy in 0..2 {
            for dx in 0..2 {
                let (cx, cy, cz) = (base.x as i64 + dx, base.y as i64 + dy, base.z as i64 + dz);
                let h = hash3(cx, cy, cz, seed);
                // One hash feeds the jitter (3 × 16 bits) and the strength (16 bits).
                let bits = |k: u32| ((h >> (16 * k)) & 0xFFFF) as f64 / 65536.0;
                let jitter = DVec3::new(bits(0), bits(1), bits(2));
                let centre = DVec3::new(cx as f64, cy as f64, cz as f64) + 0.2 + 0.6 * jitter;
                let x = (p - centre).length() / radius;
                if x < 1.0 {
                    let strength = 0.5 + 0.5 * bits(3);
                    let b = 1.0 - x * x;
                    depth = depth.max(strength * b * b);
                }
            }
        }
    }
    depth
}
