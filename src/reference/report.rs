//! How far the GPU is from the reference: per-sample errors ([`compare`]), split by where the
//! samples lie ([`split`]), the worst points, the report written as JSON and text, the error
//! images and the samples as CSV.

use super::*;

/// The GPU's result against the reference, for one method and stretch setting.
pub struct Comparison {
    /// The run's method.
    pub method: ScatterMethod,
    /// The run's stretch setting.
    pub stretch: bool,
    /// `tsd, stretch on`, `ssss`, ...
    pub label: String,
    /// Σ wᵢ·Gaussianᵢ at each sample's atlas UV, or at its pixel in screen space (NaN where the
    /// method has no value there).
    pub gpu: Vec<[f64; 3]>,
    /// GPU / reference − 1 per point and channel, the reference from the CPU irradiance: the
    /// whole method ([`stats::relative_errors`]; NaN where either has no value).
    pub errors_cpu: Vec<[f64; 3]>,
    /// The same against the reference from the GPU's irradiance atlas: the diffusion alone.
    pub errors_gpu: Option<Vec<[f64; 3]>>,
}

/// `run` looked up at every sample point of `reference` (at its atlas UV, or the pixel it projects
/// to), and its relative errors.
pub fn compare(reference: &Reference, run: &GpuRun) -> Comparison {
    let gpu: Vec<[f64; 3]> = reference
        .points
        .iter()
        .map(|p| match &run.scattered {
            Scattered::Atlas(diffuse) => diffuse
                .sample(p.atlas_uv, false)
                .map_or([f64::NAN; 3], |v| v.map(|c| c as f64)),
            Scattered::Screen(image) => image.at(p.position),
        })
        .collect();
    let errors_cpu = relative_errors(&gpu, &reference.with_cpu_irradiance);
    let errors_gpu = reference
        .with_gpu_irradiance
        .as_ref()
        .map(|r| relative_errors(&gpu, r));
    Comparison {
        method: run.method,
        stretch: run.stretch,
        label: run.label(),
        gpu,
        errors_cpu,
        errors_gpu,
    }
}

// ---- the report ----

/// The error over all points and over the kinds of place where it comes from. Away from shadow
/// edges, the points fall into exactly one of `smooth`, `near_seams` and `folds`.
#[derive(Clone, Debug, Serialize)]
pub struct Split {
    /// Every point with a value.
    pub all: ErrorStats,
    /// Leaving out points within `shadow_edge_radius_mm` of a shadow edge.
    pub away_from_shadow_edges: ErrorStats,
    /// Away from shadow edges, seams and folds: what the atlas blur does on open, gently curved
    /// skin (texel size, stretch, curvature).
    pub smooth: ErrorStats,
    /// Within `seam_radius_mm` of a seam (not on a fold, not near a shadow edge).
    pub near_seams: ErrorStats,
    /// Where the surface comes back within the profile's reach or ends (not near a shadow edge).
    pub folds: ErrorStats,
}

/// The statistics of `errors` (one per sample point of `r`) over all points and by kind of place.
pub fn split(errors: &[[f64; 3]], r: &Reference) -> Split {
    let (edge, seam, fold) = (&r.near_shadow_edge, &r.near_seam, &r.fold);
    Split {
        all: summarize(errors, |_| true),
        away_from_shadow_edges: summarize(errors, |i| !edge[i]),
        smooth: summarize(errors, |i| !edge[i] && !seam[i] && !fold[i]),
        near_seams: summarize(errors, |i| !edge[i] && seam[i] && !fold[i]),
        folds: summarize(errors, |i| !edge[i] && fold[i]),
    }
}

/// One of a run's points of largest error, as the report lists it.
#[derive(Clone, Debug, Serialize)]
pub struct WorstPoint {
    /// Position in mm (the model's coordinates times mm per unit).
    pub position_mm: [f32; 3],
    /// In the model's own units.
    pub position: [f32; 3],
    /// The point's atlas UV, [0, 1]², v = 0 at row 0.
    pub atlas_uv: [f32; 2],
    /// The atlas texel (column, row) that UV falls in.
    pub texel: [u32; 2],
    /// The reference from the CPU irradiance, linear RGB.
    pub reference: [f64; 3],
    /// The GPU's value there, linear RGB.
    pub gpu: [f64; 3],
    /// gpu / reference − 1 per channel.
    pub relative_error: [f64; 3],
    /// See [`Reference::near_shadow_edge`].
    pub near_shadow_edge: bool,
    /// See [`Reference::near_seam`].
    pub near_seam: bool,
    /// See [`Reference::fold`].
    pub fold: bool,
}

/// One GPU run in the report.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    /// tsd or ssss.
    pub method: String,
    /// The run's stretch setting.
    pub stretch: bool,
    /// Sample points this method has a value at (ssss: those the camera sees).
    pub points_with_values: usize,
    /// GPU against the reference computed from the CPU irradiance: the whole method.
    pub against_cpu_irradiance: Split,
    /// GPU against the reference computed from the GPU's own irradiance atlas: the diffusion
    /// alone (curvature, seams, stretch, texel size of the blurs).
    pub against_gpu_irradiance: Option<Split>,
    /// Largest errors against the CPU-irradiance reference, largest first.
    pub worst_points: Vec<WorstPoint>,
}

/// One Gaussian's discrete kernel mass Σ G·dA over the sample points (1 on flat, open skin).
#[derive(Clone, Debug, Serialize)]
pub struct KernelMass {
    /// The Gaussian's variance v, mm².
    pub variance_mm2: f64,
    /// Its quadrature's sub-triangle size, mm.
    pub spacing_mm: f32,
    /// Its quadrature's cut-off radius, mm.
    pub cutoff_mm: f32,
    /// Mean over the points.
    pub mean: f64,
    /// 5th percentile over the points.
    pub p05: f64,
    /// Median over the points.
    pub median: f64,
    /// 95th percentile over the points.
    pub p95: f64,
}

/// What `dermis reference` writes as JSON: the setup, the counts of each kind of place, and per
/// GPU run the error statistics.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The model's label (its file, say).
    pub model: String,
    /// mm per model unit.
    pub mm_per_unit: f32,
    /// Skin triangles integrated over ([`Reference::triangles`]).
    pub skin_triangles: usize,
    /// Their area, mm².
    pub surface_area_mm2: f64,
    /// See [`Reference::excluded_triangles`].
    pub excluded_triangles: usize,
    /// Their area, mm².
    pub excluded_area_mm2: f64,
    /// The profile's name.
    pub profile: String,
    /// The lights in their `--light` form.
    pub lights: Vec<String>,
    /// The environment (name, rotation in degrees, intensity), if one lights the model.
    pub environment: Option<(String, f32, f32)>,
    /// The ray estimate's own relative noise in the environment's light, RMS over the vertices
    /// (red, green, blue), with `environment_rays` rays a vertex.
    pub environment_noise: Option<[f64; 3]>,
    /// Rays per vertex of the environment estimate, where an environment lights the model.
    pub environment_rays: Option<usize>,
    /// Side of the irradiance atlas, texels.
    pub irradiance_size: u32,
    /// Side of the shadow maps, texels.
    pub shadow_size: u32,
    /// The renderer's mean mm per atlas texel.
    pub nominal_mm_per_texel: f32,
    /// Pre-scatter share of the albedo.
    pub mix: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    /// Specular intensity ρs.
    pub rho_s: f32,
    /// Whether the specular was on (then the light that enters is less what it reflects, the
    /// ρdt factor; the specular itself is not in the exitance compared).
    pub specular: bool,
    /// Sample points.
    pub samples: usize,
    /// Their seed.
    pub seed: u64,
    /// The convolution's quadrature.
    pub quadrature: Quadrature,
    /// Cell size of the shadow-ray grid on triangles a shadow edge crosses, mm.
    pub visibility_cell_mm: f32,
    /// See [`Reference::shadow_edge_radius_mm`].
    pub shadow_edge_radius_mm: f32,
    /// See [`Reference::shadow_edge_triangles`].
    pub shadow_edge_triangles: Vec<Option<usize>>,
    /// Points near a shadow edge.
    pub points_near_shadow_edges: usize,
    /// See [`Reference::seam_radius_mm`].
    pub seam_radius_mm: f32,
    /// See [`Reference::seam_edges`].
    pub seam_edges: usize,
    /// Points near a seam.
    pub points_near_seams: usize,
    /// See [`ReferenceOptions::fold_tolerance`].
    pub fold_tolerance: f64,
    /// Points on a fold.
    pub points_on_folds: usize,
    /// See [`Reference::evaluations`].
    pub integrand_evaluations: u64,
    /// Wall-clock time of the GPU part, seconds.
    pub gpu_seconds: f64,
    /// Wall-clock time of the CPU reference, seconds.
    pub reference_seconds: f64,
    /// The GPU irradiance atlas against the CPU irradiance at the sample points.
    pub irradiance_gpu_vs_cpu: Option<Split>,
    /// Per Gaussian: the discrete kernel mass Σ G·dA over the samples (1 on flat skin; more where
    /// the surface folds back within reach; less near an open boundary).
    pub kernel_mass: Vec<KernelMass>,
    /// One per GPU run, in the order of [`GpuAtlases::runs`].
    pub runs: Vec<RunReport>,
}

/// Up to this many points of largest error in a report.
pub const WORST_POINTS: usize = 12;

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((q * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)]
}

impl Report {
    /// The report of one check: `comparisons` one per run of `gpu`, in order.
    pub fn new(
        label: &str,
        setup: &Setup,
        options: &ReferenceOptions,
        gpu: &GpuAtlases,
        reference: &Reference,
        comparisons: &[Comparison],
    ) -> Self {
        let s = setup.settings;
        let near = &reference.near_shadow_edge;
        let irradiance_gpu_vs_cpu = reference.irradiance_gpu.as_ref().map(|g| {
            let g: Vec<[f64; 3]> = g.iter().map(|e| e.map(|c| c as f64)).collect();
            let c: Vec<[f64; 3]> = reference
                .irradiance_cpu
                .iter()
                .map(|e| e.map(|c| c as f64))
                .collect();
            split(&relative_errors(&g, &c), reference)
        });
        let kernel_mass = reference
            .terms
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut m: Vec<f64> = reference.kernel_mass.iter().map(|k| k[i]).collect();
                m.sort_by(f64::total_cmp);
                KernelMass {
                    variance_mm2: t.variance_mm2,
                    spacing_mm: t.spacing_mm,
                    cutoff_mm: t.cutoff_mm,
                    mean: m.iter().sum::<f64>() / m.len().max(1) as f64,
                    p05: percentile(&m, 0.05),
                    median: percentile(&m, 0.5),
                    p95: percentile(&m, 0.95),
                }
            })
            .collect();
        let runs = comparisons
            .iter()
            .map(|c| {
                let mut order: Vec<usize> = (0..c.errors_cpu.len())
                    .filter(|&i| dominant(&c.errors_cpu[i]).is_finite())
                    .collect();
                order.sort_by(|&a, &b| {
                    dominant(&c.errors_cpu[b])
                        .abs()
                        .total_cmp(&dominant(&c.errors_cpu[a]).abs())
                });
                let worst_points = order
                    .iter()
                    .take(WORST_POINTS)
                    .map(|&i| {
                        let p = &reference.points[i];
                        WorstPoint {
                            position_mm: p.position.to_array(),
                            position: (p.position / s.mm_per_unit).to_array(),
                            atlas_uv: p.atlas_uv.to_array(),
                            texel: gpu.irradiance.texel_of(p.atlas_uv),
                            reference: reference.with_cpu_irradiance[i],
                            gpu: c.gpu[i],
                            relative_error: c.errors_cpu[i],
                            near_shadow_edge: near[i],
                            near_seam: reference.near_seam[i],
                            fold: reference.fold[i],
                        }
                    })
                    .collect();
                RunReport {
                    method: c.method.key().to_string(),
                    stretch: c.stretch,
                    points_with_values: c.gpu.iter().filter(|v| v[0].is_finite()).count(),
                    against_cpu_irradiance: split(&c.errors_cpu, reference),
                    against_gpu_irradiance: c.errors_gpu.as_ref().map(|e| split(e, reference)),
                    worst_points,
                }
            })
            .collect();
        Report {
            model: label.to_string(),
            mm_per_unit: s.mm_per_unit,
            skin_triangles: reference.triangles,
            surface_area_mm2: reference.surface_area_mm2,
            excluded_triangles: reference.excluded_triangles,
            excluded_area_mm2: reference.excluded_area_mm2,
            profile: setup.profile.name.clone(),
            lights: setup.lights.iter().map(|l| l.to_cli_string()).collect(),
            environment: setup
                .environment
                .map(|e| (e.light.name.clone(), e.rotate_deg, e.intensity)),
            environment_noise: reference.environment_noise,
            environment_rays: reference.environment_noise.map(|_| environment::RAYS),
            irradiance_size: s.irradiance_size,
            shadow_size: s.shadow_size,
            nominal_mm_per_texel: gpu.nominal_mm_per_texel,
            mix: s.mix,
            roughness: s.roughness,
            rho_s: s.rho_s,
            specular: s.specular,
            samples: reference.points.len(),
            seed: options.seed,
            quadrature: options.quadrature,
            visibility_cell_mm: options.visibility_cell_mm,
            shadow_edge_radius_mm: reference.shadow_edge_radius_mm,
            shadow_edge_triangles: reference.shadow_edge_triangles.clone(),
            points_near_shadow_edges: near.iter().filter(|&&b| b).count(),
            seam_radius_mm: reference.seam_radius_mm,
            seam_edges: reference.seam_edges,
            points_near_seams: reference.near_seam.iter().filter(|&&b| b).count(),
            fold_tolerance: options.fold_tolerance,
            points_on_folds: reference.fold.iter().filter(|&&b| b).count(),
            integrand_evaluations: reference.evaluations,
            gpu_seconds: gpu.seconds,
            reference_seconds: reference.seconds,
            irradiance_gpu_vs_cpu,
            kernel_mass,
            runs,
        }
    }
}

/// The error picture: per comparison a row of [atlas, head], then a colour bar from −scale
/// (blue: the GPU too dark) to +scale (red: too bright). Colours show the signed relative error of
/// whichever channel is furthest off, against the reference from the CPU irradiance, or with
/// `against_gpu_irradiance` from the GPU's (the diffusion alone).
#[allow(clippy::too_many_arguments)]
pub fn error_image(
    model: &Model,
    camera: &Camera,
    gpu: &GpuAtlases,
    reference: &Reference,
    comparisons: &[Comparison],
    against_gpu_irradiance: bool,
    side: u32,
    scale: f64,
) -> (u32, u32, Vec<u8>) {
    let index = heatmap::UvIndex::new(
        reference
            .points
            .iter()
            .map(|p| p.atlas_uv)
            .collect::<Vec<Vec2>>(),
    );
    let rows: Vec<Vec<Vec<u8>>> = comparisons
        .iter()
        .map(|c| {
            let errors = match (&c.errors_gpu, against_gpu_irradiance) {
                (Some(e), true) => e,
                _ => &c.errors_cpu,
            };
            let values: Vec<f64> = errors.iter().map(dominant).collect();
            vec![
                heatmap::atlas_panel(&gpu.coverage, gpu.size, side, &index, &values, scale),
                heatmap::head_panel(model, camera, side, &index, &values, scale),
            ]
        })
        .collect();
    heatmap::compose(&rows, side)
}

/// One line per sample point: where it is, what kind of place, the references and the GPU's values.
pub fn points_csv(reference: &Reference, comparisons: &[Comparison]) -> String {
    use std::fmt::Write;
    let mut out = String::from(
        "x_mm,y_mm,z_mm,u,v,face_nx,face_ny,face_nz,nx,ny,nz,shadow_edge,seam,fold,ref_cpu_r,ref_cpu_g,ref_cpu_b,ref_gpu_r,ref_gpu_g,ref_gpu_b,\
         irr_cpu_r,irr_cpu_g,irr_cpu_b,irr_gpu_r,irr_gpu_g,irr_gpu_b",
    );
    for c in comparisons {
        let tag = match (c.method, c.stretch) {
            (ScatterMethod::ScreenSpace, _) => "ssss",
            (_, true) => "stretch",
            (_, false) => "nostretch",
        };
        let _ = write!(out, ",gpu_{tag}_r,gpu_{tag}_g,gpu_{tag}_b");
    }
    out.push('\n');
    let nan3 = [f64::NAN; 3];
    for (i, p) in reference.points.iter().enumerate() {
        let rg = reference
            .with_gpu_irradiance
            .as_ref()
            .map_or(nan3, |v| v[i]);
        let ic = reference.irradiance_cpu[i].map(|c| c as f64);
        let [face, shading] = reference.normals[i];
        let ig = reference
            .irradiance_gpu
            .as_ref()
            .map_or(nan3, |v| v[i].map(|c| c as f64));
        let _ = write!(
            out,
            "{:.4},{:.4},{:.4},{:.6},{:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{},{},{}",
            p.position.x,
            p.position.y,
            p.position.z,
            p.atlas_uv.x,
            p.atlas_uv.y,
            face.x,
            face.y,
            face.z,
            shading.x,
            shading.y,
            shading.z,
            reference.near_shadow_edge[i] as u8,
            reference.near_seam[i] as u8,
            reference.fold[i] as u8
        );
        for v in [reference.with_cpu_irradiance[i], rg, ic, ig]
            .iter()
            .chain(comparisons.iter().map(|c| &c.gpu[i]))
        {
            let _ = write!(out, ",{:.6e},{:.6e},{:.6e}", v[0], v[1], v[2]);
        }
        out.push('\n');
    }
    out
}
