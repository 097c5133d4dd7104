//! The corpus of broken inputs (issue 10): each one through the real binary's `render` at a tiny
//! size, answered with a clear message naming the file and what is wrong, or with a documented
//! recovery (a `warning:` and an image). Never a panic, never a file left in the output folder.
//! Most inputs are written by the tests; `tests/corpus/` holds the few kept as files (inputs the
//! fuzzers found, see docs/ROBUSTNESS.md). `tests/cli.rs` covers the cases it already had (missing
//! model, text that is not glTF, truncated GLB, no UVs, missing override texture, NaN variance).

mod common;

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{Value, json};

fn dermis() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dermis"));
    c.env("RUST_BACKTRACE", "0");
    c
}

/// Tiny, so that each render takes well under a second on lavapipe.
const TINY: [&str; 8] = [
    "--width",
    "64",
    "--height",
    "48",
    "--irradiance-size",
    "64",
    "--shadow-size",
    "64",
];

struct Run {
    output: Output,
    stderr: String,
    out_dir: tempfile::TempDir,
}

/// `dermis render` at [`TINY`] size with `extra`, into `out.png` in a fresh, empty folder.
fn render(extra: &[&OsStr]) -> Run {
    let out_dir = tempfile::tempdir().unwrap();
    let out = out_dir.path().join("out.png");
    let output = dermis()
        .arg("render")
        .arg("--out")
        .arg(&out)
        .args(TINY)
        .args(extra)
        .output()
        .expect("the dermis binary runs");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_ne!(
        output.status.code(),
        Some(101),
        "render {extra:?} panicked:\n{stderr}"
    );
    assert!(
        !stderr.contains("panicked"),
        "render {extra:?} panicked:\n{stderr}"
    );
    Run {
        output,
        stderr,
        out_dir,
    }
}

fn left_in(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect()
}

/// Expects a failure whose message names `file` and says each of `what` (case-insensitive), with
/// nothing written.
fn fails(extra: &[&OsStr], file: &Path, what: &[&str]) -> String {
    let run = render(extra);
    let err = &run.stderr;
    assert!(
        !run.output.status.success(),
        "render {extra:?} succeeded; stderr:\n{err}"
    );
    assert_eq!(
        run.output.status.code(),
        Some(1),
        "render {extra:?}: exit code; stderr:\n{err}"
    );
    let name = file.to_string_lossy();
    assert!(
        err.contains(&*name),
        "the message does not name {name}:\n{err}"
    );
    for w in what {
        assert!(
            err.to_lowercase().contains(&w.to_lowercase()),
            "the message does not say {w:?}:\n{err}"
        );
    }
    assert!(
        left_in(run.out_dir.path()).is_empty(),
        "files left behind: {:?}",
        left_in(run.out_dir.path())
    );
    run.stderr
}

/// Expects success with a `warning:` line saying each of `what`, and exactly the image written.
fn warns(extra: &[&OsStr], what: &[&str]) -> String {
    let run = render(extra);
    let err = &run.stderr;
    assert!(
        run.output.status.success(),
        "render {extra:?} failed; stderr:\n{err}"
    );
    let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning:")).collect();
    for w in what {
        assert!(
            warnings
                .iter()
                .any(|l| l.to_lowercase().contains(&w.to_lowercase())),
            "no warning says {w:?}:\n{err}"
        );
    }
    let out = run.out_dir.path().join("out.png");
    assert_eq!(left_in(run.out_dir.path()), vec![out.clone()]);
    let img = image::open(&out).expect("a PNG").to_rgba8();
    assert_eq!(img.dimensions(), (64, 48));
    run.stderr
}

fn os(s: &(impl AsRef<OsStr> + ?Sized)) -> &OsStr {
    s.as_ref()
}

fn write(dir: &Path, name: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&path, bytes).unwrap();
    path
}

fn model(path: &Path) -> [&OsStr; 2] {
    [os("--model"), path.as_os_str()]
}

// ---------------------------------------------------------------- inputs written here

/// A unit quad with texture coordinates: `uv` for its corners, `extra_faces` appended.
fn obj_quad(uv: [[f32; 2]; 4], extra: &str) -> String {
    let mut s = String::from("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n");
    for [u, v] in uv {
        s.push_str(&format!("vt {u} {v}\n"));
    }
    s.push_str("vn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n");
    s.push_str(extra);
    s
}

const UNIT_UV: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];

/// A one-primitive glTF with positions, UVs and u16 indices in one embedded buffer; `patch` edits
/// the JSON (images, materials, the buffer's URI) before it is written.
fn gltf(
    positions: &[[f32; 3]],
    uvs: &[[f32; 2]],
    indices: &[u16],
    patch: impl FnOnce(&mut Value),
) -> String {
    let mut bin: Vec<u8> = Vec::new();
    bin.extend(positions.iter().flatten().flat_map(|x| x.to_le_bytes()));
    let uv_at = bin.len();
    bin.extend(uvs.iter().flatten().flat_map(|x| x.to_le_bytes()));
    let index_at = bin.len();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{
            "attributes": { "POSITION": 0, "TEXCOORD_0": 1 }, "indices": 2, "material": 0 }] }],
        "materials": [{}],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3",
              "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0] },
            { "bufferView": 1, "componentType": 5126, "count": uvs.len(), "type": "VEC2" },
            { "bufferView": 2, "componentType": 5123, "count": indices.len(), "type": "SCALAR" },
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": uv_at },
            { "buffer": 0, "byteOffset": uv_at, "byteLength": index_at - uv_at },
            { "buffer": 0, "byteOffset": index_at, "byteLength": indices.len() * 2 },
        ],
        "buffers": [{ "byteLength": bin.len(),
                      "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin)) }],
    });
    patch(&mut doc);
    serde_json::to_string_pretty(&doc).unwrap()
}

const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];
const QUAD_UV: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
const QUAD_INDICES: [u16; 6] = [0, 1, 2, 0, 2, 3];

/// The text glTF as a GLB container (JSON chunk only: its buffer stays a data URI).
fn glb(json: &str) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len();
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    out
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A PNG of a signature, an IHDR declaring `width` × `height` RGBA8, a scrap of IDAT and an
/// IEND: a few dozen bytes that claim any size.
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        let mut body = kind.to_vec();
        body.extend(data);
        c.extend(&body);
        c.extend(crc32(&body).to_be_bytes());
        c
    };
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    // The start of a zlib stream: decoders read up to the first IDAT before they know the size.
    png.extend(chunk(b"IDAT", &[0x78, 0x9c, 0x63, 0x00, 0x00]));
    png.extend(chunk(b"IEND", &[]));
    png
}

fn small_png(path: &Path) {
    image::RgbaImage::from_pixel(4, 4, image::Rgba([200, 150, 120, 255]))
        .save(path)
        .unwrap();
}

// ---------------------------------------------------------------- wrong magic

#[test]
fn glb_with_wrong_magic_says_what_the_file_is() {
    let dir = tempfile::tempdir().unwrap();
    let real = glb(&gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |_| {}));
    let mut upper = real.clone();
    upper[..4].copy_from_slice(b"GLTF");
    let path = write(dir.path(), "upper.glb", &upper);
    fails(
        &model(&path),
        &path,
        &["not a model format", "47 4C 54 46", "letter case"],
    );

    let png = write(dir.path(), "image.glb", png_header_only(4, 4));
    fails(&model(&png), &png, &["not a model format", "a PNG image"]);

    let text = write(
        dir.path(),
        "text.glb",
        gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |_| {}),
    );
    fails(&model(&text), &text, &["JSON", "rename it"]);
}

#[test]
fn glb_of_another_version_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = glb(&gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |_| {}));
    bytes[4] = 1;
    let path = write(dir.path(), "v1.glb", &bytes);
    fails(&model(&path), &path, &["GLB version 1", "glTF 2.0"]);
}

// ---------------------------------------------------------------- indices and positions

#[test]
fn obj_index_out_of_range_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "index.obj",
        obj_quad(UNIT_UV, "f 1/1/1 3/3/1 9/4/1\n"),
    );
    fails(
        &model(&path),
        &path,
        &["out of bounds", "line 12", "vertex 9", "4 are defined"],
    );
}

#[test]
fn gltf_index_out_of_range_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "index.gltf",
        gltf(&QUAD, &QUAD_UV, &[0, 1, 2, 0, 2, 7], |_| {}),
    );
    fails(
        &model(&path),
        &path,
        &["invalid geometry", "index 7 is out of range", "4 vertices"],
    );
}

#[test]
fn nan_and_infinite_positions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (name, value) in [
        ("nan.obj", "nan"),
        ("inf.obj", "inf"),
        ("minus-inf.obj", "-inf"),
    ] {
        let text = obj_quad(UNIT_UV, "").replacen("v 1 1 0", &format!("v 1 {value} 0"), 1);
        let path = write(dir.path(), name, text);
        fails(
            &model(&path),
            &path,
            &["invalid geometry", "vertex 2", "non-finite position"],
        );
    }
    let mut q = QUAD;
    q[1][0] = f32::INFINITY;
    let path = write(
        dir.path(),
        "inf.gltf",
        gltf(&q, &QUAD_UV, &QUAD_INDICES, |_| {}),
    );
    fails(&model(&path), &path, &["non-finite position"]);
}

#[test]
fn positions_too_far_apart_to_frame_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = obj_quad(UNIT_UV, "")
        .replacen("v 0 0 0", "v -3e38 0 0", 1)
        .replacen("v 1 0 0", "v 3e38 0 0", 1);
    let path = write(dir.path(), "huge.obj", text);
    fails(
        &model(&path),
        &path,
        &["too large to frame", "export scale"],
    );
}

// ---------------------------------------------------------------- degenerate triangles

#[test]
fn zero_area_triangles_are_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    // A repeated corner and three collinear corners (the quad's diagonal has a midpoint).
    let extra = "v 0.5 0.5 0\nvt 0.5 0.5\nf 1/1/1 1/1/1 2/2/1\nf 1/1/1 5/5/1 3/3/1\n";
    let path = write(dir.path(), "degenerate.obj", obj_quad(UNIT_UV, extra));
    warns(
        &model(&path),
        &["2 of 4 triangles have zero area", "draw nothing"],
    );
}

#[test]
fn a_model_of_only_zero_area_triangles_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = "v 0 0 0\nv 1 0 0\nv 2 0 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 1/1 2/2\n";
    let path = write(dir.path(), "flat.obj", text);
    fails(&model(&path), &path, &["all 2 triangles have zero area"]);
    let path = write(
        dir.path(),
        "flat.gltf",
        gltf(&QUAD, &QUAD_UV, &[0, 0, 1, 2, 2, 2], |_| {}),
    );
    fails(&model(&path), &path, &["zero area"]);
}

// ---------------------------------------------------------------- texture coordinates

#[test]
fn overlapping_uvs_are_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    // A second quad beside the first, mapped onto the same UVs (a mirrored or stacked island).
    let extra = "v 2 0 0\nv 3 0 0\nv 3 1 0\nv 2 1 0\nf 5/1/1 6/2/1 7/3/1\nf 5/1/1 7/3/1 8/4/1\n";
    let path = write(dir.path(), "overlap.obj", obj_quad(UNIT_UV, extra));
    warns(
        &model(&path),
        &[
            "100% of the UV layout is covered by more than one triangle",
            "non-overlapping UV",
        ],
    );
}

#[test]
fn a_clean_uv_layout_gives_no_overlap_warning() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "clean.obj", obj_quad(UNIT_UV, ""));
    let err = warns(&model(&path), &[]);
    assert!(!err.contains("covered by more than one"), "{err}");
    assert!(!err.contains("outside [0, 1]"), "{err}");
}

#[test]
fn uvs_outside_the_unit_square_are_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "tiled.obj",
        obj_quad([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]], ""),
    );
    warns(
        &model(&path),
        &["outside [0, 1]", "u 0.000 to 3.000", "textures repeat"],
    );
}

// ---------------------------------------------------------------- textures

#[test]
fn missing_or_unreadable_textures_warn_and_render_with_a_neutral_texture() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "garbage.png", b"these bytes are no image");
    std::fs::create_dir(dir.path().join("folder.png")).unwrap();
    write(
        dir.path(),
        "skin.mtl",
        "newmtl skin\nKd 1 1 1\nmap_Kd missing.png\nmap_Bump garbage.png\nmap_Ks folder.png\n",
    );
    let path = write(
        dir.path(),
        "textured.obj",
        format!("mtllib skin.mtl\nusemtl skin\n{}", obj_quad(UNIT_UV, "")),
    );
    warns(
        &model(&path),
        &[
            "missing.png: file not found",
            "garbage.png: cannot decode the image",
            "folder.png: cannot read",
            "loaded without it",
        ],
    );

    // glTF: an image file that is missing, one that is not an image.
    let path = write(
        dir.path(),
        "textured.gltf",
        gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |d| {
            d["images"] = json!([{ "uri": "missing.png" }, { "uri": "garbage.png" }]);
            d["textures"] = json!([{ "source": 0 }, { "source": 1 }]);
            d["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } },
                                      "normalTexture": { "index": 1 } }]);
        }),
    );
    warns(
        &model(&path),
        &[
            "image 'missing.png' cannot be used",
            "missing.png: file not found",
            "neutral texture",
        ],
    );
}

#[test]
fn neutral_texture_stands_in_for_a_missing_one() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "textured.gltf",
        gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |d| {
            d["images"] = json!([{ "uri": "missing.png" }]);
            d["textures"] = json!([{ "source": 0 }]);
            d["materials"] =
                json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
        }),
    );
    let m = dermis::scene::load_model(&path, &Default::default()).unwrap();
    // No albedo map: the renderer binds its 1×1 white texture and the base colour alone counts.
    assert!(m.materials[m.primitives[0].material].albedo.is_none());
    assert!(
        m.warnings.iter().any(|w| w.contains("missing.png")),
        "{:?}",
        m.warnings
    );
}

#[test]
fn images_of_huge_declared_size_are_refused_before_allocation() {
    let dir = tempfile::tempdir().unwrap();
    let huge = write(dir.path(), "huge.png", png_header_only(100_000, 100_000));
    // As the --albedo override: an error naming the file and the size.
    let quad = write(dir.path(), "quad.obj", obj_quad(UNIT_UV, ""));
    let mut args = model(&quad).to_vec();
    args.extend([os("--albedo"), huge.as_os_str()]);
    fails(&args, &huge, &["100000×100000", "downscale it"]);
    // In a material: a warning and a neutral texture.
    write(dir.path(), "huge.mtl", "newmtl m\nmap_Kd huge.png\n");
    let obj = write(
        dir.path(),
        "huge-tex.obj",
        format!("mtllib huge.mtl\nusemtl m\n{}", obj_quad(UNIT_UV, "")),
    );
    warns(
        &model(&obj),
        &["huge.png", "100000×100000", "loaded without it"],
    );
    // Just over the side limit.
    let err = dermis::scene::load::decode_image(&png_header_only(16_385, 8), "wide.png".into())
        .unwrap_err();
    assert!(err.contains("16385×8") && err.contains("16384"), "{err}");
}

#[test]
fn gltf_image_without_mime_type_loads() {
    // gltf::Image::source() unwraps the mimeType of an image in a bufferView; dermis reads the
    // JSON itself and guesses the format from the bytes.
    let dir = tempfile::tempdir().unwrap();
    let png_path = dir.path().join("tex.png");
    small_png(&png_path);
    let png = std::fs::read(&png_path).unwrap();
    let mut bin: Vec<u8> = Vec::new();
    bin.extend(QUAD.iter().flatten().flat_map(|x| x.to_le_bytes()));
    bin.extend(QUAD_UV.iter().flatten().flat_map(|x| x.to_le_bytes()));
    bin.extend(QUAD_INDICES.iter().flat_map(|i| i.to_le_bytes()));
    let image_at = bin.len();
    bin.extend(&png);
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let json = gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |d| {
        d["buffers"][0] = json!({ "byteLength": bin.len(),
            "uri": format!("data:application/octet-stream;base64,{}", common::base64(&bin)) });
        d["bufferViews"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "buffer": 0, "byteOffset": image_at, "byteLength": png.len() }));
        d["images"] = json!([{ "bufferView": 3 }]);
        d["textures"] = json!([{ "source": 0 }]);
        d["materials"] =
            json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
    });
    let path = write(dir.path(), "nomime.gltf", json);
    let m = dermis::scene::load_model(&path, &Default::default()).unwrap();
    let albedo = m.materials[m.primitives[0].material]
        .albedo
        .as_ref()
        .expect("the image loaded");
    assert_eq!((albedo.width, albedo.height), (4, 4));
    warns(&model(&path), &[]);
}

// ---------------------------------------------------------------- files that are not files

#[test]
fn devices_and_fifos_are_refused_instead_of_read_forever() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.obj");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if made {
        fails(&model(&fifo), &fifo, &["not a regular file"]);
    }
    fails(
        &[os("--profile"), os("/dev/zero")],
        Path::new("/dev/zero"),
        &["not a regular file"],
    );
    fails(
        &[os("--scene"), os("/dev/zero")],
        Path::new("/dev/zero"),
        &["not a regular file"],
    );
    // A glTF buffer pointing at a device.
    let path = write(
        dir.path(),
        "zero.gltf",
        gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |d| {
            d["buffers"][0]["uri"] = json!("file:///dev/zero")
        }),
    );
    fails(
        &model(&path),
        &path,
        &["cannot load buffer 0", "/dev/zero", "not a regular file"],
    );
    let path = write(
        dir.path(),
        "web.gltf",
        gltf(&QUAD, &QUAD_UV, &QUAD_INDICES, |d| {
            d["buffers"][0]["uri"] = json!("https://example.com/a.bin")
        }),
    );
    fails(&model(&path), &path, &["only files beside the model"]);
}

// ---------------------------------------------------------------- profiles and scene files

#[test]
fn profile_with_nan_or_infinite_weight_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    for (name, weight, channel) in [
        ("nan.toml", "[0.5, nan, 0.5]", "green"),
        ("inf.toml", "[inf, 0.5, 0.5]", "red"),
    ] {
        let text =
            format!("name = \"bad\"\n\n[[gaussian]]\nvariance_mm2 = 0.1\nweight = {weight}\n");
        let path = write(dir.path(), name, text);
        fails(
            &[os("--profile"), path.as_os_str()],
            &path,
            &["line 5", &format!("weight {channel}"), "finite"],
        );
    }
}

#[test]
fn scene_file_with_unknown_keys_names_the_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    for (text, key, line) in [
        ("modle = \"head.glb\"\n", "modle", 1),
        (
            "mm_per_unit = 1.0\n[camera]\neye = [0.0, 0.0, 3.0]\nfocus = [0.0, 0.0, 0.0]\n",
            "focus",
            4,
        ),
        (
            "[[light]]\nkind = \"directional\"\nfrom = [0.0, 0.0, 1.0]\nbrightness = 2.0\n",
            "brightness",
            4,
        ),
    ] {
        let path = write(dir.path(), "scene.toml", text);
        let err = fails(
            &[os("--scene"), path.as_os_str()],
            &path,
            &[&format!("unknown field `{key}`"), "expected"],
        );
        assert!(err.contains(&format!("scene.toml:{line}")), "{err}");
    }
}

#[test]
fn profile_and_scene_file_that_are_not_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "latin1.toml", b"name = \"t\xeate\"\n");
    fails(
        &[os("--profile"), path.as_os_str()],
        &path,
        &["line 1", "not UTF-8"],
    );
    let path = write(
        dir.path(),
        "scene.toml",
        b"mm_per_unit = 1.0\nmodel = \"t\xeate.obj\"\n",
    );
    fails(
        &[os("--scene"), path.as_os_str()],
        &path,
        &["scene.toml:2", "not UTF-8", "--model"],
    );
}

// ---------------------------------------------------------------- paths that are not UTF-8

#[cfg(unix)]
fn non_utf8(name: &[u8]) -> OsString {
    use std::os::unix::ffi::OsStringExt;
    OsString::from_vec(name.to_vec())
}

#[cfg(unix)]
#[test]
fn paths_that_are_not_utf8_work_and_are_named_lossily() {
    let dir = tempfile::tempdir().unwrap();
    // "tête" in Latin-1: not UTF-8.
    let folder = dir.path().join(non_utf8(b"t\xeate"));
    let good = write(
        &folder,
        non_utf8(b"t\xeate.obj"),
        obj_quad(UNIT_UV, "mtllib t\u{ea}te.mtl\nusemtl m\n"),
    );
    write(&folder, "t\u{ea}te.mtl", "newmtl m\nmap_Kd albedo.png\n");
    small_png(&folder.join("albedo.png"));
    let out = folder.join(non_utf8(b"sortie-\xe9.png"));
    let o = dermis()
        .arg("render")
        .arg("--out")
        .arg(&out)
        .args(TINY)
        .arg("--model")
        .arg(&good)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("warning:"), "{err}");
    assert!(image::open(&out).is_ok());

    let bad = write(&folder, non_utf8(b"cass\xe9.obj"), "v 0 0 0\nf 1 2 3\n");
    let msg = fails(&model(&bad), &bad, &["invalid OBJ"]);
    assert!(msg.contains("cass\u{FFFD}.obj"), "{msg}");

    let missing = folder.join(non_utf8(b"absent\xff.glb"));
    fails(&model(&missing), &missing, &["file not found"]);
}

// ---------------------------------------------------------------- what the fuzzers found

/// Every file in `tests/corpus/` is an input a fuzz target once crashed on (docs/ROBUSTNESS.md
/// lists them; glTF references to the fuzz folder's files are inlined as data URIs). Models (.glb, .gltf, .obj) go to `--model`, `profile-*.toml` to `--profile`,
/// `scene-*.toml` to `--scene`; each must now give a clean error naming it, or render when its name
/// says `-loads`.
#[test]
fn fuzz_findings_are_answered_cleanly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let option = match path.extension().and_then(|e| e.to_str()) {
            Some("glb" | "gltf" | "obj") => "--model",
            Some("toml") if name.starts_with("profile-") => "--profile",
            Some("toml") if name.starts_with("scene-") => "--scene",
            _ => continue,
        };
        seen += 1;
        let args = [os(option), path.as_os_str()];
        if name.contains("-loads") {
            warns(&args, &[]);
            if option == "--model" {
                // What the fuzz targets assert of a loaded model.
                let m = dermis::scene::load_model(&path, &Default::default()).unwrap();
                for v in m.primitives.iter().flat_map(|p| &p.vertices) {
                    let all = [&v.position[..], &v.normal, &v.tangent, &v.atlas_uv];
                    assert!(
                        all.iter().all(|a| a.iter().all(|x| x.is_finite())),
                        "{name}: {v:?}"
                    );
                }
            }
        } else {
            let err = fails(&args, &path, &[]);
            // The loader's guard turns a dependency's panic into this; the fix must avoid it.
            assert!(!err.contains("parser crashed"), "{err}");
        }
    }
    assert!(seen > 0, "no inputs in {}", dir.display());
}

// ---------------------------------------------------------------- device limits and faults

mod gpu {
    use dermis::gpu::{AdapterChoice, GpuContext};
    use dermis::render::{DebugView, RenderSettings, SkinRenderer};
    use dermis::scene::camera::Camera;
    use dermis::scene::light::Light;
    use dermis::scene::mesh::Texture;
    use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
    use dermis::skin::profile::Profile;

    fn ctx() -> GpuContext {
        super::common::gpu()
    }

    fn tiny() -> RenderSettings {
        RenderSettings {
            width: 64,
            height: 48,
            irradiance_size: 64,
            shadow_size: 64,
            mm_per_unit: HEAD_MM_PER_UNIT,
            ..RenderSettings::default()
        }
    }

    #[test]
    fn a_texture_over_the_device_limit_is_downscaled() {
        let ctx = ctx();
        let tex = Texture {
            name: "wide.png".into(),
            width: 256,
            height: 128,
            rgba8: vec![128; 256 * 128 * 4],
        };
        // As if the device's max_texture_dimension_2d were 64.
        let t = dermis::render::gpu_mesh::upload_texture(&ctx, &tex, true, 64);
        assert_eq!((t.width(), t.height()), (64, 32));
        assert_eq!(t.mip_level_count(), 7);
    }

    #[test]
    fn an_irradiance_size_over_the_device_limit_is_an_error() {
        let ctx = ctx();
        let max = ctx.device.limits().max_texture_dimension_2d;
        let settings = RenderSettings {
            irradiance_size: max * 2,
            ..tiny()
        };
        let model = builtin_head(HeadDetail::default());
        let err = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings)
            .err()
            .expect("refused");
        assert!(
            err.to_string().contains("irradiance_size")
                && err.to_string().contains(&max.to_string()),
            "{err}"
        );
    }

    #[test]
    fn a_lost_device_during_a_headless_render_is_an_error_not_a_panic() {
        let ctx = ctx();
        let model = builtin_head(HeadDetail::default());
        let mut renderer = SkinRenderer::new(&ctx, &model, &Profile::skin(), tiny()).unwrap();
        let (lo, hi) = dermis::render::model_bounds(&model);
        let camera = Camera::framing(lo, hi, 64.0 / 48.0);
        let lights = vec![Light::default_key()];
        renderer
            .render_image(&ctx, &camera, &lights, DebugView::Final)
            .expect("a frame before the loss");
        // What a driver reset or a GPU unplugged does to the device.
        ctx.device.destroy();
        let err = renderer
            .render_image(&ctx, &camera, &lights, DebugView::Final)
            .expect_err("no image from a lost device");
        let msg = err.to_string();
        println!("{msg}");
        assert!(msg.contains("the GPU device was lost"), "{msg}");
        let any: anyhow::Error = err.into();
        assert_eq!(dermis::cli::exit_code(&any), 1);
    }

    /// What the viewer does on a lost device (`viewer::device_loss`), without a window: the loss
    /// is seen, and a new device from the same instance renders the same image.
    #[test]
    fn a_lost_device_is_seen_and_replaced_from_the_same_instance() {
        let ctx = ctx();
        let model = builtin_head(HeadDetail::default());
        let (lo, hi) = dermis::render::model_bounds(&model);
        let camera = Camera::framing(lo, hi, 64.0 / 48.0);
        let lights = vec![Light::default_key()];
        let mut renderer = SkinRenderer::new(&ctx, &model, &Profile::skin(), tiny()).unwrap();
        let before = renderer
            .render_image(&ctx, &camera, &lights, DebugView::Final)
            .expect("a frame before the loss");
        assert_eq!(ctx.device_lost(), None);
        ctx.device.destroy();
        let _ = ctx.wait_idle();
        let reason = ctx.device_lost().expect("the loss is seen");
        assert!(reason.contains("Destroyed"), "{reason}");

        let new = ctx
            .reopen(&AdapterChoice::from_env_or(None), None)
            .expect("a new device");
        assert_eq!(new.device_lost(), None);
        assert_eq!(new.info.name, ctx.info.name);
        let mut renderer = SkinRenderer::new(&new, &model, &Profile::skin(), tiny()).unwrap();
        let after = renderer
            .render_image(&new, &camera, &lights, DebugView::Final)
            .expect("a frame on the new device");
        assert_eq!(before.len(), after.len());
        assert!(before == after, "the new device renders the same image");
    }
}
