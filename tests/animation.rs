//! glTF skinning, morph targets and animation on the CPU (scene::animation): sampling against
//! values worked out by hand, deformation against hand calculations and against a second,
//! straight-line implementation of the spec's formulas written here, and broken files.

mod common;

use std::path::{Path, PathBuf};

use dermis::scene::animation::{
    Channel, Clip, Interpolation, Node, Pose, Property, Rig, Trs, wrap_time,
};
use dermis::scene::gltf_loader::load_gltf;
use dermis::scene::mesh::Model;
use dermis::scene::{LoadOptions, load_model};
use glam::{Mat4, Quat, Vec3, Vec4};

fn samples() -> PathBuf {
    let dir = common::shared_assets("DERMIS_GLTF_SAMPLES_DIR", "gltf-samples");
    assert!(
        dir.is_dir(),
        "the Khronos glTF samples folder {} is missing: set DERMIS_GLTF_SAMPLES_DIR or put them in \
         ../shared/assets/gltf-samples",
        dir.display()
    );
    dir
}

fn rig(m: &Model) -> &Rig {
    m.rig.as_deref().expect("the model has a rig")
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

// ---------------------------------------------------------------- sampling

fn one_node_rig(channel: Channel) -> Rig {
    let duration = *channel.times.last().unwrap();
    Rig {
        nodes: vec![Node {
            name: "n".into(),
            parent: None,
            rest: Trs::default(),
            weights: vec![0.0, 0.0],
            target_names: vec!["a".into(), "b".into()],
        }],
        clips: vec![Clip {
            name: "clip".into(),
            channels: vec![channel],
            duration,
        }],
        ..Default::default()
    }
}

fn sampled(rig: &Rig, t: f32) -> Pose {
    let mut pose = rig.rest_pose();
    rig.sample(0, t, &mut pose);
    pose
}

fn translation_channel(interpolation: Interpolation, times: Vec<f32>, values: Vec<f32>) -> Rig {
    one_node_rig(Channel {
        node: 0,
        property: Property::Translation,
        interpolation,
        times,
        values,
    })
}

#[test]
fn step_holds_each_key_until_the_next() {
    let rig = translation_channel(
        Interpolation::Step,
        vec![0.0, 1.0, 2.0],
        vec![0., 0., 0., 1., 2., 3., 4., 5., 6.],
    );
    let at = |t| sampled(&rig, t).local[0].translation;
    assert_eq!(at(0.5), Vec3::ZERO);
    assert_eq!(at(1.0), Vec3::new(1., 2., 3.));
    assert_eq!(at(1.99), Vec3::new(1., 2., 3.));
    assert_eq!(at(2.0), Vec3::new(4., 5., 6.));
    // Clamped outside the keys.
    assert_eq!(at(-1.0), Vec3::ZERO);
    assert_eq!(at(7.0), Vec3::new(4., 5., 6.));
}

#[test]
fn linear_lerps_translation_and_weights_and_clamps() {
    let rig = translation_channel(
        Interpolation::Linear,
        vec![1.0, 2.0, 4.0],
        vec![0., 0., 0., 1., 2., 3., 3., 2., 1.],
    );
    let at = |t| sampled(&rig, t).local[0].translation;
    assert!(close(at(1.5), Vec3::new(0.5, 1.0, 1.5), 1e-6));
    // Second interval is 2 s long: a quarter of it.
    assert!(close(at(2.5), Vec3::new(1.5, 2.0, 2.5), 1e-6));
    assert_eq!(at(0.0), Vec3::ZERO, "before the first key");
    assert_eq!(at(9.0), Vec3::new(3., 2., 1.), "after the last key");

    let rig = one_node_rig(Channel {
        node: 0,
        property: Property::Weights,
        interpolation: Interpolation::Linear,
        times: vec![0.0, 2.0],
        values: vec![0.0, 1.0, 1.0, 0.0],
    });
    let w = sampled(&rig, 0.5).weights[0].clone();
    assert!(
        (w[0] - 0.25).abs() < 1e-6 && (w[1] - 0.75).abs() < 1e-6,
        "{w:?}"
    );
}

#[test]
fn linear_rotation_is_a_shortest_path_slerp() {
    let q90 = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let expected = Quat::from_rotation_y(std::f32::consts::FRAC_PI_4);
    // The second key given as −q: the same rotation; the shorter arc still passes 45°.
    for end in [q90, -q90] {
        let mut values = Quat::IDENTITY.to_array().to_vec();
        values.extend(end.to_array());
        let rig = one_node_rig(Channel {
            node: 0,
            property: Property::Rotation,
            interpolation: Interpolation::Linear,
            times: vec![0.0, 1.0],
            values,
        });
        let q = sampled(&rig, 0.5).local[0].rotation;
        assert!(q.dot(expected).abs() > 1.0 - 1e-6, "{q:?} vs {expected:?}");
        assert!((q.length() - 1.0).abs() < 1e-6);
        // A quarter of the way: 22.5°, not a normalised lerp (which gives ≈ 22.0°).
        let q = sampled(&rig, 0.25).local[0].rotation;
        let angle = 2.0 * q.w.abs().acos();
        assert!(
            (angle.to_degrees() - 22.5).abs() < 1e-3,
            "{}",
            angle.to_degrees()
        );
    }
}

#[test]
fn cubic_spline_scales_tangents_by_the_key_interval() {
    // Keys at 0 s and 2 s; per key: in-tangent, value, out-tangent.
    let values = vec![
        9., 9., 9., /* v0 */ 0., 0., 0., /* b0 */ 1., 0., 0., //
        /* a1 */ 0., 2., 0., /* v1 */ 4., 0., 8., 7., 7., 7.,
    ];
    let rig = translation_channel(Interpolation::CubicSpline, vec![0.0, 2.0], values);
    // t = 0.5: s = 0.25, Δt = 2. Hermite basis by hand:
    // h00 = 2s³ − 3s² + 1 = 0.84375, h10 = s³ − 2s² + s = 0.140625,
    // h01 = −2s³ + 3s² = 0.15625, h11 = s³ − s² = −0.046875.
    // x = h10·Δt·1 + h01·4 = 0.28125 + 0.625; y = h11·Δt·2 = −0.1875; z = h01·8 = 1.25.
    let p = sampled(&rig, 0.5).local[0].translation;
    assert!(close(p, Vec3::new(0.90625, -0.1875, 1.25), 1e-6), "{p}");
    // Clamped to the key values, never the tangents.
    assert_eq!(sampled(&rig, -1.0).local[0].translation, Vec3::ZERO);
    assert_eq!(
        sampled(&rig, 5.0).local[0].translation,
        Vec3::new(4., 0., 8.)
    );
    assert_eq!(
        sampled(&rig, 2.0).local[0].translation,
        Vec3::new(4., 0., 8.)
    );
}

#[test]
fn cubic_spline_rotation_comes_out_normalised() {
    // Identity to 180° about z with zero tangents: the midpoint is (0, 0, ½, ½), length 0.707.
    let mut values = vec![0.0; 4];
    values.extend([0., 0., 0., 1.]);
    values.extend([0.0; 4]);
    values.extend([0.0; 4]);
    values.extend([0., 0., 1., 0.]);
    values.extend([0.0; 4]);
    let rig = one_node_rig(Channel {
        node: 0,
        property: Property::Rotation,
        interpolation: Interpolation::CubicSpline,
        times: vec![0.0, 1.0],
        values,
    });
    let q = sampled(&rig, 0.5).local[0].rotation;
    let h = std::f32::consts::FRAC_1_SQRT_2;
    assert!(
        (Vec4::from(q) - Vec4::new(0., 0., h, h))
            .abs()
            .max_element()
            < 1e-6,
        "{q:?}"
    );
}

#[test]
fn one_key_is_constant_and_wrap_time_loops_or_clamps() {
    let rig = translation_channel(Interpolation::Linear, vec![0.5], vec![1., 2., 3.]);
    for t in [-1.0, 0.0, 0.5, 3.0] {
        assert_eq!(sampled(&rig, t).local[0].translation, Vec3::new(1., 2., 3.));
    }
    let clip = Clip {
        name: "c".into(),
        channels: vec![Channel {
            node: 0,
            property: Property::Translation,
            interpolation: Interpolation::Linear,
            times: vec![0.0, 2.0],
            values: vec![0.0; 6],
        }],
        duration: 2.0,
    };
    assert!((wrap_time(&clip, 5.0, true) - 1.0).abs() < 1e-6);
    assert!((wrap_time(&clip, -0.5, true) - 1.5).abs() < 1e-6);
    assert_eq!(wrap_time(&clip, 5.0, false), 2.0);
    assert_eq!(wrap_time(&clip, -5.0, false), 0.0);
    assert_eq!(wrap_time(&clip, f32::NAN, true), 0.0);
}

#[test]
fn interpolation_test_loads_every_clip_with_its_mode() {
    let path = samples().join("InterpolationTest/glTF-Binary/InterpolationTest.glb");
    let m = load_model(&path, &LoadOptions::default()).unwrap();
    let rig = rig(&m);
    use Interpolation::*;
    use Property::*;
    let expected = [
        ("Step Scale", Step, Scale),
        ("Linear Scale", Linear, Scale),
        ("CubicSpline Scale", CubicSpline, Scale),
        ("Step Rotation", Step, Rotation),
        ("CubicSpline Rotation", CubicSpline, Rotation),
        ("Linear Rotation", Linear, Rotation),
        ("Step Translation", Step, Translation),
        ("CubicSpline Translation", CubicSpline, Translation),
        ("Linear Translation", Linear, Translation),
    ];
    assert_eq!(rig.clips.len(), expected.len());
    for (clip, (name, interpolation, property)) in rig.clips.iter().zip(expected) {
        assert_eq!(clip.name, name);
        assert_eq!(clip.channels.len(), 1, "{name}");
        assert_eq!(clip.channels[0].interpolation, interpolation, "{name}");
        assert_eq!(clip.channels[0].property, property, "{name}");
        assert!(clip.duration > 0.0);
        assert_eq!(
            rig.clip_index(name),
            Ok(rig.clips.iter().position(|c| c.name == name).unwrap())
        );
    }
    assert_eq!(rig.clip_index("4"), Ok(4));
    let err = rig.clip_index("Dance").unwrap_err();
    assert!(
        err.contains("Dance") && err.contains("Linear Translation"),
        "{err}"
    );
    // Each animated cube moves; the plane and the static cube's neighbours are baked.
    assert_eq!(rig.primitives.len(), m.primitives.len());
    let moving = rig.primitives.iter().filter(|p| p.is_some()).count();
    assert_eq!(moving, 9, "nine animated cubes");
    // Every clip's sampled pose stays finite and its rotations unit length.
    let mut pose = rig.rest_pose();
    for c in 0..rig.clips.len() {
        for k in 0..20 {
            rig.sample(c, k as f32 * 0.2, &mut pose);
            for l in &pose.local {
                assert!(l.translation.is_finite() && l.scale.is_finite());
                assert!((l.rotation.length() - 1.0).abs() < 1e-5);
            }
        }
    }
}

// ---------------------------------------------------------------- skinning

#[test]
fn simple_skin_matches_a_hand_calculation() {
    let m = common::load_gltf_sample("SimpleSkin/glTF/SimpleSkin.gltf");
    let rig = rig(&m);
    let d = rig.primitives[0].as_ref().unwrap();
    assert_eq!(d.skin, Some(0));
    assert_eq!(rig.skins[0].joints, vec![1, 2]);
    // At rest (joint 2's rotation is the identity) the mesh is its bind shape.
    let rest = rig.deform(0, &rig.rest_pose());
    for (v, r) in rest.iter().zip(&d.rest) {
        assert!(close(v.position.into(), r.position.into(), 1e-6));
    }
    // t = 1 s: the key (0, 0, 0.707, 0.707) exactly, 90° about z. Joint 1 is node 2 at (0, 1, 0),
    // inverse bind T(0, −1, 0): it turns its vertices 90° about (0, 1, 0): (x, y) → (1 − y, x).
    // Joint 0 stays the identity.
    let mut pose = rig.rest_pose();
    rig.sample(0, 1.0, &mut pose);
    let v = rig.deform(0, &pose);
    let turn = |x: f32, y: f32| Vec3::new(-(y - 1.0), 1.0 + x, 0.0);
    let hand = [
        // vertex, weights (joint 0, joint 1), rest (x, y)
        (0, 1.0, 0.0, -0.5, 0.0),
        (2, 0.75, 0.25, -0.5, 0.5),
        (4, 0.5, 0.5, -0.5, 1.0),
        (7, 0.25, 0.75, 0.5, 1.5),
        (8, 0.0, 1.0, -0.5, 2.0),
        (9, 0.0, 1.0, 0.5, 2.0),
    ];
    for (i, w0, w1, x, y) in hand {
        let expected = Vec3::new(x, y, 0.0) * w0 + turn(x, y) * w1;
        let got = Vec3::from(v[i].position);
        assert!(
            close(got, expected, 1e-5),
            "vertex {i}: {got} vs {expected}"
        );
    }
    // Written out for two of them: vertex 8 → (−1, 0.5), vertex 4 → (−0.25, 0.75).
    assert!(close(v[8].position.into(), Vec3::new(-1.0, 0.5, 0.0), 1e-5));
    assert!(close(
        v[4].position.into(),
        Vec3::new(-0.25, 0.75, 0.0),
        1e-5
    ));
    // The flat strip's normals stay ±z.
    assert!(v.iter().all(|v| v.normal[2].abs() > 0.9999));
    // The joint matrices the GPU gets: joint 0 the identity, joint 1 the turn about (0, 1, 0).
    let j = rig.joint_matrices(0, &rig.global_transforms(&pose));
    assert!(j[0].abs_diff_eq(Mat4::IDENTITY, 1e-6));
    assert!(close(
        j[1].transform_point3(Vec3::new(1.0, 1.0, 0.0)),
        Vec3::new(0.0, 2.0, 0.0),
        1e-5
    ));
}

/// The spec's skinning, written from scratch with the gltf crate: node transforms from the file,
/// every animated channel at its first key (which is what t = 0 gives, the first key being at or
/// after 0), globals by walking up the parents, and Σ w_i · G(joint_i) · IBM_i · p.
fn spec_skinning_at_t0(path: &Path) -> Vec<Vec<Vec3>> {
    let (doc, buffers, _) = gltf::import(path).unwrap();
    let get = |b: gltf::Buffer| Some(&buffers[b.index()].0[..]);
    let mut local: Vec<(Vec3, Quat, Vec3)> = doc
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            (t.into(), Quat::from_array(r), s.into())
        })
        .collect();
    if let Some(anim) = doc.animations().next() {
        use gltf::animation::util::ReadOutputs;
        for ch in anim.channels() {
            let cubic = ch.sampler().interpolation() == gltf::animation::Interpolation::CubicSpline;
            let r = ch.reader(get);
            let times: Vec<f32> = r.read_inputs().unwrap().collect();
            assert!(times[0] >= 0.0);
            let first = usize::from(cubic); // the value, after the in-tangent
            let n = ch.target().node().index();
            match r.read_outputs().unwrap() {
                ReadOutputs::Translations(mut it) => local[n].0 = it.nth(first).unwrap().into(),
                ReadOutputs::Rotations(it) => {
                    local[n].1 = Quat::from_array(it.into_f32().nth(first).unwrap()).normalize()
                }
                ReadOutputs::Scales(mut it) => local[n].2 = it.nth(first).unwrap().into(),
                ReadOutputs::MorphTargetWeights(_) => {}
            }
        }
    }
    let mut parent = vec![None; doc.nodes().len()];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    let global = |mut i: usize| {
        let mut m = Mat4::IDENTITY;
        loop {
            let (t, r, s) = local[i];
            m = Mat4::from_scale_rotation_translation(s, r, t) * m;
            match parent[i] {
                Some(p) => i = p,
                None => return m,
            }
        }
    };
    let mut out = Vec::new();
    for node in doc.nodes() {
        let (Some(mesh), Some(skin)) = (node.mesh(), node.skin()) else {
            continue;
        };
        let ibm: Vec<Mat4> = skin
            .reader(get)
            .read_inverse_bind_matrices()
            .unwrap()
            .map(|m| Mat4::from_cols_array_2d(&m))
            .collect();
        let joints: Vec<Mat4> = skin
            .joints()
            .zip(&ibm)
            .map(|(j, ibm)| global(j.index()) * *ibm)
            .collect();
        for prim in mesh.primitives() {
            let r = prim.reader(get);
            let p: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
            let j: Vec<[u16; 4]> = r.read_joints(0).unwrap().into_u16().collect();
            let w: Vec<[f32; 4]> = r.read_weights(0).unwrap().into_f32().collect();
            out.push(
                (0..p.len())
                    .map(|v| {
                        let mut sum = Vec3::ZERO;
                        for k in 0..4 {
                            let m = joints[j[v][k] as usize];
                            sum += m.transform_point3(Vec3::from(p[v])) * w[v][k];
                        }
                        sum
                    })
                    .collect(),
            );
        }
    }
    out
}

fn check_skinning_against_spec(rel: &str) {
    let path = samples().join(rel);
    let m = common::load_gltf_sample(rel);
    let rig = rig(&m);
    let mut pose = rig.rest_pose();
    if !rig.clips.is_empty() {
        rig.sample(0, 0.0, &mut pose);
    }
    let expected = spec_skinning_at_t0(&path);
    let skinned: Vec<usize> = (0..m.primitives.len())
        .filter(|&i| matches!(&rig.primitives[i], Some(d) if d.skin.is_some()))
        .collect();
    assert_eq!(skinned.len(), expected.len(), "{rel}: skinned primitives");
    let (lo, hi) = m.bounds();
    let size = (Vec3::from(hi) - Vec3::from(lo)).length();
    let mut worst = 0.0f32;
    for (&pi, want) in skinned.iter().zip(&expected) {
        let d = rig.primitives[pi].as_ref().unwrap();
        let got = rig.deform(pi, &pose);
        assert!(got.len() >= want.len());
        for (k, v) in got.iter().enumerate() {
            // Vertices tangent generation duplicated follow the one they copy.
            let source = if k < want.len() {
                k
            } else {
                (0..want.len())
                    .find(|&j| {
                        d.rest[j].position == d.rest[k].position
                            && d.influences[j] == d.influences[k]
                    })
                    .expect("a duplicate has its original")
            };
            worst = worst.max((Vec3::from(v.position) - want[source]).length());
        }
    }
    eprintln!("{rel}: max error {worst:e} of size {size}");
    assert!(
        worst < 1e-4 * size,
        "{rel}: max error {worst} ≥ 1e-4 × {size}"
    );
}

#[test]
fn rigged_simple_matches_the_spec_formula() {
    check_skinning_against_spec("RiggedSimple/glTF-Binary/RiggedSimple.glb");
}

#[test]
fn rigged_figure_matches_the_spec_formula() {
    check_skinning_against_spec("RiggedFigure/glTF-Binary/RiggedFigure.glb");
}

#[test]
fn cesium_man_matches_the_spec_formula() {
    check_skinning_against_spec("CesiumMan/glTF-Binary/CesiumMan.glb");
    // It loads through load_model too (it has UVs); drawn = the rest pose's deformation and
    // rest keeps the atlas coordinates.
    let path = samples().join("CesiumMan/glTF-Binary/CesiumMan.glb");
    let m = load_model(&path, &LoadOptions::default()).unwrap();
    let rig = rig(&m);
    let d = rig.primitives[0].as_ref().unwrap();
    assert_eq!(d.rest.len(), m.primitives[0].vertices.len());
    assert_eq!(d.influences.len(), d.rest.len());
    let drawn = rig.deform(0, &rig.rest_pose());
    for (a, b) in drawn.iter().zip(&m.primitives[0].vertices) {
        assert!(close(a.position.into(), b.position.into(), 1e-5));
        assert_eq!(a.atlas_uv, b.atlas_uv);
    }
}

// ---------------------------------------------------------------- morphing

#[test]
fn simple_morph_weights_and_positions_by_hand() {
    let m = common::load_gltf_sample("SimpleMorph/glTF/SimpleMorph.gltf");
    let rig = rig(&m);
    // mesh.weights = (0.5, 0.5). Vertex 2 is (0.5, 0.5, 0); its deltas (−1, 1, 0) and (1, 1, 0).
    let rest = rig.rest_pose();
    assert_eq!(rig.morph_weights(0, &rest), &[0.5, 0.5]);
    let v = rig.deform(0, &rest);
    assert!(close(v[2].position.into(), Vec3::new(0.5, 1.5, 0.0), 1e-6));
    // Keys (0,0) (0,1) (1,1) (1,0) (0,0) at 0..4 s: t = 1.5 is halfway from (0,1) to (1,1).
    let mut pose = rig.rest_pose();
    rig.sample(0, 1.5, &mut pose);
    let w = rig.morph_weights(0, &pose);
    assert!(
        (w[0] - 0.5).abs() < 1e-6 && (w[1] - 1.0).abs() < 1e-6,
        "{w:?}"
    );
    let v = rig.deform(0, &pose);
    // (0.5, 0.5) + 0.5 (−1, 1) + 1 (1, 1) = (1, 2).
    assert!(close(v[2].position.into(), Vec3::new(1.0, 2.0, 0.0), 1e-6));
    assert!(close(v[0].position.into(), Vec3::ZERO, 1e-6));
    rig.sample(0, 3.25, &mut pose);
    // A quarter of the way from (1, 0) at 3 s to (0, 0) at 4 s.
    let w = rig.morph_weights(0, &pose);
    assert!((w[0] - 0.75).abs() < 1e-6 && w[1].abs() < 1e-6, "{w:?}");
}

/// Per model primitive with morph targets: base positions and deltas read with the gltf crate.
fn file_morphs(path: &Path) -> Vec<(Vec<Vec3>, Vec<Vec<Vec3>>, Mat4)> {
    let (doc, buffers, _) = gltf::import(path).unwrap();
    let get = |b: gltf::Buffer| Some(&buffers[b.index()].0[..]);
    let mut out = Vec::new();
    fn walk(n: gltf::Node, parent: Mat4, f: &mut dyn FnMut(&gltf::Node, Mat4)) {
        let world = parent * Mat4::from_cols_array_2d(&n.transform().matrix());
        f(&n, world);
        for c in n.children() {
            walk(c, world, f);
        }
    }
    for root in doc.default_scene().unwrap().nodes() {
        walk(root, Mat4::IDENTITY, &mut |n, world| {
            if let Some(mesh) = n.mesh() {
                for prim in mesh.primitives() {
                    let r = prim.reader(get);
                    let p = r.read_positions().unwrap().map(Vec3::from).collect();
                    let deltas = r
                        .read_morph_targets()
                        .map(|(p, _, _)| p.unwrap().map(Vec3::from).collect())
                        .collect();
                    out.push((p, deltas, world));
                }
            }
        });
    }
    out
}

fn check_morphs(m: &Model, path: &Path, weights_at: &[(f32, Vec<f32>)]) {
    let rig = rig(m);
    let files = file_morphs(path);
    assert_eq!(files.len(), m.primitives.len());
    let mut pose = rig.rest_pose();
    for (t, want) in weights_at {
        rig.sample(0, *t, &mut pose);
        for (pi, (base, deltas, world)) in files.iter().enumerate() {
            let w = rig.morph_weights(pi, &pose);
            assert_eq!(w.len(), want.len());
            for (a, b) in w.iter().zip(want) {
                assert!((a - b).abs() < 1e-5, "t = {t}: weights {w:?} vs {want:?}");
            }
            let got = rig.deform(pi, &pose);
            let size = m.bounds();
            let size = (Vec3::from(size.1) - Vec3::from(size.0)).length();
            for (k, p) in base.iter().enumerate() {
                let local = *p
                    + deltas
                        .iter()
                        .zip(want)
                        .map(|(d, w)| d[k] * *w)
                        .sum::<Vec3>();
                let expected = world.transform_point3(local);
                let g = Vec3::from(got[k].position);
                assert!(
                    (g - expected).length() < 1e-5 * size,
                    "t = {t}, primitive {pi} vertex {k}: {g} vs {expected}"
                );
            }
        }
    }
}

#[test]
fn animated_morph_cube_weights_and_positions() {
    let rel = "AnimatedMorphCube/glTF-Binary/AnimatedMorphCube.glb";
    let m = common::load_gltf_sample(rel);
    let rig = rig(&m);
    // The file has no extras.targetNames; its target accessors are named.
    assert_eq!(rig.target_names(), vec![(0, "thin"), (0, "angle")]);
    // The weights at t = 0 and at keys read from the file's clip, hand-checked below.
    let c = &rig.clips[0].channels[0];
    assert_eq!(c.property, Property::Weights);
    let key = 40;
    let t = c.times[key];
    let w = c.values[2 * key..2 * key + 2].to_vec();
    // Halfway between two keys: the mean of their weights.
    let mid = 0.5 * (c.times[key] + c.times[key + 1]);
    let wm: Vec<f32> = (0..2)
        .map(|i| 0.5 * (c.values[2 * key + i] + c.values[2 * key + 2 + i]))
        .collect();
    eprintln!("t {t}: {w:?}; t {mid}: {wm:?}");
    check_morphs(
        &m,
        &samples().join(rel),
        &[(0.0, vec![0.0, 0.0]), (t, w), (mid, wm)],
    );
    // Morphed normals and tangents stay unit length.
    let mut pose = rig.rest_pose();
    rig.set_morph(&mut pose, "thin", 1.0).unwrap();
    rig.set_morph(&mut pose, "angle", 0.5).unwrap();
    for v in rig.deform(0, &pose) {
        assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-5);
        assert!((Vec4::from(v.tangent).truncate().length() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn morph_primitives_test_by_hand() {
    let rel = "MorphPrimitivesTest/glTF-Binary/MorphPrimitivesTest.glb";
    let path = samples().join(rel);
    let m = load_model(&path, &LoadOptions::default()).unwrap();
    // mesh.weights = (0.5): both primitives half morphed, no clip.
    let rig = rig(&m);
    assert!(rig.clips.is_empty());
    let files = file_morphs(&path);
    let pose = rig.rest_pose();
    for (pi, (base, deltas, world)) in files.iter().enumerate() {
        assert_eq!(rig.morph_weights(pi, &pose), &[0.5]);
        let got = rig.deform(pi, &pose);
        for (k, p) in base.iter().enumerate() {
            let expected = world.transform_point3(*p + deltas[0][k] * 0.5);
            assert!(close(got[k].position.into(), expected, 1e-5));
        }
    }
    let mut pose = rig.rest_pose();
    rig.set_morph(&mut pose, "target 0", 1.0).unwrap();
    assert_eq!(rig.morph_weights(1, &pose), &[1.0]);
    let err = rig.set_morph(&mut pose, "smile", 1.0).unwrap_err();
    assert!(err.contains("smile") && err.contains("target 0"), "{err}");
    assert!(rig.set_morph(&mut pose, "target 0", f32::NAN).is_err());
}

// ---------------------------------------------------------------- small files written here

/// A one-triangle glTF with UVs, built accessor by accessor.
#[derive(Default)]
struct Doc {
    bin: Vec<u8>,
    views: Vec<serde_json::Value>,
    accessors: Vec<serde_json::Value>,
}

impl Doc {
    fn add(&mut self, bytes: &[u8], component: u32, ty: &str, count: usize) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.push(serde_json::json!({
            "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()
        }));
        self.bin.extend_from_slice(bytes);
        self.accessors.push(serde_json::json!({
            "bufferView": self.views.len() - 1, "componentType": component, "type": ty,
            "count": count
        }));
        self.accessors.len() - 1
    }
    fn f32s(&mut self, v: &[f32], ty: &str, per: usize) -> usize {
        self.add(bytemuck::cast_slice(v), 5126, ty, v.len() / per)
    }
    fn u16s(&mut self, v: &[u16], ty: &str, per: usize) -> usize {
        self.add(bytemuck::cast_slice(v), 5123, ty, v.len() / per)
    }

    /// The triangle, with two morph targets and optionally a skin; `animation` given the
    /// accessors' builder.
    fn triangle(
        skin_joint: Option<u16>,
        animation: impl FnOnce(&mut Doc) -> serde_json::Value,
    ) -> String {
        let mut d = Doc::default();
        let pos = d.f32s(&[0., 0., 0., 1., 0., 0., 0., 1., 0.], "VEC3", 3);
        d.accessors[pos]["min"] = serde_json::json!([0., 0., 0.]);
        d.accessors[pos]["max"] = serde_json::json!([1., 1., 0.]);
        let uv = d.f32s(&[0., 0., 1., 0., 0., 1.], "VEC2", 2);
        let t0 = d.f32s(&[0., 0., 1., 0., 0., 1., 0., 0., 1.], "VEC3", 3);
        let t1 = d.f32s(&[1., 0., 0., 1., 0., 0., 1., 0., 0.], "VEC3", 3);
        let mut attributes = serde_json::json!({"POSITION": pos, "TEXCOORD_0": uv});
        let mut skin = serde_json::Value::Null;
        if let Some(j) = skin_joint {
            let joints = d.u16s(&[j, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0], "VEC4", 4);
            let weights = d.f32s(&[1., 0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0.], "VEC4", 4);
            attributes["JOINTS_0"] = joints.into();
            attributes["WEIGHTS_0"] = weights.into();
            skin = serde_json::json!([{"joints": [1]}]);
        }
        let animations = animation(&mut d);
        let mut root = serde_json::json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [{"mesh": 0}, {"name": "bone"}],
            "meshes": [{
                "primitives": [{"attributes": attributes, "targets": [{"POSITION": t0}, {"POSITION": t1}]}],
                "weights": [0.25, 0.0],
                "extras": {"targetNames": ["smile", "frown"]}
            }],
            "animations": animations,
        });
        if !skin.is_null() {
            root["skins"] = skin;
            root["nodes"][0]["skin"] = 0.into();
        }
        root["buffers"] = serde_json::json!([{
            "byteLength": d.bin.len(),
            "uri": format!("data:application/octet-stream;base64,{}", base64(&d.bin))
        }]);
        root["bufferViews"] = d.views.into();
        root["accessors"] = d.accessors.into();
        root.to_string()
    }
}

fn base64(bytes: &[u8]) -> String {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn weights_animation(d: &mut Doc, times: &[f32], weights: &[f32]) -> serde_json::Value {
    let input = d.f32s(times, "SCALAR", 1);
    let output = d.f32s(weights, "SCALAR", 1);
    serde_json::json!([{
        "name": "blink",
        "samplers": [{"input": input, "output": output, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]
    }])
}

fn write(dir: &Path, name: &str, json: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn target_names_come_from_extras() {
    let tmp = tempfile::tempdir().unwrap();
    let json = Doc::triangle(None, |d| {
        weights_animation(d, &[0.0, 1.0], &[0., 0., 1., 0.5])
    });
    let m = load_model(
        &write(tmp.path(), "named.gltf", &json),
        &LoadOptions::default(),
    )
    .unwrap();
    let rig = rig(&m);
    assert_eq!(rig.target_names(), vec![(0, "smile"), (0, "frown")]);
    let mut pose = rig.rest_pose();
    assert_eq!(rig.morph_weights(0, &pose), &[0.25, 0.0]);
    rig.set_morph(&mut pose, "frown", 1.0).unwrap();
    // Vertex 1: (1, 0, 0) + 0.25 (0, 0, 1) + 1 (1, 0, 0).
    let v = rig.deform(0, &pose);
    assert!(close(v[1].position.into(), Vec3::new(2.0, 0.0, 0.25), 1e-6));
    let err = rig.set_morph(&mut pose, "grin", 1.0).unwrap_err();
    assert!(err.contains("'smile'") && err.contains("'frown'"), "{err}");
    assert_eq!(rig.clip_index("blink"), Ok(0));
    rig.sample(0, 0.5, &mut pose);
    assert_eq!(rig.morph_weights(0, &pose), &[0.5, 0.25]);
}

fn load_error(json: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let path = write(tmp.path(), "broken.gltf", json);
    let err = load_model(&path, &LoadOptions::default()).expect_err("a broken file must not load");
    let msg = err.to_string();
    assert!(msg.contains("broken.gltf"), "{msg}");
    msg
}

#[test]
fn times_not_increasing_is_an_error_naming_the_channel() {
    let json = Doc::triangle(None, |d| {
        weights_animation(d, &[0.0, 1.0, 1.0], &[0., 0., 1., 0., 0., 1.])
    });
    let msg = load_error(&json);
    assert!(
        msg.contains("animation 'blink'") && msg.contains("channel 0"),
        "{msg}"
    );
    assert!(msg.contains("not strictly increasing"), "{msg}");
    let json = Doc::triangle(None, |d| {
        weights_animation(d, &[0.0, f32::NAN], &[0., 0., 1., 0.])
    });
    assert!(load_error(&json).contains("not finite"));
}

#[test]
fn weights_channel_with_the_wrong_count_is_an_error() {
    // Two targets, three weights per key.
    let json = Doc::triangle(None, |d| {
        weights_animation(d, &[0.0, 1.0], &[0., 0., 0., 1., 1., 1.])
    });
    let msg = load_error(&json);
    assert!(
        msg.contains("animation 'blink'") && msg.contains("channel 0"),
        "{msg}"
    );
    assert!(
        msg.contains("6 values") && msg.contains("2 morph targets"),
        "{msg}"
    );
}

#[test]
fn joint_index_past_the_skin_is_an_error() {
    let json = Doc::triangle(Some(3), |_| serde_json::json!([]));
    let msg = load_error(&json);
    assert!(
        msg.contains("JOINTS_0") && msg.contains("joint 3") && msg.contains("1 joints"),
        "{msg}"
    );
    // In range it loads, skinned to the joint node.
    let json = Doc::triangle(Some(0), |_| serde_json::json!([]));
    let tmp = tempfile::tempdir().unwrap();
    let m = load_model(
        &write(tmp.path(), "ok.gltf", &json),
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(rig(&m).primitives[0].as_ref().unwrap().skin, Some(0));
}

#[test]
fn a_static_model_has_no_rig() {
    let path = samples().join("Box/glTF-Binary/Box.glb");
    let bytes = std::fs::read(&path).unwrap();
    assert!(load_gltf(&path, &bytes).unwrap().rig.is_none());
    let m = common::load_gltf_sample("BoxAnimated/glTF-Binary/BoxAnimated.glb");
    assert!(
        rig(&m).primitives.iter().any(Option::is_some),
        "node animation moves its mesh"
    );
}

#[test]
fn tangent_seams_keep_targets_and_influences_aligned() {
    use dermis::scene::animation::{Deformable, Influences, MorphTarget};
    use dermis::scene::mesh::{Material, Primitive, Vertex};
    // A quad whose second triangle's UVs are mirrored: MikkTSpace gives the two shared corners two
    // handednesses, so they are duplicated.
    let corners = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];
    let uvs = [[0., 0.], [1., 0.], [1., 1.], [2., 0.]];
    let vertices: Vec<Vertex> = corners
        .iter()
        .zip(uvs)
        .map(|(&position, uv)| Vertex {
            position,
            normal: [0., 0., 1.],
            uv,
            ..Default::default()
        })
        .collect();
    // Per corner: a delta of (0, 0, k + 1) and a weight of k / 10 in slot 0.
    let delta = |p: [f32; 3]| corners.iter().position(|&c| c == p).unwrap() as f32 + 1.0;
    let deformable = Deformable {
        node: 0,
        skin: None,
        rest: vertices.clone(),
        targets: vec![MorphTarget {
            position: (0..4).map(|k| [0., 0., k as f32 + 1.0]).collect(),
            ..Default::default()
        }],
        influences: (0..4)
            .map(|k| {
                let mut i = Influences::default();
                i.weights[0] = k as f32 / 10.0;
                i
            })
            .collect(),
    };
    let mut m = Model {
        primitives: vec![Primitive {
            name: "quad".into(),
            vertices,
            indices: vec![0, 1, 2, 0, 2, 3],
            has_uv: true,
            has_normals: true,
            ..Default::default()
        }],
        materials: vec![Material::default()],
        rig: Some(std::sync::Arc::new(Rig {
            nodes: vec![Node {
                name: "n".into(),
                parent: None,
                rest: Trs::default(),
                weights: vec![1.0],
                target_names: vec!["lift".into()],
            }],
            primitives: vec![Some(deformable)],
            ..Default::default()
        })),
        ..Default::default()
    };
    m.finalize();
    let p = &m.primitives[0];
    let d = m.rig.as_ref().unwrap().primitives[0].as_ref().unwrap();
    assert!(p.vertices.len() > 4, "the mirrored seam is split");
    assert_eq!(d.rest.len(), p.vertices.len());
    assert_eq!(d.targets[0].position.len(), p.vertices.len());
    assert_eq!(d.influences.len(), p.vertices.len());
    for (k, (r, v)) in d.rest.iter().zip(&p.vertices).enumerate() {
        let z = delta(r.position);
        assert_eq!(d.targets[0].position[k], [0., 0., z], "vertex {k}");
        assert_eq!(d.influences[k].weights[0], (z - 1.0) / 10.0, "vertex {k}");
        // Drawn at the rest pose: the target at weight 1; rest keeps the drawn atlas coordinates.
        let lifted = Vec3::from(r.position) + Vec3::Z * z;
        assert!(close(v.position.into(), lifted, 1e-6), "vertex {k}");
        assert_eq!(r.atlas_uv, v.atlas_uv);
        assert_eq!(r.tangent, v.tangent);
    }
    // Each triangle corner still has its own position.
    let tri: Vec<[f32; 3]> = p
        .indices
        .iter()
        .map(|&i| d.rest[i as usize].position)
        .collect();
    let expected = [0, 1, 2, 0, 2, 3].map(|i| corners[i]);
    assert_eq!(tri, expected);
}

#[test]
fn sparse_morph_target_without_a_buffer_view() {
    // Target 1 ("frown") as a sparse accessor over zeros: only vertex 2 moves, by (0, 5, 0).
    let json = Doc::triangle(None, |d| {
        let indices = d.u16s(&[2, 0], "SCALAR", 1);
        let values = d.f32s(&[0., 5., 0.], "VEC3", 3);
        let view = |a: usize| d.accessors[a]["bufferView"].clone();
        let (iv, vv) = (view(indices), view(values));
        d.accessors[3] = serde_json::json!({
            "componentType": 5126, "type": "VEC3", "count": 3,
            "sparse": {"count": 1, "indices": {"bufferView": iv, "componentType": 5123},
                       "values": {"bufferView": vv}}
        });
        serde_json::json!([])
    });
    let tmp = tempfile::tempdir().unwrap();
    let m = load_model(
        &write(tmp.path(), "sparse.gltf", &json),
        &LoadOptions::default(),
    )
    .unwrap();
    let rig = rig(&m);
    let d = rig.primitives[0].as_ref().unwrap();
    assert_eq!(d.targets[1].position, vec![[0.; 3], [0.; 3], [0., 5., 0.]]);
    let mut pose = rig.rest_pose();
    rig.set_morph(&mut pose, "smile", 0.0).unwrap();
    rig.set_morph(&mut pose, "frown", 1.0).unwrap();
    let v = rig.deform(0, &pose);
    assert!(close(v[2].position.into(), Vec3::new(0.0, 6.0, 0.0), 1e-6));
    assert!(close(v[1].position.into(), Vec3::new(1.0, 0.0, 0.0), 1e-6));
}
