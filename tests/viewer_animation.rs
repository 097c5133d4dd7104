//! The viewer plays the built-in head's `talk` clip and sets its morph weights: scripted runs
//! (`--frames N --screenshot`) under X11 (Xvfb in CI) whose lower faces differ from the head at
//! rest, where a repeated run does not; bad `--morph` and `--animation` values stop before the
//! window opens; a lost GPU device keeps the pose.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

mod common;
use common::display::{Display, display_or_skip};

/// Mean absolute difference (0-255, over R, G and B) of the lower face that tells a moved face
/// from a repeated run. Measured at 320×240 on lavapipe: two runs of the same frame differ by
/// 0.000; `--frames 30 --animate` (the jaw about half open at 29/60 s) by 2.42 from the rest
/// pose, `--morph smile=1` by 2.75.
const MOVED: f64 = 0.5;

/// `dermis view` of the built-in head, scripted: `frames` frames at 320×240 with 256² atlases,
/// no settings file, the last frame saved to `shot`.
fn scripted(display: &Display, frames: u32, shot: &Path, extra: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dermis"));
    cmd.arg("view")
        .env("DISPLAY", &display.name)
        .stdin(Stdio::null())
        .args(["--frames", &frames.to_string(), "--screenshot"])
        .arg(shot)
        .args(["--width", "320", "--height", "240"])
        .args(["--irradiance-size", "256", "--shadow-size", "256"])
        .args(extra);
    if display.xvfb.is_some() {
        cmd.env_remove("WAYLAND_DISPLAY");
    }
    cmd
}

/// Runs `cmd` (it must succeed); its screenshot and stderr.
fn shot_of(mut cmd: Command, shot: &Path) -> (image::RgbImage, String) {
    let t0 = Instant::now();
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "dermis view failed:\n{stderr}");
    eprintln!("{:.1} s: {stderr}", t0.elapsed().as_secs_f32());
    let img = image::open(shot)
        .unwrap_or_else(|e| panic!("{}: {e}", shot.display()))
        .to_rgb8();
    (img, stderr.into_owned())
}

/// Mean absolute difference over the lower face (mouth, jaw and chin: the middle third across,
/// from half to four fifths down the 3D view, where the framed head's lower face lies).
fn lower_face_difference(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let (w, h) = a.dimensions();
    let (x0, x1, y0, y1) = (w * 33 / 100, w * 62 / 100, h / 2, h * 4 / 5);
    let mut sum = 0u64;
    for y in y0..y1 {
        for x in x0..x1 {
            let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
            sum += p
                .iter()
                .zip(q)
                .map(|(u, v)| u.abs_diff(v) as u64)
                .sum::<u64>();
        }
    }
    sum as f64 / (3 * (x1 - x0) * (y1 - y0)) as f64
}

#[test]
fn the_head_talks_and_smiles_in_the_window() {
    let Some(display) = display_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n);
    let run = |frames: u32, name: &str, extra: &[&str]| {
        shot_of(scripted(&display, frames, &path(name), extra), &path(name))
    };
    let (rest, _) = run(1, "rest.png", &[]);
    let (again, _) = run(1, "again.png", &[]);
    let (talking, _) = run(30, "talk.png", &["--animate"]);
    let (smiling, _) = run(1, "smile.png", &["--morph", "smile=1"]);
    let noise = lower_face_difference(&rest, &again);
    let talk = lower_face_difference(&talking, &rest);
    let smile = lower_face_difference(&smiling, &rest);
    eprintln!(
        "lower face: repeated {noise:.3}, talk {talk:.3}, smile {smile:.3} (threshold {MOVED})"
    );
    assert!(
        noise < MOVED,
        "two runs of the same frame differ by {noise:.3}"
    );
    assert!(
        talk > MOVED,
        "30 frames of `talk`: the mouth did not move ({talk:.3})"
    );
    assert!(
        smile > MOVED,
        "--morph smile=1 did not change the face ({smile:.3})"
    );
    assert!(
        lower_face_difference(&talking, &smiling) > MOVED,
        "talking and smiling look alike"
    );

    // A new device after frame 3: the new renderer is given the pose again.
    let (lost, stderr) = run(
        6,
        "lost.png",
        &["--morph", "smile=1", "--lose-device-at-frame", "3"],
    );
    assert!(stderr.contains("GPU device recreated on"), "{stderr}");
    let kept = lower_face_difference(&lost, &smiling);
    eprintln!("lower face after a device loss: {kept:.3} from the smile without one");
    assert!(
        kept < MOVED,
        "after the device loss the smile differs by {kept:.3} from one without"
    );
    assert!(
        lower_face_difference(&lost, &rest) > MOVED,
        "the smile was lost with the device"
    );
}

#[test]
fn bad_clip_and_morph_names_stop_before_the_window() {
    let dir = tempfile::tempdir().unwrap();
    for (args, named) in [
        (["--morph", "nonsense=1"], "nonsense"),
        (["--animation", "99"], "99"),
    ] {
        let shot = dir.path().join("never.png");
        // No display: the values are checked before a window is asked for.
        let out = Command::new(env!("CARGO_BIN_EXE_dermis"))
            .args(["view", "--frames", "1", "--screenshot"])
            .arg(&shot)
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(
            stderr.contains(&format!("'{named}'")) && stderr.contains(args[0]),
            "{args:?}: {stderr}"
        );
        assert!(!stderr.contains("window"), "{args:?}: {stderr}");
        assert!(!shot.exists(), "{args:?} left a screenshot");
    }
}
