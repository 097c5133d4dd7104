//! The examples do what they say (issue 16): `examples/headless.rs`, the built-in head through
//! the library alone, checked like the render goldens (mean FLIP under the threshold) and as a
//! picture of a skin-coloured head in the middle of the frame.

mod common;

#[path = "../examples/headless.rs"]
mod headless;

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
