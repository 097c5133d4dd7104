//! The options that say what to draw — model, textures, scale, camera, lights, profile — shared by
//! every command that renders (`render`, `bench`, `view`), and how they become a [`Scene`].

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use glam::Vec3;

use crate::scene::camera::Camera;
use crate::scene::environment::{Environment, EnvironmentChoice};
use crate::scene::light::Light;
use crate::scene::load::{LoadOptions, load_model};
use crate::scene::mesh::Model;
use crate::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use crate::scene::scene_file::{Ambient, SceneFile};
use crate::skin::profile::Profile;

#[derive(Args, Debug, Clone, Default)]
pub struct SceneArgs {
    /// Model to render: .gltf, .glb or .obj (with its .mtl). Without one, the built-in
    /// procedural head is drawn (no download needed).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Scene file (TOML): model, mm_per_unit, flip_v, [camera], [[light]], [ambient]. Command-line
    /// options override what it says.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Albedo (base colour, sRGB) texture replacing the model's.
    #[arg(long, value_name = "PNG|JPEG")]
    pub albedo: Option<PathBuf>,
    /// Tangent-space normal map replacing the model's.
    #[arg(long = "normal-map", value_name = "PNG|JPEG")]
    pub normal_map: Option<PathBuf>,
    /// Specular-intensity map (ρs per texel, normalised to its mean) replacing the model's.
    #[arg(long = "specular-map", value_name = "PNG|JPEG")]
    pub specular_map: Option<PathBuf>,
    /// Flip texture coordinates vertically (v → 1 − v) for files stored bottom-up.
    #[arg(long = "flip-v")]
    pub flip_v: bool,
    /// Millimetres per model unit. Every blur width depends on it. Default: the file's own scale
    /// (glTF is in metres: 1000), the built-in head's, else 1.
    #[arg(long = "mm-per-unit", value_name = "MM")]
    pub mm_per_unit: Option<f32>,
    /// A light (repeatable, up to 4): `directional from=X,Y,Z [color=R,G,B] [intensity=I]
    /// [shadow=on|off]` or `spot pos=X,Y,Z at=X,Y,Z cone=DEG [color=..] [intensity=..]`, or
    /// `none` to light the model by the environment alone. Intensity I is the irradiance at
    /// normal incidence: a white Lambertian surface facing the light shows radiance I.
    /// Default: one warm key light with a soft shadow.
    #[arg(long = "light", value_name = "SPEC")]
    pub lights: Vec<LightArg>,
    /// Light from the whole sky: `studio` (the built-in procedural studio: a few soft area
    /// lights and a dim floor; the default), `none` (the lights only), or an equirectangular
    /// panorama of linear radiance, Radiance .hdr or OpenEXR .exr, up to 8192 wide (a uniform
    /// radiance L makes a white Lambertian surface show L). Its diffuse light is scattered under
    /// the skin like the lights', its brightest sources (the sun, softboxes; up to 3, as many as
    /// fit beside the lights, 4 in all) become lights with shadows, its reflection is in the
    /// specular, and both are occluded by the mesh (ambient occlusion by rays, once per mesh).
    #[arg(long, value_name = "studio|none|FILE")]
    pub env: Option<EnvironmentChoice>,
    /// Multiplies the environment's radiance (default 1).
    #[arg(long = "env-intensity", value_name = "X", allow_hyphen_values = true)]
    pub env_intensity: Option<f32>,
    /// Turns the environment about the up axis (+Y), in degrees (default 0).
    #[arg(long = "env-rotate", value_name = "DEG", allow_hyphen_values = true)]
    pub env_rotate: Option<f32>,
    /// Lighting preset when no --light is given: `key` (a warm key light, the default) or
    /// `backlit` (a strong light behind the head, to show light through the ears, plus a dim key).
    #[arg(long, value_name = "NAME", value_parser = ["key", "backlit"])]
    pub preset: Option<String>,
    /// Camera: `eye=X,Y,Z target=X,Y,Z [fov=DEG] [up=X,Y,Z]` in model units. Default: framed on
    /// the model from the front.
    #[arg(long, value_name = "SPEC")]
    pub camera: Option<Camera>,
    /// Diffusion profile file (TOML, `[[gaussian]] variance_mm2 = .. weight = [r, g, b]`).
    /// Default: the six-Gaussian skin profile of d'Eon and Luebke.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,
}

/// One `--light` value: a light, or `none`.
#[derive(Clone, Debug, PartialEq)]
pub enum LightArg {
    None,
    Light(Light),
}

impl std::str::FromStr for LightArg {
    type Err = crate::scene::light::LightParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim().eq_ignore_ascii_case("none") {
            return Ok(LightArg::None);
        }
        s.parse().map(LightArg::Light)
    }
}

/// The environment of a scene, loaded.
#[derive(Clone, Debug)]
pub struct SceneEnvironment {
    pub environment: Environment,
    pub rotate_deg: f32,
    pub intensity: f32,
    /// Prefiltered when first asked for, then shared by every renderer of the scene.
    prepared: std::sync::OnceLock<std::sync::Arc<crate::ibl::EnvironmentLight>>,
}

impl SceneEnvironment {
    pub fn new(environment: Environment, rotate_deg: f32, intensity: f32) -> Self {
        SceneEnvironment {
            environment,
            rotate_deg,
            intensity,
            prepared: Default::default(),
        }
    }

    /// The renderer's settings for it (the first call prefilters: about a second).
    pub fn settings(&self) -> crate::render::environment::EnvironmentSettings {
        crate::render::environment::EnvironmentSettings {
            light: self
                .prepared
                .get_or_init(|| crate::ibl::EnvironmentLight::new(&self.environment))
                .clone(),
            rotate_deg: self.rotate_deg,
            intensity: self.intensity,
        }
    }
}

/// Everything a render needs besides the settings.
pub struct Scene {
    pub model: Model,
    pub mm_per_unit: f32,
    /// The camera as given, or `None` to frame the model.
    pub camera: Option<Camera>,
    pub lights: Vec<Light>,
    pub ambient: Ambient,
    /// The environment, or `None` for the lights (and the hemisphere `ambient`) only.
    pub environment: Option<SceneEnvironment>,
    pub profile: Profile,
    /// What was drawn, for messages.
    pub label: String,
}

impl Scene {
    /// The camera to use for an image of this aspect ratio.
    pub fn camera_for(&self, aspect: f32) -> Camera {
        self.camera.clone().unwrap_or_else(|| {
            let (min, max) = crate::render::model_bounds(&self.model);
            Camera::framing(min, max, aspect)
        })
    }
}

impl SceneArgs {
    /// Reads every file named and resolves defaults; errors name the file at fault.
    pub fn load(&self) -> Result<Scene> {
        let file = match &self.scene {
            Some(path) => Some(SceneFile::load(path).map_err(anyhow::Error::new)?),
            None => None,
        };
        let model_path = self
            .model
            .clone()
            .or_else(|| file.as_ref().and_then(|f| f.model.clone()));
        let flip_v = self.flip_v || file.as_ref().and_then(|f| f.flip_v).unwrap_or(false);
        let opts = LoadOptions {
            flip_v,
            albedo: self.albedo.clone(),
            normal_map: self.normal_map.clone(),
            specular_map: self.specular_map.clone(),
        };
        let (model, label, file_scale) = match &model_path {
            Some(path) => {
                let model = load_model(path, &opts).map_err(anyhow::Error::new)?;
                let scale = model.mm_per_unit.or_else(|| default_scale_for(path));
                (model, path.display().to_string(), scale)
            }
            None => {
                if self.albedo.is_some()
                    || self.normal_map.is_some()
                    || self.specular_map.is_some()
                    || flip_v
                {
                    bail!(
                        "--albedo, --normal-map, --specular-map and --flip-v apply to a model file; \
                         give one with --model (the built-in head has its own textures)"
                    );
                }
                (
                    builtin_head(HeadDetail::default()),
                    "built-in head".to_string(),
                    Some(HEAD_MM_PER_UNIT),
                )
            }
        };
        for warning in &model.warnings {
            eprintln!("warning: {label}: {warning}");
        }
        let mm_per_unit = self
            .mm_per_unit
            .or(file.as_ref().and_then(|f| f.mm_per_unit))
            .or(file_scale)
            .unwrap_or(1.0);
        if !(mm_per_unit.is_finite() && mm_per_unit > 0.0) {
            bail!("--mm-per-unit {mm_per_unit}: must be a positive number of millimetres");
        }
        let no_lights = self.lights.contains(&LightArg::None);
        if no_lights && self.lights.len() > 1 {
            bail!("--light none means no lights: give it alone, not with other --light values");
        }
        let lights = if no_lights {
            Vec::new()
        } else if !self.lights.is_empty() {
            self.lights
                .iter()
                .filter_map(|l| match l {
                    LightArg::Light(l) => Some(l.clone()),
                    LightArg::None => None,
                })
                .collect()
        } else if let Some(f) = file.as_ref().filter(|f| !f.lights.is_empty()) {
            f.lights.clone()
        } else {
            preset_lights(self.preset.as_deref().unwrap_or("key"))
        };
        if lights.len() > crate::render::MAX_LIGHTS {
            bail!(
                "{} lights given; dermis takes at most {}",
                lights.len(),
                crate::render::MAX_LIGHTS
            );
        }
        let camera = self
            .camera
            .clone()
            .or_else(|| file.as_ref().and_then(|f| f.camera.clone()));
        let (ambient, environment) = self.environment(file.as_ref())?;
        let profile = load_profile(self.profile.as_deref())?;
        Ok(Scene {
            model,
            mm_per_unit,
            camera,
            lights,
            ambient,
            environment,
            profile,
            label,
        })
    }

    /// `--env` (else the scene file's `[environment]`, else the studio, unless the scene file
    /// gives a hemisphere `[ambient]` and no environment) and the ambient that goes with it: none
    /// beside an environment or after `--env none`, the file's `[ambient]` if it has one.
    fn environment(&self, file: Option<&SceneFile>) -> Result<(Ambient, Option<SceneEnvironment>)> {
        let table = file.and_then(|f| f.environment.as_ref());
        let file_ambient = file.and_then(|f| f.ambient.clone());
        let choice = match (&self.env, table.and_then(|t| t.choice.clone())) {
            (Some(c), _) => c.clone(),
            (None, Some(c)) => c,
            (None, None) if file_ambient.is_some() => EnvironmentChoice::None,
            (None, None) => EnvironmentChoice::Studio,
        };
        let intensity = self
            .env_intensity
            .or(table.and_then(|t| t.intensity))
            .unwrap_or(1.0);
        if !(intensity.is_finite() && intensity >= 0.0) {
            bail!("--env-intensity {intensity}: must be a finite number ≥ 0");
        }
        let rotate_deg = self
            .env_rotate
            .or(table.and_then(|t| t.rotate_deg))
            .unwrap_or(0.0);
        if !rotate_deg.is_finite() {
            bail!("--env-rotate {rotate_deg}: must be a finite number of degrees");
        }
        let no_ambient = Ambient {
            sky: [0.0; 3],
            ground: [0.0; 3],
        };
        let loaded = choice
            .load(&mut |w| eprintln!("warning: {w}"))
            .map_err(anyhow::Error::new)?;
        Ok(match loaded {
            None => (file_ambient.unwrap_or(no_ambient), None),
            Some(environment) => (
                no_ambient,
                Some(SceneEnvironment::new(environment, rotate_deg, intensity)),
            ),
        })
    }
}

/// The lights of a `--preset`.
pub fn preset_lights(name: &str) -> Vec<Light> {
    match name {
        "backlit" => {
            let mut key = Light::default_key();
            key.intensity *= 0.25;
            vec![Light::backlit(), key]
        }
        _ => vec![Light::default_key()],
    }
}

/// `--profile FILE`, or the built-in skin profile.
pub fn load_profile(path: Option<&Path>) -> Result<Profile> {
    match path {
        Some(p) => Profile::load(p).map_err(anyhow::Error::new),
        None => Ok(Profile::skin()),
    }
}

/// glTF's unit is the metre (glTF 2.0 §3.3); OBJ has none.
fn default_scale_for(path: &Path) -> Option<f32> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    matches!(ext.as_str(), "gltf" | "glb").then_some(1000.0)
}

/// One line about the model's size, so that a wrong scale is noticed.
pub fn describe_extent(scene: &Scene) -> String {
    let (min, max) = crate::render::model_bounds(&scene.model);
    let e: Vec3 = (max - min) * scene.mm_per_unit;
    format!(
        "{}: {} triangles, {:.0} × {:.0} × {:.0} mm at {} mm per unit",
        scene.label,
        scene.model.triangle_count(),
        e.x,
        e.y,
        e.z,
        scene.mm_per_unit
    )
}

/// Ensures an output path can be written: its folder exists and is a folder.
pub fn check_output_path(path: &Path, what: &str) -> Result<()> {
    if path.as_os_str().is_empty() {
        bail!("{what}: empty output path");
    }
    if path.is_dir() {
        bail!("{what} {}: is a folder; give a file name", path.display());
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let meta = std::fs::metadata(parent).with_context(|| {
        format!(
            "{what} {}: folder {} does not exist",
            path.display(),
            parent.display()
        )
    })?;
    if !meta.is_dir() {
        bail!(
            "{what} {}: {} is not a folder",
            path.display(),
            parent.display()
        );
    }
    Ok(())
}
