//! Relative error per channel over the sample points: RMS, 95th percentile and maximum of the
//! magnitude, and the mean (signed: a bias shows there).

use serde::Serialize;

/// One channel's relative error (value / reference − 1) over a set of points (all NaN when no
/// point has a finite error).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ChannelStats {
    /// Root mean square.
    pub rms: f64,
    /// 95th percentile of the magnitude.
    pub p95: f64,
    /// Largest magnitude.
    pub max: f64,
    /// Mean, signed: positive where the values are too bright on average.
    pub mean: f64,
}

/// The relative error over a set of points, per channel.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Points with a finite error in every channel.
    pub points: usize,
    /// Red's statistics.
    pub red: ChannelStats,
    /// Green's statistics.
    pub green: ChannelStats,
    /// Blue's statistics.
    pub blue: ChannelStats,
}

impl ErrorStats {
    /// Channel `c`: 0 red, 1 green, anything else blue.
    pub fn channel(&self, c: usize) -> &ChannelStats {
        match c {
            0 => &self.red,
            1 => &self.green,
            _ => &self.blue,
        }
    }

    /// [`ChannelStats::rms`] of red, green, blue.
    pub fn rms(&self) -> [f64; 3] {
        [self.red.rms, self.green.rms, self.blue.rms]
    }

    /// [`ChannelStats::p95`] of red, green, blue.
    pub fn p95(&self) -> [f64; 3] {
        [self.red.p95, self.green.p95, self.blue.p95]
    }

    /// [`ChannelStats::max`] of red, green, blue.
    pub fn max(&self) -> [f64; 3] {
        [self.red.max, self.green.max, self.blue.max]
    }
}

/// A reference below this fraction of its channel's largest value gives no relative error (the
/// ratio of two near-zero numbers says nothing).
pub const REFERENCE_FLOOR: f64 = 1e-4;

/// value / reference − 1 per point and channel; NaN where either is missing or the reference is
/// below [`REFERENCE_FLOOR`] of its channel's maximum.
pub fn relative_errors(values: &[[f64; 3]], reference: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut peak = [0.0f64; 3];
    for r in reference {
        for c in 0..3 {
            if r[c].is_finite() {
                peak[c] = peak[c].max(r[c]);
            }
        }
    }
    values
        .iter()
        .zip(reference)
        .map(|(v, r)| {
            let mut e = [f64::NAN; 3];
            for c in 0..3 {
                if v[c].is_finite()
                    && r[c].is_finite()
                    && r[c] > REFERENCE_FLOOR * peak[c]
                    && r[c] > 0.0
                {
                    e[c] = v[c] / r[c] - 1.0;
                }
            }
            e
        })
        .collect()
}

/// Statistics of the errors of the points `include` accepts.
pub fn summarize(errors: &[[f64; 3]], include: impl Fn(usize) -> bool) -> ErrorStats {
    let chosen: Vec<&[f64; 3]> = errors
        .iter()
        .enumerate()
        .filter(|(i, e)| include(*i) && e.iter().all(|x| x.is_finite()))
        .map(|(_, e)| e)
        .collect();
    let channel = |c: usize| {
        let mut mags: Vec<f64> = chosen.iter().map(|e| e[c].abs()).collect();
        if mags.is_empty() {
            return ChannelStats {
                rms: f64::NAN,
                p95: f64::NAN,
                max: f64::NAN,
                mean: f64::NAN,
            };
        }
        let n = mags.len() as f64;
        let rms = (mags.iter().map(|m| m * m).sum::<f64>() / n).sqrt();
        let mean = chosen.iter().map(|e| e[c]).sum::<f64>() / n;
        mags.sort_by(f64::total_cmp);
        let p95 = mags[((0.95 * (mags.len() - 1) as f64).round() as usize).min(mags.len() - 1)];
        ChannelStats {
            rms,
            p95,
            max: *mags.last().unwrap_or(&f64::NAN),
            mean,
        }
    };
    ErrorStats {
        points: chosen.len(),
        red: channel(0),
        green: channel(1),
        blue: channel(2),
    }
}

/// The signed error of the channel whose error is largest in magnitude (NaN if none is finite).
pub fn dominant(e: &[f64; 3]) -> f64 {
    e.iter()
        .copied()
        .filter(|x| x.is_finite())
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_known_errors() {
        let reference = vec![[1.0, 2.0, 4.0]; 4];
        let values = vec![
            [1.1, 2.0, 4.0],
            [0.9, 2.0, 4.0],
            [1.1, 2.2, 4.0],
            [0.9, 1.8, 0.0],
        ];
        let e = relative_errors(&values, &reference);
        let s = summarize(&e, |_| true);
        assert_eq!(s.points, 4);
        assert!((s.red.rms - 0.1).abs() < 1e-12);
        assert!(s.red.mean.abs() < 1e-12);
        assert!((s.green.max - 0.1).abs() < 1e-12);
        assert!((s.blue.max - 1.0).abs() < 1e-12);
        assert_eq!(dominant(&[0.01, -0.2, 0.1]), -0.2);
    }
}
