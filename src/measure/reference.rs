//! The object-space check (`dermis reference`): the renderer's scattering on any model against the
//! exact convolution over its surface on the CPU, texture space or screen space
//! (docs/ACCURACY.md explains the method and the numbers). [`crate::reference`] holds the
//! machinery; [`check`] runs it in order and returns what the command prints and writes.

use std::collections::BTreeMap;

use serde::Serialize;

use super::{MeasureError, Quantity};
use crate::gpu::GpuContext;
use crate::reference::convolve::Quadrature;
use crate::reference::{self, Comparison, GpuAtlases, Reference, ReferenceOptions, Report, Setup};
use crate::render::environment::EnvironmentSettings;
use crate::render::{RenderSettings, ScatterMethod};
use crate::scene::animation::Pose;
use crate::scene::camera::Camera;
use crate::scene::light::Light;
use crate::scene::mesh::Model;
use crate::skin::profile::Profile;

/// What the check compares: the scene as the renderer draws it.
pub struct CheckScene<'a> {
    /// A name for the report (the model's file, say).
    pub label: &'a str,
    /// The model as measured: for a moving model, one frame of it as a static mesh (the reference
    /// knows nothing of rigs, and the GPU is fed the same vertices so that only the scattering is
    /// compared).
    pub model: &'a Model,
    /// The diffusion profile, on both sides.
    pub profile: &'a Profile,
    /// The lights; the reference casts their shadow rays against the mesh.
    pub lights: &'a [Light],
    /// The render settings; scattering must be on ([`MeasureError::ScatteringOff`]), and their
    /// method is the one compared unless [`CheckOptions::compare_methods`].
    pub settings: &'a RenderSettings,
    /// Image-based light, if any: the GPU's, and on the CPU estimated at every vertex by rays.
    pub environment: Option<&'a EnvironmentSettings>,
    /// The camera of screen-space scattering (at the settings' image size).
    pub view: &'a Camera,
}

/// How the check runs.
#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// Points, drawn uniformly by area over the skin, where the exitance is computed on the CPU
    /// and compared with the GPU's.
    pub samples: usize,
    /// Seed of the sample points.
    pub seed: u64,
    /// Every sub-triangle spacing of the convolution divided by this (its cost grows with the
    /// square); 1: σ/2 per Gaussian, at most 0.4 mm.
    pub quadrature: f32,
    /// Also run texture space with the stretch correction the other way.
    pub compare_stretch: bool,
    /// Measure both methods against the same reference (else the settings' method alone).
    pub compare_methods: bool,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            samples: 20_000,
            seed: 1,
            quadrature: 1.0,
            compare_stretch: false,
            compare_methods: false,
        }
    }
}

impl CheckOptions {
    /// The numbers in range (before anything is loaded or run).
    pub fn check(&self) -> Result<(), MeasureError> {
        if self.samples == 0 {
            return Err(MeasureError::out_of_range(
                Quantity::Samples,
                0,
                "give at least one sample point",
            ));
        }
        let q = self.quadrature;
        if !(q.is_finite() && (0.25..=16.0).contains(&q)) {
            return Err(MeasureError::out_of_range(
                Quantity::Quadrature,
                q,
                "use a refinement factor between 0.25 and 16",
            ));
        }
        Ok(())
    }
}

/// What the check tells as it goes: the GPU's part takes seconds, the CPU reference minutes.
/// Called from the reference's worker threads ([`Progress::point_done`]), hence `Sync`.
pub trait Progress: Sync {
    /// The GPU is about to run: texture space once per stretch setting in `stretch`, screen
    /// space too at `screen_space` (width, height) if given.
    fn gpu_started(
        &self,
        _irradiance_size: u32,
        _stretch: &[bool],
        _screen_space: Option<(u32, u32)>,
    ) {
    }
    /// The GPU's runs are read back.
    fn gpu_finished(&self, _gpu: &GpuAtlases) {}
    /// The CPU reference starts at `points` points; with an environment, its light is first
    /// estimated at every vertex by rays.
    fn reference_started(&self, _points: usize, _environment: Option<&EnvironmentSettings>) {}
    /// One point of the reference is done.
    fn point_done(&self) {}
    /// Every point of the reference is done.
    fn reference_finished(&self, _reference: &Reference) {}
}

/// A [`Progress`] that tells nothing.
pub struct Silent;
impl Progress for Silent {}

/// Everything the check computed.
pub struct ReferenceCheck {
    /// What the GPU computed: its irradiance atlas and one run per method and stretch setting.
    pub gpu: GpuAtlases,
    /// The CPU's exitance at the sample points.
    pub reference: Reference,
    /// One per GPU run, in the order of `gpu.runs`.
    pub comparisons: Vec<Comparison>,
    /// The reference's options as run (from [`CheckOptions`], the rest at their defaults).
    pub options: ReferenceOptions,
    /// The summary that the report file holds ([`report_json`]).
    pub report: Report,
}

/// Runs the GPU's scattering passes on the scene, computes the reference at the sample points,
/// and compares them.
pub fn check(
    ctx: &GpuContext,
    scene: &CheckScene,
    options: &CheckOptions,
    progress: &dyn Progress,
) -> Result<ReferenceCheck, MeasureError> {
    options.check()?;
    let settings = scene.settings;
    if !settings.sss {
        return Err(MeasureError::ScatteringOff);
    }
    if !scene.model.primitives.iter().any(|p| p.has_uv) {
        return Err(MeasureError::NoTextureCoordinates {
            model: scene.label.to_string(),
        });
    }
    let texture_space = options.compare_methods || settings.method == ScatterMethod::TextureSpace;
    let mut stretch = Vec::new();
    if texture_space {
        stretch.push(settings.stretch);
        if options.compare_stretch {
            stretch.push(!settings.stretch);
        }
    }
    let screen_space = (options.compare_methods || settings.method == ScatterMethod::ScreenSpace)
        .then_some(scene.view);
    progress.gpu_started(
        settings.irradiance_size,
        &stretch,
        screen_space.map(|_| (settings.width, settings.height)),
    );
    let gpu = reference::run_gpu(
        ctx,
        scene.model,
        scene.profile,
        settings,
        scene.lights,
        &stretch,
        screen_space,
        scene.environment,
    )?;
    progress.gpu_finished(&gpu);

    let setup = Setup {
        model: scene.model,
        profile: scene.profile,
        lights: scene.lights,
        settings,
        environment: scene.environment,
    };
    let reference_options = ReferenceOptions {
        samples: options.samples,
        seed: options.seed,
        quadrature: Quadrature::default().refined(options.quadrature),
        ..ReferenceOptions::default()
    };
    let edge_radius =
        reference::shadow_edge_radius_mm(gpu.shadow_texel_mm, gpu.nominal_mm_per_texel);
    progress.reference_started(options.samples, scene.environment);
    let point_done = || progress.point_done();
    let reference = reference::compute_reference(
        &setup,
        Some(&gpu.irradiance),
        edge_radius,
        &reference_options,
        Some(&point_done),
    );
    progress.reference_finished(&reference);
    let comparisons: Vec<_> = gpu
        .runs
        .iter()
        .map(|run| reference::compare(&reference, run))
        .collect();
    let report = Report::new(
        scene.label,
        &setup,
        &reference_options,
        &gpu,
        &reference,
        &comparisons,
    );
    Ok(ReferenceCheck {
        gpu,
        reference,
        comparisons,
        options: reference_options,
        report,
    })
}

/// Which frame of a moving model was measured, as the report records it.
#[derive(Debug, Serialize)]
pub struct FrameRecord {
    /// The moment asked for, seconds.
    pub time_s: Option<f32>,
    /// The moment of the clip that was drawn (held at the clip's ends).
    pub clip_time_s: Option<f32>,
    /// The clip's name, if a clip was played.
    pub clip: Option<String>,
    /// The clip's index in the rig's clips.
    pub clip_index: Option<usize>,
    /// The morph weights asked for by name, set after the clip.
    pub morphs: BTreeMap<String, f32>,
    /// Every morph target's weight in the frame, clip and asked-for morphs together.
    pub weights: Vec<TargetWeight>,
    /// The largest distance a vertex moved from the model as loaded, mm.
    pub max_displacement_mm: f32,
}

/// One morph target's weight in a [`FrameRecord`].
#[derive(Debug, Serialize)]
pub struct TargetWeight {
    /// The name of the node that carries the target.
    pub node: String,
    /// The target's name.
    pub target: String,
    /// Its weight in the frame (usually 0 to 1).
    pub weight: f32,
}

impl FrameRecord {
    /// The record of `pose` of `model` (which has a rig), `posed` being the model deformed to it:
    /// clip `clip_index` at `time_s` with `morphs` set after it. `None` if the model has no rig.
    pub fn new(
        model: &Model,
        posed: &Model,
        pose: &Pose,
        mm_per_unit: f32,
        time_s: Option<f32>,
        clip_index: Option<usize>,
        morphs: BTreeMap<String, f32>,
    ) -> Option<FrameRecord> {
        let rig = model.rig.as_deref()?;
        let clip_time_s = clip_index.map(|c| rig.wrap_time(c, time_s.unwrap_or(0.0), false));
        let weights = rig
            .nodes
            .iter()
            .enumerate()
            .flat_map(|(i, node)| {
                node.target_names
                    .iter()
                    .enumerate()
                    .map(move |(k, target)| TargetWeight {
                        node: node.name.clone(),
                        target: target.clone(),
                        weight: pose
                            .weights
                            .get(i)
                            .and_then(|w| w.get(k))
                            .copied()
                            .unwrap_or(0.0),
                    })
            })
            .collect();
        let max_displacement_mm = model
            .primitives
            .iter()
            .zip(&posed.primitives)
            .flat_map(|(a, b)| a.vertices.iter().zip(&b.vertices))
            .map(|(a, b)| {
                glam::Vec3::from(a.position).distance(glam::Vec3::from(b.position)) * mm_per_unit
            })
            .fold(0.0f32, f32::max);
        Some(FrameRecord {
            time_s,
            clip_time_s,
            clip: clip_index
                .and_then(|c| rig.clips.get(c))
                .map(|c| c.name.clone()),
            clip_index,
            morphs,
            weights,
            max_displacement_mm,
        })
    }
}

/// The report as written (JSON): the reference's own, and the frame (`null`: the model as
/// loaded, its rest pose if it moves).
#[derive(Serialize)]
struct ReportFile<'a> {
    #[serde(flatten)]
    report: &'a Report,
    pose: Option<&'a FrameRecord>,
}

/// The report file's bytes, pretty-printed JSON.
pub fn report_json(report: &Report, pose: Option<&FrameRecord>) -> serde_json::Result<Vec<u8>> {
    serde_json::to_vec_pretty(&ReportFile { report, pose })
}
