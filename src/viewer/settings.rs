//! What the viewer's panel controls, how it maps onto the renderer's settings, and how it is kept
//! between runs (a TOML file in the user's configuration folder).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::ranges::{self, Rule};
use crate::render::{AntiAliasing, DebugView, PassMode, RenderSettings, ScatterMethod};
use crate::scene::light::Light;

/// The atlas sizes the panel offers.
pub const IRRADIANCE_SIZES: [u32; 6] = [256, 512, 1024, 2048, 4096, 8192];
/// The shadow-map sizes the panel offers.
pub const SHADOW_SIZES: [u32; 6] = [256, 512, 1024, 2048, 4096, 8192];
/// Name of the settings file inside the configuration folder.
pub const CONFIG_FILE: &str = "viewer.toml";

/// Every switch and slider of the panel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PanelSettings {
    /// Texture-space diffusion or screen-space scattering.
    #[serde(with = "as_text")]
    pub method: ScatterMethod,
    /// Anti-aliasing of the final image.
    #[serde(with = "as_text")]
    pub anti_aliasing: AntiAliasing,
    /// Subsurface scattering (off: Lambert diffuse with the same light).
    pub sss: bool,
    /// Stretch correction of the blur widths.
    pub stretch: bool,
    /// Translucent shadow maps (light through ears and nostrils).
    pub tsm: bool,
    pub specular: bool,
    /// Pre-scatter share of the albedo.
    #[serde(serialize_with = "short_f32")]
    pub mix: f32,
    #[serde(serialize_with = "short_f32")]
    pub rho_s: f32,
    #[serde(serialize_with = "short_f32")]
    pub roughness: f32,
    #[serde(serialize_with = "short_f32")]
    pub exposure: f32,
    pub irradiance_size: u32,
    pub shadow_size: u32,
    /// Where the composite shades, the shadow maps and the visibility buffer are rasterised:
    /// auto, raster or compute ([`RenderSettings::composite`], `shadow_maps`, `visibility`).
    #[serde(with = "as_text")]
    pub composite: PassMode,
    #[serde(with = "as_text")]
    pub shadow_maps: PassMode,
    #[serde(with = "as_text")]
    pub visibility: PassMode,
    /// A built-in profile (`skin`, `skin1`, `skin2`), used when `profile_file` is empty.
    pub profile_preset: String,
    /// A profile file, which wins over the preset.
    pub profile_file: Option<PathBuf>,
    /// Skin from physiology (melanin, haemoglobin), which wins over the file and the preset.
    pub physiology: Option<crate::skin::physio::Physiology>,
    /// What the window shows.
    #[serde(with = "as_text")]
    pub view: DebugView,
    /// Thumbnails of every intermediate in the panel.
    pub thumbnails: bool,
    pub vsync: bool,
    pub show_panel: bool,
    pub show_timings: bool,
}

impl Default for PanelSettings {
    fn default() -> Self {
        Self::from_render(&RenderSettings::default(), DebugView::Final)
    }
}

impl PanelSettings {
    /// The panel showing `settings` (as the command line gave them) and `view`.
    pub fn from_render(settings: &RenderSettings, view: DebugView) -> Self {
        Self {
            method: settings.method,
            anti_aliasing: settings.anti_aliasing,
            sss: settings.sss,
            stretch: settings.stretch,
            tsm: settings.tsm,
            specular: settings.specular,
            mix: settings.mix,
            rho_s: settings.rho_s,
            roughness: settings.roughness,
            exposure: settings.exposure,
            irradiance_size: settings.irradiance_size,
            shadow_size: settings.shadow_size,
            composite: settings.composite,
            shadow_maps: settings.shadow_maps,
            visibility: settings.visibility,
            profile_preset: "skin".to_string(),
            profile_file: None,
            physiology: None,
            view,
            thumbnails: false,
            vsync: true,
            show_panel: true,
            show_timings: true,
        }
    }

    /// The renderer's settings: `base` (image size, scale, ambient light, ...) with every field
    /// the panel controls replaced by the panel's value.
    pub fn apply_to(&self, base: &RenderSettings) -> RenderSettings {
        RenderSettings {
            method: self.method,
            anti_aliasing: self.anti_aliasing,
            sss: self.sss,
            stretch: self.stretch,
            tsm: self.tsm,
            specular: self.specular,
            mix: self.mix.clamp(0.0, 1.0),
            rho_s: self.rho_s.max(0.0),
            roughness: self.roughness.clamp(0.02, 1.0),
            exposure: self.exposure.max(1e-3),
            irradiance_size: self.irradiance_size,
            shadow_size: self.shadow_size,
            composite: self.composite,
            shadow_maps: self.shadow_maps,
            visibility: self.visibility,
            ..base.clone()
        }
    }

    /// `saved` (from the settings file) with every setting that the command line changed from its
    /// default (`cli` differs from `defaults`) taken from the command line instead.
    pub fn overridden_by(saved: &Self, cli: &Self, defaults: &Self) -> Self {
        let mut out = saved.clone();
        macro_rules! take {
            ($($f:ident),*) => {$(
                if cli.$f != defaults.$f {
                    out.$f = cli.$f.clone();
                }
            )*};
        }
        take!(
            method,
            anti_aliasing,
            sss,
            stretch,
            tsm,
            specular,
            mix,
            rho_s,
            roughness,
            exposure,
            irradiance_size,
            shadow_size,
            composite,
            shadow_maps,
            visibility,
            profile_preset,
            profile_file,
            physiology,
            view,
            thumbnails,
            vsync,
            show_panel,
            show_timings
        );
        out
    }

    /// Every value that the command line checks, by the same rules (a settings file must not
    /// give what the options may not): the first one out of its range.
    pub fn check(&self) -> Result<(), OutOfRange> {
        type Check<T> = fn(T) -> Result<(), Rule>;
        let numbers: [(&'static str, f32, Check<f32>); 4] = [
            ("mix", self.mix, ranges::mix),
            ("rho_s", self.rho_s, ranges::rho_s),
            ("roughness", self.roughness, ranges::roughness),
            ("exposure", self.exposure, ranges::exposure),
        ];
        let sizes: [(&'static str, u32, Check<u32>); 2] = [
            (
                "irradiance_size",
                self.irradiance_size,
                ranges::irradiance_size,
            ),
            ("shadow_size", self.shadow_size, ranges::shadow_size),
        ];
        let out = |key, value: String| move |rule| OutOfRange { key, value, rule };
        for (key, value, check) in numbers {
            check(value).map_err(out(key, value.to_string()))?;
        }
        for (key, value, check) in sizes {
            check(value).map_err(out(key, value.to_string()))?;
        }
        Ok(())
    }

    /// The profile the panel asks for, as a short label.
    pub fn profile_label(&self) -> String {
        if self.physiology.is_some() {
            return "from physiology".to_string();
        }
        match &self.profile_file {
            Some(p) => p
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_else(|| p.display().to_string()),
            None => self.profile_preset.clone(),
        }
    }
}

/// True when going from `old` to `new` needs a new renderer (atlas, shadow maps or tables of
/// another size, or another scale, which the atlas bake depends on); everything else is pushed
/// into the running one.
pub fn needs_rebuild(old: &RenderSettings, new: &RenderSettings) -> bool {
    old.rebuild_field(new).is_some()
}

/// A panel setting out of the range the command line allows.
#[derive(Clone, Debug, PartialEq)]
pub struct OutOfRange {
    pub key: &'static str,
    pub value: String,
    pub rule: Rule,
}

/// What the settings file holds: the panel and the lights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct ViewerConfig {
    /// Lights in their `--light` form; empty means "the scene's own".
    pub lights: Vec<String>,
    pub panel: PanelSettings,
}

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read viewer settings {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "viewer settings {path} are not valid ({message}); fix or delete the file, or press \"Reset settings\""
    )]
    Parse { path: PathBuf, message: String },
    #[error(
        "viewer settings {path}: [panel] {key} = {value}: {rule}; fix or delete the file, or press \"Reset settings\""
    )]
    Invalid {
        path: PathBuf,
        key: &'static str,
        value: String,
        rule: Rule,
    },
    #[error("cannot create the settings folder {path}: {source}")]
    Folder {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

impl ViewerConfig {
    /// Lights written in `--light` form.
    pub fn with_lights(panel: PanelSettings, lights: &[Light]) -> Self {
        Self {
            lights: lights.iter().map(|l| l.to_cli_string()).collect(),
            panel,
        }
    }

    /// The lights of the file; an entry that does not parse is left out with a warning.
    pub fn parsed_lights(&self) -> (Vec<Light>, Vec<String>) {
        let mut lights = Vec::new();
        let mut warnings = Vec::new();
        for text in self.lights.iter().take(crate::render::MAX_LIGHTS) {
            match text.parse::<Light>() {
                Ok(l) => lights.push(l),
                Err(e) => warnings.push(format!("saved light left out: {e}")),
            }
        }
        (lights, warnings)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// The settings in `text` (from `path`, for messages); a value out of its range refuses the
    /// file, as one of the wrong type does.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        config
            .panel
            .check()
            .map_err(|OutOfRange { key, value, rule }| ConfigError::Invalid {
                path: path.to_path_buf(),
                key,
                value,
                rule,
            })?;
        Ok(config)
    }

    /// `Ok(None)` when the file does not exist yet. At most [`MAX_CONFIG_BYTES`] are read (a
    /// settings file is a few hundred bytes; `--config /dev/zero` must not read forever).
    pub fn load(path: &Path) -> Result<Option<Self>, ConfigError> {
        match read_bounded(path, MAX_CONFIG_BYTES) {
            Ok(text) => Self::from_toml(&text, path).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(ConfigError::Read {
                path: path.to_path_buf(),
                source,
            }),
        }
    }

    /// Written atomically, creating the folder if needed.
    pub fn save(&self, path: &Path) -> Result<(), ConfigError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| ConfigError::Folder {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        crate::io::write_bytes_atomic(path, self.to_toml().as_bytes())?;
        Ok(())
    }
}

/// The largest settings file the viewer reads.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// The file as UTF-8 text, refused past `limit` bytes without reading further.
fn read_bounded(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::other(format!(
            "larger than {} KiB; a settings file is a few hundred bytes",
            limit / 1024
        )));
    }
    String::from_utf8(bytes).map_err(|_| std::io::Error::other("not UTF-8 text"))
}

/// `viewer.toml` in the user's configuration folder (`$XDG_CONFIG_HOME/dermis` on Linux), or
/// `None` where the system has no home folder.
pub fn default_config_path() -> Option<PathBuf> {
    directories::ProjectDirs::from("", "", "dermis").map(|d| d.config_dir().join(CONFIG_FILE))
}

/// An `f32` written as the shortest decimal that reads back to it (0.18, not 0.18000000715...).
fn short_f32<S: serde::Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(v.to_string().parse::<f64>().unwrap_or(*v as f64))
}

/// Values kept in the file in their command-line form (`gaussian:2`, `ssss`).
mod as_text {
    use serde::{Deserialize, Deserializer, Serializer};
    use std::fmt::Display;
    use std::str::FromStr;

    pub fn serialize<T: Display, S: Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&value.to_string())
    }

    pub fn deserialize<'de, T, D>(d: D) -> Result<T, D::Error>
    where
        T: FromStr,
        T::Err: Display,
        D: Deserializer<'de>,
    {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod bounded_read_tests {
    use super::*;

    #[test]
    fn an_endless_or_huge_settings_file_is_refused() {
        let e = ViewerConfig::load(Path::new("/dev/zero"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/dev/zero") && e.contains("larger than"), "{e}");
    }
}
