//! The bytes behind a glTF: the GLB header checked, the buffers loaded (the GLB's own, files
//! beside the model, data URIs in base64), with errors that say which buffer and why.

use std::path::Path;

/// The gltf crate reports a cut-off GLB as a generic parse error; say plainly what is wrong.
pub(super) fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    if bytes.len() < 12 {
        return Err(format!(
            "truncated GLB: {} bytes, shorter than the 12-byte header",
            bytes.len()
        ));
    }
    let word = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    let (version, length) = (word(4), word(8) as usize);
    if version != 2 {
        return Err(format!("GLB version {version}; only glTF 2.0 is supported"));
    }
    // The gltf crate subtracts the header size from this length unchecked.
    if length < 12 {
        return Err(format!(
            "corrupt GLB header: it gives the file length as {length} bytes, less than the \
             header itself"
        ));
    }
    if bytes.len() < length {
        return Err(format!(
            "truncated GLB: the header says {length} bytes but the file has {}; re-export or \
             re-download it",
            bytes.len()
        ));
    }
    Ok(())
}

/// Every buffer's bytes: the GLB's BIN chunk, a base64 data URI or a file beside the model. The
/// gltf crate's own `import_buffers` would also follow `file:///dev/zero` or an absolute path to a
/// FIFO and read forever; [`read_uri`] takes regular files only.
pub(super) fn load_buffers(
    document: &gltf::Document,
    base: &Path,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<gltf::buffer::Data>, String> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let index = buffer.index();
        let mut data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                format!("buffer {index} refers to the GLB's binary chunk, which is missing")
            })?,
            gltf::buffer::Source::Uri(uri) => {
                read_uri(base, uri).map_err(|e| format!("cannot load buffer {index}: {e}"))?
            }
        };
        if data.len() < buffer.length() {
            return Err(format!(
                "buffer {index} has {} bytes but the file says {}; it is truncated or the wrong \
                 file",
                data.len(),
                buffer.length()
            ));
        }
        while data.len() % 4 != 0 {
            data.push(0);
        }
        buffers.push(gltf::buffer::Data(data));
    }
    Ok(buffers)
}

/// The bytes a glTF URI names: `data:...;base64,...`, or a path relative to `base`
/// (percent-encoded, as glTF requires; `file:` too). Other schemes (http:) are refused.
pub(super) fn read_uri(base: &Path, uri: &str) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((_, payload)) = rest.split_once(";base64,") else {
            return Err("a data: URI that is not base64".into());
        };
        return decode_base64(payload).ok_or_else(|| "a data: URI with invalid base64".into());
    }
    let relative = match uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))
    {
        Some(rest) => rest,
        None if uri.contains(':') => {
            return Err(format!(
                "URI '{uri}': only files beside the model and data: URIs are read"
            ));
        }
        None => uri,
    };
    let decoded = percent_decode(relative);
    let file = base.join(path_from_bytes(&decoded));
    crate::scene::load::read_file(&file).map_err(|e| e.to_string())
}

fn percent_decode(s: &str) -> Vec<u8> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%'
            && let (Some(h), Some(l)) = (
                bytes.get(i + 1).copied().and_then(hex),
                bytes.get(i + 2).copied().and_then(hex),
            )
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    out
}

/// File names are bytes on Unix; a percent-encoded name need not be UTF-8.
#[cfg(unix)]
fn path_from_bytes(bytes: &[u8]) -> std::path::PathBuf {
    use std::os::unix::ffi::OsStrExt;
    std::ffi::OsStr::from_bytes(bytes).into()
}

#[cfg(not(unix))]
fn path_from_bytes(bytes: &[u8]) -> std::path::PathBuf {
    String::from_utf8_lossy(bytes).into_owned().into()
}

/// Standard base64 (padding optional, whitespace ignored); `None` on any other byte.
fn decode_base64(text: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for b in text.bytes() {
        let v = match b {
            b'A'..=b'Z' => b - b'A',
            b'a'..=b'z' => b - b'a' + 26,
            b'0'..=b'9' => b - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' | b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => return None,
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}
