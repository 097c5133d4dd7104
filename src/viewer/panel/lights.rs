//! The panel's lights and environment sections: the presets, each light's editor (kind,
//! direction or position about the model, colour, intensity, shadow), the environment's source
//! and how it lights the model.

use egui::RichText;
use glam::Vec3;

use super::super::orbit;
use super::{Action, Message, Session, set_preset};
use crate::render::MAX_LIGHTS;
use crate::scene::light::{Light, LightKind};

pub(super) fn lights_section(ui: &mut egui::Ui, s: &mut Session) {
    ui.horizontal(|ui| {
        if ui
            .button("Back-lit")
            .on_hover_text(
                "B: a strong light behind the head, to see the ears glow (--preset backlit)",
            )
            .clicked()
        {
            set_preset(s, "backlit");
        }
        if ui
            .button("Front key")
            .on_hover_text("one warm key light (--preset key)")
            .clicked()
        {
            set_preset(s, "key");
        }
        if ui
            .add_enabled(s.lights.len() < MAX_LIGHTS, egui::Button::new("Add light"))
            .clicked()
        {
            // A dim fill from the camera's side, opposite the key.
            let (right, _) = s.orbit.axes();
            let from = (s.orbit.direction() + right).normalize_or(Vec3::Z);
            s.lights.push(Light {
                kind: LightKind::Directional { from },
                color: [0.8, 0.85, 1.0],
                intensity: 1.0,
                casts_shadow: false,
            });
        }
    });
    ui.label(
        RichText::new("right drag in the view moves the selected light")
            .small()
            .weak(),
    );
    let mut remove = None;
    let (center, radius) = (s.center, s.radius);
    for (i, light) in s.lights.iter_mut().enumerate() {
        ui.separator();
        ui.horizontal(|ui| {
            ui.radio_value(
                &mut s.selected_light,
                i,
                if i == 0 {
                    "Key light".to_string()
                } else {
                    format!("Light {}", i + 1)
                },
            );
            if ui.small_button("remove").clicked() {
                remove = Some(i);
            }
        });
        ui.push_id(i, |ui| light_editor(ui, light, center, radius));
    }
    if let Some(i) = remove {
        s.lights.remove(i);
        s.selected_light = s.selected_light.min(s.lights.len().saturating_sub(1));
    }
    if s.lights.is_empty() {
        ui.label(
            RichText::new("no lights: only the ambient light is left")
                .small()
                .weak(),
        );
    }
}

fn light_editor(ui: &mut egui::Ui, light: &mut Light, center: Vec3, radius: f32) {
    let kind_of = |k: &LightKind| match k {
        LightKind::Directional { .. } => 0,
        LightKind::Spot { .. } => 1,
        LightKind::Point { .. } => 2,
    };
    let was = kind_of(&light.kind);
    let mut kind = was;
    ui.horizontal(|ui| {
        for (k, name) in ["directional", "spot", "point"].into_iter().enumerate() {
            ui.selectable_value(&mut kind, k, name);
        }
    });
    if kind != was {
        // Keep where the light is seen from: a spot aims at the centre, a point light keeps the
        // centre's irradiance (its reference distance is the distance to it).
        let (dir, dist) = match &light.kind {
            LightKind::Directional { from } => (*from, radius * 4.0),
            LightKind::Spot {
                position, target, ..
            } => (*position - *target, (*position - *target).length()),
            LightKind::Point { position, .. } => {
                (*position - center, (*position - center).length())
            }
        };
        let (dir, dist) = (dir.normalize_or(Vec3::Z), dist.max(1e-3));
        light.kind = match kind {
            0 => LightKind::Directional { from: dir },
            1 => LightKind::Spot {
                position: center + dir * dist,
                target: center,
                cone_deg: 40.0,
            },
            _ => LightKind::Point {
                position: center + dir * dist,
                reference_distance: dist,
            },
        };
    }
    ui.horizontal(|ui| {
        ui.color_edit_button_rgb(&mut light.color);
        ui.add(egui::Slider::new(&mut light.intensity, 0.0..=20.0).text("intensity"));
    });
    ui.checkbox(&mut light.casts_shadow, "casts a shadow");
    match &mut light.kind {
        LightKind::Directional { from } => {
            let (mut az, mut el) = orbit::azimuth_elevation(*from);
            let a = ui.add(egui::Slider::new(&mut az, -180.0..=180.0).text("azimuth °"));
            let e = ui.add(egui::Slider::new(&mut el, -89.0..=89.0).text("elevation °"));
            if a.changed() || e.changed() {
                *from = orbit::from_azimuth_elevation(az, el);
            }
        }
        LightKind::Spot {
            position,
            target,
            cone_deg,
        } => {
            position_about(ui, position, *target, radius);
            ui.add(egui::Slider::new(cone_deg, 5.0..=170.0).text("cone °"));
            if ui.small_button("aim at the model's centre").clicked() {
                *target = center;
            }
        }
        LightKind::Point {
            position,
            reference_distance,
        } => {
            position_about(ui, position, center, radius);
            let text = format!("intensity at {reference_distance:.3} units (6 shadow layers)");
            ui.label(RichText::new(text).small().weak());
        }
    }
}

/// Sliders for a light's position about `about`: azimuth, elevation, distance.
fn position_about(ui: &mut egui::Ui, position: &mut Vec3, about: Vec3, radius: f32) {
    let offset = *position - about;
    let (mut az, mut el) = orbit::azimuth_elevation(offset);
    let mut dist = offset.length();
    let a = ui.add(egui::Slider::new(&mut az, -180.0..=180.0).text("azimuth °"));
    let e = ui.add(egui::Slider::new(&mut el, -89.0..=89.0).text("elevation °"));
    let d = ui.add(
        egui::Slider::new(&mut dist, radius * 1.1..=radius * 40.0)
            .logarithmic(true)
            .text("distance"),
    );
    if a.changed() || e.changed() || d.changed() {
        *position = about + orbit::from_azimuth_elevation(az, el) * dist.max(1e-6);
    }
}

pub(super) fn environment_section(ui: &mut egui::Ui, s: &mut Session) {
    use crate::scene::environment::EnvironmentChoice;
    let e = &mut s.environment;
    ui.label(format!("lit by: {}", e.name));
    ui.horizontal(|ui| {
        if ui
            .button("Studio")
            .on_hover_text("the built-in procedural studio")
            .clicked()
        {
            s.actions
                .push(Action::LoadEnvironment(EnvironmentChoice::Studio));
        }
        if ui.button("None").on_hover_text("the lights only").clicked() {
            s.actions
                .push(Action::LoadEnvironment(EnvironmentChoice::None));
        }
        if ui
            .button("Open…")
            .on_hover_text("a .hdr or .exr panorama (or drop one on the window)")
            .clicked()
        {
            s.actions.push(Action::OpenEnvironmentDialog);
        }
    });
    ui.horizontal(|ui| {
        ui.add(
            egui::TextEdit::singleline(&mut e.path_text)
                .hint_text(".hdr or .exr panorama")
                .desired_width(170.0),
        );
        if ui.button("Load").clicked() && !e.path_text.trim().is_empty() {
            match e.path_text.parse::<EnvironmentChoice>() {
                Ok(c) => s.actions.push(Action::LoadEnvironment(c)),
                Err(m) => s.messages.push(Message {
                    error: true,
                    text: m,
                    at: std::time::Instant::now(),
                }),
            }
        }
    });
    let e = &mut s.environment;
    ui.add(egui::Slider::new(&mut e.intensity, 0.0..=4.0).text("intensity"));
    ui.add(egui::Slider::new(&mut e.rotate_deg, -180.0..=180.0).text("rotation °"));
    ui.checkbox(&mut e.background, "show it behind the model");
}
