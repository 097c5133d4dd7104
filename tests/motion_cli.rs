//! `render --time / --animation / --morph` as a user meets them (issue 15): a moment of a clip, a
//! morph by name, and bad input answered with a message naming it, a non-zero exit, no panic and no
//! output file. `--time` outside a clip is held at the clip's ends (clamped, as the glTF
//! specification leaves it to the application), so two times past the end give the same image.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dermis"))
        .env("RUST_BACKTRACE", "0")
        .args(args)
        .output()
        .expect("the dermis binary runs")
}

const SMALL: [&str; 8] = [
    "--width",
    "96",
    "--height",
    "96",
    "--irradiance-size",
    "256",
    "--shadow-size",
    "256",
];

fn render(dir: &Path, name: &str, extra: &[&str]) -> (Output, std::path::PathBuf) {
    let out = dir.join(name);
    let mut args = vec!["render", "--env", "none", "--out", out.to_str().unwrap()];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    (run(&args), out)
}

fn assert_refused(extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (o, out) = render(dir.path(), "out.png", extra);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{extra:?} succeeded:\n{err}");
    assert!(!err.contains("panicked"), "{extra:?} panicked:\n{err}");
    for n in needles {
        assert!(
            err.contains(n),
            "{extra:?}: the message does not say '{n}':\n{err}"
        );
    }
    assert!(!out.exists(), "{extra:?} left {}", out.display());
}

#[test]
fn bad_motion_arguments_are_refused_with_what_was_wrong() {
    // An unknown morph target: the message lists the model's names.
    assert_refused(
        &["--morph", "grin=1"],
        &["grin", "jaw_open", "smile", "brow_raise", "eyes_closed"],
    );
    assert_refused(&["--morph", "smile"], &["NAME=WEIGHT"]);
    assert_refused(&["--morph", "smile=lots"], &["lots"]);
    // An unknown clip, by index and by name: the message lists the clips.
    assert_refused(&["--animation", "7"], &["7", "talk"]);
    assert_refused(&["--animation", "dance"], &["dance", "talk"]);
    assert_refused(&["--time", "NaN"], &["--time"]);
    // A model that does not move.
    let boxed = common::gltf_sample("BoxTextured/glTF-Embedded/BoxTextured.gltf");
    assert_refused(
        &["--model", boxed.to_str().unwrap(), "--time", "1"],
        &["BoxTextured", "no skin, morph targets or animations"],
    );
}

/// A one-triangle glTF with UVs and an animation whose key times are given by `times`.
fn animated_triangle(dir: &Path, times: [f32; 2]) -> std::path::PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for uv in [[0.0f32, 0.0], [1.0, 0.0], [0.0, 1.0]] {
        for c in uv {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in times {
        bin.extend_from_slice(&t.to_le_bytes());
    }
    for v in [[0.0f32, 0.0, 0.0], [0.0, 0.5, 0.0]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}}}}]}}],
"buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{b64}"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":24}},
 {{"buffer":0,"byteOffset":60,"byteLength":8}},{{"buffer":0,"byteOffset":68,"byteLength":24}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
 {{"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"}},
 {{"bufferView":2,"componentType":5126,"count":2,"type":"SCALAR","min":[0],"max":[1]}},
 {{"bufferView":3,"componentType":5126,"count":2,"type":"VEC3"}}],
"animations":[{{"name":"slide","samplers":[{{"input":2,"output":3,"interpolation":"LINEAR"}}],
 "channels":[{{"sampler":0,"target":{{"node":0,"path":"translation"}}}}]}}]}}"#,
        len = bin.len(),
        b64 = common::base64(&bin)
    );
    let path = dir.join(format!("triangle-{}-{}.gltf", times[0], times[1]));
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn an_invalid_animation_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // Key times that go backwards, and a NaN key time.
    for times in [[1.0f32, 0.0], [0.0, f32::NAN]] {
        let model = animated_triangle(dir.path(), times);
        let name = model.file_name().unwrap().to_str().unwrap().to_string();
        assert_refused(
            &["--model", model.to_str().unwrap(), "--time", "0.5"],
            &[&name, "slide"],
        );
    }
    // The same file with valid times renders.
    let good = animated_triangle(dir.path(), [0.0, 1.0]);
    let (o, out) = render(
        dir.path(),
        "good.png",
        &["--model", good.to_str().unwrap(), "--time", "0.5"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.is_file());
}

#[test]
fn a_time_past_the_clip_is_held_at_its_end() {
    let dir = tempfile::tempdir().unwrap();
    let (a, pa) = render(dir.path(), "a.png", &["--time", "60"]);
    let (b, pb) = render(dir.path(), "b.png", &["--time", "600"]);
    let (c, pc) = render(dir.path(), "c.png", &["--time", "1.5"]);
    for o in [&a, &b, &c] {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let read = |p: &Path| image::open(p).unwrap().to_rgba8().into_raw();
    assert_eq!(read(&pa), read(&pb), "two times past the clip's end differ");
    // And a moment inside the clip (mid-sentence: the jaw is open) is another picture.
    assert_ne!(read(&pa), read(&pc), "1.5 s into 'talk' looks like its end");
}
