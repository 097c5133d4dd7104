//! Skinning and morphing on the GPU (render/deform.wgsl) against the CPU's glTF formulas
//! (scene::animation::Rig::deform), vertex by vertex, for every shared sample with a skin or
//! morph targets and for the built-in head's expressions: positions within 1e-4 of the model's
//! size, normals and tangents within 1e-3 (unit vectors), at several moments of each clip.
//! Then the mesh that moved is what the frame draws: the atlas made from it differs from the
//! rest pose's where it moved.

mod common;

use dermis::gpu::GpuContext;
use dermis::render::{RenderSettings, SkinRenderer};
use dermis::scene::animation::Pose;
use dermis::scene::mesh::{Model, Vertex};
use dermis::skin::profile::Profile;

fn small_settings(model: &Model) -> RenderSettings {
    RenderSettings {
        width: 64,
        height: 64,
        irradiance_size: 128,
        shadow_size: 128,
        mm_per_unit: model.mm_per_unit.unwrap_or(1000.0),
        ..RenderSettings::default()
    }
}

/// Puts the renderer in `pose`, draws one frame and reads the drawn vertices back.
fn gpu_vertices(
    ctx: &GpuContext,
    renderer: &mut SkinRenderer,
    model: &Model,
    pose: &Pose,
) -> Vec<Vertex> {
    assert!(
        renderer.set_pose(ctx, pose),
        "{}: nothing moves",
        model.name
    );
    let (lo, hi) = dermis::render::model_bounds(model);
    let camera = dermis::scene::camera::Camera::framing(lo, hi, 1.0);
    renderer
        .render_image(ctx, &camera, &[], dermis::render::DebugView::Final)
        .expect("a frame");
    let bytes =
        dermis::gpu::readback::read_buffer(ctx, renderer.vertex_buffer()).expect("readback");
    bytemuck::pod_collect_to_vec(&bytes)
}

fn extent(model: &Model) -> f32 {
    let (lo, hi) = dermis::render::model_bounds(model);
    (hi - lo).length()
}

/// The largest position error (relative to the model's size) and normal / tangent error over the
/// moving primitives, GPU against CPU, and how far the GPU's vertices moved from the drawn rest
/// pose (relative to the size).
fn compare(model: &Model, pose: &Pose, gpu: &[Vertex]) -> (f32, f32, f32, f32) {
    let rig = model.rig.as_deref().unwrap();
    let size = extent(model).max(1e-6);
    let (mut dp, mut dn, mut dt, mut moved) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    let mut base = 0usize;
    for (i, p) in model.primitives.iter().enumerate() {
        let cpu = rig.deform(i, pose);
        if !cpu.is_empty() {
            assert_eq!(cpu.len(), p.vertices.len());
            let drawn = &gpu[base..base + cpu.len()];
            for ((c, g), r) in cpu.iter().zip(drawn).zip(&p.vertices) {
                let d = |a: &[f32], b: &[f32]| {
                    a.iter()
                        .zip(b)
                        .map(|(x, y)| (x - y) * (x - y))
                        .sum::<f32>()
                        .sqrt()
                };
                moved = moved.max(d(&g.position, &r.position) / size);
                dp = dp.max(d(&c.position, &g.position) / size);
                dn = dn.max(d(&c.normal, &g.normal));
                dt = dt.max(d(&c.tangent, &g.tangent));
                assert_eq!(c.uv, g.uv);
                assert_eq!(c.atlas_uv, g.atlas_uv);
            }
        }
        base += p.vertices.len();
    }
    (dp, dn, dt, moved)
}

fn check_model(ctx: &GpuContext, name: &str, model: &Model, poses: &[(String, Pose)]) {
    let mut renderer =
        SkinRenderer::new(ctx, model, &Profile::skin(), small_settings(model)).expect("renderer");
    let mut moved_most = 0.0f32;
    for (what, pose) in poses {
        let gpu = gpu_vertices(ctx, &mut renderer, model, pose);
        let (dp, dn, dt, moved) = compare(model, pose, &gpu);
        moved_most = moved_most.max(moved);
        eprintln!(
            "{name} {what}: moved {moved:.2e} of the size; position error {dp:.2e}, normal {dn:.2e}, tangent {dt:.2e}"
        );
        assert!(
            dp < 1e-4,
            "{name} {what}: position error {dp:.2e} of the model's size"
        );
        assert!(dn < 1e-3, "{name} {what}: normal error {dn:.2e}");
        assert!(dt < 1e-3, "{name} {what}: tangent error {dt:.2e}");
    }
    // Not a comparison of two copies of the rest pose.
    assert!(
        moved_most > 1e-2,
        "{name}: no pose moved a vertex by more than {moved_most:.2e} of the model's size"
    );
}

/// Poses at five moments of every clip of the model, each morph target at weight 1, and the
/// rest pose.
fn clip_poses(model: &Model) -> Vec<(String, Pose)> {
    let rig = model.rig.as_deref().expect("a rig");
    let mut poses = vec![("rest".to_string(), rig.rest_pose())];
    for (c, clip) in rig.clips.iter().enumerate() {
        for k in 0..5 {
            let t = clip.duration * k as f32 / 4.0 + 0.013;
            let mut pose = rig.rest_pose();
            rig.sample(c, rig.wrap_time(c, t, true), &mut pose);
            poses.push((format!("clip {c} '{}' at {t:.3} s", clip.name), pose));
        }
    }
    for (_, name) in rig.target_names() {
        let mut pose = rig.rest_pose();
        rig.set_morph(&mut pose, name, 1.0).unwrap();
        poses.push((format!("{name}=1"), pose));
    }
    poses
}

#[test]
fn skinning_and_morphing_on_the_gpu_match_the_gltf_formulas() {
    let ctx = common::gpu();
    for rel in [
        "SimpleSkin/glTF/SimpleSkin.gltf",
        "RiggedSimple/glTF-Binary/RiggedSimple.glb",
        "RiggedFigure/glTF-Binary/RiggedFigure.glb",
        "CesiumMan/glTF-Binary/CesiumMan.glb",
        "SimpleMorph/glTF/SimpleMorph.gltf",
        "AnimatedMorphCube/glTF-Binary/AnimatedMorphCube.glb",
        "MorphPrimitivesTest/glTF-Binary/MorphPrimitivesTest.glb",
    ] {
        let model = common::load_gltf_sample(rel);
        assert!(
            model.rig.is_some(),
            "{rel}: loaded without its skin or morph targets"
        );
        check_model(&ctx, rel, &model, &clip_poses(&model));
    }
}

#[test]
fn the_builtin_heads_expressions_on_the_gpu_match_the_cpu() {
    let ctx = common::gpu();
    let model =
        dermis::scene::procedural::builtin_head(dermis::scene::procedural::HeadDetail::COARSE);
    let rig = model
        .rig
        .as_deref()
        .expect("the built-in head has morph targets");
    let mut poses = clip_poses(&model);
    for (_, name) in rig.target_names() {
        let mut pose = rig.rest_pose();
        rig.set_morph(&mut pose, name, 1.0).unwrap();
        poses.push((format!("{name}=1"), pose));
    }
    check_model(&ctx, "built-in head", &model, &poses);
}

/// The stretch map after the mesh moved is the deformed mesh's: at the texel under each large
/// triangle's centroid, the GPU's mm per texel along u and v equals |∂P/∂u| and |∂P/∂v| of the
/// deformed triangle (its positions against its atlas UVs) within 0.5% (the map is f16), with the
/// built-in head smiling and its jaw open; and there the cheeks and lips have stretched: some
/// triangles' stretch changed by more than 5%.
#[test]
fn the_stretch_map_is_redone_from_the_deformed_mesh() {
    use glam::{Mat2, Vec2, Vec3};
    let ctx = common::gpu();
    let model =
        dermis::scene::procedural::builtin_head(dermis::scene::procedural::HeadDetail::COARSE);
    let rig = model.rig.as_deref().unwrap();
    let settings = RenderSettings {
        irradiance_size: 1024,
        ..small_settings(&model)
    };
    let size = settings.irradiance_size as f32;
    let mm = settings.mm_per_unit;
    let mut renderer = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).unwrap();
    let mut pose = rig.rest_pose();
    rig.set_morph(&mut pose, "smile", 1.0).unwrap();
    rig.set_morph(&mut pose, "jaw_open", 1.0).unwrap();
    gpu_vertices(&ctx, &mut renderer, &model, &pose);
    let (stretch, channels) =
        dermis::gpu::readback::read_texture_f32(&ctx, &renderer.atlas().stretch).unwrap();
    let deformed = rig.deform(0, &pose);
    let rest = &model.primitives[0].vertices;
    let indices = &model.primitives[0].indices;
    // |∂P/∂u|, |∂P/∂v| of a triangle, in mm per texel.
    let jacobian = |v: &[Vertex], t: &[u32]| -> Option<(Vec2, Vec2)> {
        let p = |i: u32| Vec3::from(v[i as usize].position);
        let uv = |i: u32| Vec2::from(v[i as usize].atlas_uv) * size;
        let e = Mat2::from_cols(uv(t[1]) - uv(t[0]), uv(t[2]) - uv(t[0]));
        if e.determinant().abs() < 40.0 {
            return None; // under ~20 texels: its centroid texel may belong to a neighbour
        }
        let inv = e.inverse();
        let (d1, d2) = (p(t[1]) - p(t[0]), p(t[2]) - p(t[0]));
        let du = d1 * inv.x_axis.x + d2 * inv.x_axis.y;
        let dv = d1 * inv.y_axis.x + d2 * inv.y_axis.y;
        let centroid = (uv(t[0]) + uv(t[1]) + uv(t[2])) / 3.0;
        Some((centroid, Vec2::new(du.length(), dv.length()) * mm))
    };
    let (mut checked, mut worst, mut stretched) = (0, 0.0f32, 0);
    for t in indices.chunks_exact(3) {
        let (Some((c, want)), Some((_, before))) = (jacobian(&deformed, t), jacobian(rest, t))
        else {
            continue;
        };
        let (x, y) = (c.x.floor() as usize, c.y.floor() as usize);
        let o = (y * size as usize + x) * channels as usize;
        let got = Vec2::new(stretch[o], stretch[o + 1]);
        let err = ((got - want) / want).abs().max_element();
        worst = worst.max(err);
        checked += 1;
        if ((want - before) / before).abs().max_element() > 0.05 {
            stretched += 1;
        }
    }
    eprintln!(
        "{checked} triangles: worst stretch error {:.3}%, {stretched} stretched by more than 5%",
        worst * 100.0
    );
    assert!(checked > 500, "only {checked} triangles checked");
    assert!(worst < 0.005, "stretch off by {:.3}%", worst * 100.0);
    assert!(
        stretched > 20,
        "only {stretched} triangles stretched by the smile and the jaw"
    );
}
