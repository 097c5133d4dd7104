//! Screenshots: the 3D view read back and written as a PNG, and the time-stamped names of the
//! panel's screenshots.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::Viewer;

impl Viewer {
    pub(super) fn save_view(&self, path: &Path) -> Result<()> {
        let rgba = crate::gpu::read_texture_rgba8(&self.ctx, &self.view_target.texture)?;
        let (w, h) = self.view_target.size;
        let rgba = to_rgba_order(self.view_target.texture.format(), rgba);
        crate::io::save_png_rgba8(path, w, h, &rgba)?;
        Ok(())
    }
}

/// RGBA byte order from a read-back 8-bit texture.
pub(super) fn to_rgba_order(format: wgpu::TextureFormat, mut bytes: Vec<u8>) -> Vec<u8> {
    if matches!(
        format,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    ) {
        for px in bytes.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    bytes
}

/// Seconds since 1970 (UTC), for screenshot names.
pub struct SystemClock;

impl SystemClock {
    pub fn now() -> u64 {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs())
    }
}

/// `dir/dermis-YYYYMMDD-HHMMSS.png` for a time in seconds since 1970 (UTC), with `-2`, `-3`, ...
/// added where that file exists.
pub fn timestamped_name(dir: &Path, unix_seconds: u64) -> PathBuf {
    let stamp = utc_stamp(unix_seconds);
    let mut path = dir.join(format!("dermis-{stamp}.png"));
    let mut n = 2;
    while path.exists() {
        path = dir.join(format!("dermis-{stamp}-{n}.png"));
        n += 1;
    }
    path
}

/// `YYYYMMDD-HHMMSS` (UTC) of a time in seconds since 1970.
pub fn utc_stamp(unix_seconds: u64) -> String {
    let days = (unix_seconds / 86_400) as i64;
    let secs = unix_seconds % 86_400;
    // Howard Hinnant's days-to-civil.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}
