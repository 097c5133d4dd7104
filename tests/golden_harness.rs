//! The golden-image harness itself, on synthetic images in a temporary folder.

mod common;

use std::path::Path;

use common::golden::{
    BlessMode, DEFAULT_FLIP_THRESHOLD, GoldenFailure, GoldenOutcome, assert_golden_in,
    compare_golden, golden_paths, lsb_noise,
};

const W: u32 = 96;
const H: u32 = 64;

/// A smooth colour gradient, opaque.
fn gradient() -> Vec<u8> {
    let mut px = Vec::with_capacity((W * H * 4) as usize);
    for y in 0..H {
        for x in 0..W {
            px.extend_from_slice(&[
                (x * 255 / (W - 1)) as u8,
                (y * 255 / (H - 1)) as u8,
                (128 + (x + y) % 64) as u8,
                255,
            ]);
        }
    }
    px
}

/// The gradient with a white square, 24 px wide, centred at (cx, cy).
fn with_white_square(mut px: Vec<u8>, cx: u32, cy: u32) -> Vec<u8> {
    for y in cy - 12..cy + 12 {
        for x in cx - 12..cx + 12 {
            let i = ((y * W + x) * 4) as usize;
            px[i..i + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    px
}

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rgba = img.into_rgba8();
    (rgba.width(), rgba.height(), rgba.into_raw())
}

fn bless(dir: &Path, name: &str, px: &[u8]) {
    let out = compare_golden(dir, name, W, H, px, DEFAULT_FLIP_THRESHOLD, BlessMode::All).unwrap();
    assert_eq!(
        out,
        GoldenOutcome::Blessed {
            reference: dir.join(format!("{name}.png"))
        }
    );
}

#[test]
fn bless_writes_the_reference_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    bless(dir.path(), "nested/grad", &px);
    let (w, h, back) = decode(&dir.path().join("nested/grad.png"));
    assert_eq!((w, h), (W, H));
    assert!(
        back == px,
        "the reference PNG does not hold the blessed pixels"
    );
}

#[test]
fn identical_image_matches_with_zero_error() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    bless(dir.path(), "same", &px);
    let out = compare_golden(
        dir.path(),
        "same",
        W,
        H,
        &px,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Off,
    );
    assert_eq!(out, Ok(GoldenOutcome::Matched { mean_error: 0.0 }));
}

/// A lit sphere of skin colour on a dark background: smooth shading, as renders have.
fn shaded_sphere() -> Vec<u8> {
    let mut px = Vec::with_capacity((W * H * 4) as usize);
    for y in 0..H {
        for x in 0..W {
            let (dx, dy) = ((x as f32 - 48.0) / 28.0, (y as f32 - 32.0) / 28.0);
            let r2 = dx * dx + dy * dy;
            if r2 >= 1.0 {
                px.extend_from_slice(&[5, 5, 6, 255]);
                continue;
            }
            let n = [dx, -dy, (1.0 - r2).sqrt()];
            let lambert = (0.5 * n[0] + 0.5 * n[1] + 0.7 * n[2]).max(0.0) / 0.99;
            let c = |albedo: f32| (255.0 * (0.05 + 0.9 * albedo * lambert).powf(1.0 / 2.2)) as u8;
            px.extend_from_slice(&[c(0.8), c(0.55), c(0.45), 255]);
        }
    }
    px
}

#[test]
fn one_lsb_noise_passes() {
    let dir = tempfile::tempdir().unwrap();
    let px = shaded_sphere();
    bless(dir.path(), "noise", &px);
    // A fixed pseudo-random ±1 on every channel (a small LCG, so the test is reproducible).
    let noisy = lsb_noise(&px);
    assert_ne!(noisy, px);
    let out = compare_golden(
        dir.path(),
        "noise",
        W,
        H,
        &noisy,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Off,
    );
    let Ok(GoldenOutcome::Matched { mean_error }) = out else {
        panic!("noise failed: {out:?}")
    };
    assert!(
        mean_error > 0.0,
        "FLIP saw no difference at all, so the comparison did not run"
    );
    assert!(
        mean_error < DEFAULT_FLIP_THRESHOLD / 2.0,
        "mean error {mean_error} for ±1 LSB"
    );
}

#[test]
fn visible_change_fails_and_leaves_actual_and_difference() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    bless(dir.path(), "square", &px);
    let changed = with_white_square(px.clone(), 30, 32);
    let out = compare_golden(
        dir.path(),
        "square",
        W,
        H,
        &changed,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Off,
    );
    let (reference, actual, difference) = golden_paths(dir.path(), "square");
    let Err(failure) = out else {
        panic!("a white square passed: {out:?}")
    };
    let GoldenFailure::TooDifferent {
        mean_error,
        threshold,
        ref actual_path,
        ref difference_path,
        ..
    } = failure
    else {
        panic!("wrong failure: {failure}")
    };
    assert!(
        mean_error > DEFAULT_FLIP_THRESHOLD,
        "mean error {mean_error}"
    );
    eprintln!("white square: mean FLIP error {mean_error}");
    assert_eq!(threshold, DEFAULT_FLIP_THRESHOLD);
    assert_eq!((actual_path, difference_path), (&actual, &difference));
    let msg = failure.to_string();
    for needle in [
        format!("{mean_error:.5}"),
        DEFAULT_FLIP_THRESHOLD.to_string(),
        actual.display().to_string(),
        difference.display().to_string(),
        reference.display().to_string(),
    ] {
        assert!(msg.contains(&needle), "message lacks {needle:?}:\n{msg}");
    }

    let (w, h, written) = decode(&actual);
    assert_eq!((w, h), (W, H));
    assert!(
        written == changed,
        "-actual.png does not hold the tested image"
    );

    // The error map is bright inside the square and dark far from it.
    let (w, h, diff) = decode(&difference);
    assert_eq!((w, h), (W, H));
    let luma = |x: u32, y: u32| {
        let i = ((y * W + x) * 4) as usize;
        diff[i] as u32 + diff[i + 1] as u32 + diff[i + 2] as u32
    };
    assert!(
        luma(30, 32) > 3 * luma(85, 10) + 100,
        "inside {} outside {}",
        luma(30, 32),
        luma(85, 10)
    );

    // The reference is untouched, and a later pass clears the stale outputs.
    let (_, _, still) = decode(&reference);
    assert!(still == px, "a failing comparison changed the reference");
    let out = compare_golden(
        dir.path(),
        "square",
        W,
        H,
        &px,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Off,
    );
    assert_eq!(out, Ok(GoldenOutcome::Matched { mean_error: 0.0 }));
    assert!(
        !actual.exists() && !difference.exists(),
        "stale -actual/-difference left behind"
    );
}

#[test]
fn a_larger_square_gives_a_larger_error() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    bless(dir.path(), "grow", &px);
    let mean = |img: &[u8]| match compare_golden(dir.path(), "grow", W, H, img, 1.0, BlessMode::Off)
    {
        Ok(GoldenOutcome::Matched { mean_error }) => mean_error,
        other => panic!("{other:?}"),
    };
    let one = mean(&with_white_square(px.clone(), 30, 32));
    let two = mean(&with_white_square(
        with_white_square(px.clone(), 30, 32),
        70,
        32,
    ));
    assert!(
        two > 1.6 * one && two < 2.4 * one,
        "one square {one}, two squares {two}"
    );
}

#[test]
fn missing_reference_says_how_to_create_it() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    let out = compare_golden(
        dir.path(),
        "absent",
        W,
        H,
        &px,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Off,
    );
    let Err(failure @ GoldenFailure::MissingReference { .. }) = out else {
        panic!("{out:?}")
    };
    let msg = failure.to_string();
    assert!(
        msg.contains("DERMIS_BLESS=1 cargo test") && msg.contains("absent.png"),
        "{msg}"
    );
    assert!(!dir.path().join("absent.png").exists());
}

#[test]
fn bless_missing_writes_only_missing_references() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    let first = compare_golden(
        dir.path(),
        "m",
        W,
        H,
        &px,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Missing,
    );
    assert!(
        matches!(first, Ok(GoldenOutcome::Blessed { .. })),
        "{first:?}"
    );
    // Now it exists: a changed image is compared, not written.
    let changed = with_white_square(px.clone(), 48, 32);
    let second = compare_golden(
        dir.path(),
        "m",
        W,
        H,
        &changed,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Missing,
    );
    assert!(
        matches!(second, Err(GoldenFailure::TooDifferent { .. })),
        "{second:?}"
    );
    assert!(
        decode(&dir.path().join("m.png")).2 == px,
        "Missing mode overwrote a reference"
    );
    // All overwrites it and clears the failure's outputs.
    bless(dir.path(), "m", &changed);
    assert!(decode(&dir.path().join("m.png")).2 == changed);
    assert!(
        !dir.path().join("m-actual.png").exists() && !dir.path().join("m-difference.png").exists()
    );
}

#[test]
fn size_mismatch_fails() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    bless(dir.path(), "size", &px);
    let small = vec![128u8; (W / 2 * H * 4) as usize];
    let out = compare_golden(
        dir.path(),
        "size",
        W / 2,
        H,
        &small,
        DEFAULT_FLIP_THRESHOLD,
        BlessMode::Off,
    );
    let Err(GoldenFailure::SizeMismatch {
        expected,
        actual,
        actual_path,
        ..
    }) = out
    else {
        panic!("{out:?}")
    };
    assert_eq!((expected, actual), ((W, H), (W / 2, H)));
    assert_eq!(decode(&actual_path).0, W / 2);
}

#[test]
fn wrong_buffer_length_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let out = compare_golden(dir.path(), "len", W, H, &[0u8; 10], 0.05, BlessMode::All);
    let Err(failure @ GoldenFailure::BadImage { .. }) = out else {
        panic!("{out:?}")
    };
    assert!(failure.to_string().contains("10 bytes"), "{failure}");
    assert!(!dir.path().join("len.png").exists());
}

#[test]
fn assert_golden_in_passes_a_match_and_panics_on_a_difference() {
    let dir = tempfile::tempdir().unwrap();
    let px = gradient();
    bless(dir.path(), "assert", &px);
    assert_golden_in(dir.path(), "assert", W, H, &px, DEFAULT_FLIP_THRESHOLD);
    // Under DERMIS_BLESS the changed image would be written instead of compared.
    if BlessMode::from_env() != BlessMode::Off {
        return;
    }
    let changed = with_white_square(px, 48, 32);
    let caught = std::panic::catch_unwind(|| {
        assert_golden_in(dir.path(), "assert", W, H, &changed, DEFAULT_FLIP_THRESHOLD)
    });
    let Err(payload) = caught else {
        panic!("assert_golden_in accepted a white square")
    };
    let msg = payload
        .downcast_ref::<String>()
        .cloned()
        .unwrap_or_default();
    assert!(
        msg.starts_with("golden 'assert': image differs") && msg.contains("99th percentile"),
        "{msg}"
    );
}
