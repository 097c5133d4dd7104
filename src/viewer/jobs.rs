//! Work that does not hold up the frame: models and profiles loaded on background threads, file
//! dialogs, and what the frame does with their results when they come back.

use std::path::{Path, PathBuf};

use super::Viewer;
use super::settings::PanelSettings;
use crate::scene::spec::{LoadedModel, ModelSpec};
use crate::skin::profile::Profile;

/// What a background thread hands back.
pub(super) enum JobResult {
    Model(Result<Box<LoadedModel>, String>),
    Profile(Result<Profile, String>, ProfileChoice),
    ModelDialog(Option<PathBuf>),
    ProfileDialog(Option<PathBuf>),
    EnvironmentDialog(Option<PathBuf>),
}

#[derive(Clone, Debug, PartialEq)]
pub(super) struct ProfileChoice {
    pub(super) preset: String,
    pub(super) file: Option<PathBuf>,
}

impl ProfileChoice {
    pub(super) fn of(panel: &PanelSettings) -> Self {
        Self {
            preset: panel.profile_preset.clone(),
            file: panel.profile_file.clone(),
        }
    }

    pub(super) fn load(&self) -> Result<Profile, String> {
        match &self.file {
            Some(path) => Profile::load(path).map_err(|e| e.to_string()),
            None => Profile::preset(&self.preset).map_err(|e| e.to_string()),
        }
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
        self.session.busy = Some(format!(
            "loading profile {}…",
            choice
                .file
                .as_ref()
                .map_or(choice.preset.clone(), |f| f.display().to_string())
        ));
        let tx = self.jobs.0.clone();
        // Taken at once so that the same choice is not started twice.
        self.profile_requested = choice.clone();
        std::thread::spawn(move || {
            let result = choice.load();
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
                JobResult::Profile(Ok(profile), choice) => {
                    self.session.busy = None;
                    self.profile = profile;
                    self.profile_in_use = choice;
                    let settings = self.renderer.settings().clone();
                    self.rebuild(settings);
                    self.session.info(format!("profile {}", self.profile.name));
                }
                JobResult::Profile(Err(e), _) => {
                    self.session.busy = None;
                    self.session.error(format!("cannot use the profile: {e}"));
                    // Back to the profile in use.
                    self.session.panel.profile_preset = self.profile_in_use.preset.clone();
                    self.session.panel.profile_file = self.profile_in_use.file.clone();
                    self.profile_requested = self.profile_in_use.clone();
                }
                JobResult::ModelDialog(Some(path)) => self.start_model_load(path),
                JobResult::ProfileDialog(Some(path)) => {
                    self.session.profile_path_text = path.display().to_string();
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
