//! Which moment of a moving model to draw: a clip, a time in it, morph weights set by name
//! (`dermis render --time --animation --morph`, and where the viewer's timeline starts).
//! The messages name the command-line options, which is where these values come from.

use super::{Pose, Rig};
use crate::scene::mesh::Model;

/// A moment of the model's motion, as asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Motion {
    /// Seconds into the clip (held at the clip's ends); with it or `animation`, a clip is drawn.
    pub time: Option<f32>,
    /// The clip by name or index; `list` asks for the list. `None`: the first.
    pub animation: Option<String>,
    /// `NAME=WEIGHT` morph weights, applied after the clip.
    pub morphs: Vec<String>,
}

/// Why a motion cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// A motion was asked of a model that has nothing that moves.
    #[error("{what}: model '{model}' has no skin, morph targets or animations to move")]
    NothingMoves {
        /// What asked (`--time`, `--animation`, `--morph`).
        what: &'static str,
        /// The model's name.
        model: String,
    },
    /// A clip was asked of a model without clips.
    #[error("model '{model}' has no animation clips")]
    NoClips {
        /// The model's name.
        model: String,
    },
    /// `--animation list`: the list, to print.
    #[error("{0}")]
    ClipList(String),
    /// No clip of that name or index (the message lists the model's clips).
    #[error("--animation {given}: {message}")]
    UnknownClip {
        /// What was asked.
        given: String,
        /// Why it matches nothing, with the clips there are.
        message: String,
    },
    /// A time that is not a finite number.
    #[error("--time {0}: must be a finite number of seconds")]
    Time(f32),
    /// A morph weight that does not parse or names no target (the message lists them).
    #[error("--morph {given}: {message}")]
    Morph {
        /// What was given.
        given: String,
        /// What is wrong with it.
        message: String,
    },
}

impl Motion {
    /// Nothing asked: the rest pose.
    pub fn is_empty(&self) -> bool {
        self.time.is_none() && self.animation.is_none() && self.morphs.is_empty()
    }

    /// The clip this picks (`None` without a time and a clip).
    pub fn clip(&self, model: &Model) -> Result<Option<usize>, MotionError> {
        if self.time.is_none() && self.animation.is_none() {
            return Ok(None);
        }
        let rig = rig_of(model, "--time / --animation")?;
        if rig.clips.is_empty() {
            return Err(MotionError::NoClips {
                model: model.name.clone(),
            });
        }
        match &self.animation {
            None => Ok(Some(0)),
            Some(a) if a == "list" => Err(MotionError::ClipList(clip_list(rig))),
            Some(a) => rig
                .clip_index(a)
                .map(Some)
                .map_err(|e| MotionError::UnknownClip {
                    given: a.clone(),
                    message: e.to_string(),
                }),
        }
    }

    /// The pose to draw, or `None` for the model as loaded (no motion asked for).
    pub fn pose(&self, model: &Model) -> Result<Option<Pose>, MotionError> {
        if self.is_empty() {
            return Ok(None);
        }
        if let Some(t) = self.time
            && !t.is_finite()
        {
            return Err(MotionError::Time(t));
        }
        let clip = self.clip(model)?;
        let rig = rig_of(model, "--morph")?;
        let mut pose = rig.rest_pose();
        if let Some(c) = clip {
            let t = rig.wrap_time(c, self.time.unwrap_or(0.0), false);
            rig.sample(c, t, &mut pose);
        }
        for m in &self.morphs {
            let (name, weight) = parse_morph(m)?;
            rig.set_morph(&mut pose, name, weight)
                .map_err(|e| MotionError::Morph {
                    given: m.clone(),
                    message: e.to_string(),
                })?;
        }
        Ok(Some(pose))
    }
}

fn rig_of<'m>(model: &'m Model, what: &'static str) -> Result<&'m Rig, MotionError> {
    model
        .rig
        .as_deref()
        .ok_or_else(|| MotionError::NothingMoves {
            what,
            model: model.name.clone(),
        })
}

fn clip_list(rig: &Rig) -> String {
    let mut s = String::from("the model's animation clips:");
    for (i, c) in rig.clips.iter().enumerate() {
        s.push_str(&format!("\n  {i}: {} ({:.2} s)", c.name, c.duration));
    }
    s
}

/// `NAME=WEIGHT` with a finite weight.
pub fn parse_morph(s: &str) -> Result<(&str, f32), MotionError> {
    let bad = |message: String| MotionError::Morph {
        given: s.to_string(),
        message,
    };
    let Some((name, w)) = s.split_once('=') else {
        return Err(bad("use NAME=WEIGHT, e.g. smile=1".into()));
    };
    let name = name.trim();
    if name.is_empty() {
        return Err(bad("the morph target's name is missing".into()));
    }
    match w.trim().parse::<f32>() {
        Ok(w) if w.is_finite() => Ok((name, w)),
        _ => Err(bad(format!("the weight '{w}' is not a finite number"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morph_arguments_parse_or_say_why_not() {
        assert_eq!(parse_morph("smile=1").unwrap(), ("smile", 1.0));
        assert_eq!(
            parse_morph(" jaw_open = 0.25 ").unwrap(),
            ("jaw_open", 0.25)
        );
        for bad in ["smile", "=1", "smile=x", "smile=NaN", "smile=inf"] {
            let e = parse_morph(bad).unwrap_err().to_string();
            assert!(e.contains("--morph"), "{bad}: {e}");
        }
    }
}
