//! `--time`, `--animation` and `--morph`: which moment of a moving model to draw.

use anyhow::{Result, bail};
use clap::Args;

use crate::scene::animation::{Pose, Rig};
use crate::scene::mesh::Model;

#[derive(Args, Debug, Clone, Default)]
pub struct MotionArgs {
    /// Render this moment (seconds) of the animation clip: skins, morph weights and node
    /// transforms as the clip has them then (held at the clip's ends). Without it and without
    /// --animation the model is drawn in its rest pose.
    #[arg(long, value_name = "SECONDS")]
    pub time: Option<f32>,
    /// The clip to play, by name or index (`dermis render --animation list` lists them). Default:
    /// the first (the built-in head's is `talk`).
    #[arg(long, value_name = "NAME|INDEX")]
    pub animation: Option<String>,
    /// Set a morph target's weight by name, after the clip (repeatable), e.g. `--morph smile=1`.
    /// The built-in head has jaw_open, smile, brow_raise and eyes_closed.
    #[arg(long = "morph", value_name = "NAME=WEIGHT")]
    pub morphs: Vec<String>,
}

impl MotionArgs {
    pub fn is_empty(&self) -> bool {
        self.time.is_none() && self.animation.is_none() && self.morphs.is_empty()
    }

    /// The clip these arguments pick (`None` without --time and --animation).
    pub fn clip(&self, model: &Model) -> Result<Option<usize>> {
        if self.time.is_none() && self.animation.is_none() {
            return Ok(None);
        }
        let rig = rig_of(model, "--time / --animation")?;
        if rig.clips.is_empty() {
            bail!("model '{}' has no animation clips", model.name);
        }
        match &self.animation {
            None => Ok(Some(0)),
            Some(a) if a == "list" => bail!("{}", clip_list(rig)),
            Some(a) => rig
                .clip_index(a)
                .map(Some)
                .map_err(|e| anyhow::anyhow!("--animation {a}: {e}")),
        }
    }

    /// The pose to draw, or `None` for the model as loaded (no motion asked for).
    pub fn pose(&self, model: &Model) -> Result<Option<Pose>> {
        if self.is_empty() {
            return Ok(None);
        }
        if let Some(t) = self.time
            && !t.is_finite()
        {
            bail!("--time {t}: must be a finite number of seconds");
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
                .map_err(|e| anyhow::anyhow!("--morph {m}: {e}"))?;
        }
        Ok(Some(pose))
    }
}

fn rig_of<'m>(model: &'m Model, what: &str) -> Result<&'m Rig> {
    model.rig.as_deref().ok_or_else(|| {
        anyhow::anyhow!(
            "{what}: model '{}' has no skin, morph targets or animations to move",
            model.name
        )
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
pub fn parse_morph(s: &str) -> Result<(&str, f32)> {
    let Some((name, w)) = s.split_once('=') else {
        bail!("--morph {s}: use NAME=WEIGHT, e.g. smile=1");
    };
    let name = name.trim();
    if name.is_empty() {
        bail!("--morph {s}: the morph target's name is missing");
    }
    match w.trim().parse::<f32>() {
        Ok(w) if w.is_finite() => Ok((name, w)),
        _ => bail!("--morph {s}: the weight '{w}' is not a finite number"),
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
