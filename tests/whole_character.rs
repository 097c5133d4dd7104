//! Skin beside other materials (issue 19), on the GPU: no skin light on a standard surface, a
//! profile per region, the metallic-roughness BRDF against the CPU, each material's own
//! roughness, alpha masks and blending, and `--albedo` on the scan rendering the map's own colours.

mod common;

use std::sync::Arc;

use dermis::gpu::readback::read_texture_f32;
use dermis::measure::profile::{MeasureOptions, measure_profile_regions};
use dermis::render::{DebugView, RenderSettings, ScatterMethod, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::{Light, LightKind};
use dermis::scene::mesh::{AlphaMode, Material, Model, Primitive, Texture};
use dermis::scene::procedural::flat_patch;
use dermis::skin::profile::{Gaussian, Profile};
use glam::Vec3;

const SIZE: u32 = 320;

/// A flat patch (mm, facing +Z) of side `size` moved by `offset`, drawn with material `material`.
fn piece(size: f32, offset: Vec3, material: usize) -> Primitive {
    let mut p = flat_patch(size, 8, 1.0).primitives.remove(0);
    for v in &mut p.vertices {
        v.position = (Vec3::from(v.position) + offset).into();
    }
    p.material = material;
    p
}

fn model(primitives: Vec<Primitive>, materials: Vec<Material>) -> Model {
    let mut m = Model {
        name: "test-scene".into(),
        primitives,
        materials,
        mm_per_unit: Some(1.0),
        ..Model::default()
    };
    m.finalize();
    m
}

fn standard(name: &str, base: [f32; 3], roughness: f32, metallic: f32) -> Material {
    Material {
        name: name.into(),
        base_color: [base[0], base[1], base[2], 1.0],
        skin: false,
        perceptual_roughness: roughness,
        metallic,
        ..Material::default()
    }
}

fn skin(name: &str, base: [f32; 3]) -> Material {
    Material {
        name: name.into(),
        base_color: [base[0], base[1], base[2], 1.0],
        ..Material::default()
    }
}

fn settings(method: ScatterMethod) -> RenderSettings {
    RenderSettings {
        width: SIZE,
        height: SIZE,
        irradiance_size: 256,
        shadow_size: 1024,
        mm_per_unit: 1.0,
        ambient_sky: [0.0; 3],
        ambient_ground: [0.0; 3],
        background: [0.0; 3],
        tsm: false,
        method,
        ..RenderSettings::default()
    }
}

fn directional(from: Vec3, intensity: f32) -> Light {
    Light {
        kind: LightKind::Directional { from },
        color: [1.0; 3],
        intensity,
        casts_shadow: true,
    }
}

/// Renders and reads back the linear HDR image (RGBA f32 per pixel).
fn render_hdr(
    ctx: &dermis::gpu::GpuContext,
    renderer: &mut SkinRenderer,
    camera: &Camera,
    lights: &[Light],
    view: DebugView,
) -> Vec<f32> {
    renderer.render_image(ctx, camera, lights, view).unwrap();
    let (hdr, channels) = read_texture_f32(ctx, renderer.hdr_texture()).unwrap();
    assert_eq!(channels, 4);
    hdr
}

/// The pixel (column, row) whose centre the world point `p` projects to.
fn pixel_of(camera: &Camera, p: Vec3) -> (u32, u32) {
    let clip = camera.view_projection(1.0) * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let x = ((ndc.x * 0.5 + 0.5) * SIZE as f32).floor();
    let y = ((0.5 - ndc.y * 0.5) * SIZE as f32).floor();
    (x as u32, y as u32)
}

fn rgb(hdr: &[f32], (x, y): (u32, u32)) -> [f32; 3] {
    let k = 4 * (y * SIZE + x) as usize;
    [hdr[k], hdr[k + 1], hdr[k + 2]]
}

/// The world point on the plane z = `z` under pixel centre (x, y).
fn on_plane(camera: &Camera, (x, y): (u32, u32), z: f32) -> Vec3 {
    let inv = camera.view_projection(1.0).inverse();
    let ndc = glam::Vec2::new(
        (x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0,
        1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0,
    );
    let a = inv.project_point3(ndc.extend(0.0));
    let b = inv.project_point3(ndc.extend(1.0));
    let t = (z - a.z) / (b.z - a.z);
    a + (b - a) * t
}

const ALBEDO: [f32; 3] = [0.8, 0.4, 0.3];

/// A skin patch and a standard patch side by side (x < 0 and x > 0), an opaque plate above
/// them (out of the camera's view) whose shadow covers y > 0 of both: across the standard patch's
/// shadow edge the colour stays the albedo's (R/G within 1%), across the skin's red light
/// scatters into the shadow.
#[test]
fn no_skin_light_reaches_a_standard_surface_across_its_shadow_edge() {
    let ctx = common::gpu();
    let scene = model(
        vec![
            piece(20.0, Vec3::new(-12.0, 0.0, 0.0), 0),
            piece(20.0, Vec3::new(12.0, 0.0, 0.0), 1),
            piece(60.0, Vec3::new(0.0, 70.0, 40.0), 2),
        ],
        vec![
            skin("skin", ALBEDO),
            standard("cloth", ALBEDO, 0.6, 0.0),
            standard("plate", [0.5; 3], 0.6, 0.0),
        ],
    );
    assert!(scene.scatters(&scene.primitives[0]) && !scene.scatters(&scene.primitives[1]));
    // Light along (0, 1, 1): the plate at z = 40 over y ∈ [40, 100] shades y ∈ [0, 60] of z = 0.
    let light = directional(Vec3::new(0.0, 1.0, 1.0), 1.0);
    let camera = Camera {
        eye: Vec3::new(0.0, -300.0, 300.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 9.0,
        near: 100.0,
        far: 1000.0,
    };
    let ratio = ALBEDO[0] / ALBEDO[1];
    for method in ScatterMethod::ALL {
        let mut s = settings(method);
        s.specular = false;
        let mut renderer = SkinRenderer::new(&ctx, &scene, &Profile::skin(), s).unwrap();
        let hdr = render_hdr(
            &ctx,
            &mut renderer,
            &camera,
            &[light.clone()],
            DebugView::Final,
        );
        let line = |x: f32| -> Vec<(f32, [f32; 3])> {
            (0..=160)
                .map(|k| {
                    let y = -8.0 + 0.1 * k as f32;
                    (y, rgb(&hdr, pixel_of(&camera, Vec3::new(x, y, 0.0))))
                })
                .collect()
        };
        let lit_green = |samples: &[(f32, [f32; 3])]| {
            let lit: Vec<f32> = samples
                .iter()
                .filter(|(y, _)| *y < -4.0)
                .map(|(_, c)| c[1])
                .collect();
            lit.iter().sum::<f32>() / lit.len() as f32
        };
        // The standard surface: every sample in the penumbra keeps the albedo's colour.
        let cloth = line(12.0);
        let g_lit = lit_green(&cloth);
        assert!(g_lit > 0.1, "{method}: the cloth is lit ({g_lit})");
        let penumbra: Vec<f32> = cloth
            .iter()
            .filter(|(_, c)| c[1] > 0.05 * g_lit && c[1] < 0.95 * g_lit)
            .map(|(_, c)| c[0] / c[1])
            .collect();
        assert!(penumbra.len() >= 3, "{method}: a penumbra to look at");
        let worst = penumbra
            .iter()
            .map(|r| (r / ratio - 1.0).abs())
            .fold(0.0f32, f32::max);
        eprintln!(
            "{method}: cloth R/G over {} penumbra samples within {:.4} of the albedo's",
            penumbra.len(),
            worst
        );
        assert!(
            worst < 0.01,
            "{method}: cloth R/G off the albedo's by {worst}"
        );
        // The skin: in its penumbra and shadow red arrives from the lit side.
        let skin_line = line(-12.0);
        let s_lit = lit_green(&skin_line);
        let bled = skin_line
            .iter()
            .filter(|(y, c)| *y > 0.0 && c[1] < 0.5 * s_lit && c[1] > 1e-4)
            .map(|(_, c)| c[0] / c[1] / ratio)
            .fold(0.0f32, f32::max);
        eprintln!("{method}: skin R/G in its shadow up to {bled:.2}× the albedo's");
        assert!(
            bled > 1.5,
            "{method}: no red scattered into the skin's shadow ({bled})"
        );
    }
}

/// Skin's variances with more of the light kept near the entry point (a lips-like profile):
/// another profile on the same chain.
fn lips() -> Profile {
    let w = [
        [0.40, 0.52, 0.66],
        [0.20, 0.30, 0.30],
        [0.15, 0.15, 0.04],
        [0.12, 0.03, 0.0],
        [0.10, 0.0, 0.0],
        [0.03, 0.0, 0.0],
    ];
    Profile {
        name: "lips".into(),
        gaussians: Profile::skin()
            .gaussians
            .iter()
            .zip(w)
            .map(|(g, weight)| Gaussian {
                variance_mm2: g.variance_mm2,
                weight,
            })
            .collect(),
    }
}

/// One patch, a profile map giving its left half skin and its right half the lips profile: each
/// half spreads an impulse by its own profile, in both methods.
#[test]
fn a_profile_map_gives_each_region_its_own_profile() {
    let ctx = common::gpu();
    let (skin, lips) = (Profile::skin(), lips());
    for method in ScatterMethod::ALL {
        let opts = MeasureOptions {
            method,
            size: 384,
            mm_per_texel: 0.05,
            ..MeasureOptions::default()
        };
        let [a, b] = measure_profile_regions(&ctx, &skin, [&skin, &lips], &opts).unwrap();
        let r_max = 0.8 * 96.0 * 0.05;
        for (m, p) in [(&a, &skin), (&b, &lips)] {
            let err = m.energy_weighted_error(0.1, r_max);
            eprintln!(
                "{method}, region {}: error {err:?} (r ≤ {r_max} mm)",
                p.name
            );
            assert!(
                err.iter().all(|&e| e < 0.03),
                "{method}, {}: {err:?}",
                p.name
            );
        }
        // And they differ: each against the other's profile is far off.
        let mut swapped = a.clone();
        for row in &mut swapped.rows {
            row.analytic = lips.eval(row.r_mm);
        }
        let cross = swapped.energy_weighted_error(0.1, r_max);
        assert!(cross.iter().any(|&e| e > 0.1), "{method}: {cross:?}");
    }
}

/// The metallic-roughness BRDF on the GPU against `dermis::standard` at pixels of a flat patch,
/// for a dielectric and a partly metallic surface, within 1%.
#[test]
fn the_standard_brdf_matches_the_cpu_formulas() {
    let ctx = common::gpu();
    let camera = Camera {
        eye: Vec3::new(20.0, -30.0, 120.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 30.0,
        near: 10.0,
        far: 1000.0,
    };
    let from = Vec3::new(-0.4, 0.5, 1.0);
    let light = directional(from, 2.0);
    for (base, roughness, metallic) in [([0.7, 0.5, 0.3], 0.4, 0.0), ([0.9, 0.6, 0.2], 0.3, 0.6)] {
        let scene = model(
            vec![piece(80.0, Vec3::ZERO, 0)],
            vec![standard("surface", base, roughness, metallic)],
        );
        let mut renderer = SkinRenderer::new(
            &ctx,
            &scene,
            &Profile::skin(),
            settings(ScatterMethod::TextureSpace),
        )
        .unwrap();
        let hdr = render_hdr(
            &ctx,
            &mut renderer,
            &camera,
            &[light.clone()],
            DebugView::Final,
        );
        let surface = dermis::standard::StandardSurface {
            base,
            metallic,
            roughness,
        };
        let mut worst = 0.0f64;
        for y in (40..SIZE - 40).step_by(23) {
            for x in (40..SIZE - 40).step_by(23) {
                let p = on_plane(&camera, (x, y), 0.0);
                let v = (camera.eye - p).normalize();
                let expected =
                    dermis::standard::radiance(&surface, Vec3::Z, from.normalize(), v, [2.0; 3]);
                let got = rgb(&hdr, (x, y));
                for c in 0..3 {
                    let e = (got[c] as f64 - expected[c]).abs() / expected[c];
                    worst = worst.max(e);
                }
            }
        }
        eprintln!("standard BRDF (metallic {metallic}): worst relative error {worst:.4}");
        assert!(worst < 0.01, "metallic {metallic}: {worst}");
    }
}

/// A skin material's own roughness sets its highlight: the specular view of a patch with
/// roughness 0.15 and one with 0.4 against the CPU KSK formula at each pixel (3%), and the
/// highlight's width (pixels above half the peak) grows as the formula says.
#[test]
fn each_materials_roughness_sets_its_highlight() {
    let ctx = common::gpu();
    let camera = Camera {
        eye: Vec3::new(0.0, -120.0, 300.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 40.0,
        near: 10.0,
        far: 2000.0,
    };
    let from = Vec3::new(0.0, 0.4, 1.0).normalize();
    let light = directional(from, 1.0);
    let mut widths = Vec::new();
    for m in [0.15f32, 0.4] {
        let mut mat = skin("skin", [1.0; 3]);
        mat.roughness = Some(m);
        let scene = model(vec![piece(600.0, Vec3::ZERO, 0)], vec![mat]);
        // The setting is neither: the material's own must be what shows.
        let mut s = settings(ScatterMethod::TextureSpace);
        s.roughness = 0.3;
        let mut renderer = SkinRenderer::new(&ctx, &scene, &Profile::skin(), s).unwrap();
        let hdr = render_hdr(
            &ctx,
            &mut renderer,
            &camera,
            &[light.clone()],
            DebugView::Specular,
        );
        let (mut gpu_above, mut cpu_above, mut worst, mut peak) = (0, 0, 0.0f64, 0.0f64);
        let mut samples = Vec::new();
        for y in (20..SIZE - 20).step_by(3) {
            for x in (20..SIZE - 20).step_by(3) {
                let p = on_plane(&camera, (x, y), 0.0);
                let v = (camera.eye - p).normalize().as_dvec3();
                let expected = dermis::skin::brdf::ksk_specular(
                    glam::DVec3::Z,
                    from.as_dvec3(),
                    v,
                    m as f64,
                    0.18,
                    1.0,
                );
                samples.push((rgb(&hdr, (x, y))[1] as f64, expected));
                peak = peak.max(expected);
            }
        }
        for &(got, expected) in &samples {
            if expected > 0.1 * peak {
                worst = worst.max((got - expected).abs() / expected);
            }
            gpu_above += (got > 0.5 * peak) as usize;
            cpu_above += (expected > 0.5 * peak) as usize;
        }
        eprintln!(
            "m {m}: worst {worst:.4} over the highlight, {gpu_above} vs {cpu_above} samples above half the peak"
        );
        assert!(worst < 0.03, "m {m}: {worst}");
        widths.push((gpu_above as f64, cpu_above as f64));
    }
    let (gpu, cpu) = (widths[1].0 / widths[0].0, widths[1].1 / widths[0].1);
    assert!(cpu > 2.0, "the formula's highlight grows ({cpu})");
    assert!(
        (gpu / cpu - 1.0).abs() < 0.05,
        "highlight area ratio {gpu} vs {cpu}"
    );
}

fn checker_card(side: u32, cell: u32, color: [u8; 3]) -> Arc<Texture> {
    let rgba8 = (0..side * side)
        .flat_map(|k| {
            let (x, y) = (k % side / cell, k / side / cell);
            let a = if (x + y) % 2 == 0 { 255 } else { 0 };
            [color[0], color[1], color[2], a]
        })
        .collect();
    Arc::new(Texture {
        name: "checker".into(),
        width: side,
        height: side,
        rgba8,
    })
}

/// A masked card in front of a skin patch shows the skin through its holes and itself elsewhere;
/// two blended cards over the background compose far to near, whatever their order in the model.
#[test]
fn masked_cards_have_holes_and_blended_ones_compose_far_to_near() {
    use dermis::render::{CompositeMode, ShadowMapMode};
    masked_and_blended_cards(CompositeMode::Raster, ShadowMapMode::Raster);
    // The visibility buffer: masked holes write no visibility, blended cards are drawn after the
    // compute shading, and a model of blended cards alone has no opaque draw at all.
    masked_and_blended_cards(CompositeMode::Compute, ShadowMapMode::Raster);
    // The shadow maps rasterised in compute: the mask's holes let the light through there too.
    masked_and_blended_cards(CompositeMode::Raster, ShadowMapMode::Compute);
}

fn masked_and_blended_cards(
    composite: dermis::render::CompositeMode,
    shadow_maps: dermis::render::ShadowMapMode,
) {
    let ctx = common::gpu();
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 200.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 20.0,
        near: 10.0,
        far: 1000.0,
    };
    // From the front: the card's shadow on the skin has the card's holes.
    let light = directional(Vec3::new(0.0, 0.0, 1.0), 1.0);
    // Masked: card at z = 10 with 8 × 8 cells, skin behind at z = 0.
    let mut card = standard("card", [1.0, 1.0, 1.0], 0.8, 0.0);
    card.albedo = Some(checker_card(64, 8, [40, 200, 40]));
    card.alpha = AlphaMode::Mask { cutoff: 0.5 };
    let scene = model(
        vec![
            piece(40.0, Vec3::ZERO, 0),
            piece(30.0, Vec3::new(0.0, 0.0, 10.0), 1),
        ],
        vec![skin("skin", [0.8, 0.3, 0.6]), card],
    );
    let mut s = settings(ScatterMethod::TextureSpace);
    s.specular = false;
    s.shadow_size = 256;
    s.composite = composite;
    s.shadow_maps = shadow_maps;
    let mut renderer = SkinRenderer::new(&ctx, &scene, &Profile::skin(), s.clone()).unwrap();
    assert_eq!(
        renderer.composite_in_compute(),
        composite == dermis::render::CompositeMode::Compute
    );
    let hdr = render_hdr(&ctx, &mut renderer, &camera, &[light], DebugView::Final);
    // Cell centres: (i + 0.5) / 8 of the card's 30 mm, from its top-left (u right, v down).
    let (mut holes, mut solid) = (0, 0);
    for j in 1..7 {
        for i in 1..7 {
            let x = -15.0 + 30.0 * (i as f32 + 0.5) / 8.0;
            let y = 15.0 - 30.0 * (j as f32 + 0.5) / 8.0;
            let c = rgb(&hdr, pixel_of(&camera, Vec3::new(x, y, 10.0)));
            if (i + j) % 2 == 0 {
                // The card: green over red.
                assert!(
                    c[1] > c[0],
                    "{composite}: cell ({i}, {j}) should be the card: {c:?}"
                );
                solid += 1;
            } else {
                assert!(
                    c[0] > c[1],
                    "{composite}: cell ({i}, {j}) should show the skin: {c:?}"
                );
                holes += 1;
            }
        }
    }
    assert_eq!((holes, solid), (18, 18));
    // Through the holes the skin is lit (the light comes through them too): at least half of
    // what it gets where no card is in the way.
    let open = rgb(&hdr, pixel_of(&camera, Vec3::new(18.0, 18.0, 0.0)));
    for j in [1, 3, 5] {
        let (i, j) = (2, j);
        let x = -15.0 + 30.0 * (i as f32 + 0.5) / 8.0;
        let y = 15.0 - 30.0 * (j as f32 + 0.5) / 8.0;
        let c = rgb(&hdr, pixel_of(&camera, Vec3::new(x, y, 10.0)));
        assert!(
            c[0] > 0.5 * open[0],
            "{shadow_maps} shadow maps: hole ({i}, {j}) is in the card's shadow: {c:?} vs {open:?}"
        );
    }

    // Blended: a red card (alpha 0.5) at z = 20 in front of a blue one (alpha 0.5) at z = 10, over
    // the black background, unlit but emissive (radiance 1 in their colour), in both orders in the
    // model: far to near gives 0.5·red + 0.25·blue wherever both cover.
    let card = |name: &str, rgb: [f32; 3]| {
        let mut m = standard(name, [0.0; 3], 1.0, 0.0);
        m.base_color[3] = 0.5;
        m.emissive = rgb;
        m.alpha = AlphaMode::Blend;
        m
    };
    for red_first in [true, false] {
        let (red, blue) = (
            piece(20.0, Vec3::new(0.0, 0.0, 20.0), 0),
            piece(20.0, Vec3::new(5.0, 0.0, 10.0), 1),
        );
        let primitives = if red_first {
            vec![red, blue]
        } else {
            vec![blue, red]
        };
        let mut materials = vec![card("red", [1.0, 0.0, 0.0]), card("blue", [0.0, 0.0, 1.0])];
        if !red_first {
            materials.swap(0, 1);
        }
        let mut primitives = primitives;
        if !red_first {
            primitives[0].material = 0;
            primitives[1].material = 1;
        }
        let scene = model(primitives, materials);
        let mut renderer = SkinRenderer::new(&ctx, &scene, &Profile::skin(), s.clone()).unwrap();
        let hdr = render_hdr(&ctx, &mut renderer, &camera, &[], DebugView::Final);
        let both = rgb(&hdr, pixel_of(&camera, Vec3::new(2.0, 0.0, 20.0)));
        let blue_only = rgb(&hdr, pixel_of(&camera, Vec3::new(13.0, 0.0, 10.0)));
        eprintln!("red first in the file: {red_first}: both {both:?}, blue alone {blue_only:?}");
        for (got, want) in [(both, [0.5, 0.0, 0.25]), (blue_only, [0.0, 0.0, 0.5])] {
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() < 0.01,
                    "{composite}: red first {red_first}: {got:?} vs {want:?}"
                );
            }
        }
    }
}

/// `--albedo` on the scan renders the map's own colours: with scattering and specular off, the
/// rendered colour over the albedo map's colour at the same texels is the same in red, green and
/// blue within 3% (the glb's placeholder factor (0.665, 0.665, 0.823) made blue 1.24× red).
#[test]
fn albedo_on_the_scan_renders_the_maps_own_colours() {
    use dermis::scene::load::{LoadOptions, load_model};
    let ctx = common::gpu();
    let dir = common::lps_dir();
    let tmp = tempfile::tempdir().unwrap();
    // Three renders under the same light: the map, white, and a map of the texture coordinates
    // (red = u, green = v, 8 bits each, linear values written through the sRGB curve).
    let white = tmp.path().join("white.png");
    image::RgbImage::from_pixel(8, 8, image::Rgb([255, 255, 255]))
        .save(&white)
        .unwrap();
    let ramp = tmp.path().join("uv.png");
    let side = 256u32;
    let encode = |x: f32| -> u8 {
        let s = if x <= 0.0031308 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    image::RgbImage::from_fn(side, side, |x, y| {
        image::Rgb([
            encode((x as f32 + 0.5) / side as f32),
            encode((y as f32 + 0.5) / side as f32),
            encode(1.0),
        ])
    })
    .save(&ramp)
    .unwrap();
    let map_path = dir.join("Map-COL.jpg");
    let map = image::open(&map_path).unwrap().to_rgb8();
    let render = |albedo: &std::path::Path| -> Vec<f32> {
        let opts = LoadOptions {
            flip_v: true,
            albedo: Some(albedo.to_path_buf()),
            ..LoadOptions::default()
        };
        let scan = load_model(&dir.join("LeePerrySmith.glb"), &opts).unwrap();
        let mut s = settings(ScatterMethod::TextureSpace);
        s.sss = false;
        s.specular = false;
        s.mm_per_unit = common::LPS_MM_PER_UNIT;
        let (min, max) = dermis::render::model_bounds(&scan);
        let camera = Camera::framing(min, max, 1.0);
        let mut renderer = SkinRenderer::new(&ctx, &scan, &Profile::skin(), s).unwrap();
        let light = directional(camera.eye - camera.target, 1.0);
        render_hdr(&ctx, &mut renderer, &camera, &[light], DebugView::Final)
    };
    let with_map = render(&map_path);
    let with_white = render(&white);
    let with_uv = render(&ramp);
    let srgb_decode = |c: u8| {
        let c = c as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let (mut rendered, mut mapped, mut n) = ([0.0f64; 3], [0.0f64; 3], 0);
    for k in 0..(SIZE * SIZE) as usize {
        let w = &with_white[4 * k..4 * k + 3];
        // Lit skin only: the white render's radiance is the light there.
        if w[1] < 0.3 || with_white[4 * k + 3] < 1.0 {
            continue;
        }
        let (u, v) = (with_uv[4 * k] / w[0], with_uv[4 * k + 1] / w[1]);
        if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
            continue;
        }
        let texel = map.get_pixel(
            ((u * map.width() as f32) as u32).min(map.width() - 1),
            ((v * map.height() as f32) as u32).min(map.height() - 1),
        );
        for c in 0..3 {
            rendered[c] += (with_map[4 * k + c] / w[c]) as f64;
            mapped[c] += srgb_decode(texel[c]) as f64;
        }
        n += 1;
    }
    assert!(n > 2000, "lit skin pixels: {n}");
    let ratio: Vec<f64> = (0..3).map(|c| rendered[c] / mapped[c]).collect();
    eprintln!("rendered / map per channel over {n} pixels: {ratio:?}");
    for c in [0, 2] {
        assert!(
            (ratio[c] / ratio[1] - 1.0).abs() < 0.03,
            "channel {c}: {ratio:?} (the placeholder factor would give blue 1.24× red)"
        );
    }
}
