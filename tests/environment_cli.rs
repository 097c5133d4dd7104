//! `--env` through the real binary: the white furnace read from the `.exr` output for both
//! methods, the scene file's `[environment]` table, and broken panoramas (a clear message naming
//! the file, a non-zero exit, nothing written).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dermis(args: &[&str]) -> (Output, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_dermis"))
        .env("RUST_BACKTRACE", "0")
        .args(args)
        .output()
        .expect("the dermis binary runs");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{args:?} panicked:\n{stderr}");
    (output, stderr)
}

const SMALL: [&str; 8] = [
    "--width",
    "96",
    "--height",
    "96",
    "--irradiance-size",
    "128",
    "--shadow-size",
    "128",
];

fn write_exr(path: &Path, width: u32, height: u32, f: impl Fn(u32, u32) -> [f32; 3]) {
    let mut img = image::Rgb32FImage::new(width, height);
    for (x, y, p) in img.enumerate_pixels_mut() {
        p.0 = f(x, y);
    }
    image::DynamicImage::ImageRgb32F(img)
        .save_with_format(path, image::ImageFormat::OpenExr)
        .unwrap();
}

fn write_hdr(path: &Path, width: u32, height: u32, value: f32) {
    let img = image::Rgb32FImage::from_pixel(width, height, image::Rgb([value; 3]));
    image::DynamicImage::ImageRgb32F(img)
        .save_with_format(path, image::ImageFormat::Hdr)
        .unwrap();
}

fn read_exr(path: &Path) -> (u32, u32, Vec<[f32; 3]>) {
    let img = image::open(path).expect("an EXR").into_rgb32f();
    let (w, h) = img.dimensions();
    (w, h, img.pixels().map(|p| p.0).collect())
}

/// A UV sphere of radius 20 (mm) as an OBJ with normals and texture coordinates.
fn sphere_obj(path: &Path) {
    let (seg, rings) = (48u32, 24u32);
    let mut s = String::new();
    for j in 0..=rings {
        let v = j as f32 / rings as f32;
        let theta = std::f32::consts::PI * v;
        for i in 0..=seg {
            let u = i as f32 / seg as f32;
            let phi = std::f32::consts::TAU * u;
            let n = [
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            ];
            s += &format!("v {} {} {}\n", 20.0 * n[0], 20.0 * n[1], 20.0 * n[2]);
            s += &format!("vn {} {} {}\n", n[0], n[1], n[2]);
            s += &format!("vt {} {}\n", u, 1.0 - v);
        }
    }
    let id = |i: u32, j: u32| j * (seg + 1) + i + 1;
    for j in 0..rings {
        for i in 0..seg {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if j > 0 {
                s += &format!("f {a}/{a}/{a} {d}/{d}/{d} {b}/{b}/{b}\n");
            }
            if j + 1 < rings {
                s += &format!("f {b}/{b}/{b} {d}/{d}/{d} {c}/{c}/{c}\n");
            }
        }
    }
    std::fs::write(path, s).unwrap();
}

/// `render --model sphere --env sky --method method EXTRA --out out` (an `.exr`) at the small
/// size; the image it wrote.
fn render_sphere(
    sphere: &Path,
    sky: &Path,
    method: &str,
    extra: &[&str],
    out: &Path,
) -> (u32, u32, Vec<[f32; 3]>) {
    let mut args = vec![
        "render",
        "--model",
        sphere.to_str().unwrap(),
        "--env",
        sky.to_str().unwrap(),
        "--method",
        method,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    args.extend(SMALL);
    let (o, err) = dermis(&args);
    assert!(o.status.success(), "{method} {extra:?}: {err}");
    read_exr(out)
}

/// `render --model sphere.obj --env uniform.exr --light none --no-specular --out f.exr`: every
/// pixel of the sphere shows the sky's radiance L within 2%, for both methods.
#[test]
fn white_furnace_read_from_the_exr_output() {
    let dir = tempfile::tempdir().unwrap();
    let (sky, obj) = (dir.path().join("sky.exr"), dir.path().join("sphere.obj"));
    let l = 0.75f32;
    write_exr(&sky, 64, 32, |_, _| [l; 3]);
    sphere_obj(&obj);
    for method in ["tsd", "ssss"] {
        let out = dir.path().join(format!("furnace-{method}.exr"));
        let extra = ["--mm-per-unit", "1", "--light", "none", "--no-specular"];
        let (w, h, px) = render_sphere(&obj, &sky, method, &extra, &out);
        assert_eq!((w, h), (96, 96));
        let sphere: Vec<&[f32; 3]> = px.iter().filter(|p| p[1] > 0.3 * l).collect();
        assert!(
            sphere.len() > 96 * 96 / 4,
            "{method}: {} sphere pixels",
            sphere.len()
        );
        let worst = sphere
            .iter()
            .flat_map(|p| p.iter())
            .map(|v| (v / l - 1.0).abs())
            .fold(0.0f32, f32::max);
        eprintln!("{method}: worst sphere pixel {:.3}% off L", worst * 100.0);
        assert!(worst < 0.02, "{method}: {:.2}% off L", worst * 100.0);
    }
}

/// The scene file's `[environment]` (file relative to the scene file, intensity, rotation) gives
/// the same image as the options, and `--env-intensity 2` doubles a render lit by the sky alone.
#[test]
fn scene_file_environment_table_and_intensity() {
    let dir = tempfile::tempdir().unwrap();
    let sky = dir.path().join("sky.hdr");
    write_hdr(&sky, 64, 32, 0.4);
    std::fs::write(
        dir.path().join("scene.toml"),
        "[environment]\nfile = \"sky.hdr\"\nintensity = 2.0\nrotate_deg = 30.0\n",
    )
    .unwrap();
    let render = |extra: &[&str], name: &str| -> Vec<[f32; 3]> {
        let out = dir.path().join(name);
        let mut args = vec![
            "render",
            "--light",
            "none",
            "--background",
            "0,0,0",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(SMALL);
        args.extend(extra);
        let (o, err) = dermis(&args);
        assert!(o.status.success(), "{extra:?}: {err}");
        read_exr(&out).2
    };
    let scene = dir.path().join("scene.toml");
    let a = render(&["--scene", scene.to_str().unwrap()], "a.exr");
    let s = sky.to_str().unwrap();
    let b = render(
        &["--env", s, "--env-intensity", "2", "--env-rotate", "30"],
        "b.exr",
    );
    let c = render(&["--env", s], "c.exr");
    let mean = |px: &[[f32; 3]]| px.iter().map(|p| p[1] as f64).sum::<f64>() / px.len() as f64;
    assert!(
        (mean(&a) / mean(&b) - 1.0).abs() < 1e-3,
        "{} vs {}",
        mean(&a),
        mean(&b)
    );
    let ratio = mean(&b) / mean(&c);
    assert!(
        (ratio - 2.0).abs() < 0.02,
        "intensity 2 gives {ratio}× the light"
    );
}

struct Failed {
    stderr: String,
}

/// `render --env env --out out` at the small size.
fn render_lit_by(env: &Path, out: &Path) -> (Output, String) {
    let mut args = vec![
        "render",
        "--env",
        env.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(SMALL);
    dermis(&args)
}

/// A render with `--env env` that must fail, naming the file and saying `what`, writing nothing.
fn refused(env: &Path, what: &[&str]) -> Failed {
    let out_dir = tempfile::tempdir().unwrap();
    let (o, err) = render_lit_by(env, &out_dir.path().join("out.png"));
    assert!(
        !o.status.success(),
        "{} was accepted:\n{err}",
        env.display()
    );
    let name = env.file_name().unwrap().to_str().unwrap();
    assert!(
        err.contains(name),
        "the message does not name {name}:\n{err}"
    );
    for w in what {
        assert!(
            err.to_lowercase().contains(&w.to_lowercase()),
            "the message for {name} does not say '{w}':\n{err}"
        );
    }
    assert_eq!(
        std::fs::read_dir(out_dir.path()).unwrap().count(),
        0,
        "{name}: something was written"
    );
    Failed { stderr: err }
}

#[test]
fn broken_panoramas_are_refused_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| -> PathBuf { dir.path().join(name) };

    refused(&p("missing.hdr"), &["cannot read"]);

    std::fs::write(p("notes.hdr"), "these are notes, not a panorama\n").unwrap();
    refused(&p("notes.hdr"), &["not a readable"]);

    write_hdr(&p("whole.hdr"), 64, 32, 0.5);
    let bytes = std::fs::read(p("whole.hdr")).unwrap();
    std::fs::write(p("truncated.hdr"), &bytes[..bytes.len() / 2]).unwrap();
    refused(&p("truncated.hdr"), &["not a readable"]);

    write_hdr(&p("tiny.hdr"), 1, 1, 0.5);
    refused(&p("tiny.hdr"), &["1×1"]);

    std::fs::write(
        p("empty.hdr"),
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 0 +X 0\n",
    )
    .unwrap();
    refused(&p("empty.hdr"), &[]);

    write_exr(&p("nan.exr"), 64, 32, |x, y| {
        if (x, y) == (5, 3) {
            [f32::NAN, 0.0, 0.0]
        } else {
            [0.2; 3]
        }
    });
    let f = refused(&p("nan.exr"), &["not finite", "x=5, y=3"]);
    assert!(f.stderr.contains("1 pixels"), "{}", f.stderr);

    write_exr(&p("inf.exr"), 64, 32, |_, _| [f32::INFINITY, 0.0, 0.0]);
    refused(&p("inf.exr"), &["not finite"]);

    let png = p("photo.hdr");
    image::RgbImage::new(8, 4)
        .save_with_format(&png, image::ImageFormat::Png)
        .unwrap();
    refused(&png, &["Png"]);
}

#[test]
fn a_panorama_that_is_not_2_to_1_is_used_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let square = dir.path().join("square.exr");
    write_exr(&square, 32, 32, |_, _| [0.3; 3]);
    let out = dir.path().join("out.png");
    let (o, err) = render_lit_by(&square, &out);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("warning") && err.contains("not 2:1"), "{err}");
    assert!(out.is_file());
}

#[test]
fn bad_environment_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    for (flag, value, says) in [
        ("--env-intensity", "-1", "--env-intensity"),
        ("--env-intensity", "NaN", "--env-intensity"),
        ("--env-rotate", "inf", "--env-rotate"),
        ("--out", "x.tif", ".png"),
    ] {
        let o_str = if flag == "--out" {
            value.to_string()
        } else {
            out.display().to_string()
        };
        let mut args = vec!["render", "--out", &o_str];
        if flag != "--out" {
            args.extend([flag, value]);
        }
        args.extend(SMALL);
        let (o, err) = dermis(&args);
        assert!(!o.status.success(), "{flag} {value} was accepted");
        assert!(err.contains(says), "{flag} {value}: {err}");
    }
    let (o, err) = dermis(&[
        "render",
        "--light",
        "none",
        "--light",
        "directional from=0,0,1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success() && err.contains("--light none"), "{err}");
    assert!(!out.exists());
}

/// `--background env` shows the sky along each pixel's view ray, turned with `--env-rotate`: a sky
/// red behind the head (−Z, the middle half of the panorama) and blue in front of it; a camera in
/// front looks at the red half, and after half a turn at the blue one. Both methods.
#[test]
fn the_background_is_the_environment_along_the_view_rays() {
    let dir = tempfile::tempdir().unwrap();
    let (sky, obj) = (dir.path().join("sky.exr"), dir.path().join("sphere.obj"));
    write_exr(&sky, 64, 32, |x, _| {
        let u = (x as f32 + 0.5) / 64.0;
        if (0.25..0.75).contains(&u) {
            [0.5, 0.0, 0.0]
        } else {
            [0.0, 0.0, 0.5]
        }
    });
    sphere_obj(&obj);
    for method in ["tsd", "ssss"] {
        for (rotate, want) in [("0", [0.5, 0.0, 0.0]), ("180", [0.0, 0.0, 0.5])] {
            let out = dir.path().join(format!("bg-{method}-{rotate}.exr"));
            let extra = ["--env-rotate", rotate, "--background", "env"];
            let (w, h, px) = render_sphere(&obj, &sky, method, &extra, &out);
            for (x, y) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1), (w / 2, 2)] {
                let p = px[(y * w + x) as usize];
                for c in 0..3 {
                    assert!(
                        (p[c] - want[c]).abs() < 0.01,
                        "{method}, rotated {rotate}: pixel ({x}, {y}) is {p:?}, the sky there is {want:?}"
                    );
                }
            }
        }
    }
}
