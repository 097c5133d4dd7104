//! The viewer's settings applied: the panel's session pushed into the renderer each frame (a new
//! renderer where a rebuild field changed), the environment loaded, the settings reset and saved,
//! and the GPU's uncaptured errors gathered.

use super::*;

impl Viewer {
    /// Lights the model by another environment (prefiltered and, the first time, the mesh's
    /// occlusion: a second or two, in this frame).
    pub(super) fn load_environment(
        &mut self,
        choice: &crate::scene::environment::EnvironmentChoice,
    ) {
        let mut warnings = Vec::new();
        match choice.load(&mut |w| warnings.push(w)) {
            Ok(env) => {
                let e = &self.session.environment;
                self.environment =
                    env.as_ref()
                        .map(|env| crate::render::environment::EnvironmentSettings {
                            light: crate::ibl::EnvironmentLight::new(env),
                            rotate_deg: e.rotate_deg,
                            intensity: e.intensity,
                        });
                self.renderer
                    .set_environment(&self.ctx, self.environment.clone());
                self.session.environment.name =
                    env.map_or("none".to_string(), |env| env.name.clone());
                let name = self.session.environment.name.clone();
                self.session.info(format!("environment: {name}"));
            }
            Err(e) => self.session.error(e.to_string()),
        }
        for w in warnings {
            self.session.error(w);
        }
    }

    /// Pushes the session's settings into the renderer; a new renderer where needed.
    pub(super) fn apply_session(&mut self) {
        let mut base = self.renderer.settings().clone();
        base.mm_per_unit = self.session.mm_per_unit;
        let env = &self.session.environment;
        base.background_environment = env.background;
        self.renderer
            .set_environment_transform(env.rotate_deg, env.intensity);
        let wanted = self.session.panel.apply_to(&base);
        let choice = ProfileChoice::of(&self.session.panel);
        if choice != self.profile_requested && self.session.busy.is_none() {
            self.start_profile_load(choice);
        }
        let next = wanted.clone();
        match self.renderer.update_settings(&self.ctx, |s| *s = next) {
            Ok(SettingsChange::NeedsRebuild(_)) => self.rebuild(wanted),
            Ok(SettingsChange::Applied | SettingsChange::None) => {}
            Err(e) => self
                .session
                .error(format!("cannot use these settings: {e}")),
        }
    }

    /// A new renderer for `settings` (and the current model and profile); on failure the old one
    /// stays and the panel goes back to its settings.
    pub(super) fn rebuild(&mut self, settings: RenderSettings) {
        let t0 = Instant::now();
        match SkinRenderer::new(&self.ctx, &self.model, &self.profile, settings) {
            Ok(mut r) => {
                r.set_environment(&self.ctx, self.environment.clone());
                self.use_renderer(r);
                log::info!("renderer rebuilt in {:.2} s", t0.elapsed().as_secs_f32());
            }
            Err(e) => {
                let old = self.renderer.settings().clone();
                self.session
                    .error(format!("cannot use these settings: {e}"));
                self.session.panel.irradiance_size = old.irradiance_size;
                self.session.panel.shadow_size = old.shadow_size;
                self.session.panel.shadow_maps = old.shadow_maps;
                self.session.panel.visibility = old.visibility;
                self.session.mm_per_unit = old.mm_per_unit;
            }
        }
    }

    /// Puts `renderer` in place of the one in use, and tells the panel what it offers.
    pub(super) fn use_renderer(&mut self, renderer: SkinRenderer) {
        self.renderer = renderer;
        self.session.timeline.renderer_replaced();
        self.session.views = self.renderer.available_views();
        if !self.session.views.contains(&self.session.panel.view) {
            self.session.panel.view = DebugView::Final;
        }
        let (c, r) = self.renderer.bounds();
        self.session.center = c;
        self.session.radius = r;
        self.session.orbit.center = c;
        self.session.orbit.radius = r;
        self.session.timestamps = self.renderer.timer().enabled();
        self.session.timings.clear();
        self.free_thumbs();
    }

    pub(super) fn rebuild_for_model(&mut self, settings: RenderSettings) {
        self.rebuild(settings);
        let (center, radius) = self.renderer.bounds();
        let aspect = self.view_target.size.0 as f32 / self.view_target.size.1.max(1) as f32;
        let (min, max) = crate::render::model_bounds(&self.model);
        let camera = crate::scene::camera::Camera::framing(min, max, aspect);
        self.session.orbit = OrbitCamera::from_camera(&camera, center, radius);
        self.session.home = self.session.orbit.clone();
    }

    pub(super) fn reset_settings(&mut self) {
        self.session.panel = self.reset_panel.clone();
        self.session.lights = self.reset_lights.clone();
        self.session.selected_light = 0;
        self.session.orbit = self.session.home.clone();
        if let Some(path) = &self.config_path {
            self.session
                .info(format!("settings reset (kept in {})", path.display()));
        }
        self.save_config();
    }

    pub(super) fn collect_gpu_errors(&mut self) {
        if self.frames.is_some() {
            // A scripted run reports them at its end and fails.
            return;
        }
        for e in self.take_gpu_errors() {
            self.session.error(format!("GPU: {e}"));
        }
    }

    pub(super) fn take_gpu_errors(&self) -> Vec<String> {
        self.gpu_errors
            .lock()
            .map(|mut l| std::mem::take(&mut *l))
            .unwrap_or_default()
    }

    pub(super) fn save_config(&mut self) {
        self.last_save = Instant::now();
        let Some(path) = self.config_path.clone() else {
            return;
        };
        let config = ViewerConfig::with_lights(self.session.panel.clone(), &self.session.lights);
        if self.saved.as_ref() == Some(&config) {
            return;
        }
        match config.save(&path) {
            Ok(()) => self.saved = Some(config),
            Err(e) => {
                self.session.error(e.to_string());
                // Do not retry every two seconds with the same error.
                self.saved = Some(config);
            }
        }
    }
}
