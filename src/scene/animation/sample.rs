//! Sampling clips into poses (glTF 2.0 §3.11, Appendix C "Interpolation").

use glam::{Quat, Vec3, Vec4};

use super::{Channel, Clip, Interpolation, Pose, Property, Rig};

impl Channel {
    /// Floats per key value: 3 (translation, scale), 4 (rotation) or the target count (weights).
    pub fn components(&self) -> usize {
        let per_key = self.times.len()
            * match self.interpolation {
                Interpolation::CubicSpline => 3,
                _ => 1,
            };
        self.values.len().checked_div(per_key).unwrap_or(0)
    }

    fn element(&self, key: usize, slot: usize, n: usize) -> &[f32] {
        let start = match self.interpolation {
            // in-tangent, value, out-tangent per key.
            Interpolation::CubicSpline => (3 * key + slot) * n,
            _ => key * n,
        };
        &self.values[start..start + n]
    }

    /// The key value `key` (for CUBICSPLINE the value between its tangents).
    pub fn key_value(&self, key: usize) -> &[f32] {
        let n = self.components();
        let slot = usize::from(self.interpolation == Interpolation::CubicSpline);
        self.element(key, slot, n)
    }

    /// The channel's value at `time` into `out` (`components()` floats). Before the first key and
    /// after the last the end value holds; a rotation comes out normalised.
    pub fn sample_into(&self, time: f32, out: &mut [f32]) {
        let n = self.components();
        if n == 0 || self.times.is_empty() {
            return;
        }
        let out = &mut out[..n];
        let last = self.times.len() - 1;
        let rotation = self.property == Property::Rotation;
        // NaN lands on the first key.
        let time = if time.is_nan() { self.times[0] } else { time };
        if last == 0 || time <= self.times[0] || time >= self.times[last] {
            let key = if last > 0 && time >= self.times[last] {
                last
            } else {
                0
            };
            out.copy_from_slice(self.key_value(key));
        } else {
            // times[k] <= time < times[k + 1]
            let k = self.times.partition_point(|&t| t <= time) - 1;
            let dt = self.times[k + 1] - self.times[k];
            let s = (time - self.times[k]) / dt;
            match self.interpolation {
                Interpolation::Step => out.copy_from_slice(self.key_value(k)),
                Interpolation::Linear if rotation => {
                    let q = slerp(quat(self.key_value(k)), quat(self.key_value(k + 1)), s);
                    out.copy_from_slice(&q.to_array());
                }
                Interpolation::Linear => {
                    let (a, b) = (self.key_value(k), self.key_value(k + 1));
                    for i in 0..n {
                        out[i] = a[i] + s * (b[i] - a[i]);
                    }
                }
                Interpolation::CubicSpline => {
                    let v0 = self.element(k, 1, n);
                    let b0 = self.element(k, 2, n);
                    let v1 = self.element(k + 1, 1, n);
                    let a1 = self.element(k + 1, 0, n);
                    let [h00, h10, h01, h11] = hermite(s);
                    for i in 0..n {
                        out[i] = h00 * v0[i] + h10 * dt * b0[i] + h01 * v1[i] + h11 * dt * a1[i];
                    }
                }
            }
        }
        if rotation {
            let q = Vec4::from_slice(out).try_normalize().unwrap_or(Vec4::W);
            out.copy_from_slice(&q.to_array());
        }
    }
}

/// The cubic Hermite basis at s ∈ [0, 1]: weights of p₀, m₀, p₁, m₁ (the tangents already scaled
/// by the key interval).
pub fn hermite(s: f32) -> [f32; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ]
}

fn quat(v: &[f32]) -> Vec4 {
    Vec4::from_slice(v)
}

/// Spherical interpolation along the shorter arc (Appendix C), as xyzw.
pub fn slerp(a: Vec4, b: Vec4, s: f32) -> Quat {
    let (a, mut b) = (
        a.try_normalize().unwrap_or(Vec4::W),
        b.try_normalize().unwrap_or(Vec4::W),
    );
    let mut d = a.dot(b);
    if d < 0.0 {
        b = -b;
        d = -d;
    }
    let q = if d > 0.9995 {
        // Nearly parallel: sin θ → 0, the chord is the arc.
        a.lerp(b, s)
    } else {
        let theta = d.clamp(-1.0, 1.0).acos();
        let sin = theta.sin();
        a * (((1.0 - s) * theta).sin() / sin) + b * ((s * theta).sin() / sin)
    };
    Quat::from_vec4(q.try_normalize().unwrap_or(Vec4::W))
}

impl Clip {
    /// (earliest, latest) key time over the clip's channels; (0, 0) without keys.
    pub fn key_range(&self) -> (f32, f32) {
        let first = self
            .channels
            .iter()
            .filter_map(|c| c.times.first().copied())
            .fold(f32::INFINITY, f32::min);
        if first.is_finite() {
            (first, self.duration)
        } else {
            (0.0, 0.0)
        }
    }
}

/// A playback time mapped into the clip: looping, `time` wraps over [0, duration] (the clip's time
/// zero is the animation's, as in the spec; keys before zero extend the period); otherwise it is
/// clamped to it. A non-finite time gives the start.
pub fn wrap_time(clip: &Clip, time: f32, looping: bool) -> f32 {
    let start = clip.key_range().0.min(0.0);
    let end = clip.duration.max(start);
    if !time.is_finite() {
        return start;
    }
    if looping && end > start {
        start + (time - start).rem_euclid(end - start)
    } else {
        time.clamp(start, end)
    }
}

impl Rig {
    /// Every node at its file transform and default morph weights.
    pub fn rest_pose(&self) -> Pose {
        Pose {
            local: self.nodes.iter().map(|n| n.rest).collect(),
            weights: self.nodes.iter().map(|n| n.weights.clone()).collect(),
        }
    }

    /// [`wrap_time`] for clip `clip` (the time unchanged if there is no such clip).
    pub fn wrap_time(&self, clip: usize, time: f32, looping: bool) -> f32 {
        self.clips
            .get(clip)
            .map_or(time, |c| wrap_time(c, time, looping))
    }

    /// Clip `clip` at `time` seconds into `pose`: the rest pose, overwritten by every channel of the
    /// clip. Each channel holds its end values outside its keys. An unknown clip gives the rest
    /// pose.
    pub fn sample(&self, clip: usize, time: f32, pose: &mut Pose) {
        pose.local.clear();
        pose.local.extend(self.nodes.iter().map(|n| n.rest));
        pose.weights.resize(self.nodes.len(), Vec::new());
        for (w, n) in pose.weights.iter_mut().zip(&self.nodes) {
            w.clear();
            w.extend_from_slice(&n.weights);
        }
        let Some(clip) = self.clips.get(clip) else {
            return;
        };
        let mut value = Vec::new();
        for channel in &clip.channels {
            if channel.node >= self.nodes.len() {
                continue;
            }
            value.clear();
            value.resize(channel.components(), 0.0);
            channel.sample_into(time, &mut value);
            let local = &mut pose.local[channel.node];
            match channel.property {
                Property::Translation if value.len() == 3 => {
                    local.translation = Vec3::from_slice(&value)
                }
                Property::Scale if value.len() == 3 => local.scale = Vec3::from_slice(&value),
                Property::Rotation if value.len() == 4 => local.rotation = Quat::from_slice(&value),
                Property::Weights => {
                    let w = &mut pose.weights[channel.node];
                    let n = w.len().min(value.len());
                    w[..n].copy_from_slice(&value[..n]);
                }
                _ => {}
            }
        }
    }
}
