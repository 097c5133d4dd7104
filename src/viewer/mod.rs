//! The interactive viewer (`dermis view`): a winit window, the skin renderer drawing into a
//! texture that an egui panel shows beside its controls, and the loop that keeps both going
//! through resizes, minimising and lost surfaces.
//!
//! One frame: the panel's UI runs (and edits the `panel::Session`); the session is pushed into
//! the renderer (a new renderer only where an atlas size, the scale, the profile or the model
//! changed); the renderer records its passes into the 3D view's texture; egui draws over the
//! window's surface in a second pass; both are submitted and the surface is presented.
//! Thumbnails of the intermediates are refreshed after the frame, from what it left in the
//! atlases. A lost GPU device is replaced at the start of the next frame (`device_loss`).
//!
//! This module holds the app and its frame; beside it are the settings applied (`apply`), the
//! window's surface (`surface`), the
//! thumbnails and the textures the panel shows (`thumbnails`), the work done on background
//! threads (`jobs`), screenshots (`screenshot`) and the scripted run's hooks (`scripted`).

mod apply;
mod device_loss;
mod jobs;
pub mod orbit;
pub mod panel;
pub mod physiology;
mod screenshot;
mod scripted;
pub mod settings;
mod surface;
mod thumbnails;
pub mod timeline;

pub use jobs::load_model;
pub use screenshot::{SystemClock, timestamped_name, utc_stamp};
pub use surface::pick_surface_format;

use std::path::PathBuf;
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use crate::gpu::{AdapterChoice, GpuContext};
use crate::render::{DebugView, RenderSettings, SettingsChange, SkinRenderer};
use crate::scene::light::Light;
use crate::scene::mesh::Model;
use crate::scene::spec::{ModelSpec, Scene};
use crate::skin::profile::Profile;
use jobs::{JobResult, ProfileChoice};
use orbit::OrbitCamera;
use panel::{Action, Session};
use settings::{PanelSettings, ViewerConfig};
use surface::{attach_window, collect_uncaptured_errors, open_gpu, present_mode};
use thumbnails::ImageTarget;

/// How often the per-pass GPU times are read back (reading waits for the GPU).
const TIMING_PERIOD: Duration = Duration::from_millis(500);
/// How often changed settings are written to the settings file.
const SAVE_PERIOD: Duration = Duration::from_secs(2);

/// Everything `dermis view` decided before the window opens.
pub struct ViewerOptions {
    pub scene: Scene,
    /// The renderer's settings; width and height are those of the 3D view.
    pub settings: RenderSettings,
    /// The panel as it starts (saved settings, overridden by the command line).
    pub panel: PanelSettings,
    /// What "Reset settings" goes back to: the command line over the built-in defaults.
    pub reset_panel: PanelSettings,
    /// The lights "Reset settings" goes back to.
    pub reset_lights: Vec<Light>,
    pub adapter: Option<String>,
    /// Render this many frames, then exit.
    pub frames: Option<u32>,
    /// Where a scripted run saves its last frame.
    pub screenshot: Option<PathBuf>,
    /// Ask for another window size after this many frames (for tests of resizing).
    pub resize_at: Option<(u32, PhysicalSize<u32>)>,
    /// Settings file to keep the panel in; `None` keeps nothing.
    pub config_path: Option<PathBuf>,
    /// Messages to show in the panel from the start (a broken settings file, ...).
    pub messages: Vec<String>,
    /// The file the scene's profile came from (`--profile`), `None` for the built-in one.
    pub scene_profile_file: Option<PathBuf>,
    /// Destroy the GPU device after this many frames (to test the recovery from a lost device).
    pub lose_device_at: Option<u32>,
    /// The animation as it starts (`--animate`, `--morph`, ...).
    pub timeline: timeline::Timeline,
}

/// Opens the window and runs until it is closed (or a scripted run is done).
pub fn run(options: ViewerOptions) -> Result<()> {
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow!(
            "cannot open a window: {e}.\n`dermis view` needs a display (X11 or Wayland). On a machine \
             without one, run it under Xvfb: `Xvfb :99 & DISPLAY=:99 dermis view`, or render images \
             with `dermis render`"
        )
    })?;
    // Frames follow one another through `request_redraw` (see `about_to_wait`); while the window
    // is minimised nothing is asked for and the loop sleeps until an event.
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut app = App {
        options: Some(options),
        viewer: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .context("the window's event loop failed")?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    options: Option<ViewerOptions>,
    viewer: Option<Viewer>,
    error: Option<anyhow::Error>,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, err: anyhow::Error) {
        if self.error.is_none() {
            self.error = Some(err);
        }
        if let Some(v) = self.viewer.as_mut() {
            v.save_config();
        }
        self.viewer = None;
        event_loop.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.viewer.is_some() {
            return;
        }
        let Some(options) = self.options.take() else {
            return;
        };
        match Viewer::new(event_loop, options) {
            Ok(v) => self.viewer = Some(v),
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(viewer) = self.viewer.as_mut() else {
            return;
        };
        match viewer.window_event(event_loop, event) {
            Ok(Flow::Continue) => {}
            Ok(Flow::Exit) => {
                if let Some(v) = self.viewer.as_mut() {
                    v.save_config();
                    let _ = v.ctx.wait_idle();
                }
                self.viewer = None;
                event_loop.exit();
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(v) = &self.viewer
            && !v.minimized()
        {
            v.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(v) = self.viewer.as_mut() {
            v.save_config();
        }
        self.viewer = None;
    }
}

enum Flow {
    Continue,
    Exit,
}

struct Viewer {
    window: Arc<Window>,
    /// How the adapter was chosen, to choose again after a device loss.
    adapter_choice: AdapterChoice,
    surface: wgpu::Surface<'static>,
    surface_config: wgpu::SurfaceConfiguration,
    surface_needs_configure: bool,
    ctx: GpuContext,
    renderer: SkinRenderer,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    view_target: ImageTarget,
    thumbs: Vec<(DebugView, ImageTarget)>,
    /// Which screen-space thumbnail (diffuse, specular, ...) is refreshed next.
    thumb_turn: usize,
    /// The thumbnails were just made: fill them all this frame.
    thumbs_new: bool,
    session: Session,
    model: Model,
    /// What `model` was loaded from, to load it again with the same options.
    model_source: ModelSpec,
    profile: Profile,
    /// The environment every renderer of this window is lit by (prefiltered once).
    environment: Option<crate::render::environment::EnvironmentSettings>,
    /// The choice that gave `profile`, and the last one asked for (loading, or loaded).
    profile_in_use: ProfileChoice,
    profile_requested: ProfileChoice,
    reset_panel: PanelSettings,
    reset_lights: Vec<Light>,
    jobs: (mpsc::Sender<JobResult>, mpsc::Receiver<JobResult>),
    gpu_errors: Arc<Mutex<Vec<String>>>,
    config_path: Option<PathBuf>,
    saved: Option<ViewerConfig>,
    last_save: Instant,
    last_timing: Instant,
    last_frame: Option<Instant>,
    /// Frames drawn so far.
    frames_done: u32,
    frames: Option<u32>,
    screenshot: Option<PathBuf>,
    resize_at: Option<(u32, PhysicalSize<u32>)>,
    /// A resize asked for, when, and whether a scripted run fails if it never comes; a scripted
    /// run does not end before it arrived.
    resize_pending: Option<(PhysicalSize<u32>, Instant, bool)>,
    /// The 3D view size the command line asked for, until the first frame has fitted the
    /// window around it and the panel.
    fit_view: Option<(u32, u32)>,
    frames_after_resize: u32,
    lose_device_at: Option<u32>,
    device_losses: device_loss::LossHistory,
}

impl Viewer {
    fn new(event_loop: &ActiveEventLoop, o: ViewerOptions) -> Result<Self> {
        let scale_guess = event_loop
            .primary_monitor()
            .map_or(1.0, |m| m.scale_factor());
        let panel_px = if o.panel.show_panel {
            (panel::PANEL_WIDTH as f64 * scale_guess).round() as u32
        } else {
            0
        };
        let mut size = PhysicalSize::new(o.settings.width + panel_px, o.settings.height);
        if let Some(m) = event_loop.primary_monitor() {
            let ms = m.size();
            if ms.width > 0 && ms.height > 0 {
                size.width = size.width.min(ms.width);
                size.height = size.height.min(ms.height);
            }
        }
        let attrs = Window::default_attributes()
            .with_title(format!("dermis — {}", o.scene.label))
            .with_inner_size(size);
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("cannot create the window")?,
        );

        let adapter_choice = AdapterChoice::from_env_or(o.adapter.clone());
        let (ctx, surface) = open_gpu(event_loop, &window, &adapter_choice)?;
        let gpu_errors = Arc::new(Mutex::new(Vec::new()));
        collect_uncaptured_errors(&ctx, &gpu_errors);
        let (surface_config, mut egui_renderer) =
            attach_window(&ctx, &surface, &window, o.panel.vsync)?;

        let egui_ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(ctx.device.limits().max_texture_dimension_2d as usize),
        );

        let mut panel = o.panel.clone();
        let mut startup_messages = o.messages.clone();
        let mut settings = panel.apply_to(&o.settings);
        let environment = o.scene.environment.as_ref().map(|e| e.settings());
        let mut renderer =
            match SkinRenderer::new(&ctx, &o.scene.model, &o.scene.profile, settings.clone()) {
                Ok(r) => r,
                // Saved settings this adapter cannot take (an atlas too large, ...): the command
                // line's instead, and say so.
                Err(e) if panel != o.reset_panel => {
                    startup_messages.push(format!(
                        "the saved settings do not work here ({e}); using the defaults"
                    ));
                    panel = o.reset_panel.clone();
                    settings = panel.apply_to(&o.settings);
                    SkinRenderer::new(&ctx, &o.scene.model, &o.scene.profile, settings.clone())
                        .context("building the skin renderer")?
                }
                Err(e) => return Err(anyhow::Error::new(e).context("building the skin renderer")),
            };
        renderer.set_environment(&ctx, environment.clone());
        let view_target = ImageTarget::new(
            &ctx,
            &mut egui_renderer,
            renderer.output_format(),
            (settings.width, settings.height),
            "3d view",
        );

        let (center, radius) = renderer.bounds();
        let camera = o
            .scene
            .camera_for(settings.width as f32 / settings.height as f32);
        let orbit = OrbitCamera::from_camera(&camera, center, radius);
        let mut session = Session {
            panel,
            lights: o.scene.lights.clone(),
            home: orbit.clone(),
            orbit,
            mm_per_unit: o.scene.mm_per_unit,
            mm_per_unit_edit: None,
            flip_v: o.scene.source.flip_v,
            model_label: o.scene.label.clone(),
            model_path: o.scene.source.path.clone(),
            adapter: ctx.describe(),
            views: renderer.available_views(),
            timings: Vec::new(),
            timestamps: renderer.timer().enabled(),
            fps: 0.0,
            frame_ms: 0.0,
            messages: Vec::new(),
            busy: None,
            view_texture: Some((
                view_target.egui_id,
                [view_target.size.0, view_target.size.1],
            )),
            thumbnails: Vec::new(),
            view_size: [settings.width, settings.height],
            actions: Vec::new(),
            config_path: o.config_path.clone(),
            selected_light: 0,
            model_path_text: o
                .scene
                .source
                .path
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            physio_report: None,
            profile_path_text: o
                .scene_profile_file
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            center,
            radius,
            environment: panel::EnvironmentControls {
                name: o
                    .scene
                    .environment
                    .as_ref()
                    .map_or("none".to_string(), |e| e.environment.name.clone()),
                path_text: String::new(),
                intensity: o.scene.environment.as_ref().map_or(1.0, |e| e.intensity),
                rotate_deg: o.scene.environment.as_ref().map_or(0.0, |e| e.rotate_deg),
                background: o.settings.background_environment,
            },
            timeline: o.timeline,
        };
        for m in startup_messages {
            session.error(m);
        }
        if !session.views.contains(&session.panel.view) {
            session.panel.view = DebugView::Final;
        }
        // The scene's profile is what --profile or the default gave; the panel may ask for a
        // saved one, which the first frame loads.
        let profile_in_use = match &o.scene_profile_file {
            Some(f) => ProfileChoice {
                preset: o.panel.profile_preset.clone(),
                file: Some(f.clone()),
                physiology: None,
            },
            None => ProfileChoice {
                preset: "skin".to_string(),
                file: None,
                physiology: None,
            },
        };
        eprintln!("GPU: {}", ctx.describe());
        Ok(Self {
            window,
            adapter_choice,
            surface,
            surface_config,
            surface_needs_configure: false,
            ctx,
            renderer,
            egui_ctx,
            egui_state,
            egui_renderer,
            view_target,
            thumbs: Vec::new(),
            thumb_turn: 0,
            thumbs_new: false,
            session,
            model: o.scene.model,
            model_source: o.scene.source,
            profile: o.scene.profile,
            environment,
            profile_requested: profile_in_use.clone(),
            profile_in_use,
            reset_panel: o.reset_panel,
            reset_lights: o.reset_lights,
            jobs: mpsc::channel(),
            gpu_errors,
            config_path: o.config_path,
            saved: None,
            last_save: Instant::now(),
            last_timing: Instant::now(),
            last_frame: None,
            frames_done: 0,
            frames: o.frames,
            screenshot: o.screenshot,
            resize_at: o.resize_at,
            resize_pending: None,
            fit_view: Some((o.settings.width, o.settings.height)),
            frames_after_resize: 0,
            lose_device_at: o.lose_device_at,
            device_losses: device_loss::LossHistory::default(),
        })
    }

    fn minimized(&self) -> bool {
        let s = self.window.inner_size();
        s.width == 0 || s.height == 0 || self.window.is_minimized() == Some(true)
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, event: WindowEvent) -> Result<Flow> {
        // egui sees every event; the 3D view's mouse and keys come back through egui's input.
        let _ = self.egui_state.on_window_event(&self.window, &event);
        match event {
            WindowEvent::CloseRequested | WindowEvent::Destroyed => return Ok(Flow::Exit),
            // A zero size (minimised) keeps the old configuration until the window comes back.
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                self.surface_config.width = size.width;
                self.surface_config.height = size.height;
                self.surface_needs_configure = true;
            }
            WindowEvent::DroppedFile(path) => self.open_dropped(path),
            WindowEvent::RedrawRequested => return self.redraw(event_loop),
            _ => {}
        }
        Ok(Flow::Continue)
    }

    fn open_dropped(&mut self, path: PathBuf) {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .unwrap_or_default();
        if ext == "toml" {
            self.session.profile_path_text = path.display().to_string();
            self.session.panel.physiology = None;
            self.session.panel.profile_file = Some(path);
        } else if ext == "hdr" || ext == "exr" {
            self.session.environment.path_text = path.display().to_string();
            self.load_environment(&crate::scene::environment::EnvironmentChoice::File(path));
        } else {
            self.start_model_load(path);
        }
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<Flow> {
        if self.minimized() {
            // Nothing to draw into; a scripted run waits for the window to come back.
            return Ok(Flow::Continue);
        }
        self.replace_device_if_lost()?;
        let now = Instant::now();
        if let Some(last) = self.last_frame {
            let dt = now.duration_since(last).as_secs_f32().max(1e-6);
            let s = &mut self.session;
            s.frame_ms = if s.frame_ms == 0.0 {
                dt * 1e3
            } else {
                s.frame_ms * 0.9 + dt * 1e3 * 0.1
            };
            s.fps = 1e3 / s.frame_ms;
        }
        self.last_frame = Some(now);
        if self.surface_needs_configure
            || self.surface_config.present_mode != present_mode(self.session.panel.vsync)
        {
            self.configure_surface();
        }
        self.poll_jobs();
        self.collect_gpu_errors();

        // The panel.
        let input = self.egui_state.take_egui_input(&self.window);
        let egui_ctx = self.egui_ctx.clone();
        self.session.thumbnails = self
            .thumbs
            .iter()
            .map(|(v, t)| (*v, t.egui_id, [t.size.0, t.size.1]))
            .collect();
        let session = &mut self.session;
        let full_output = egui_ctx.run_ui(input, |ui| panel::draw(ui, session));
        self.egui_state.handle_platform_output_with_event_loop(
            &self.window,
            event_loop,
            full_output.platform_output,
        );

        // The panel's wishes.
        let actions = std::mem::take(&mut self.session.actions);
        let mut screenshot_now = false;
        for action in actions {
            match action {
                Action::Screenshot => screenshot_now = true,
                Action::OpenModelDialog => self.start_dialog(true),
                Action::OpenProfileDialog => self.start_dialog(false),
                Action::OpenModel(path) => self.start_model_load(path),
                Action::ReloadModel => {
                    if let Some(p) = self.session.model_path.clone() {
                        self.start_model_load(p);
                    }
                }
                Action::ResetSettings => self.reset_settings(),
                Action::LoadEnvironment(choice) => self.load_environment(&choice),
                Action::OpenEnvironmentDialog => self.start_environment_dialog(),
            }
        }
        self.apply_session();
        if let Some((w, h)) = self.fit_view.take() {
            self.fit_window_to_view(w, h);
        }
        let [vw, vh] = self.session.view_size;
        if (vw, vh) != self.view_target.size {
            self.renderer.resize(&self.ctx, vw, vh);
            self.view_target
                .resize(&self.ctx, &mut self.egui_renderer, (vw, vh), "3d view");
            self.session.view_texture = Some((self.view_target.egui_id, [vw, vh]));
            self.thumbs_sized();
        }
        self.sync_thumbnails();
        if let Some(pose) = self.session.timeline.step(self.model.rig.as_ref()) {
            self.renderer.set_pose(&self.ctx, pose);
        }

        // The 3D frame, then egui over the window.
        let camera = self.session.orbit.camera();
        let lights = self.session.lights.clone();
        let view = self.session.panel.view;
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("viewer frame"),
            });
        encoder.push_debug_group("skin");
        if let Err(e) = self.renderer.encode_frame(
            &self.ctx,
            &mut encoder,
            &camera,
            &lights,
            view,
            &self.view_target.render_view,
        ) {
            self.session.error(format!("cannot render this frame: {e}"));
            self.session.panel.view = DebugView::Final;
        }
        encoder.pop_debug_group();

        let mut textures_delta = full_output.textures_delta;
        for (id, deltas) in textures_delta.set.drain() {
            for delta in &deltas {
                self.egui_renderer
                    .update_texture(&self.ctx.device, &self.ctx.queue, id, delta);
            }
        }
        let ppp = full_output.pixels_per_point;
        let paint_jobs = self.egui_ctx.tessellate(full_output.shapes, ppp);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.surface_config.width, self.surface_config.height],
            pixels_per_point: ppp,
        };
        let frame = self.acquire()?;
        let mut extra = Vec::new();
        if let Some(frame) = &frame {
            extra = self.egui_renderer.update_buffers(
                &self.ctx.device,
                &self.ctx.queue,
                &mut encoder,
                &paint_jobs,
                &screen,
            );
            let target = frame.texture.create_view(&Default::default());
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.egui_renderer
                .render(&mut pass.forget_lifetime(), &paint_jobs, &screen);
        }
        self.ctx
            .queue
            .submit(extra.into_iter().chain([encoder.finish()]));
        if let Some(frame) = frame {
            self.window.pre_present_notify();
            self.ctx.queue.present(frame);
        }
        for id in textures_delta.free.drain() {
            self.egui_renderer.free_texture(&id);
        }

        // After the frame: times, thumbnails, screenshots, saving.
        let last_scripted = self.frames.is_some_and(|n| self.frames_done + 1 >= n);
        if self.session.timestamps && (self.last_timing.elapsed() >= TIMING_PERIOD || last_scripted)
        {
            self.last_timing = Instant::now();
            match self.renderer.timer().read(&self.ctx) {
                Ok(t) => self.session.timings = t,
                Err(e) => self.session.error(format!("reading GPU times: {e}")),
            }
        }
        self.refresh_thumbnails(&camera, &lights);
        if screenshot_now {
            let dir = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
            let path = timestamped_name(&dir, SystemClock::now());
            match self.save_view(&path) {
                Ok(()) => self.session.info(format!("wrote {}", path.display())),
                Err(e) => self.session.error(format!("screenshot: {e:#}")),
            }
        }
        if self.config_path.is_some() && self.last_save.elapsed() >= SAVE_PERIOD {
            self.save_config();
        }
        self.frames_done += 1;
        if self.lose_device_at == Some(self.frames_done) {
            self.lose_device();
        }
        self.scripted_step()
    }
}
