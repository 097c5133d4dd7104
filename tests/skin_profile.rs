//! The sum-of-Gaussians skin profile against the reference values of SKIN-TECHNIQUE.md, and
//! profile files: the exact file form, round trips, and the rejection of bad files.
//!
//! Tolerances for the reference values: half a unit in the last digit the document quotes (the
//! document rounds; a value outside that half-unit would round to something else).

use std::f64::consts::PI;

use dermis::skin::gaussian::{gaussian, gaussian_energy_within};
use dermis::skin::profile::{Profile, ProfileError};

/// `value` rounds to `quoted`, which has `decimals` digits after the point in its mantissa
/// (`exp10` the power of ten it is written with, e.g. 1.79e-4 → decimals 2, exp10 −4).
fn assert_rounds_to(what: &str, value: f64, quoted: f64, decimals: i32, exp10: i32) {
    let half_unit = 0.5 * 10f64.powi(exp10 - decimals);
    assert!(
        (value - quoted).abs() <= half_unit,
        "{what} = {value:e}, the document quotes {quoted:e} (tolerance ±{half_unit:e})"
    );
}

#[test]
fn profile_values_match_the_technique_document() {
    let p = Profile::skin();
    // (r mm, red, green, blue, decimals per channel, exponent per channel)
    let r0 = p.eval(0.0);
    assert_rounds_to("R(0) red", r0[0], 6.29, 2, 0);
    assert_rounds_to("R(0) green", r0[1], 12.59, 3, 1);
    assert_rounds_to("R(0) blue", r0[2], 17.27, 3, 1);
    let r05 = p.eval(0.5);
    assert_rounds_to("R(0.5) red", r05[0], 0.130, 2, -1);
    assert_rounds_to("R(0.5) green", r05[1], 0.172, 2, -1);
    assert_rounds_to("R(0.5) blue", r05[2], 0.0871, 2, -2);
    let r1 = p.eval(1.0);
    assert_rounds_to("R(1) red", r1[0], 0.0439, 2, -2);
    assert_rounds_to("R(1) green", r1[1], 0.0127, 2, -2);
    assert_rounds_to("R(1) blue", r1[2], 0.00085, 1, -4);
    let r2 = p.eval(2.0);
    assert_rounds_to("R(2) red", r2[0], 0.0127, 2, -2);
    assert_rounds_to("R(2) green", r2[1], 1.79e-4, 2, -4);
    assert_rounds_to("R(2) blue", r2[2], 5.8e-5, 1, -5);
}

#[test]
fn red_energy_shares_match_the_technique_document() {
    let p = Profile::skin();
    let total = p.total()[0];
    for (r, quoted) in [(0.5, 0.43), (1.0, 0.59), (2.0, 0.81), (4.0, 0.97)] {
        let share = p.energy_within(r)[0] / total;
        assert_rounds_to(&format!("red share inside {r} mm"), share, quoted, 2, 0);
    }
}

/// The closed forms of the energy against a numeric integral of 2πr·R(r) (composite Simpson,
/// 20 000 cells on [0, r]).
#[test]
fn energy_within_agrees_with_numeric_integral() {
    let p = Profile::skin();
    for r_max in [0.3, 1.0, 4.0, 20.0] {
        let n = 20_000;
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
            let v = p.eval(r);
            for c in 0..3 {
                sum[c] += w * 2.0 * PI * r * v[c];
            }
        }
        let closed = p.energy_within(r_max);
        for c in 0..3 {
            let numeric = sum[c] * h / 3.0;
            assert!(
                (numeric - closed[c]).abs() < 1e-9,
                "energy inside {r_max} mm, channel {c}: numeric {numeric}, closed form {}",
                closed[c]
            );
        }
    }
    // Each channel sums to 1: the profile only spreads light.
    for (c, t) in p.total().iter().enumerate() {
        assert!((t - 1.0).abs() < 1e-12, "channel {c} total {t}");
    }
    // And the energy inside a very large radius is that total.
    let far = p.energy_within(1e3);
    assert!(far.iter().all(|e| (e - 1.0).abs() < 1e-12), "{far:?}");
}

#[test]
fn gaussian_is_normalised_and_convolution_adds_variances() {
    assert!((gaussian(0.25, 0.0) - 1.0 / (2.0 * PI * 0.25)).abs() < 1e-15);
    assert!((gaussian_energy_within(2.0, 2.0) - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
    // The chain's increments: σ = 0.080, 0.205, 0.372, 0.616, 1.193, 2.328 mm (the document).
    let inc = Profile::skin().variance_increments();
    let quoted = [0.080, 0.205, 0.372, 0.616, 1.193, 2.328];
    assert_eq!(inc.len(), quoted.len());
    for (i, (dv, q)) in inc.iter().zip(quoted).enumerate() {
        assert!(*dv > 0.0);
        assert_rounds_to(&format!("σ of increment {}", i + 1), dv.sqrt(), q, 3, 0);
    }
    let sum: f64 = inc.iter().sum();
    assert!(
        (sum - 7.41).abs() < 1e-12,
        "increments sum to {sum}, not the last variance 7.41"
    );
}

const ISSUE_EXAMPLE: &str = r#"name = "skin"
[[gaussian]]
variance_mm2 = 0.0064
weight = [0.233, 0.455, 0.649]   # red, green, blue
"#;

#[test]
fn the_issue_example_parses() {
    let p = Profile::from_toml_str(ISSUE_EXAMPLE, "example.toml").unwrap();
    assert_eq!(p.name, "skin");
    assert_eq!(p.gaussians.len(), 1);
    assert_eq!(p.gaussians[0].variance_mm2, 0.0064);
    assert_eq!(p.gaussians[0].weight, [0.233, 0.455, 0.649]);
}

#[test]
fn file_form_is_exactly_the_documented_one_and_round_trips() {
    let skin = Profile::skin();
    let text = skin.to_toml();
    assert!(
        text.starts_with(
            "name = \"skin\"\n\n[[gaussian]]\nvariance_mm2 = 0.0064\nweight = [0.233, 0.455, 0.649]   # red, green, blue\n"
        ),
        "unexpected file form:\n{text}"
    );
    assert_eq!(text.matches("[[gaussian]]").count(), 6);
    assert!(text.contains("weight = [0.078, 0.0, 0.0]"), "{text}");
    assert_eq!(Profile::from_toml_str(&text, "x").unwrap(), skin);

    // Awkward values survive: long fractions, tiny and huge magnitudes, integers, names to escape.
    let odd = Profile {
        name: "wax \"test\" \\ 1".to_string(),
        gaussians: vec![
            dermis::skin::Gaussian {
                variance_mm2: 1e-9,
                weight: [0.1 + 0.2, 3.2613950484148034e-5, 0.0],
            },
            dermis::skin::Gaussian {
                variance_mm2: 2.0,
                weight: [1.0, 1e-300, 7.0],
            },
            dermis::skin::Gaussian {
                variance_mm2: 1e20,
                weight: [123456789.125, 0.5, 2.5e-7],
            },
        ],
    };
    let back = Profile::from_toml_str(&odd.to_toml(), "odd").unwrap();
    assert_eq!(back, odd, "round trip of\n{}", odd.to_toml());
}

#[test]
fn integer_weights_and_variances_are_accepted() {
    let p = Profile::from_toml_str(
        "name = \"ints\"\n[[gaussian]]\nvariance_mm2 = 1\nweight = [1, 0, 0]\n",
        "ints.toml",
    )
    .unwrap();
    assert_eq!(p.gaussians[0].variance_mm2, 1.0);
    assert_eq!(p.gaussians[0].weight, [1.0, 0.0, 0.0]);
}

/// Parse `text` as `bad.toml`, expect a rejection on `line`, and return the message.
fn rejected(text: &str, line: usize, must_contain: &[&str]) -> String {
    let err =
        Profile::from_toml_str(text, "profiles/bad.toml").expect_err("a bad profile was accepted");
    let message = err.to_string();
    match &err {
        ProfileError::Invalid { file, line: l, .. } => {
            assert_eq!(file, "profiles/bad.toml");
            assert_eq!(*l, line, "wrong line in `{message}` for\n{text}");
        }
        other => panic!("expected an Invalid error, got {other:?}"),
    }
    assert!(
        message.starts_with(&format!("profiles/bad.toml line {line}: ")),
        "message does not start with the file and line: `{message}`"
    );
    for part in must_contain {
        assert!(
            message.contains(part),
            "message `{message}` does not name `{part}`"
        );
    }
    message
}

const HEAD: &str = "name = \"bad\"\n";

#[test]
fn bad_values_are_rejected_with_file_line_and_value() {
    // line 1: name, line 2: [[gaussian]], line 3: variance, line 4: weight.
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = nan\nweight = [1, 0, 0]\n"),
        3,
        &["variance_mm2 = NaN", "finite"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = inf\nweight = [1, 0, 0]\n"),
        3,
        &["variance_mm2 = inf", "finite"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = -0.01\nweight = [1, 0, 0]\n"),
        3,
        &["variance_mm2 = -0.01", "positive"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.0\nweight = [1, 0, 0]\n"),
        3,
        &["variance_mm2 = 0", "positive"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\nweight = [1, 0, nan]\n"),
        4,
        &["weight blue = NaN", "gaussian 1"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\nweight = [1, -0.5, 0]\n"),
        4,
        &["weight green = -0.5", "non-negative"],
    );
}

#[test]
fn variances_must_increase() {
    let text = format!(
        "{HEAD}[[gaussian]]\nvariance_mm2 = 0.2\nweight = [1, 0, 0]\n\n[[gaussian]]\nvariance_mm2 = 0.05\nweight = [1, 0, 0]\n"
    );
    rejected(
        &text,
        7,
        &["variance_mm2 = 0.05", "gaussian 2", "previous one (0.2)"],
    );
    let equal = format!(
        "{HEAD}[[gaussian]]\nvariance_mm2 = 0.2\nweight = [1, 0, 0]\n[[gaussian]]\nvariance_mm2 = 0.2\nweight = [1, 0, 0]\n"
    );
    rejected(&equal, 6, &["variance_mm2 = 0.2", "gaussian 2"]);
}

#[test]
fn empty_and_gaussian_free_files_are_rejected() {
    rejected("", 1, &["empty"]);
    rejected("  \n\n", 1, &["empty"]);
    rejected("name = \"nothing\"\n", 2, &["no [[gaussian]]"]);
    rejected(
        "# just a comment\nname = \"nothing\"\ngaussian = []\n",
        4,
        &["no [[gaussian]]"],
    );
}

#[test]
fn wrong_types_and_shapes_are_rejected() {
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = \"0.1\"\nweight = [1, 0, 0]\n"),
        3,
        &["\"0.1\""],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\nweight = \"white\"\n"),
        4,
        &["\"white\""],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\nweight = [1, \"x\", 0]\n"),
        4,
        &["\"x\""],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\nweight = [1, 0]\n"),
        4,
        &["weight has 2 values", "3"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\nweight = [1, 0, 0, 0]\n"),
        4,
        &["weight has 4 values"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\n"),
        2,
        &["missing field `weight`"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nweight = [1, 0, 0]\n"),
        2,
        &["missing field `variance_mm2`"],
    );
    rejected(
        &format!("{HEAD}[[gaussian]]\nvariance_mm2 = 0.1\nweights = [1, 0, 0]\n"),
        4,
        &["unknown field `weights`"],
    );
    rejected(
        "[[gaussian]]\nvariance_mm2 = 0.1\nweight = [1, 0, 0]\n",
        1,
        &["missing field `name`"],
    );
    rejected(&format!("{HEAD}[[gaussian]\nvariance_mm2 = 0.1\n"), 2, &[]);
}

#[test]
fn load_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.toml");
    let err = Profile::load(&missing).unwrap_err().to_string();
    assert!(err.contains("nope.toml"), "{err}");

    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\n[[gaussian]]\nvariance_mm2 = -1\nweight = [1, 0, 0]\n",
    )
    .unwrap();
    let err = Profile::load(&bad).unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("{} line 3: variance_mm2 = -1", bad.display())),
        "{err}"
    );

    let good = dir.path().join("skin.toml");
    Profile::skin().save(&good).unwrap();
    assert_eq!(Profile::load(&good).unwrap(), Profile::skin());
}

#[test]
fn presets_exist_and_unknown_ones_are_named() {
    assert_eq!(Profile::preset("skin").unwrap(), Profile::skin());
    let err = Profile::preset("marble").unwrap_err().to_string();
    assert!(err.contains("marble") && err.contains("skin1"), "{err}");
}
