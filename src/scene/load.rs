//! One entry point for every model file: [`load_model`] picks the loader by extension, applies the
//! command-line texture overrides and `--flip-v`, validates the geometry, then calls
//! [`Model::finalize`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::mesh::{Model, Texture};
use super::{gltf_loader, obj_loader};

#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("{}: file not found; check the path", path.display())]
    NotFound { path: PathBuf },
    #[error("{}: cannot read the file: {source}", path.display())]
    Unreadable {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{}: not a model format dermis reads; give a .gltf, .glb (starting with the bytes \"glTF\") \
         or .obj file",
        path.display()
    )]
    UnknownFormat { path: PathBuf },
    #[error("{}: invalid glTF: {message}", path.display())]
    Gltf { path: PathBuf, message: String },
    #[error("{}: invalid OBJ: {message}", path.display())]
    Obj { path: PathBuf, message: String },
    #[error(
        "{}: no primitive has texture coordinates (glTF TEXCOORD_0 / OBJ vt); texture-space \
         diffusion needs a UV atlas: unwrap the mesh (e.g. Blender's Smart UV Project) and export \
         it with UVs",
        path.display()
    )]
    NoUvs { path: PathBuf },
    #[error("{}: the model has no triangles", path.display())]
    Empty { path: PathBuf },
    #[error("{}: invalid geometry: {message}", path.display())]
    InvalidGeometry { path: PathBuf, message: String },
    #[error("{}: cannot decode the image: {message} (PNG and JPEG are supported)", path.display())]
    Texture { path: PathBuf, message: String },
}

/// What the command line adds to the file: `flip_v` for files whose textures are stored bottom-up,
/// and textures that replace the file's in every material.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    pub flip_v: bool,
    pub albedo: Option<PathBuf>,
    pub normal_map: Option<PathBuf>,
    pub specular_map: Option<PathBuf>,
}

/// Loads a .gltf, .glb or .obj file, ready for the renderer (finalized, validated).
pub fn load_model(path: &Path, opts: &LoadOptions) -> Result<Model, LoadError> {
    let bytes = read_file(path)?;
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let mut model = match extension.as_deref() {
        Some("glb") if !bytes.starts_with(b"glTF") => {
            return Err(LoadError::UnknownFormat { path: path.into() });
        }
        Some("gltf" | "glb") => guard(path, false, || gltf_loader::load_gltf(path, &bytes))?,
        Some("obj") => guard(path, true, || obj_loader::load_obj(path, &bytes))?,
        _ => return Err(LoadError::UnknownFormat { path: path.into() }),
    };

    apply_overrides(&mut model, opts)?;
    if opts.flip_v {
        model.flip_v();
    }
    validate(path, &model)?;
    model.finalize();
    Ok(model)
}

/// Decodes a PNG or JPEG into RGBA8. The texture's name is the file name.
pub fn load_texture(path: &Path) -> Result<Texture, LoadError> {
    let bytes = read_file(path)?;
    let image = image::load_from_memory(&bytes).map_err(|e| LoadError::Texture {
        path: path.into(),
        message: e.to_string(),
    })?;
    let rgba = image.to_rgba8();
    Ok(Texture {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        width: rgba.width(),
        height: rgba.height(),
        rgba8: rgba.into_raw(),
    })
}

pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, LoadError> {
    std::fs::read(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => LoadError::NotFound { path: path.into() },
        _ => LoadError::Unreadable {
            path: path.into(),
            source,
        },
    })
}

/// The last safety net: a malformed file must give an error, never bring the program down, even
/// where a dependency panics on it.
fn guard(
    path: &Path,
    obj: bool,
    load: impl FnOnce() -> Result<Model, LoadError>,
) -> Result<Model, LoadError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(load)).unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let message = format!("the parser crashed on this file ({what}); it is probably corrupt");
        Err(if obj {
            LoadError::Obj {
                path: path.into(),
                message,
            }
        } else {
            LoadError::Gltf {
                path: path.into(),
                message,
            }
        })
    })
}

fn apply_overrides(model: &mut Model, opts: &LoadOptions) -> Result<(), LoadError> {
    let load = |p: &Option<PathBuf>| -> Result<Option<Arc<Texture>>, LoadError> {
        p.as_deref()
            .map(|p| load_texture(p).map(Arc::new))
            .transpose()
    };
    let albedo = load(&opts.albedo)?;
    let normal = load(&opts.normal_map)?;
    let specular = load(&opts.specular_map)?;
    if model.materials.is_empty() && (albedo.is_some() || normal.is_some() || specular.is_some()) {
        model.materials.push(Default::default());
    }
    for m in &mut model.materials {
        if let Some(t) = &albedo {
            m.albedo = Some(t.clone());
        }
        if let Some(t) = &normal {
            m.normal = Some(t.clone());
        }
        if let Some(t) = &specular {
            m.specular = Some(t.clone());
        }
    }
    Ok(())
}

fn validate(path: &Path, model: &Model) -> Result<(), LoadError> {
    let invalid = |message: String| LoadError::InvalidGeometry {
        path: path.into(),
        message,
    };
    for p in &model.primitives {
        if p.indices.len() % 3 != 0 {
            return Err(invalid(format!(
                "primitive '{}': {} indices is not a whole number of triangles",
                p.name,
                p.indices.len()
            )));
        }
        if let Some(&i) = p.indices.iter().find(|&&i| i as usize >= p.vertices.len()) {
            return Err(invalid(format!(
                "primitive '{}': index {i} is out of range ({} vertices)",
                p.name,
                p.vertices.len()
            )));
        }
        if let Some((i, v)) = p
            .vertices
            .iter()
            .enumerate()
            .find(|(_, v)| !v.position.iter().all(|x| x.is_finite()))
        {
            return Err(invalid(format!(
                "primitive '{}': vertex {i} has a non-finite position {:?}",
                p.name, v.position
            )));
        }
        if p.has_uv
            && let Some((i, v)) = p
                .vertices
                .iter()
                .enumerate()
                .find(|(_, v)| !v.uv.iter().all(|x| x.is_finite()))
        {
            return Err(invalid(format!(
                "primitive '{}': vertex {i} has a non-finite texture coordinate {:?}",
                p.name, v.uv
            )));
        }
        if p.material >= model.materials.len() {
            return Err(invalid(format!(
                "primitive '{}': material {} does not exist ({} materials)",
                p.name,
                p.material,
                model.materials.len()
            )));
        }
    }
    if model.triangle_count() == 0 {
        return Err(LoadError::Empty { path: path.into() });
    }
    if !model.primitives.iter().any(|p| p.has_uv) {
        return Err(LoadError::NoUvs { path: path.into() });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parser_panic_becomes_an_error_naming_the_file() {
        let path = Path::new("/models/evil.glb");
        let err = guard(path, false, || panic!("index out of bounds: 7 >= 3")).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, LoadError::Gltf { .. }), "{msg}");
        assert!(msg.contains("evil.glb") && msg.contains("7 >= 3"), "{msg}");
        let err = guard(path, true, || panic!("{}", String::from("bad"))).unwrap_err();
        assert!(matches!(err, LoadError::Obj { .. }) && err.to_string().contains("bad"));
    }
}
