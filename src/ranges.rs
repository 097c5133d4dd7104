//! The ranges of the values a person gives — on the command line, in a scene file or in the
//! viewer's settings file — one check for each, so that every way in refuses the same values.
//! A check gives the rule the value breaks; the caller names the value the way its user wrote it
//! (`--mix 2: must be between 0 and 1`, `viewer.toml: [panel] mix = 2: must be between 0 and 1`).

#![warn(missing_docs)]

/// The rule a refused value breaks, in words that follow the value.
pub type Rule = &'static str;

/// Pre-scatter share of the albedo: 0 to 1.
pub fn mix(v: f32) -> Result<(), Rule> {
    ok_if((0.0..=1.0).contains(&v), "must be between 0 and 1")
}

/// Beckmann roughness m of the specular: above 0, at most 1.
pub fn roughness(v: f32) -> Result<(), Rule> {
    ok_if(v > 0.0 && v <= 1.0, "must be in (0, 1]")
}

/// Specular intensity ρs: finite, ≥ 0.
pub fn rho_s(v: f32) -> Result<(), Rule> {
    ok_if(v >= 0.0 && v.is_finite(), "must be a non-negative number")
}

/// Exposure multiplier before tone mapping: finite, > 0.
pub fn exposure(v: f32) -> Result<(), Rule> {
    ok_if(v > 0.0 && v.is_finite(), "must be positive")
}

/// Side of the irradiance atlas, texels: 16 to 8192 (the rule advises 512 to 4096).
pub fn irradiance_size(v: u32) -> Result<(), Rule> {
    ok_if((16..=8192).contains(&v), "use 512 to 4096 (at least 16)")
}

/// Side of a shadow map, texels: 64 to 8192.
pub fn shadow_size(v: u32) -> Result<(), Rule> {
    ok_if((64..=8192).contains(&v), "use 64 to 8192")
}

/// Millimetres per model unit: finite, > 0.
pub fn mm_per_unit(v: f32) -> Result<(), Rule> {
    ok_if(
        v.is_finite() && v > 0.0,
        "must be a positive number of millimetres",
    )
}

/// Multiplier of the environment's radiance: finite, ≥ 0.
pub fn env_intensity(v: f32) -> Result<(), Rule> {
    ok_if(v.is_finite() && v >= 0.0, "must be a finite number ≥ 0")
}

/// Turn of the environment about +Y, degrees: any finite number.
pub fn env_rotate(v: f32) -> Result<(), Rule> {
    ok_if(v.is_finite(), "must be a finite number of degrees")
}

fn ok_if(ok: bool, rule: Rule) -> Result<(), Rule> {
    if ok { Ok(()) } else { Err(rule) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn not_a_number_is_refused_everywhere() {
        for check in [
            mix,
            roughness,
            rho_s,
            exposure,
            mm_per_unit,
            env_intensity,
            env_rotate,
        ] {
            assert!(check(f32::NAN).is_err());
        }
        for check in [rho_s, exposure, mm_per_unit, env_intensity, env_rotate] {
            assert!(check(f32::INFINITY).is_err());
        }
    }
}
