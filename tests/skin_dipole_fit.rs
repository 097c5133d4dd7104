//! The classic dipole against the values of SKIN-TECHNIQUE.md and against its own integral, and the
//! sum-of-Gaussians fit to it.

use std::f64::consts::PI;

use dermis::skin::dipole::Medium;
use dermis::skin::fit::{fit_gaussians, fit_medium};
use dermis::skin::profile::{Gaussian, Profile};

/// Composite Simpson of `2πr·R(r)` per channel on `[0, r_max]` with `n` (even) cells.
fn numeric_energy(f: &dyn Fn(f64) -> [f64; 3], r_max: f64, n: usize) -> [f64; 3] {
    let h = r_max / n as f64;
    let mut sum = [0.0; 3];
    for k in 0..=n {
        let r = k as f64 * h;
        let w = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let v = f(r);
        for c in 0..3 {
            sum[c] += w * 2.0 * PI * r * v[c];
        }
    }
    sum.map(|s| s * h / 3.0)
}

#[test]
fn boundary_term_at_eta_1_3() {
    let a = Medium::skin1().a();
    assert!((a - 2.602).abs() < 5e-4, "A = {a}, the document says 2.602");
}

/// Tolerance: half a unit in the last quoted digit (the document rounds to three digits).
#[test]
fn skin1_total_diffuse_reflectance() {
    let rd = Medium::skin1().dipole_rd();
    for (c, quoted) in [0.436, 0.227, 0.131].iter().enumerate() {
        assert!(
            (rd[c] - quoted).abs() <= 5e-4,
            "skin1 Rd[{c}] = {}, document {quoted}",
            rd[c]
        );
    }
}

#[test]
fn skin1_profile_at_one_millimetre() {
    let r1 = Medium::skin1().dipole_r(1.0);
    for (c, quoted) in [0.0220, 0.0182, 0.0101].iter().enumerate() {
        assert!(
            (r1[c] - quoted).abs() <= 5e-5,
            "skin1 R(1 mm)[{c}] = {}, document {quoted}",
            r1[c]
        );
    }
}

/// ∫ 2πr R(r) dr by Simpson (400 000 cells to 400 mm, where e^(−σtr r) < 1e-40) against the closed
/// form Rd, and against the closed-form energy inside a radius; both presets.
#[test]
fn numeric_integral_of_dipole_matches_closed_form() {
    for medium in [Medium::skin1(), Medium::skin2()] {
        let numeric = numeric_energy(&|r| medium.dipole_r(r), 400.0, 400_000);
        let rd = medium.dipole_rd();
        for c in 0..3 {
            let rel = (numeric[c] / rd[c] - 1.0).abs();
            assert!(
                rel < 1e-7,
                "{medium:?} channel {c}: numeric {} vs closed form {} ({rel:e})",
                numeric[c],
                rd[c]
            );
        }
        for r_max in [0.5, 2.0, 8.0] {
            let numeric = numeric_energy(&|r| medium.dipole_r(r), r_max, 20_000);
            let closed = medium.dipole_energy_within(r_max);
            for c in 0..3 {
                assert!(
                    (numeric[c] - closed[c]).abs() < 1e-9,
                    "energy inside {r_max} mm, channel {c}: numeric {} vs closed {}",
                    numeric[c],
                    closed[c]
                );
            }
        }
    }
}

/// Energy-weighted relative L1 error `∫ r|fit − target| dr / ∫ r·target dr` on [0, r_max],
/// computed here on a fine grid (20 000 midpoints), independently of the fit's own report.
fn energy_weighted_error(fit: &Profile, target: &dyn Fn(f64) -> [f64; 3], r_max: f64) -> [f64; 3] {
    let n = 20_000;
    let h = r_max / n as f64;
    let (mut num, mut den) = ([0.0; 3], [0.0; 3]);
    for k in 0..n {
        let r = (k as f64 + 0.5) * h;
        let (f, t) = (fit.eval(r), target(r));
        for c in 0..3 {
            num[c] += r * (f[c] - t[c]).abs();
            den[c] += r * t[c];
        }
    }
    std::array::from_fn(|c| num[c] / den[c])
}

fn assert_valid_profile(p: &Profile) {
    let text = p.to_toml();
    let back = Profile::from_toml_str(&text, "fit").expect("a fitted profile must pass validation");
    assert_eq!(&back, p);
    for w in p.gaussians.windows(2) {
        assert!(w[1].variance_mm2 > w[0].variance_mm2);
    }
    assert!(
        p.gaussians
            .iter()
            .all(|g| g.weight.iter().all(|&w| w >= 0.0))
    );
}

/// The bound: with 6 Gaussians on 0..16 mm the energy-weighted error of skin1 is below 0.01 in every
/// channel (it is about 0.005), and the totals are within 1% of the dipole's Rd (about 0.4%; what is
/// missing is the dipole's energy beyond 16 mm and the fit's tail).
#[test]
fn skin1_fit_with_six_gaussians() {
    let medium = Medium::skin1();
    let fit = fit_medium(&medium, 6, 16.0);
    let p = &fit.profile;
    assert_eq!(p.gaussians.len(), 6);
    assert_valid_profile(p);
    let err = energy_weighted_error(p, &|r| medium.dipole_r(r), 16.0);
    let rd = medium.dipole_rd();
    let total = p.total();
    for c in 0..3 {
        assert!(
            err[c] < 0.01,
            "channel {c}: energy-weighted error {} (fit reports {})",
            err[c],
            fit.error[c]
        );
        assert!(
            (fit.error[c] - err[c]).abs() < 2e-3,
            "fit reports {} but it is {}",
            fit.error[c],
            err[c]
        );
        assert!(
            (total[c] / rd[c] - 1.0).abs() < 0.01,
            "channel {c}: total {} vs Rd {}",
            total[c],
            rd[c]
        );
    }
    // The fit is close where it matters for the renderer, at R(1 mm) too (within 3%).
    let (f1, d1) = (p.eval(1.0), medium.dipole_r(1.0));
    for c in 0..3 {
        assert!(
            (f1[c] / d1[c] - 1.0).abs() < 0.03,
            "R(1 mm)[{c}]: fit {} vs dipole {}",
            f1[c],
            d1[c]
        );
    }
}

#[test]
fn skin2_preset_is_a_good_fit() {
    let medium = Medium::skin2();
    let p = Profile::preset("skin2").unwrap();
    assert_eq!(p.name, "skin2");
    assert_valid_profile(&p);
    let err = energy_weighted_error(&p, &|r| medium.dipole_r(r), 16.0);
    let (rd, total) = (medium.dipole_rd(), p.total());
    for c in 0..3 {
        assert!(err[c] < 0.015, "skin2 channel {c}: error {}", err[c]);
        assert!(
            (total[c] / rd[c] - 1.0).abs() < 0.01,
            "skin2 channel {c}: total {} vs Rd {}",
            total[c],
            rd[c]
        );
    }
}

/// A target that is itself a sum of three Gaussians is recovered by a three-Gaussian fit.
#[test]
fn fit_recovers_a_known_sum_of_gaussians() {
    let truth = Profile {
        name: "truth".into(),
        gaussians: vec![
            Gaussian {
                variance_mm2: 0.05,
                weight: [0.2, 0.5, 0.6],
            },
            Gaussian {
                variance_mm2: 0.6,
                weight: [0.3, 0.3, 0.1],
            },
            Gaussian {
                variance_mm2: 4.0,
                weight: [0.4, 0.05, 0.0],
            },
        ],
    };
    let fit = fit_gaussians(&|r| truth.eval(r), 3, 16.0);
    let err = energy_weighted_error(&fit.profile, &|r| truth.eval(r), 16.0);
    for (c, e) in err.iter().enumerate() {
        assert!(
            *e < 2e-3,
            "channel {c}: error {e} recovering a sum of Gaussians"
        );
    }
    for (g, t) in fit.profile.gaussians.iter().zip(&truth.gaussians) {
        assert!(
            (g.variance_mm2 / t.variance_mm2 - 1.0).abs() < 0.02,
            "variance {} vs {}",
            g.variance_mm2,
            t.variance_mm2
        );
        for c in 0..3 {
            assert!(
                (g.weight[c] - t.weight[c]).abs() < 0.01,
                "weight {:?} vs {:?}",
                g.weight,
                t.weight
            );
        }
    }
}

/// The multipole of a slab: a thick slab is the semi-infinite dipole, totals are the integrals of
/// the profiles, thinner slabs reflect less and transmit more, and R + T never exceeds 1.
#[test]
fn multipole_slab_against_dipole_and_its_integrals() {
    let medium = Medium::skin1();
    // 300 mm: every image pole but the first pair is e^(−0.27·600) away.
    for r in [0.0, 0.5, 1.0, 4.0] {
        let (m, d) = (medium.multipole_r(300.0, r, 10), medium.dipole_r(r));
        for c in 0..3 {
            assert!(
                (m[c] / d[c] - 1.0).abs() < 1e-9,
                "r = {r}: multipole {} vs dipole {}",
                m[c],
                d[c]
            );
        }
    }
    let (thick, rd) = (medium.multipole_rd(300.0, 10), medium.dipole_rd());
    for c in 0..3 {
        assert!((thick[c] / rd[c] - 1.0).abs() < 1e-9);
    }
    let mut previous = [0.0; 3];
    let mut previous_t = [f64::INFINITY; 3];
    for thickness in [1.5, 3.0, 6.0, 12.0] {
        let numeric_r = numeric_energy(&|r| medium.multipole_r(thickness, r, 10), 150.0, 60_000);
        let numeric_t = numeric_energy(&|r| medium.multipole_t(thickness, r, 10), 150.0, 60_000);
        let (rd, td) = (
            medium.multipole_rd(thickness, 10),
            medium.multipole_td(thickness, 10),
        );
        for c in 0..3 {
            assert!(
                (numeric_r[c] - rd[c]).abs() < 1e-7,
                "d = {thickness}: R numeric {} vs {}",
                numeric_r[c],
                rd[c]
            );
            assert!(
                (numeric_t[c] - td[c]).abs() < 1e-7,
                "d = {thickness}: T numeric {} vs {}",
                numeric_t[c],
                td[c]
            );
            assert!(
                rd[c] > previous[c] && td[c] < previous_t[c],
                "d = {thickness}, channel {c}: R {} T {}",
                rd[c],
                td[c]
            );
            assert!(rd[c] <= medium.dipole_rd()[c] + 1e-12 && rd[c] + td[c] <= 1.0 && td[c] > 0.0);
        }
        previous = rd;
        previous_t = td;
        // Converged in the number of image pairs.
        let (a, b) = (
            medium.multipole_r(thickness, 1.0, 10),
            medium.multipole_r(thickness, 1.0, 40),
        );
        assert!((0..3).all(|c| (a[c] - b[c]).abs() < 1e-12 * b[c].abs().max(1e-30)));
    }
}

/// A fit works on any physical profile: six Gaussians to a 3 mm slab of skin1.
#[test]
fn fit_to_a_thin_slab() {
    let medium = Medium::skin1();
    let target = |r: f64| medium.multipole_r(3.0, r, 10);
    let fit = fit_gaussians(&target, 6, 16.0);
    let err = energy_weighted_error(&fit.profile, &target, 16.0);
    let rd = medium.multipole_rd(3.0, 10);
    let total = fit.profile.total();
    for c in 0..3 {
        assert!(err[c] < 0.01, "channel {c}: error {}", err[c]);
        assert!(
            (total[c] / rd[c] - 1.0).abs() < 0.01,
            "channel {c}: total {} vs Rd {}",
            total[c],
            rd[c]
        );
    }
}
