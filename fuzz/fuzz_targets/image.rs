//! Texture decoding: an error or an RGBA8 image within the size limits, never a huge allocation
//! (libFuzzer's -rss_limit_mb catches one).
#![no_main]
use dermis::scene::load::{MAX_IMAGE_SIDE, decode_image};

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| {
    if let Ok(t) = decode_image(bytes, "fuzz.png".into()) {
        assert!(t.width >= 1 && t.height >= 1);
        assert!(t.width <= MAX_IMAGE_SIDE && t.height <= MAX_IMAGE_SIDE);
        assert_eq!(t.rgba8.len(), t.width as usize * t.height as usize * 4);
    }
});
