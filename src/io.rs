//! Output files are written atomically: into a temporary file beside the target, then renamed over
//! it, so a failed or interrupted run never leaves a half-written PNG, CSV or table behind.

#![warn(missing_docs)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why an output file was not written; `path` left as it was either way.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// Creating, writing, syncing or renaming the temporary file failed (or `path` is a folder).
    #[error("cannot write {path}: {source}")]
    Io {
        /// The output file.
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The data could not be encoded (the PNG, EXR or HDR encoder failed, or the size does not
    /// match the buffer).
    #[error("cannot encode {path}: {message}")]
    Encode {
        /// The output file.
        path: PathBuf,
        /// The encoder's error.
        message: String,
    },
}

/// Write `path` atomically with whatever `fill` writes into the temporary file.
/// On any error the temporary file is removed and `path` is left as it was.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> Result<(), WriteError>,
{
    let io_err = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if path.is_dir() {
        return Err(io_err(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "it is a directory",
        )));
    }
    let mut tmp = tempfile::Builder::new()
        .prefix(".dermis-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(io_err)?;
    {
        let file = tmp.as_file_mut();
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush().map_err(io_err)?;
    }
    tmp.as_file().sync_all().map_err(io_err)?;
    // tempfile creates 0600; an output file is an ordinary file (0644 before the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path)
            .map(|m| m.permissions().mode() & 0o777)
            .unwrap_or(0o644);
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(mode))
            .map_err(io_err)?;
    }
    tmp.persist(path).map_err(|e| io_err(e.error))?;
    Ok(())
}

/// Write `path` atomically with a writer that reports plain I/O errors (a CSV, a text report).
pub fn write_text_atomic<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> std::io::Result<()>,
{
    write_atomic(path, |w| {
        fill(w).map_err(|source| WriteError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Write bytes atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_atomic(path, |w| {
        w.write_all(bytes).map_err(|source| WriteError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Encode an 8-bit RGBA image as PNG and write it atomically.
pub fn save_png_rgba8(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), WriteError> {
    let mut buf = Vec::new();
    {
        use image::ImageEncoder;
        let enc = image::codecs::png::PngEncoder::new(&mut buf);
        enc.write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
            .map_err(|e| WriteError::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
    }
    write_bytes_atomic(path, &buf)
}

/// Encode an 8-bit RGB image as PNG and write it atomically.
pub fn save_png_rgb8(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), WriteError> {
    let mut buf = Vec::new();
    {
        use image::ImageEncoder;
        let enc = image::codecs::png::PngEncoder::new(&mut buf);
        enc.write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
            .map_err(|e| WriteError::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
    }
    write_bytes_atomic(path, &buf)
}

/// Reads a small input file (a profile, a scene file): a regular file of at most `max_bytes`.
/// A device or FIFO (`/dev/zero`) is refused instead of being read forever, and so is a file
/// far too large to be what was meant.
pub fn read_small_file(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(Error::new(
            ErrorKind::IsADirectory,
            "it is a folder, not a file",
        ));
    }
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "not a regular file (a device, FIFO or socket)",
        ));
    }
    if meta.len() > max_bytes {
        return Err(Error::new(
            ErrorKind::InvalidData,
            format!(
                "{} bytes; a file of this kind is at most {max_bytes}",
                meta.len()
            ),
        ));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(max_bytes + 1)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Why [`read_small_text`] gave no text.
#[derive(Debug)]
pub enum SmallTextError {
    /// [`read_small_file`] failed: missing, not a regular file, too large, unreadable.
    Read(std::io::Error),
    /// The file is not UTF-8.
    NotUtf8 {
        /// Offset of the first bad byte from the start of the file (from 0).
        byte: usize,
        /// The line it is on (from 1).
        line: usize,
    },
}

/// [`read_small_file`], as UTF-8 text (TOML inputs: profiles, scene files).
pub fn read_small_text(path: &Path, max_bytes: u64) -> Result<String, SmallTextError> {
    let bytes = read_small_file(path, max_bytes).map_err(SmallTextError::Read)?;
    String::from_utf8(bytes).map_err(|e| {
        let byte = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..byte].iter().filter(|&&b| b == b'\n').count() + 1;
        SmallTextError::NotUtf8 { byte, line }
    })
}

/// The image formats an output path can name, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageKind {
    /// Tone-mapped sRGB, 8 bits.
    Png,
    /// Linear 32-bit float RGB (OpenEXR).
    Exr,
    /// Linear RGBE (Radiance).
    Hdr,
}

impl ImageKind {
    /// `.png`, `.exr` or `.hdr` (any case); anything else is `None`.
    pub fn of(path: &Path) -> Option<ImageKind> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(ImageKind::Png),
            "exr" => Some(ImageKind::Exr),
            "hdr" => Some(ImageKind::Hdr),
            _ => None,
        }
    }
}

/// Encode linear float RGB (row-major, 3 floats a pixel) as OpenEXR or Radiance HDR, by
/// `kind`, and write it atomically.
pub fn save_float_rgb(
    path: &Path,
    kind: ImageKind,
    width: u32,
    height: u32,
    rgb: Vec<f32>,
) -> Result<(), WriteError> {
    let encode = |message: String| WriteError::Encode {
        path: path.to_path_buf(),
        message,
    };
    let image = image::Rgb32FImage::from_raw(width, height, rgb)
        .ok_or_else(|| encode(format!("{width}×{height} does not match the pixel data")))?;
    let format = match kind {
        ImageKind::Exr => image::ImageFormat::OpenExr,
        ImageKind::Hdr => image::ImageFormat::Hdr,
        ImageKind::Png => return Err(encode("a PNG is not a float image".into())),
    };
    let mut buf = std::io::Cursor::new(Vec::new());
    image::DynamicImage::ImageRgb32F(image)
        .write_to(&mut buf, format)
        .map_err(|e| encode(e.to_string()))?;
    write_bytes_atomic(path, buf.get_ref())
}
