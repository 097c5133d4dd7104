//! Shared by the loader targets: a folder for the fake model path holding `seeds/files` (so
//! external URIs and `mtllib`s find a texture, a buffer and an MTL) and the rule that a caught
//! parser panic is still a finding.

use std::path::PathBuf;
use std::sync::OnceLock;

use dermis::scene::load::{LoadOptions, load_model_bytes};

pub fn model_path(name: &str) -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("dermis-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a temporary folder");
        // A texture, a buffer and a material library for external references to find.
        let files = concat!(env!("CARGO_MANIFEST_DIR"), "/seeds/files");
        for entry in std::fs::read_dir(files).expect("fuzz/seeds/files") {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), dir.join(entry.file_name())).unwrap();
        }
        dir
    })
    .join(name)
}

/// Loads `bytes` as the file `name`. `load_model` turns a dependency's panic into an error; for
/// the fuzzer that is still a bug to fix, so it panics again here (libFuzzer records it).
pub fn load(name: &str, bytes: &[u8]) {
    match load_model_bytes(&model_path(name), bytes, &LoadOptions::default()) {
        Ok(model) => check(&model),
        Err(e) => {
            let message = e.to_string();
            assert!(!message.contains("parser crashed"), "{message}");
            assert!(message.contains(name), "the error does not name the file: {message}");
        }
    }
}

/// What every loaded model promises the renderer.
fn check(model: &dermis::scene::mesh::Model) {
    assert!(model.triangle_count() > 0);
    for p in &model.primitives {
        assert_eq!(p.indices.len() % 3, 0);
        assert!(p.indices.iter().all(|&i| (i as usize) < p.vertices.len()), "{}", p.name);
        assert!(p.material < model.materials.len());
        for v in &p.vertices {
            assert!(v.position.iter().all(|x| x.is_finite()), "{:?}", v.position);
            assert!(v.normal.iter().all(|x| x.is_finite()), "{:?}", v.normal);
            assert!(v.tangent.iter().all(|x| x.is_finite()), "{:?}", v.tangent);
            assert!(v.atlas_uv.iter().all(|x| x.is_finite()), "{:?}", v.atlas_uv);
        }
    }
    for m in &model.materials {
        for t in [&m.albedo, &m.normal, &m.specular].into_iter().flatten() {
            assert_eq!(t.rgba8.len(), t.width as usize * t.height as usize * 4, "{}", t.name);
        }
    }
}
