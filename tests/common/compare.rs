//! Two renders of one scene compared: the linear images and the final ones.

use super::golden::{flip_image, foreground_mean};

/// Over the pixels either image covers (alpha > 0): the mean absolute difference of the linear
/// colour over its mean, and the share of those pixels whose colour differs by more than 1%.
pub fn hdr_difference(a: &[f32], b: &[f32]) -> (f64, f64) {
    let (mut diff, mut sum, mut far, mut n) = (0.0f64, 0.0f64, 0usize, 0usize);
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        if p[3] <= 0.0 && q[3] <= 0.0 {
            continue;
        }
        n += 1;
        let (mut d, mut m) = (0.0f64, 0.0f64);
        for c in 0..3 {
            d += (p[c] - q[c]).abs() as f64;
            m += p[c].abs().max(q[c].abs()) as f64;
        }
        diff += d;
        sum += m;
        if d > 0.01 * m + 1e-6 {
            far += 1;
        }
    }
    (diff / sum.max(1e-30), far as f64 / n.max(1) as f64)
}

/// Mean FLIP over the model (the pixels off the background) of two `w`×`h` RGBA images, as the
/// goldens measure it.
pub fn model_flip(w: u32, h: u32, a: &[u8], b: &[u8]) -> f32 {
    let rgb = |img: &[u8]| -> Vec<u8> {
        img.chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    };
    foreground_mean(&flip_image(w, h, a, b).to_vec(), &rgb(a), &rgb(b))
}
