//! The viewer's "reload model" (what toggling flip V does) loads the model again with every option
//! it was opened with: the albedo, normal and specular overrides and the scale stay; only flip V
//! changes. No window: `dermis::viewer::load_model` is what the viewer's background job runs.

use std::path::Path;

use dermis::cli::scene_args::SceneArgs;
use dermis::scene::environment::EnvironmentChoice;
use dermis::scene::mesh::{Model, Texture};
use dermis::scene::procedural::{HeadDetail, builtin_head};

/// A quad with texture coordinates and no material of its own: every texture it shows is an
/// override.
const QUAD: &str = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\n\
    vt 0 0.1\nvt 1 0.1\nvt 1 0.9\nvt 0 0.9\n\
    vn 0 0 1\n\
    f 1/1/1 2/2/1 3/3/1 4/4/1\n";

fn save(t: &Texture, path: &Path) {
    dermis::io::save_png_rgba8(path, t.width, t.height, &t.rgba8).unwrap();
}

fn same(a: &Texture, b: &Texture) -> bool {
    (a.width, a.height) == (b.width, b.height) && a.rgba8 == b.rgba8
}

fn v_coordinates(m: &Model) -> Vec<f32> {
    m.primitives[0].vertices.iter().map(|v| v.uv[1]).collect()
}

#[test]
fn reload_keeps_the_texture_overrides_and_the_scale() {
    let dir = tempfile::tempdir().unwrap();
    // The override files: the built-in head's own maps (three different images).
    let head = builtin_head(HeadDetail::COARSE);
    let m = &head.materials[0];
    let maps: Vec<(&str, &Texture)> = vec![
        ("albedo.png", m.albedo.as_deref().unwrap()),
        ("normal.png", m.normal.as_deref().unwrap()),
        ("specular.png", m.specular.as_deref().unwrap()),
    ];
    for (name, t) in &maps {
        save(t, &dir.path().join(name));
    }
    let quad = dir.path().join("quad.obj");
    std::fs::write(&quad, QUAD).unwrap();

    // What `dermis view --model quad.obj --albedo .. --normal-map .. --specular-map ..
    // --mm-per-unit 37.5` opens.
    let args = SceneArgs {
        model: Some(quad.clone()),
        albedo: Some(dir.path().join("albedo.png")),
        normal_map: Some(dir.path().join("normal.png")),
        specular_map: Some(dir.path().join("specular.png")),
        mm_per_unit: Some(37.5),
        env: Some(EnvironmentChoice::None),
        ..Default::default()
    };
    let scene = args.load().unwrap();
    let opened_v = v_coordinates(&scene.model);

    let has_the_overrides = |model: &Model, what: &str| {
        assert!(!model.materials.is_empty(), "{what}: no material");
        for mat in &model.materials {
            let slots = [&mat.albedo, &mat.normal, &mat.specular];
            for ((name, want), got) in maps.iter().zip(slots) {
                let got = got
                    .as_deref()
                    .unwrap_or_else(|| panic!("{what}: the {name} override was dropped"));
                assert!(
                    same(got, want),
                    "{what}: {name} is {}×{}, not the override's {}×{} pixels",
                    got.width,
                    got.height,
                    want.width,
                    want.height
                );
            }
        }
    };
    has_the_overrides(&scene.model, "opened");
    assert_eq!(scene.mm_per_unit, 37.5);

    // Flip V ticked in the panel: the viewer reloads the model in use.
    let reloaded = dermis::viewer::load_model(&scene.source, &quad, true, scene.mm_per_unit)
        .unwrap_or_else(|e| panic!("{e}"));
    has_the_overrides(&reloaded.model, "reloaded with flip V");
    assert_eq!(
        reloaded.mm_per_unit, 37.5,
        "the reload went back to the file's scale"
    );
    let flipped: Vec<f32> = opened_v.iter().map(|v| 1.0 - v).collect();
    assert_eq!(
        v_coordinates(&reloaded.model),
        flipped,
        "flip V not applied"
    );

    // A scale set in the panel is the one a reload keeps; flip V off again.
    let again = dermis::viewer::load_model(&reloaded.source, &quad, false, 12.0)
        .unwrap_or_else(|e| panic!("{e}"));
    has_the_overrides(&again.model, "reloaded again");
    assert_eq!(again.mm_per_unit, 12.0);
    assert_eq!(v_coordinates(&again.model), opened_v);

    // Another file starts from its own defaults: no overrides, its own scale (OBJ: 1).
    let other = dir.path().join("other.obj");
    std::fs::write(&other, QUAD).unwrap();
    let opened = dermis::viewer::load_model(&again.source, &other, false, 12.0)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(opened.model.materials.iter().all(|m| m.albedo.is_none()));
    assert_eq!(opened.mm_per_unit, 1.0);
}
