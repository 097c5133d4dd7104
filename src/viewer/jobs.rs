//! Work that does not hold up the frame: models and profiles loaded on background threads, file
//! dialogs, and what the frame does with their results when they come back.

use std::path::{Path, PathBuf};

use super::Viewer;
use super::settings::PanelSettings;
use crate::scene::spec::{LoadedModel, ModelSpec};
use crate::skin::physio::Physiology;
use crate::skin::profile::Profile;

/// What a background thread hands back.
pub(super) enum JobResult {
    Model(Result<Box<LoadedModel>, String>),
    /// The profile, with a line about how it was made (a physiology fit), or why it could not be.
    Profile(Result<(Profile, Option<String>), String>, ProfileChoice),
    ModelDialog(Option<PathBuf>),
    ProfileDialog(Option<PathBuf>),
    EnvironmentDialog(Option<PathBuf>),
}

#[derive(Clone, Debug, PartialEq)]
pub(super) struct ProfileChoice {
    pub(super) preset: String,
    pub(super) file: Option<PathBuf>,
    /// Skin from physiology: wins over the file and the preset.
    pub(super) physiology: Option<Physiology>,
}

impl ProfileChoice {
    pub(super) fn of(panel: &PanelSettings) -> Self {
        Self {
            preset: panel.profile_preset.clone(),
            file: panel.profile_file.clone(),
            physiology: panel.physiology,
        }
    }

    /// The profile; a physiology's is fitted on `chain` (the renderer's variances) where given.
    pub(super) fn load(&self, chain: Option<&[f64]>) -> Result<(Profile, Option<String>), String> {
        if let Some(p) = &self.physiology {
            return super::physiology::fit(p, chain)
                .map(|(profile, report)| (profile, Some(report)));
        }
        let profile = match &self.file {
            Some(path) => Profile::load(path).map_err(|e| e.to_string()),
            None => Profile::preset(&self.preset).map_err(|e| e.to_string()),
        }?;
        Ok((profile, None))
    }
}

impl Viewer {
    pub(super) fn start_model_load(&mut self, path: PathBuf) {
        if self.session.busy.is_some() {
            self.session
                .error("still busy; try again when the current load has finished");
            return;
        }
        self.session.busy = Some(format!("loading {}…", path.display()));
        let current = self.model_source.clone();
        let (flip_v, mm_per_unit) = (self.session.flip_v, self.session.mm_per_unit);
        let tx = self.jobs.0.clone();
        std::thread::spawn(move || {
            let result = load_model(&current, &path, flip_v, mm_per_unit).map(Box::new);
            let _ = tx.send(JobResult::Model(result));
        });
    }

    pub(super) fn start_profile_load(&mut self, choice: ProfileChoice) {
        self.session.busy = Some(match (&choice.physiology, &choice.file) {
            (Some(_), _) => "fitting the profile to the physiology…".to_string(),
            (None, Some(f)) => format!("loading profile {}…", f.display()),
            (None, None) => format!("loading profile {}…", choice.preset),
        });
        // From one physiology to the next, only the weights are fitted, on the renderer's chain
        // (which the first physiology fit chose), and swapped in without a rebuild.
        let chain = (choice.physiology.is_some() && self.profile_in_use.physiology.is_some())
            .then(|| self.renderer.chain_variances());
        let tx = self.jobs.0.clone();
        // Taken at once so that the same choice is not started twice.
        self.profile_requested = choice.clone();
        std::thread::spawn(move || {
            let result = choice.load(chain.as_deref());
            let _ = tx.send(JobResult::Profile(result, choice));
        });
    }

    pub(super) fn start_environment_dialog(&mut self) {
        let tx = self.jobs.0.clone();
        std::thread::spawn(move || {
            let picked = rfd::FileDialog::new()
                .set_title("Open an environment (equirectangular panorama)")
                .add_filter("panoramas", &["hdr", "exr"])
                .pick_file();
            let _ = tx.send(JobResult::EnvironmentDialog(picked));
        });
    }

    pub(super) fn start_dialog(&mut self, model: bool) {
        let tx = self.jobs.0.clone();
        std::thread::spawn(move || {
            if model {
                let picked = rfd::FileDialog::new()
                    .set_title("Open a model")
                    .add_filter("models", &["glb", "gltf", "obj"])
                    .pick_file();
                let _ = tx.send(JobResult::ModelDialog(picked));
            } else {
                let picked = rfd::FileDialog::new()
                    .set_title("Open a diffusion profile")
                    .add_filter("profiles", &["toml"])
                    .pick_file();
                let _ = tx.send(JobResult::ProfileDialog(picked));
            }
        });
    }

    pub(super) fn poll_jobs(&mut self) {
        while let Ok(job) = self.jobs.1.try_recv() {
            match job {
                JobResult::Model(Ok(loaded)) => {
                    let loaded = *loaded;
                    self.session.busy = None;
                    self.model = loaded.model;
                    self.session.mm_per_unit = loaded.mm_per_unit;
                    self.session.model_label = loaded.label.clone();
                    self.session.model_path = loaded.source.path.clone();
                    self.session.model_path_text = loaded
                        .source
                        .path
                        .as_ref()
                        .map(|p| p.display().to_string())
                        .unwrap_or_default();
                    self.session.flip_v = loaded.source.flip_v;
                    self.model_source = loaded.source;
                    self.window.set_title(&format!("dermis — {}", loaded.label));
                    let mut settings = self.renderer.settings().clone();
                    settings.mm_per_unit = loaded.mm_per_unit;
                    let settings = self.session.panel.apply_to(&settings);
                    self.rebuild_for_model(settings);
                    self.session.info(format!("opened {}", loaded.label));
                }
                JobResult::Model(Err(e)) => {
                    self.session.busy = None;
                    self.session.error(e);
                }
                JobResult::Profile(Ok((profile, report)), choice) => {
                    self.session.busy = None;
                    let variances: Vec<f64> =
                        profile.gaussians.iter().map(|g| g.variance_mm2).collect();
                    let on_chain = variances == self.renderer.chain_variances();
                    self.profile = profile;
                    self.profile_in_use = choice;
                    if on_chain {
                        // Same Gaussians: new weights, no new renderer.
                        if let Err(e) = self.renderer.set_profile(&self.ctx, &self.profile) {
                            self.session.error(format!("cannot use the profile: {e}"));
                        }
                    } else {
                        let settings = self.renderer.settings().clone();
                        self.rebuild(settings);
                    }
                    match report {
                        Some(line) => {
                            log::info!(
                                "profile from physiology{}: {line}",
                                if on_chain {
                                    " (swapped in)"
                                } else {
                                    " (renderer rebuilt)"
                                }
                            );
                            self.session.physio_report = Some(line);
                        }
                        None => {
                            self.session.physio_report = None;
                            self.session.info(format!("profile {}", self.profile.name));
                        }
                    }
                }
                JobResult::Profile(Err(e), _) => {
                    self.session.busy = None;
                    self.session.error(format!("cannot use the profile: {e}"));
                    // Back to the profile in use.
                    self.session.panel.profile_preset = self.profile_in_use.preset.clone();
                    self.session.panel.profile_file = self.profile_in_use.file.clone();
                    self.session.panel.physiology = self.profile_in_use.physiology;
                    self.profile_requested = self.profile_in_use.clone();
                }
                JobResult::ModelDialog(Some(path)) => self.start_model_load(path),
                JobResult::ProfileDialog(Some(path)) => {
                    self.session.profile_path_text = path.display().to_string();
                    self.session.panel.physiology = None;
                    self.session.panel.profile_file = Some(path);
                }
                JobResult::EnvironmentDialog(Some(path)) => {
                    self.session.environment.path_text = path.display().to_string();
                    self.load_environment(&crate::scene::environment::EnvironmentChoice::File(
                        path,
                    ));
                }
                JobResult::ModelDialog(None)
                | JobResult::ProfileDialog(None)
                | JobResult::EnvironmentDialog(None) => {
                    self.session.info(
                        "no file chosen (where no file dialog is available, type the path, or drop the file on the window)",
                    );
                }
            }
        }
    }
}

/// Loads `path` for the viewer ("open" and "reload model"). The model in use again keeps every
/// option it was loaded with (the texture overrides, and the scale as the panel has it); only flip
/// V is as the panel says. Another file starts from its own defaults. The error says which file.
pub fn load_model(
    current: &ModelSpec,
    path: &Path,
    flip_v: bool,
    mm_per_unit: f32,
) -> Result<LoadedModel, String> {
    let spec = if current.path.as_deref() == Some(path) {
        ModelSpec {
            flip_v,
            mm_per_unit: Some(mm_per_unit),
            ..current.clone()
        }
    } else {
        ModelSpec {
            path: Some(path.to_path_buf()),
            flip_v,
            ..ModelSpec::default()
        }
    };
    spec.load(None)
        .map_err(|e| format!("cannot open {}: {e}", path.display()))
}
