//! `--time`, `--animation` and `--morph`: which moment of a moving model to draw, a
//! [`Motion`] in command-line form.

use anyhow::Result;
use clap::Args;

use crate::scene::animation::Pose;
use crate::scene::animation::motion::Motion;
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
    /// What these options ask for.
    pub fn motion(&self) -> Motion {
        Motion {
            time: self.time,
            animation: self.animation.clone(),
            morphs: self.morphs.clone(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.motion().is_empty()
    }

    /// The clip these arguments pick (`None` without --time and --animation).
    pub fn clip(&self, model: &Model) -> Result<Option<usize>> {
        Ok(self.motion().clip(model)?)
    }

    /// The pose to draw, or `None` for the model as loaded (no motion asked for).
    pub fn pose(&self, model: &Model) -> Result<Option<Pose>> {
        Ok(self.motion().pose(model)?)
    }
}
