//! The viewer's animation timeline: which clip of the model's [`Rig`] is on it, where in the clip
//! it is, whether it plays (how fast, looping or not), and one slider per morph target that
//! overrides the clip's weight for that target while it is set by hand.
//!
//! Each frame [`Timeline::step`] advances the time and says whether the renderer needs a new pose.
//! It gives one only where something moved (playing, a scrub, a slider, a new renderer): a frame
//! where nothing moved uploads nothing, and the renderer reuses its atlas, stretch and shadows.
//! A scripted run (`--frames N`) advances by a fixed [`SCRIPTED_STEP`] a frame, so its frames are
//! the same on every machine.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Result, bail};

use crate::scene::animation::motion::{Motion, parse_morph};
use crate::scene::animation::{Pose, Rig};
use crate::scene::mesh::Model;

/// The time a scripted run's frame advances by, seconds.
pub const SCRIPTED_STEP: f32 = 1.0 / 60.0;
/// The longest real frame time a frame advances by: a pause (a model loading, a new GPU device)
/// does not jump the animation ahead.
const MAX_FRAME_STEP: f32 = 0.25;
/// The speed slider's range.
pub const SPEEDS: std::ops::RangeInclusive<f32> = 0.1..=4.0;

/// One morph target's slider. Targets of the same name on several nodes share one slider (as
/// `--morph` sets them all).
#[derive(Clone, Debug, PartialEq)]
pub struct MorphSlider {
    pub name: String,
    /// The weight set by hand (used while `manual`).
    pub weight: f32,
    /// The slider overrides the clip's weight for this target.
    pub manual: bool,
}

/// Where the frame's time comes from.
#[derive(Clone, Copy, Debug)]
enum Clock {
    /// The real time between two frames (interactive).
    Real(Option<Instant>),
    /// A fixed step a frame after the first (scripted runs).
    Fixed { step: f32, started: bool },
}

#[derive(Clone, Debug)]
pub struct Timeline {
    rig: Option<Arc<Rig>>,
    /// The clip on the timeline; `None`: the rest pose (and the morph sliders).
    clip: Option<usize>,
    /// Seconds into the clip, within its range.
    time: f32,
    playing: bool,
    speed: f32,
    looping: bool,
    morphs: Vec<MorphSlider>,
    clock: Clock,
    /// The renderer does not have the pose the timeline shows.
    stale: bool,
    pose: Pose,
}

impl Default for Timeline {
    fn default() -> Self {
        Self::new(None, None)
    }
}

impl Timeline {
    /// A stopped timeline for `rig` at its rest pose; `fixed_step` for a scripted run's clock.
    pub fn new(rig: Option<Arc<Rig>>, fixed_step: Option<f32>) -> Self {
        let clock = match fixed_step {
            Some(step) => Clock::Fixed {
                step,
                started: false,
            },
            None => Clock::Real(None),
        };
        let mut t = Self {
            rig: None,
            clip: None,
            time: 0.0,
            playing: false,
            speed: 1.0,
            looping: true,
            morphs: Vec::new(),
            clock,
            stale: false,
            pose: Pose {
                local: Vec::new(),
                weights: Vec::new(),
            },
        };
        t.attach(rig);
        // The renderer starts at the rest pose: nothing to upload yet.
        t.stale = false;
        t
    }

    /// The timeline `dermis view` starts with: `--animate`, `--animation`, `--time` and `--morph`
    /// checked against `model` (an unknown clip or target is an error naming it). `--animate`
    /// plays the clip (`--animation`'s, else the first); `--animation` alone plays it too, unless
    /// `--time` holds it at one moment. `scripted`: the clock of `--frames`.
    pub fn for_view(model: &Model, motion: &Motion, animate: bool, scripted: bool) -> Result<Self> {
        // Every value checked, with the messages `dermis render` gives.
        motion.pose(model)?;
        let mut clip = motion.clip(model)?;
        if animate && clip.is_none() {
            let Some(rig) = model.rig.as_deref() else {
                bail!(
                    "--animate: model '{}' has no skin, morph targets or animations to move",
                    model.name
                );
            };
            if rig.clips.is_empty() {
                bail!("--animate: model '{}' has no animation clips", model.name);
            }
            clip = Some(0);
        }
        let mut t = Self::new(model.rig.clone(), scripted.then_some(SCRIPTED_STEP));
        if let Some(c) = clip {
            t.select_clip(Some(c));
            if let Some(time) = motion.time {
                t.scrub(time);
            }
            if animate || (motion.animation.is_some() && motion.time.is_none()) {
                t.play();
            }
        }
        for m in &motion.morphs {
            let (name, weight) = parse_morph(m)?;
            t.set_morph(name, weight);
        }
        Ok(t)
    }

    /// Follows `rig` (a new model's): the timeline starts again, stopped at the rest pose, with
    /// the new model's targets; speed and looping stay.
    fn attach(&mut self, rig: Option<Arc<Rig>>) {
        let mut morphs: Vec<MorphSlider> = Vec::new();
        if let Some(r) = &rig {
            for (_, name) in r.target_names() {
                if !morphs.iter().any(|m| m.name == name) {
                    morphs.push(MorphSlider {
                        name: name.to_string(),
                        weight: 0.0,
                        manual: false,
                    });
                }
            }
            self.pose = r.rest_pose();
        }
        self.rig = rig;
        self.clip = None;
        self.time = 0.0;
        self.playing = false;
        self.morphs = morphs;
        self.stale = true;
    }

    pub fn rig(&self) -> Option<&Rig> {
        self.rig.as_deref()
    }

    pub fn clip(&self) -> Option<usize> {
        self.clip
    }

    pub fn time(&self) -> f32 {
        self.time
    }

    pub fn playing(&self) -> bool {
        self.playing
    }

    pub fn morphs(&self) -> &[MorphSlider] {
        &self.morphs
    }

    /// The clip's time range, seconds (start is 0 unless keys come before it).
    pub fn range(&self) -> (f32, f32) {
        match (&self.rig, self.clip) {
            (Some(r), Some(c)) => (
                r.wrap_time(c, f32::MIN, false),
                r.wrap_time(c, f32::MAX, false),
            ),
            _ => (0.0, 0.0),
        }
    }

    /// Puts clip `clip` (or the rest pose) on the timeline, at its start, stopped.
    pub fn select_clip(&mut self, clip: Option<usize>) {
        let count = self.rig.as_ref().map_or(0, |r| r.clips.len());
        let clip = clip.filter(|&c| c < count);
        if clip != self.clip {
            self.clip = clip;
            self.playing = false;
            self.time = self.range().0;
            self.stale = true;
        }
    }

    /// Plays the clip on the timeline (the first where none is); a clip that does not loop and
    /// stopped at its end starts again.
    pub fn play(&mut self) {
        if self.clip.is_none() {
            self.select_clip(Some(0));
        }
        if self.clip.is_none() {
            return;
        }
        let (start, end) = self.range();
        if !self.looping && self.time >= end {
            self.time = start;
        }
        self.playing = true;
        self.stale = true;
    }

    pub fn pause(&mut self) {
        self.playing = false;
    }

    /// Sets the time (clamped to the clip's range).
    pub fn scrub(&mut self, time: f32) {
        let (start, end) = self.range();
        let time = if time.is_finite() {
            time.clamp(start, end)
        } else {
            start
        };
        if time != self.time {
            self.time = time;
            self.stale = true;
        }
    }

    pub fn set_speed(&mut self, speed: f32) {
        if speed.is_finite() {
            self.speed = speed.clamp(*SPEEDS.start(), *SPEEDS.end());
        }
    }

    pub fn set_looping(&mut self, looping: bool) {
        self.looping = looping;
    }

    /// Sets morph target `name` by hand (it no longer follows the clip); false for no such
    /// target.
    pub fn set_morph(&mut self, name: &str, weight: f32) -> bool {
        let Some(m) = self.morphs.iter_mut().find(|m| m.name == name) else {
            return false;
        };
        if !m.manual || m.weight != weight {
            m.manual = true;
            m.weight = weight;
            self.stale = true;
        }
        true
    }

    /// Gives target `name` back to the clip (or to its rest weight without one).
    pub fn release_morph(&mut self, name: &str) {
        if let Some(m) = self.morphs.iter_mut().find(|m| m.name == name && m.manual) {
            m.manual = false;
            self.stale = true;
        }
    }

    /// The renderer was replaced (new settings, a new device): it has the rest pose, so the
    /// timeline's pose goes to it again.
    pub fn renderer_replaced(&mut self) {
        if self.rig.is_some() {
            self.stale = true;
        }
    }

    /// Advances the time by `dt` seconds of the frame (times the speed) where the clip plays:
    /// looping it wraps over the clip's range, otherwise it stops at the end.
    pub fn advance(&mut self, dt: f32) {
        let (Some(rig), Some(c)) = (&self.rig, self.clip) else {
            self.playing = false;
            return;
        };
        if !self.playing || dt.is_nan() || dt <= 0.0 {
            return;
        }
        let (_, end) = self.range();
        let t = self.time + dt * self.speed;
        if self.looping {
            self.time = rig.wrap_time(c, t, true);
        } else if t >= end {
            self.time = end;
            self.playing = false;
        } else {
            self.time = rig.wrap_time(c, t, false);
        }
        self.stale = true;
    }

    /// One frame: follows the model's rig (a new one resets the timeline), advances the clock,
    /// and gives the pose to upload where it changed.
    pub fn step(&mut self, rig: Option<&Arc<Rig>>) -> Option<&Pose> {
        let same = match (&self.rig, rig) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        };
        if !same {
            self.attach(rig.cloned());
        }
        let dt = self.tick();
        self.advance(dt);
        if !self.stale {
            return None;
        }
        self.stale = false;
        let rig = self.rig.as_deref()?;
        match self.clip {
            Some(c) => rig.sample(c, self.time, &mut self.pose),
            None => self.pose = rig.rest_pose(),
        }
        for m in self.morphs.iter().filter(|m| m.manual) {
            let _ = rig.set_morph(&mut self.pose, &m.name, m.weight);
        }
        Some(&self.pose)
    }

    /// The frame's time step: real (capped) or fixed, 0 for the first frame.
    fn tick(&mut self) -> f32 {
        match &mut self.clock {
            Clock::Real(last) => {
                let now = Instant::now();
                let dt = last.map_or(0.0, |l| now.duration_since(l).as_secs_f32());
                *last = Some(now);
                dt.min(MAX_FRAME_STEP)
            }
            Clock::Fixed { step, started } => {
                let dt = if *started { *step } else { 0.0 };
                *started = true;
                dt
            }
        }
    }

    /// The weight target `name` has in the pose last given (the clip's, or the slider's).
    fn shown_weight(&self, name: &str) -> f32 {
        let Some(rig) = &self.rig else { return 0.0 };
        rig.nodes
            .iter()
            .enumerate()
            .find_map(|(i, n)| {
                let k = n.target_names.iter().position(|t| t == name)?;
                self.pose.weights.get(i)?.get(k).copied()
            })
            .unwrap_or(0.0)
    }
}

/// The panel's "Animation" section.
pub fn section(ui: &mut egui::Ui, t: &mut Timeline) {
    let Some(rig) = t.rig.clone() else {
        ui.label(
            egui::RichText::new("this model does not move (no skin, morph targets or animations)")
                .weak(),
        );
        return;
    };
    if !rig.clips.is_empty() {
        let name = |c: Option<usize>| match c.and_then(|c| rig.clips.get(c).map(|k| (c, k))) {
            Some((i, k)) if k.name.is_empty() => format!("clip {i} ({:.2} s)", k.duration),
            Some((_, k)) => format!("{} ({:.2} s)", k.name, k.duration),
            None => "none (rest pose)".to_string(),
        };
        let mut clip = t.clip;
        egui::ComboBox::from_label("clip")
            .selected_text(name(clip))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut clip, None, name(None));
                for c in 0..rig.clips.len() {
                    ui.selectable_value(&mut clip, Some(c), name(Some(c)));
                }
            });
        t.select_clip(clip);
        ui.horizontal(|ui| {
            let label = if t.playing { "Pause" } else { "Play" };
            if ui.button(label).clicked() {
                if t.playing {
                    t.pause();
                } else {
                    t.play();
                }
            }
            if ui.button("To start").clicked() {
                let start = t.range().0;
                t.scrub(start);
            }
            let mut looping = t.looping;
            ui.checkbox(&mut looping, "loop")
                .on_hover_text("off: stops at the end");
            t.set_looping(looping);
        });
        if t.clip.is_some() {
            let (start, end) = t.range();
            let mut time = t.time;
            let r = ui.add(
                egui::Slider::new(&mut time, start..=end.max(start + 1e-3))
                    .text("time")
                    .suffix(" s")
                    .fixed_decimals(2),
            );
            if r.changed() {
                t.scrub(time);
            }
        }
        let mut speed = t.speed;
        ui.add(
            egui::Slider::new(&mut speed, SPEEDS)
                .logarithmic(true)
                .text("speed")
                .suffix("×"),
        );
        t.set_speed(speed);
    }
    if t.morphs.is_empty() {
        return;
    }
    ui.label("morph targets (drag to set by hand; \"clip\" gives one back to the clip)");
    for i in 0..t.morphs.len() {
        let MorphSlider {
            name,
            weight,
            manual,
        } = t.morphs[i].clone();
        let mut w = if manual {
            weight
        } else {
            t.shown_weight(&name)
        };
        ui.horizontal(|ui| {
            let text = if manual {
                egui::RichText::new(&name).strong()
            } else {
                egui::RichText::new(&name)
            };
            let r = ui.add(
                egui::Slider::new(&mut w, 0.0..=1.0)
                    .clamping(egui::SliderClamping::Edits)
                    .fixed_decimals(2)
                    .text(text),
            );
            if r.changed() {
                t.set_morph(&name, w);
            }
            if manual
                && ui
                    .small_button("clip")
                    .on_hover_text("follow the clip again")
                    .clicked()
            {
                t.release_morph(&name);
            }
        });
    }
    if t.morphs.iter().any(|m| m.manual) && ui.small_button("all back to the clip").clicked() {
        for name in t.morphs.iter().map(|m| m.name.clone()).collect::<Vec<_>>() {
            t.release_morph(&name);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::animation::{Channel, Clip, Interpolation, Node, Property, Trs};

    /// One node with targets `a` and `b`, and a 2 s clip that ramps `a` from 0 to 1.
    fn rig() -> Arc<Rig> {
        Arc::new(Rig {
            nodes: vec![Node {
                name: "n".into(),
                parent: None,
                rest: Trs::default(),
                weights: vec![0.0, 0.0],
                target_names: vec!["a".into(), "b".into()],
            }],
            clips: vec![Clip {
                name: "ramp".into(),
                duration: 2.0,
                channels: vec![Channel {
                    node: 0,
                    property: Property::Weights,
                    interpolation: Interpolation::Linear,
                    times: vec![0.0, 2.0],
                    values: vec![0.0, 0.0, 1.0, 0.0],
                }],
            }],
            ..Default::default()
        })
    }

    fn playing(looping: bool) -> Timeline {
        let mut t = Timeline::new(Some(rig()), Some(SCRIPTED_STEP));
        t.set_looping(looping);
        t.play();
        t
    }

    #[test]
    fn looping_wraps_over_the_clip() {
        let mut t = playing(true);
        assert_eq!(t.clip(), Some(0), "play picks the first clip");
        t.advance(1.5);
        t.advance(1.0);
        assert!((t.time() - 0.5).abs() < 1e-5, "{}", t.time());
        assert!(t.playing());
    }

    #[test]
    fn without_looping_the_clip_stops_at_its_end() {
        let mut t = playing(false);
        t.advance(1.5);
        assert!(t.playing());
        t.advance(1.0);
        assert_eq!(t.time(), 2.0);
        assert!(!t.playing(), "stopped at the end");
        t.advance(1.0);
        assert_eq!(t.time(), 2.0);
        // Play again: from the start.
        t.play();
        assert_eq!(t.time(), 0.0);
        assert!(t.playing());
    }

    #[test]
    fn speed_scales_the_frame_time() {
        let mut t = playing(true);
        t.set_speed(0.5);
        t.advance(1.0);
        assert!((t.time() - 0.5).abs() < 1e-6);
        t.set_speed(100.0);
        t.advance(0.1);
        assert!((t.time() - 0.9).abs() < 1e-5, "speed capped at 4×");
        t.pause();
        t.advance(1.0);
        assert!((t.time() - 0.9).abs() < 1e-5, "paused: no time passes");
    }

    #[test]
    fn scrubbing_sets_the_time_within_the_clip() {
        let mut t = Timeline::new(Some(rig()), None);
        t.select_clip(Some(0));
        t.scrub(1.25);
        assert_eq!(t.time(), 1.25);
        t.scrub(9.0);
        assert_eq!(t.time(), 2.0);
        t.scrub(-1.0);
        assert_eq!(t.time(), 0.0);
        t.scrub(f32::NAN);
        assert_eq!(t.time(), 0.0);
    }

    #[test]
    fn a_pose_goes_out_only_where_something_moved() {
        let r = rig();
        let mut t = Timeline::new(Some(r.clone()), Some(SCRIPTED_STEP));
        assert!(t.step(Some(&r)).is_none(), "rest pose: nothing to upload");
        assert!(t.step(Some(&r)).is_none());
        t.select_clip(Some(0));
        t.scrub(1.0);
        let pose = t.step(Some(&r)).expect("scrubbed").clone();
        assert!((pose.weights[0][0] - 0.5).abs() < 1e-6);
        assert!(t.step(Some(&r)).is_none(), "still: nothing again");
        // A slider overrides the clip for its target only, until it is released.
        assert!(t.set_morph("b", 0.75));
        assert!(!t.set_morph("nonsense", 1.0));
        let pose = t.step(Some(&r)).expect("slider moved").clone();
        assert_eq!(pose.weights[0][1], 0.75);
        assert!((pose.weights[0][0] - 0.5).abs() < 1e-6);
        assert!(t.set_morph("a", 0.1));
        assert_eq!(t.step(Some(&r)).unwrap().weights[0][0], 0.1);
        t.release_morph("a");
        assert!((t.step(Some(&r)).unwrap().weights[0][0] - 0.5).abs() < 1e-6);
        // Playing: a pose every frame, 1/60 s apart.
        t.play();
        let a = t.step(Some(&r)).expect("playing").weights[0][0];
        let b = t.step(Some(&r)).expect("playing").weights[0][0];
        assert!((b - a - SCRIPTED_STEP / 2.0).abs() < 1e-5, "{a} {b}");
        // A new renderer gets the pose again.
        t.pause();
        assert!(t.step(Some(&r)).is_none());
        t.renderer_replaced();
        assert!(t.step(Some(&r)).is_some());
    }

    #[test]
    fn a_new_rig_starts_the_timeline_again() {
        let mut t = playing(true);
        t.set_speed(2.0);
        t.set_morph("a", 1.0);
        t.advance(0.5);
        let other = rig();
        let pose = t.step(Some(&other)).expect("new model").clone();
        assert_eq!(pose, other.rest_pose());
        assert_eq!((t.clip(), t.time(), t.playing()), (None, 0.0, false));
        assert!(t.morphs().iter().all(|m| !m.manual));
        assert_eq!(t.speed, 2.0, "speed stays");
        assert!(t.step(Some(&other)).is_none());
        // A model that does not move.
        assert!(t.step(None).is_none());
        assert!(t.rig().is_none() && t.morphs().is_empty());
    }
}
