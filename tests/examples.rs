//! The examples do what they say (issue 16): `examples/headless.rs`, the built-in head through
//! the library alone, checked like the render goldens (mean FLIP under the threshold) and as a
//! picture of a skin-coloured head in the middle of the frame; `examples/many_heads.rs`, three
//! instances in one frame, checked the same way.

mod common;

#[path = "../examples/headless.rs"]
mod headless;
#[path = "../examples/many_heads.rs"]
mod many_heads;

use common::golden::{DEFAULT_FLIP_THRESHOLD, assert_golden};

#[test]
fn the_headless_example_renders_the_head() {
    let (w, h) = (320, 240);
    let rgba = headless::render_head(w, h).expect("the example renders");
    // The centre of the frame is the face: skin, redder than it is blue, not the background.
    let px = |x: u32, y: u32| {
        let i = ((y * w + x) * 4) as usize;
        [rgba[i] as f32, rgba[i + 1] as f32, rgba[i + 2] as f32]
    };
    let c = px(w / 2, h / 2);
    let corner = px(2, 2);
    assert!(
        c[0] > c[2] + 20.0 && c[0] > 80.0,
        "the centre is not skin: {c:?}"
    );
    assert!(corner[0] < 40.0, "the corner is not background: {corner:?}");
    assert_golden("example-headless", w, h, &rgba, DEFAULT_FLIP_THRESHOLD);
}

#[test]
fn the_many_heads_example_draws_three_heads_in_one_frame() {
    let (w, h) = (480, 200);
    let rgba = many_heads::render_heads(w, h).expect("the example renders");
    // Each third of the frame holds a head: skin-coloured pixels, redder than blue.
    for third in 0..3 {
        let skin = (0..h)
            .flat_map(|y| (third * w / 3..(third + 1) * w / 3).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let i = ((y * w + x) * 4) as usize;
                let (r, b) = (rgba[i] as i32, rgba[i + 2] as i32);
                r > 80 && r > b + 20
            })
            .count();
        assert!(skin > 1500, "third {third} has {skin} skin pixels");
    }
    assert_golden("example-many-heads", w, h, &rgba, DEFAULT_FLIP_THRESHOLD);
}

#[cfg(feature = "viewer")]
#[test]
fn the_embed_winit_example_opens_its_window_and_draws_frames() {
    // `cargo test` builds the examples beside the test binaries (target/<profile>/examples).
    let Some(display) = common::display::display_or_skip() else {
        return;
    };
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(|deps| deps.parent()).unwrap();
    let example = profile_dir.join("examples/embed_winit");
    assert!(
        example.exists(),
        "{} is missing: `cargo test` builds it (or `cargo build --example embed_winit`)",
        example.display()
    );
    let out = std::process::Command::new(&example)
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .env("DERMIS_EXAMPLE_FRAMES", "4")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "embed_winit failed ({}):\n{stderr}",
        out.status
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}
