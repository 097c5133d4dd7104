//! What the interactive viewer needs of the renderer beyond a headless frame.

#[allow(unused_imports)]
use super::SkinRenderer;
