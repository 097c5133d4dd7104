//! The command line as a user meets it: the README's render command, help, and every kind of bad
//! input answered with a clear message naming the input, a non-zero exit, no panic and no output
//! file left behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dermis() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dermis"));
    c.env("RUST_BACKTRACE", "0");
    c
}

fn run(args: &[&str]) -> Output {
    dermis()
        .args(args)
        .output()
        .expect("the dermis binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Small and quick on lavapipe.
const SMALL: [&str; 8] = [
    "--width",
    "160",
    "--height",
    "120",
    "--irradiance-size",
    "256",
    "--shadow-size",
    "256",
];

fn samples() -> PathBuf {
    std::env::var_os("DERMIS_GLTF_SAMPLES_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets/gltf-samples")
        })
}

/// Runs `render` with `extra` and an output in a fresh folder, expects failure, and checks the
/// message names `needle`, there is no panic, and no file is left in the folder.
fn assert_render_fails(extra: &[&str], needle: &str, also: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");
    let mut args = vec!["render", "--out", out.to_str().unwrap()];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    let o = run(&args);
    let err = stderr(&o);
    assert!(
        !o.status.success(),
        "render {extra:?} succeeded; stderr:\n{err}"
    );
    assert_ne!(
        o.status.code(),
        Some(101),
        "render {extra:?} panicked:\n{err}"
    );
    assert!(
        !err.contains("panicked"),
        "render {extra:?} panicked:\n{err}"
    );
    assert!(
        err.contains(needle),
        "message does not name {needle:?}:\n{err}"
    );
    assert!(
        err.to_lowercase().contains(&also.to_lowercase()),
        "message does not say {also:?}:\n{err}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(
        left.is_empty(),
        "render {extra:?} left files behind: {left:?}"
    );
    err
}

#[test]
fn render_writes_a_png_of_the_builtin_head() {
    render_writes_a_png_of_the_builtin_head_with(&[]);
}

#[test]
fn render_with_screen_space_scattering_writes_a_png_of_the_builtin_head() {
    render_writes_a_png_of_the_builtin_head_with(&["--method", "ssss"]);
}

fn render_writes_a_png_of_the_builtin_head_with(extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("skin.png");
    let mut args = vec!["render", "--out", out.to_str().unwrap()];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "render failed:\n{}", stderr(&o));
    let img = image::open(&out).expect("a PNG").to_rgba8();
    assert_eq!(img.dimensions(), (160, 120));
    // Skin in the middle: red over green over blue, not the background.
    let p = img.get_pixel(80, 55);
    assert!(
        p[0] > 60 && p[0] > p[1] && p[1] > p[2],
        "centre pixel {p:?} is not skin"
    );
    // Nothing but the PNG is left (no temporary file).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// `--passes-sheet`: every intermediate tiled four to a row at a quarter of the image size, for
/// both methods; the Gaussians are different images, the first narrower than the last.
#[test]
fn passes_sheet_tiles_every_intermediate_for_both_methods() {
    for method in ["tsd", "ssss"] {
        let dir = tempfile::tempdir().unwrap();
        let (out, sheet) = (dir.path().join("x.png"), dir.path().join("sheet.png"));
        let o = run(&[
            "render",
            "--out",
            out.to_str().unwrap(),
            "--passes-sheet",
            sheet.to_str().unwrap(),
            "--method",
            method,
            "--width",
            "320",
            "--height",
            "180",
            "--irradiance-size",
            "256",
            "--shadow-size",
            "256",
        ]);
        let err = stderr(&o);
        assert!(o.status.success(), "{method}: {err}");
        assert!(
            err.contains("gaussian:6") && err.contains("transmitted"),
            "{err}"
        );
        let img = image::open(&sheet).expect("a PNG").to_rgba8();
        // 14 views (final, irradiance, stretch, 6 Gaussians, diffuse, specular, thickness,
        // transmitted, occlusion) in 4 columns of 80×45 tiles.
        assert_eq!(img.dimensions(), (320, 180), "{method}");
        let tile = |i: u32| -> Vec<u8> {
            let (x0, y0) = ((i % 4) * 80, (i / 4) * 45);
            let mut texels = Vec::new();
            for y in y0..y0 + 45 {
                for x in x0..x0 + 80 {
                    texels.extend_from_slice(&img.get_pixel(x, y).0);
                }
            }
            texels
        };
        let mean = |t: &[u8]| t.iter().map(|&v| v as f64).sum::<f64>() / t.len() as f64;
        let (final_, g1, g6) = (tile(0), tile(3), tile(8));
        assert!(mean(&final_) > 20.0, "{method}: the final tile is dark");
        assert!(
            mean(&g1) > 10.0 && mean(&g6) > 10.0,
            "{method}: a Gaussian tile is dark"
        );
        assert_ne!(g1, g6, "{method}: Gaussian 1 and 6 are the same image");
    }
}

#[test]
fn render_does_not_overwrite_its_default_output_silently() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("dermis.png"), b"keep me").unwrap();
    let mut args = vec!["render"];
    args.extend_from_slice(&SMALL);
    let o = dermis()
        .args(&args)
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--out dermis.png"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.path().join("dermis.png")).unwrap(),
        b"keep me"
    );
}

#[test]
fn help_explains_the_commands_and_options() {
    let o = run(&["--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for cmd in ["render", "adapters", "profile", "lut", "measure-profile"] {
        assert!(text.contains(cmd), "--help does not mention {cmd}:\n{text}");
    }
    let o = run(&["render", "--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for opt in [
        "--out",
        "--model",
        "--albedo",
        "--normal-map",
        "--specular-map",
        "--flip-v",
        "--mm-per-unit",
        "--light",
        "--camera",
        "--scene",
        "--width",
        "--height",
        "--adapter",
        "--profile",
        "--mix",
        "--roughness",
        "--rho-s",
        "--irradiance-size",
        "--no-sss",
        "--no-stretch",
        "--no-specular",
        "--debug-view",
        "--passes-sheet",
        "--method",
    ] {
        assert!(text.contains(opt), "render --help does not mention {opt}");
    }
}

#[test]
fn adapters_lists_at_least_one() {
    let o = run(&["adapters"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!o.stdout.is_empty());
}

#[test]
fn no_adapter_says_how_to_get_one_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = dermis()
        .args(["render", "--out", out.to_str().unwrap()])
        .args(SMALL)
        .env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "stderr:\n{err}");
    assert!(
        err.contains("no GPU adapter") && err.contains("lavapipe"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn unknown_adapter_name_lists_the_available_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = dermis()
        .args([
            "render",
            "--out",
            out.to_str().unwrap(),
            "--adapter",
            "no-such-gpu-xyz",
        ])
        .args(SMALL)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no-such-gpu-xyz"));
}

#[test]
fn missing_model_file() {
    assert_render_fails(
        &["--model", "/nonexistent/head.glb"],
        "/nonexistent/head.glb",
        "not found",
    );
}

#[test]
fn a_file_that_is_not_gltf() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("head.glb");
    std::fs::write(&path, b"this is not a model").unwrap();
    assert_render_fails(
        &["--model", path.to_str().unwrap()],
        path.to_str().unwrap(),
        "not a model format",
    );
    let path = dir.path().join("head.gltf");
    std::fs::write(&path, b"{ not json").unwrap();
    assert_render_fails(
        &["--model", path.to_str().unwrap()],
        path.to_str().unwrap(),
        "invalid glTF",
    );
}

#[test]
fn a_truncated_glb() {
    let source = samples().join("Duck/glTF-Binary/Duck.glb");
    let bytes = std::fs::read(&source).unwrap_or_else(|e| panic!("{}: {e}", source.display()));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("truncated.glb");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    assert_render_fails(
        &["--model", path.to_str().unwrap()],
        path.to_str().unwrap(),
        "invalid glTF",
    );
}

#[test]
fn a_mesh_without_uvs_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-uvs.obj");
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n",
    )
    .unwrap();
    let err = assert_render_fails(
        &["--model", path.to_str().unwrap()],
        path.to_str().unwrap(),
        "UV",
    );
    assert!(
        err.contains("texture-space diffusion needs a UV atlas"),
        "{err}"
    );
}

#[test]
fn an_unwritable_output_path() {
    let o = run(&[
        "render",
        "--out",
        "/nonexistent-folder/skin.png",
        "--width",
        "64",
        "--height",
        "64",
    ]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("/nonexistent-folder/skin.png"), "{err}");
    assert!(!Path::new("/nonexistent-folder").exists());
}

#[test]
fn an_output_path_that_is_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "render",
        "--out",
        dir.path().to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "64",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("is a folder"), "{}", stderr(&o));
}

#[test]
fn a_missing_texture_and_a_bad_profile_are_named() {
    let model = samples().join("Duck/glTF-Binary/Duck.glb");
    assert_render_fails(
        &[
            "--model",
            model.to_str().unwrap(),
            "--albedo",
            "/nonexistent/albedo.png",
        ],
        "/nonexistent/albedo.png",
        "",
    );
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("bad.toml");
    std::fs::write(
        &profile,
        "name = \"bad\"\n[[gaussian]]\nvariance_mm2 = nan\nweight = [1.0, 1.0, 1.0]\n",
    )
    .unwrap();
    let out = dir.path().join("out.png");
    let o = dermis()
        .args([
            "render",
            "--out",
            out.to_str().unwrap(),
            "--profile",
            profile.to_str().unwrap(),
        ])
        .args(SMALL)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("bad.toml") && err.contains("line 3"), "{err}");
    assert!(!out.exists());
}

#[test]
fn bad_option_values_are_explained() {
    for (args, needle) in [
        (vec!["--mix", "1.5"], "--mix"),
        (vec!["--debug-view", "nonsense"], "debug view"),
        (vec!["--light", "directional from=a,b,c"], "--light"),
        (vec!["--debug-view", "gaussian:9"], "gaussian:9"),
        (vec!["--method", "texture"], "ssss"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.png");
        let o = dermis()
            .args(["render", "--out", out.to_str().unwrap()])
            .args(SMALL)
            .args(&args)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: message does not mention {needle:?}:\n{err}"
        );
        assert!(!out.exists());
    }
}

#[test]
fn measure_profile_writes_the_csv_header_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("profile.csv");
    let o = run(&[
        "measure-profile",
        "--size",
        "256",
        "--mm-per-texel",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("r_mm,red,green,blue,analytic_red,analytic_green,analytic_blue")
    );
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(first.len(), 7);
    assert!(text.lines().count() > 100);
}

#[test]
fn a_scene_file_sets_camera_and_lights_and_the_command_line_wins() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    // A red light from the front and no environment: the head turns red.
    std::fs::write(
        &scene,
        "[camera]\neye = [0.0, 0.2, 4.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 30.0\n\
         [[light]]\nkind = \"directional\"\nfrom = [0.0, 0.0, 1.0]\ncolor = [1.0, 0.0, 0.0]\nintensity = 3.0\n\
         [environment]\nfile = \"none\"\n",
    )
    .unwrap();
    let out = dir.path().join("red.png");
    let o = dermis()
        .args([
            "render",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(SMALL)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgba8();
    let p = img.get_pixel(80, 60);
    assert!(
        p[0] as u32 > 3 * p[1].max(1) as u32 / 2 && p[0] > 80,
        "centre {p:?} is not lit red"
    );
    // --light replaces the file's lights: white light, skin colour again.
    let out2 = dir.path().join("white.png");
    let o = dermis()
        .args([
            "render",
            "--scene",
            scene.to_str().unwrap(),
            "--light",
            "directional from=0,0,1 intensity=3",
        ])
        .args(["--out", out2.to_str().unwrap()])
        .args(SMALL)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let q = *image::open(&out2).unwrap().to_rgba8().get_pixel(80, 60);
    assert!(
        q[1] > p[1] + 30,
        "the command-line light did not replace the file's: {q:?} vs {p:?}"
    );
}
