//! The egui side panel, the 3D view's mouse and keyboard controls, and what they ask the viewer to
//! do. Everything here works on [`Session`], the viewer's state without GPU objects.

use std::path::PathBuf;

use egui::{Color32, Key, PointerButton, RichText, Sense};
use glam::Vec3;

use super::orbit::{self, OrbitCamera};
use super::settings::{IRRADIANCE_SIZES, PanelSettings, SHADOW_SIZES};
use crate::render::DebugView;
use crate::scene::light::Light;
use crate::skin::profile::PRESETS;

mod lights;
use lights::{environment_section, lights_section};

/// Default width of the side panel, in points.
pub const PANEL_WIDTH: f32 = 300.0;
/// Width of a thumbnail, in pixels.
pub const THUMB_WIDTH: u32 = 136;

/// What the panel asks the viewer to do after the frame's UI has run.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    Screenshot,
    OpenModelDialog,
    OpenModel(PathBuf),
    OpenProfileDialog,
    ResetSettings,
    /// Reload the model (after a change of flip-V).
    ReloadModel,
    /// Light the model by another environment (studio, none or a panorama file).
    LoadEnvironment(crate::scene::environment::EnvironmentChoice),
    OpenEnvironmentDialog,
}

/// The environment's controls: which one lights the model, and how (applied every frame).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentControls {
    /// What lights the model now: "studio", "none" or the file's name.
    pub name: String,
    /// The typed panorama path (or "studio" / "none").
    pub path_text: String,
    pub intensity: f32,
    pub rotate_deg: f32,
    /// Show it behind the model.
    pub background: bool,
}

/// A message shown in the panel.
#[derive(Clone, Debug)]
pub struct Message {
    pub error: bool,
    pub text: String,
    pub at: std::time::Instant,
}

/// The viewer's state that the panel shows and edits.
pub struct Session {
    pub panel: PanelSettings,
    pub lights: Vec<Light>,
    pub orbit: OrbitCamera,
    /// Where "reset camera" goes back to.
    pub home: OrbitCamera,
    pub mm_per_unit: f32,
    /// The scale being dragged or typed, not yet applied.
    pub mm_per_unit_edit: Option<f32>,
    pub flip_v: bool,
    pub model_label: String,
    pub model_path: Option<PathBuf>,
    pub adapter: String,
    /// Views the renderer offers (its profile decides how many Gaussians).
    pub views: Vec<DebugView>,
    pub timings: Vec<(&'static str, f64)>,
    pub timestamps: bool,
    pub fps: f32,
    pub frame_ms: f32,
    pub messages: Vec<Message>,
    /// A background job in progress (loading a model or a profile).
    pub busy: Option<String>,
    /// The 3D view's texture and its size in pixels.
    pub view_texture: Option<(egui::TextureId, [u32; 2])>,
    pub thumbnails: Vec<(DebugView, egui::TextureId, [u32; 2])>,
    /// The size in pixels the 3D view had on screen this frame.
    pub view_size: [u32; 2],
    pub actions: Vec<Action>,
    pub config_path: Option<PathBuf>,
    /// The light that right-dragging moves (0: the key light).
    pub selected_light: usize,
    /// Text fields for typed paths (where no file dialog is available).
    pub model_path_text: String,
    pub profile_path_text: String,
    /// The last physiology fit: its colour, error and time.
    pub physio_report: Option<String>,
    /// The model's bounding sphere, for new lights and framing.
    pub center: Vec3,
    pub radius: f32,
    pub environment: EnvironmentControls,
    pub timeline: super::timeline::Timeline,
}

impl Session {
    pub fn info(&mut self, text: impl Into<String>) {
        self.push(false, text.into());
    }

    pub fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        log::error!("{text}");
        self.push(true, text);
    }

    fn push(&mut self, error: bool, text: String) {
        self.messages.push(Message {
            error,
            text,
            at: std::time::Instant::now(),
        });
        if self.messages.len() > 6 {
            self.messages.remove(0);
        }
    }
}

/// The whole UI of one frame: the side panel (unless hidden) and the 3D view.
pub fn draw(ui: &mut egui::Ui, s: &mut Session) {
    shortcuts(ui, s);
    if s.panel.show_panel {
        egui::Panel::left("controls")
            .resizable(true)
            .default_size(PANEL_WIDTH)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| side_panel(ui, s));
            });
    }
    egui::CentralPanel::no_frame().show(ui, |ui| view_area(ui, s));
}

fn shortcuts(ui: &mut egui::Ui, s: &mut Session) {
    let ctx = ui.ctx().clone();
    if ctx.egui_wants_keyboard_input() {
        return;
    }
    let (pressed, down, shift, dt) = ctx.input(|i| {
        let keys = [Key::F12, Key::R, Key::F, Key::H, Key::B, Key::V];
        let pressed: Vec<Key> = keys.into_iter().filter(|k| i.key_pressed(*k)).collect();
        let arrows = [
            Key::ArrowLeft,
            Key::ArrowRight,
            Key::ArrowUp,
            Key::ArrowDown,
            Key::PageUp,
            Key::PageDown,
            Key::Plus,
            Key::Minus,
            Key::Equals,
        ];
        let down: Vec<Key> = arrows.into_iter().filter(|k| i.key_down(*k)).collect();
        (pressed, down, i.modifiers.shift, i.stable_dt.min(0.1))
    });
    for k in pressed {
        match k {
            Key::F12 => s.actions.push(Action::Screenshot),
            Key::R => s.orbit = s.home.clone(),
            Key::F => frame_model(s),
            Key::H => s.panel.show_panel = !s.panel.show_panel,
            Key::B => set_preset(s, "backlit"),
            Key::V => cycle_view(s),
            _ => {}
        }
    }
    // Held keys move at a steady rate whatever the frame rate.
    let step = 400.0 * dt;
    for k in down {
        match (k, shift) {
            (Key::ArrowLeft, false) => s.orbit.orbit(-step, 0.0),
            (Key::ArrowRight, false) => s.orbit.orbit(step, 0.0),
            (Key::ArrowUp, false) => s.orbit.orbit(0.0, step),
            (Key::ArrowDown, false) => s.orbit.orbit(0.0, -step),
            (Key::ArrowLeft, true) => s.orbit.pan(-step, 0.0, s.view_size[1] as f32),
            (Key::ArrowRight, true) => s.orbit.pan(step, 0.0, s.view_size[1] as f32),
            (Key::ArrowUp, true) => s.orbit.pan(0.0, -step, s.view_size[1] as f32),
            (Key::ArrowDown, true) => s.orbit.pan(0.0, step, s.view_size[1] as f32),
            (Key::PageUp | Key::Plus | Key::Equals, _) => s.orbit.zoom((-2.0 * dt).exp()),
            (Key::PageDown | Key::Minus, _) => s.orbit.zoom((2.0 * dt).exp()),
            _ => {}
        }
    }
}

fn frame_model(s: &mut Session) {
    let aspect = s.view_size[0].max(1) as f32 / s.view_size[1].max(1) as f32;
    let r = Vec3::splat(s.radius / 3f32.sqrt());
    let framed = crate::scene::camera::Camera::framing(s.center - r, s.center + r, aspect);
    let mut orbit = OrbitCamera::from_camera(&framed, s.center, s.radius);
    // Keep the direction the user turned to; only the target and distance change.
    orbit.yaw = s.orbit.yaw;
    orbit.pitch = s.orbit.pitch;
    s.orbit = orbit;
}

/// The lights of a `--preset` (`key` or `backlit`), replacing the current ones.
fn set_preset(s: &mut Session, name: &str) {
    s.lights = crate::scene::light::Light::preset(name);
    s.selected_light = 0;
}

fn cycle_view(s: &mut Session) {
    let i = s
        .views
        .iter()
        .position(|v| *v == s.panel.view)
        .map_or(0, |i| (i + 1) % s.views.len().max(1));
    if let Some(v) = s.views.get(i) {
        s.panel.view = *v;
    }
}

/// The 3D image and the mouse: left drag turns, middle (or shift + left) drag pans, right drag
/// moves the selected light, the wheel zooms, a double click frames the model.
fn view_area(ui: &mut egui::Ui, s: &mut Session) {
    let rect = ui.max_rect();
    let ppp = ui.ctx().pixels_per_point();
    s.view_size = [
        ((rect.width() * ppp).round() as u32).max(1),
        ((rect.height() * ppp).round() as u32).max(1),
    ];
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    if let Some((id, _)) = s.view_texture {
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        ui.painter().image(id, rect, uv, Color32::WHITE);
    }
    let delta = response.drag_delta() * ppp;
    let shift = ui.input(|i| i.modifiers.shift);
    if response.dragged_by(PointerButton::Primary) && !shift {
        s.orbit.orbit(delta.x, delta.y);
    } else if response.dragged_by(PointerButton::Middle)
        || (response.dragged_by(PointerButton::Primary) && shift)
    {
        s.orbit.pan(delta.x, delta.y, s.view_size[1] as f32);
    } else if response.dragged_by(PointerButton::Secondary) {
        let i = s.selected_light.min(s.lights.len().saturating_sub(1));
        if let Some(light) = s.lights.get_mut(i) {
            orbit::drag_light(light, &s.orbit, delta.x, delta.y);
        }
    }
    if response.double_clicked() {
        frame_model(s);
    }
    if response.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        if scroll != 0.0 {
            s.orbit.zoom((-scroll * 0.002).exp());
        }
        if zoom != 1.0 {
            s.orbit.zoom(1.0 / zoom);
        }
    }
    if ui.input(|i| !i.raw.hovered_files.is_empty()) {
        ui.painter()
            .rect_filled(rect, 0.0, Color32::from_black_alpha(140));
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "drop a model (.glb .gltf .obj), a profile (.toml) or a panorama (.hdr .exr) to open it",
            egui::FontId::proportional(16.0),
            Color32::WHITE,
        );
    }
    if let Some(busy) = &s.busy {
        ui.painter().text(
            rect.center_top() + egui::vec2(0.0, 12.0),
            egui::Align2::CENTER_TOP,
            busy,
            egui::FontId::proportional(16.0),
            Color32::WHITE,
        );
    }
    // The latest message, for a few seconds, where the eye is.
    if let Some(m) = s
        .messages
        .last()
        .filter(|m| m.at.elapsed().as_secs_f32() < 6.0)
    {
        let color = if m.error {
            Color32::from_rgb(255, 130, 120)
        } else {
            Color32::from_gray(220)
        };
        ui.painter().text(
            rect.center_bottom() - egui::vec2(0.0, 12.0),
            egui::Align2::CENTER_BOTTOM,
            &m.text,
            egui::FontId::proportional(14.0),
            color,
        );
    }
    if !s.panel.show_panel {
        ui.painter().text(
            rect.left_top() + egui::vec2(8.0, 8.0),
            egui::Align2::LEFT_TOP,
            format!("{:.0} fps · H shows the panel", s.fps),
            egui::FontId::proportional(13.0),
            Color32::from_gray(200),
        );
    }
}

fn side_panel(ui: &mut egui::Ui, s: &mut Session) {
    ui.heading("dermis");
    ui.label(RichText::new(&s.model_label).small());
    ui.label(RichText::new(&s.adapter).small().weak());
    for m in &s.messages {
        let color = if m.error {
            Color32::from_rgb(255, 110, 100)
        } else {
            ui.visuals().text_color()
        };
        ui.label(RichText::new(&m.text).color(color).small());
    }
    if !s.messages.is_empty() && ui.small_button("clear messages").clicked() {
        s.messages.clear();
    }
    ui.separator();
    timings(ui, s);
    egui::CollapsingHeader::new("Camera")
        .default_open(true)
        .show(ui, |ui| camera_section(ui, s));
    egui::CollapsingHeader::new("Method")
        .default_open(true)
        .show(ui, |ui| method_section(ui, s));
    egui::CollapsingHeader::new("Lights")
        .default_open(true)
        .show(ui, |ui| lights_section(ui, s));
    egui::CollapsingHeader::new("Environment")
        .default_open(true)
        .show(ui, |ui| environment_section(ui, s));
    egui::CollapsingHeader::new("Animation")
        .default_open(s.timeline.rig().is_some())
        .show(ui, |ui| super::timeline::section(ui, &mut s.timeline));
    egui::CollapsingHeader::new("View")
        .default_open(true)
        .show(ui, |ui| view_section(ui, s));
    egui::CollapsingHeader::new("Model and profile")
        .default_open(false)
        .show(ui, |ui| files_section(ui, s));
    egui::CollapsingHeader::new("Settings")
        .default_open(false)
        .show(ui, |ui| settings_section(ui, s));
    egui::CollapsingHeader::new("Controls").default_open(false).show(ui, |ui| {
        ui.label(
            "Left drag: turn · shift+left or middle drag: pan · wheel: zoom · right drag: move the \
             selected light · double click or F: frame · R: reset camera · B: back-lit · V: next view · \
             arrows (shift: pan), PgUp/PgDn: keyboard camera · F12: screenshot · H: hide the panel · \
             drop a model (.glb .gltf .obj), a profile (.toml) or an environment (.hdr .exr) on the \
             window to open it",
        );
    });
}

fn timings(ui: &mut egui::Ui, s: &mut Session) {
    ui.horizontal(|ui| {
        ui.label(RichText::new(format!("{:.1} fps", s.fps)).strong());
        ui.label(format!("{:.1} ms/frame", s.frame_ms));
        ui.checkbox(&mut s.panel.show_timings, "GPU times");
    });
    if !s.panel.show_timings {
        return;
    }
    if !s.timestamps {
        ui.label(
            RichText::new("this adapter has no timestamp queries: no per-pass times")
                .small()
                .weak(),
        );
        return;
    }
    egui::Grid::new("timings")
        .striped(true)
        .num_columns(2)
        .show(ui, |ui| {
            let mut total = 0.0;
            for (name, ms) in &s.timings {
                ui.label(*name);
                ui.label(format!("{ms:.3} ms"));
                ui.end_row();
                total += ms;
            }
            ui.label(RichText::new("GPU total").strong());
            ui.label(RichText::new(format!("{total:.3} ms")).strong());
            ui.end_row();
        });
}

fn camera_section(ui: &mut egui::Ui, s: &mut Session) {
    ui.horizontal(|ui| {
        if ui.button("Reset").on_hover_text("R").clicked() {
            s.orbit = s.home.clone();
        }
        if ui
            .button("Frame model")
            .on_hover_text("F or double click")
            .clicked()
        {
            frame_model(s);
        }
    });
    let mut yaw = s.orbit.yaw.to_degrees();
    if ui
        .add(egui::Slider::new(&mut yaw, -180.0..=180.0).text("turn °"))
        .changed()
    {
        s.orbit.yaw = yaw.to_radians();
    }
    let mut pitch = s.orbit.pitch.to_degrees();
    if ui
        .add(egui::Slider::new(&mut pitch, -88.0..=88.0).text("tilt °"))
        .changed()
    {
        s.orbit.pitch = pitch.to_radians();
    }
    let r = s.orbit.radius;
    ui.add(
        egui::Slider::new(&mut s.orbit.distance, r * 0.05..=r * 100.0)
            .logarithmic(true)
            .text("distance"),
    );
    ui.add(egui::Slider::new(&mut s.orbit.fov_y_deg, 5.0..=90.0).text("field of view °"));
}

fn method_section(ui: &mut egui::Ui, s: &mut Session) {
    let p = &mut s.panel;
    egui::ComboBox::from_label("method")
        .selected_text(p.method.description())
        .show_ui(ui, |ui| {
            for m in crate::render::ScatterMethod::ALL {
                ui.selectable_value(&mut p.method, m, format!("{} ({})", m.description(), m.key()));
            }
        })
        .response
        .on_hover_text("tsd: blurs in the UV atlas (d'Eon & Luebke); ssss: blurs over the image (Jimenez et al.)");
    egui::ComboBox::from_label("anti-aliasing")
        .selected_text(p.anti_aliasing.key())
        .show_ui(ui, |ui| {
            for aa in crate::render::AntiAliasing::ALL {
                ui.selectable_value(&mut p.anti_aliasing, aa, aa.description());
            }
        })
        .response
        .on_hover_text("fxaa: edges of the tone-mapped image blended across (Lottes 2009)");
    ui.checkbox(&mut p.sss, "Subsurface scattering")
        .on_hover_text("off: Lambert diffuse under the same light");
    ui.checkbox(&mut p.stretch, "Stretch correction")
        .on_hover_text("off: one blur width everywhere on the atlas");
    ui.checkbox(&mut p.tsm, "Translucent shadow maps")
        .on_hover_text("light through thin parts: ears, nostrils");
    ui.checkbox(&mut p.specular, "Specular (Kelemen/Szirmay-Kalos)");
    ui.add(egui::Slider::new(&mut p.mix, 0.0..=1.0).text("mix (pre-scatter albedo)"));
    ui.add(egui::Slider::new(&mut p.rho_s, 0.0..=1.0).text("ρs (specular)"));
    ui.add(egui::Slider::new(&mut p.roughness, 0.05..=1.0).text("roughness m"));
    ui.add(
        egui::Slider::new(&mut p.exposure, 0.05..=8.0)
            .logarithmic(true)
            .text("exposure"),
    );
    egui::ComboBox::from_label("irradiance atlas")
        .selected_text(format!("{0}²", p.irradiance_size))
        .show_ui(ui, |ui| {
            for n in IRRADIANCE_SIZES {
                ui.selectable_value(&mut p.irradiance_size, n, format!("{n}²"));
            }
        });
    egui::ComboBox::from_label("shadow maps")
        .selected_text(format!("{0}²", p.shadow_size))
        .show_ui(ui, |ui| {
            for n in SHADOW_SIZES {
                ui.selectable_value(&mut p.shadow_size, n, format!("{n}²"));
            }
        });
    for (label, mode, hint) in [
        (
            "composite",
            &mut p.composite,
            "compute: shading through a visibility buffer (fast on GPUs); raster: fragment shading",
        ),
        (
            "shadow rasteriser",
            &mut p.shadow_maps,
            "compute: the shadow and translucent shadow maps rasterised by compute invocations",
        ),
        (
            "visibility buffer",
            &mut p.visibility,
            "compute: the compute composite's visibility buffer rasterised in compute",
        ),
    ] {
        egui::ComboBox::from_label(label)
            .selected_text(mode.key())
            .show_ui(ui, |ui| {
                for m in crate::render::PassMode::ALL {
                    ui.selectable_value(mode, m, m.key());
                }
            })
            .response
            .on_hover_text(format!(
                "{hint}; auto: what measured faster on this kind of adapter"
            ));
    }
    ui.horizontal(|ui| {
        ui.label("mm per unit");
        // Every new scale rebakes the atlas: taken when the drag ends, not on every step.
        let mut value = s.mm_per_unit_edit.unwrap_or(s.mm_per_unit);
        let speed = 0.005 * value;
        let r = ui.add(
            egui::DragValue::new(&mut value)
                .speed(speed)
                .range(1e-4..=1e6),
        );
        if r.dragged() || r.has_focus() {
            s.mm_per_unit_edit = Some(value);
        } else {
            if value != s.mm_per_unit {
                s.mm_per_unit = value;
            }
            s.mm_per_unit_edit = None;
        }
    })
    .response
    .on_hover_text("the model's scale: every blur width is in millimetres");
}

fn view_section(ui: &mut egui::Ui, s: &mut Session) {
    let views = s.views.clone();
    egui::ComboBox::from_label("full-screen view")
        .selected_text(view_name(s.panel.view))
        .show_ui(ui, |ui| {
            for v in &views {
                ui.selectable_value(&mut s.panel.view, *v, view_name(*v));
            }
        });
    ui.horizontal(|ui| {
        ui.checkbox(&mut s.panel.thumbnails, "thumbnails of every pass");
        if ui
            .button("Screenshot")
            .on_hover_text("F12: the 3D view to a PNG named with the time")
            .clicked()
        {
            s.actions.push(Action::Screenshot);
        }
    });
    ui.checkbox(&mut s.panel.vsync, "vsync");
    if s.panel.thumbnails {
        let width = (ui.available_width() / 2.0 - 6.0).max(40.0);
        let thumbs = s.thumbnails.clone();
        egui::Grid::new("thumbnails")
            .num_columns(2)
            .spacing([4.0, 4.0])
            .show(ui, |ui| {
                for (i, (view, id, size)) in thumbs.iter().enumerate() {
                    let h = width * size[1] as f32 / size[0].max(1) as f32;
                    ui.vertical(|ui| {
                        let image =
                            egui::Image::new(egui::load::SizedTexture::new(*id, [width, h]))
                                .sense(Sense::click());
                        let mut r = ui.add(image);
                        if *view == s.panel.view {
                            ui.painter().rect_stroke(
                                r.rect,
                                0.0,
                                (2.0, Color32::LIGHT_BLUE),
                                egui::StrokeKind::Inside,
                            );
                        }
                        r = r.on_hover_text("click: show full screen");
                        if r.clicked() {
                            s.panel.view = *view;
                        }
                        ui.label(RichText::new(view_name(*view)).small());
                    });
                    if i % 2 == 1 {
                        ui.end_row();
                    }
                }
            });
    }
}

fn files_section(ui: &mut egui::Ui, s: &mut Session) {
    ui.horizontal(|ui| {
        if ui.button("Open model…").clicked() {
            s.actions.push(Action::OpenModelDialog);
        }
        if ui.checkbox(&mut s.flip_v, "flip V").changed() && s.model_path.is_some() {
            s.actions.push(Action::ReloadModel);
        }
    });
    if let Some(path) = path_field(
        ui,
        &mut s.model_path_text,
        "Open",
        "or type a model's path (.glb .gltf .obj)",
    ) {
        s.actions.push(Action::OpenModel(path));
    }
    ui.separator();
    ui.label(format!("profile: {}", s.panel.profile_label()));
    ui.horizontal(|ui| {
        for name in PRESETS {
            let chosen = s.panel.profile_file.is_none()
                && s.panel.physiology.is_none()
                && s.panel.profile_preset == name;
            if ui.selectable_label(chosen, name).clicked() {
                s.panel.profile_file = None;
                s.panel.physiology = None;
                s.panel.profile_preset = name.to_string();
            }
        }
        if ui.button("File…").clicked() {
            s.actions.push(Action::OpenProfileDialog);
        }
    });
    if let Some(path) = path_field(
        ui,
        &mut s.profile_path_text,
        "Load",
        "or type a profile's path (.toml)",
    ) {
        s.panel.physiology = None;
        s.panel.profile_file = Some(path);
    }
    super::physiology::section(ui, &mut s.panel.physiology, s.physio_report.as_deref());
}

/// A path typed into a field, given when the button is pressed or Enter is hit in the field.
fn path_field(ui: &mut egui::Ui, text: &mut String, button: &str, hint: &str) -> Option<PathBuf> {
    let mut go = false;
    ui.horizontal(|ui| {
        let width = (ui.available_width() - 56.0).max(60.0);
        let field = ui.add(
            egui::TextEdit::singleline(text)
                .hint_text(hint)
                .desired_width(width),
        );
        go |= field.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
        go |= ui.button(button).clicked();
    });
    let trimmed = text.trim();
    (go && !trimmed.is_empty()).then(|| PathBuf::from(trimmed))
}

fn settings_section(ui: &mut egui::Ui, s: &mut Session) {
    match &s.config_path {
        Some(p) => ui.label(RichText::new(format!("kept in {}", p.display())).small()),
        None => ui.label(RichText::new("not kept (scripted run without --config)").small()),
    };
    if ui
        .button("Reset settings")
        .on_hover_text("back to the defaults and the command line's options")
        .clicked()
    {
        s.actions.push(Action::ResetSettings);
    }
}

/// A view's name in the panel.
pub fn view_name(view: DebugView) -> String {
    match view {
        DebugView::Final => "final image".to_string(),
        DebugView::Irradiance => "irradiance".to_string(),
        DebugView::Stretch => "stretch (u red, v green)".to_string(),
        DebugView::Gaussian(n) => format!("Gaussian {n}"),
        DebugView::Diffuse => "diffuse".to_string(),
        DebugView::Specular => "specular".to_string(),
        DebugView::Thickness => "thickness (TSM)".to_string(),
        DebugView::Transmitted => "transmitted (TSM)".to_string(),
        DebugView::Occlusion => "ambient occlusion".to_string(),
    }
}
