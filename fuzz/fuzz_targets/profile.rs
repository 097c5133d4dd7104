//! Profile TOML: either an error naming the source and a line, or a profile the GPU chain takes.
#![no_main]
use dermis::skin::profile::{Profile, ProfileError};

libfuzzer_sys::fuzz_target!(|text: &str| {
    match Profile::from_toml_str(text, "fuzz.toml") {
        Ok(p) => {
            assert!(!p.gaussians.is_empty());
            let mut previous = 0.0;
            for g in &p.gaussians {
                assert!(g.variance_mm2.is_finite() && g.variance_mm2 > previous);
                assert!(g.weight.iter().all(|w| w.is_finite() && *w >= 0.0));
                previous = g.variance_mm2;
            }
            assert!(p.variance_increments().iter().all(|v| *v > 0.0));
            // What it writes reads back the same.
            assert_eq!(Profile::from_toml_str(&p.to_toml(), "again.toml").ok(), Some(p));
        }
        Err(ProfileError::Invalid { file, line, .. }) => {
            assert_eq!(file, "fuzz.toml");
            assert!(line >= 1 && line <= text.lines().count().max(1) + 1, "line {line}");
        }
        Err(e) => panic!("unexpected error kind: {e}"),
    }
});
