//! Raw bytes as an .obj file (its `mtllib`s resolve into an empty folder).
#![no_main]
#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| {
    common::load("fuzz.obj", bytes);
});
