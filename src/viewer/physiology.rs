//! Skin from physiology in the viewer (issue 18): sliders for melanin and haemoglobin (and the
//! eumelanin share and oxygenation beside them) that re-fit the profile from the layered
//! spectral model (`crate::skin::physio`) and re-render while they move.
//!
//! The first fit after the sliders are switched on chooses its own six Gaussians
//! (`SpectralSkin::fit`, 0.1–0.3 s) and the renderer is rebuilt on them; every later move fits
//! only the weights on the renderer's chain (`SpectralSkin::fit_on`, about 35 ms in a release
//! build) and swaps them in with `SkinRenderer::set_profile`, which rebuilds no pass. Fits run on
//! the job thread; while one runs, the sliders' newest values wait for it.

use egui::RichText;

use crate::skin::physio::{
    EUMELANIN_SHARE_RANGE, HEMOGLOBIN_RANGE, MELANIN_RANGE, OXYGENATION_RANGE, PRESETS, Physiology,
};
use crate::skin::profile::Profile;

/// The parameters of a preset (`type1` … `type6`); `type2` if the name is unknown.
pub fn preset(name: &str) -> Physiology {
    Physiology::preset(name)
        .or_else(|_| Physiology::preset("type2"))
        .expect("type2 is a preset")
}

/// The fitted profile of `p` and a line for the panel. With `chain` (the renderer's variances)
/// only the weights are fitted on them (the fast path); without, six Gaussians of their own.
pub fn fit(p: &Physiology, chain: Option<&[f64]>) -> Result<(Profile, String), String> {
    let t0 = std::time::Instant::now();
    let skin = p
        .spectral_profile()
        .map_err(|e| format!("skin from physiology: {e}"))?;
    let fit = match chain {
        Some(variances) => skin.fit_on(variances),
        None => skin.fit(6),
    };
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut profile = fit.profile;
    profile.name = format!(
        "physiology (melanin {:.3}, eumelanin {:.2}, haemoglobin {:.3}, oxygenation {:.2})",
        p.melanin, p.eumelanin_share, p.hemoglobin, p.oxygenation
    );
    let [r, g, b] = fit.total_srgb8;
    let report = format!(
        "reflectance #{r:02x}{g:02x}{b:02x} (linear {:.3}, {:.3}, {:.3}); fit error {:.1}%, {:.1}%, \
         {:.1}% ({}, {ms:.0} ms)",
        fit.total_linear[0],
        fit.total_linear[1],
        fit.total_linear[2],
        100.0 * fit.error[0],
        100.0 * fit.error[1],
        100.0 * fit.error[2],
        if chain.is_some() {
            "weights on the renderer's Gaussians"
        } else {
            "six Gaussians of its own"
        },
    );
    Ok((profile, report))
}

/// The panel's part: a switch, the four sliders, the presets and the last fit's report.
pub fn section(ui: &mut egui::Ui, physiology: &mut Option<Physiology>, report: Option<&str>) {
    let mut on = physiology.is_some();
    if ui
        .checkbox(&mut on, "skin from physiology")
        .on_hover_text(
            "the profile and the skin's colour from melanin and haemoglobin (Donner and Jensen's \
             two-layer model, docs/PHYSIOLOGY.md); the model's albedo map still multiplies it",
        )
        .changed()
    {
        *physiology = on.then(|| physiology.unwrap_or_else(|| preset("type2")));
    }
    let Some(p) = physiology else {
        return;
    };
    let slider = |ui: &mut egui::Ui, value: &mut f64, range: [f64; 2], log: bool, text: &str| {
        ui.add(
            egui::Slider::new(value, range[0]..=range[1])
                .logarithmic(log)
                .smallest_positive(1e-3)
                .text(text),
        );
    };
    slider(ui, &mut p.melanin, MELANIN_RANGE, true, "melanin");
    slider(ui, &mut p.hemoglobin, HEMOGLOBIN_RANGE, true, "haemoglobin");
    slider(
        ui,
        &mut p.eumelanin_share,
        EUMELANIN_SHARE_RANGE,
        false,
        "eumelanin share",
    );
    slider(
        ui,
        &mut p.oxygenation,
        OXYGENATION_RANGE,
        false,
        "oxygenation",
    );
    ui.horizontal_wrapped(|ui| {
        for name in PRESETS {
            let chosen = preset(name);
            if ui.selectable_label(*p == chosen, name).clicked() {
                *p = chosen;
            }
        }
    });
    if let Some(text) = report {
        ui.label(RichText::new(text).small());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_path_keeps_the_chain_and_the_totals() {
        let p = preset("type3");
        let (own, _) = fit(&p, None).unwrap();
        let chain: Vec<f64> = own.gaussians.iter().map(|g| g.variance_mm2).collect();
        let darker = Physiology {
            melanin: p.melanin * 2.0,
            ..p
        };
        let (fast, report) = fit(&darker, Some(&chain)).unwrap();
        assert!(report.contains("renderer's Gaussians"), "{report}");
        let fast_chain: Vec<f64> = fast.gaussians.iter().map(|g| g.variance_mm2).collect();
        assert_eq!(fast_chain, chain);
        let want = darker.spectral_profile().unwrap().rgb_total();
        for c in 0..3 {
            assert!((fast.total()[c] - want[c]).abs() < 1e-9 * want[c].max(1.0));
            assert!(fast.total()[c] < own.total()[c], "more melanin, less light");
        }
        let bad = Physiology { melanin: 0.9, ..p };
        assert!(fit(&bad, None).unwrap_err().contains("melanin"));
    }
}
