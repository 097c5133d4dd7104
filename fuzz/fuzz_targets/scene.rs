//! Scene-file TOML: an error naming the source (and a line inside the text), or a scene whose
//! numbers are usable.
#![no_main]
use dermis::scene::scene_file::{SceneFile, SceneFileError};

libfuzzer_sys::fuzz_target!(|text: &str| {
    match SceneFile::from_toml_str(text, "fuzz.toml") {
        Ok(scene) => {
            if let Some(m) = scene.mm_per_unit {
                assert!(m.is_finite() && m > 0.0);
            }
            if let Some(a) = &scene.ambient {
                assert!(a.sky.iter().chain(&a.ground).all(|x| x.is_finite() && *x >= 0.0));
            }
            let _ = format!("{:?}", scene.camera);
        }
        Err(e @ SceneFileError::Invalid { .. }) => {
            let message = e.to_string();
            assert!(message.starts_with("fuzz.toml"), "{message}");
            if let Some(line) = e.line() {
                assert!(line >= 1 && line <= text.lines().count().max(1) + 1, "line {line}");
            }
        }
        Err(e) => panic!("unexpected error kind: {e}"),
    }
});
