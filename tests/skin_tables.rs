//! The Beckmann and ρdt tables against independent computations, their bounds, and their files.
//!
//! The baker integrates ρdt over the half vector with `u = tanθ_h/m`, Gauss–Legendre in u and the
//! φ-integral in closed form. The reference here shares none of that: composite Simpson in θ_h
//! itself (256 cells) and, per ring, composite Simpson (256 cells) in φ over the part of the ring
//! where `cosθ_L > 0`, graded towards the horizon, on the plain integrand — about 66 000 points per
//! entry against the baker's 24. A second check integrates the BRDF function `ksk_brdf` itself over
//! light directions (no half-vector change of variables at all).

use std::f64::consts::PI;

use dermis::skin::brdf::{F0_SKIN, beckmann, fresnel_schlick, ksk_brdf};
use dermis::skin::lut::{self, Table, bake_beckmann, bake_rho_dt};
use glam::DVec3;
use rayon::prelude::*;

fn simpson_weight(n: usize, k: usize) -> f64 {
    if k == 0 || k == n {
        1.0
    } else if k % 2 == 1 {
        4.0
    } else {
        2.0
    }
}

/// `(1/π) ∫ f cosθ_L dω_L` (the share the specular reflects, `1 − ρdt`) by the reference scheme
/// of the module docs, with `n` Simpson cells per dimension.
fn reference_albedo(cos_v: f64, m: f64, n: usize) -> f64 {
    let sin_v = (1.0 - cos_v * cos_v).max(0.0).sqrt();
    // e^(−tan²θ/m²) < 1e-31 beyond tanθ = 8.5 m.
    let theta_max = (8.5 * m).atan().min(0.5 * PI);
    let dt = theta_max / n as f64;
    let mut sum = 0.0;
    for i in 0..=n {
        let theta = i as f64 * dt;
        let (st, ct) = theta.sin_cos();
        // H·V = a cos φ + b; cosθ_L = 2 (H·V) cosθ_h − cosθ_V.
        let (a, b) = (st * sin_v, ct * cos_v);
        let c0 = if a > 0.0 {
            (cos_v / (2.0 * ct) - b) / a
        } else if 2.0 * b * ct > cos_v {
            -2.0
        } else {
            2.0
        };
        if c0 >= 1.0 {
            continue;
        }
        let phi0 = if c0 <= -1.0 { PI } else { c0.acos() };
        let mut ring = 0.0;
        for k in 0..=n {
            // φ = φ0 (1 − (1 − s)³): points crowd towards the horizon at φ0.
            let s = k as f64 / n as f64;
            let phi = phi0 * (1.0 - (1.0 - s).powi(3));
            let jacobian = 3.0 * phi0 * (1.0 - s).powi(2);
            let h_dot_v = a * phi.cos() + b;
            let cos_l = 2.0 * h_dot_v * ct - cos_v;
            if h_dot_v <= 0.0 || cos_l <= 0.0 {
                continue;
            }
            // f cosθ_L dω_L = P F cosθ_L / (H·V) dω_h, dω_h = sinθ_h dθ_h dφ.
            ring += simpson_weight(n, k) * jacobian * fresnel_schlick(h_dot_v, F0_SKIN) * cos_l
                / h_dot_v;
        }
        sum += simpson_weight(n, i) * beckmann(ct, m) * st * ring / (3.0 * n as f64);
    }
    // φ ∈ [0, φ0] is half of the symmetric range; 1/π makes it radiometric.
    2.0 * sum * dt / 3.0 / PI
}

/// `(1/π) ∫ ksk_brdf(N, L, V) cosθ_L dω_L` by the midpoint rule over light directions (θ_L, φ_L),
/// `n_theta × n_phi` cells. Only for lobes that such a grid resolves (m ≥ 0.1, V not grazing).
fn brute_force_albedo(cos_v: f64, m: f64, n_theta: usize, n_phi: usize) -> f64 {
    let n = DVec3::Z;
    let v = DVec3::new((1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v);
    let (dt, dp) = (0.5 * PI / n_theta as f64, 2.0 * PI / n_phi as f64);
    let mut sum = 0.0;
    for i in 0..n_theta {
        let theta = (i as f64 + 0.5) * dt;
        let (st, ct) = theta.sin_cos();
        for k in 0..n_phi {
            let phi = (k as f64 + 0.5) * dp;
            let l = DVec3::new(st * phi.cos(), st * phi.sin(), ct);
            sum += ksk_brdf(n, l, v, m, F0_SKIN) * ct * st;
        }
    }
    sum * dt * dp / PI
}

/// Every entry of a 33 × 32 table (x = i/32, m = (j+1)/32) within 1e-3 of the reference.
#[test]
fn every_rho_dt_entry_matches_an_independent_quadrature() {
    let table = bake_rho_dt(33, 32);
    let errors: Vec<(f64, u32, u32)> = (0..table.height)
        .into_par_iter()
        .flat_map_iter(|j| {
            let table = &table;
            (0..table.width).map(move |i| {
                let (x, m) = (table.x_of_column(i), table.m_of_row(j));
                let want = 1.0 - reference_albedo(x, m, 256);
                ((table.get(i, j) as f64 - want).abs(), i, j)
            })
        })
        .collect();
    let worst = errors
        .iter()
        .cloned()
        .fold((0.0, 0, 0), |a, b| if b.0 > a.0 { b } else { a });
    assert_eq!(errors.len(), 33 * 32);
    eprintln!(
        "33×32 ρdt: worst error {:e} at column {}, row {}",
        worst.0, worst.1, worst.2
    );
    assert!(
        worst.0 < 1e-3,
        "ρdt entry (column {}, row {}) is {:e} off the reference",
        worst.1,
        worst.2,
        worst.0
    );
    // In fact the two agree far better than required.
    assert!(
        worst.0 < 3e-4,
        "worst ρdt error {:e} at column {}, row {}",
        worst.0,
        worst.1,
        worst.2
    );
}

/// The full-size 512² table, on a lattice of entries that includes the first and last rows
/// (m = 1/512 and 1) and columns (cosθ = 0 and 1).
#[test]
fn rho_dt_512_matches_the_reference_on_a_lattice() {
    let table = bake_rho_dt(512, 512);
    let lattice: Vec<u32> = (0..512).step_by(31).chain([1, 2, 510, 511]).collect();
    let pairs: Vec<(u32, u32)> = lattice
        .iter()
        .flat_map(|&j| lattice.iter().map(move |&i| (i, j)))
        .collect();
    let worst = pairs
        .par_iter()
        .map(|&(i, j)| {
            let want = 1.0 - reference_albedo(table.x_of_column(i), table.m_of_row(j), 192);
            ((table.get(i, j) as f64 - want).abs(), i, j)
        })
        .reduce(|| (0.0, 0, 0), |a, b| if b.0 > a.0 { b } else { a });
    eprintln!(
        "512² ρdt lattice: worst error {:e} at column {}, row {}",
        worst.0, worst.1, worst.2
    );
    assert!(
        worst.0 < 1e-3,
        "512² ρdt entry (column {}, row {}) is {:e} off",
        worst.1,
        worst.2,
        worst.0
    );
    for &v in &table.data {
        assert!((0.0..=1.0).contains(&v), "ρdt value {v} outside [0, 1]");
    }
}

/// Energy: the specular reflects at most all of the light, `(1/π) ∫ f cosθ dω ≤ 1`, for m in
/// [0.1, 1] and every view angle; and the table's `1 − ρdt` is that integral, computed from the BRDF
/// function itself (within 2e-3 where the brute-force grid resolves the lobe).
#[test]
fn specular_reflects_at_most_all_light() {
    let cases: Vec<(f64, f64)> = [0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 1.0]
        .iter()
        .flat_map(|&m| {
            [0.0, 0.02, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
                .into_iter()
                .map(move |c| (c, m))
        })
        .collect();
    let results: Vec<(f64, f64, f64, f64)> = cases
        .par_iter()
        .map(|&(c, m)| {
            (
                c,
                m,
                reference_albedo(c, m, 192),
                lut::specular_albedo(c, m),
            )
        })
        .collect();
    for &(c, m, reference, table) in &results {
        assert!(
            reference <= 1.0 && table <= 1.0,
            "cosθ {c}, m {m}: specular albedo {reference} / {table} > 1"
        );
        assert!(reference >= 0.0 && table >= 0.0);
    }
    let brute: Vec<(f64, f64, f64)> = [
        (1.0, 0.1),
        (0.8, 0.3),
        (0.5, 0.2),
        (0.5, 0.5),
        (0.3, 1.0),
        (1.0, 1.0),
    ]
    .par_iter()
    .map(|&(c, m)| (c, m, brute_force_albedo(c, m, 400, 800)))
    .collect();
    for (c, m, b) in brute {
        let t = lut::specular_albedo(c, m);
        eprintln!("cosθ {c}, m {m}: brute force {b:.6}, table {t:.6}");
        assert!(
            (b - t).abs() < 2e-3,
            "cosθ {c}, m {m}: ∫ ksk_brdf cos / π = {b}, table {t}"
        );
        assert!(b <= 1.0);
    }
}

/// At normal incidence and small m the specular reflects Fresnel's F0 = 0.028 and no more: the
/// table's normalisation (1/π of the published P) is right. The published form would give 0.087.
#[test]
fn normal_incidence_reflects_f0() {
    let table = bake_rho_dt(64, 64);
    let r = 1.0 - table.sample(1.0, 1.0 / 64.0) as f64;
    assert!(
        (r - F0_SKIN).abs() < 2e-4,
        "1 − ρdt(1, 1/64) = {r}, want about F0 = {F0_SKIN}"
    );
    let published = lut::specular_integral_gpu_gems(1.0, 0.1);
    assert!((published / PI - (1.0 - lut::rho_dt(1.0, 0.1))).abs() < 1e-12);
    assert!(
        published > 0.08,
        "the GPU Gems scaling is π times larger: {published}"
    );
}

/// Every entry of the 512² Beckmann table against the published form (via acos and tan), within
/// 1e-3 relative (the table is f32; P reaches 2.6e5 at m = 1/512).
#[test]
fn every_beckmann_entry_matches_the_formula() {
    let table = bake_beckmann(512, 512);
    for j in 0..table.height {
        let m = (j + 1) as f64 / 512.0;
        for i in 0..table.width {
            let x = i as f64 / 511.0;
            let want = if x <= 0.0 {
                0.0
            } else {
                let ta = x.acos().tan();
                (-(ta * ta) / (m * m)).exp() / (m * m * x.powi(4))
            };
            let got = table.get(i, j) as f64;
            assert!(
                (got - want).abs() <= 1e-3 * want.abs() + 1e-30,
                "Beckmann ({x}, {m}): table {got}, formula {want}"
            );
        }
    }
    assert_eq!(table.get(511, 511), 1.0);
    assert_eq!(table.get(511, 0), 512.0 * 512.0);
}

/// The published P has no 1/π: ∫ P cosθ_h dω_h = π for every roughness (Simpson in θ_h).
#[test]
fn beckmann_integrates_to_pi() {
    for m in [0.02f64, 0.1, 0.3, 0.6, 1.0] {
        let n = 4000;
        let top = (10.0 * m).atan().min(0.5 * PI);
        let h = top / n as f64;
        let s: f64 = (0..=n)
            .map(|k| {
                let t = k as f64 * h;
                simpson_weight(n, k) * beckmann(t.cos(), m) * t.cos() * t.sin()
            })
            .sum::<f64>()
            * h
            / 3.0
            * 2.0
            * PI;
        assert!((s / PI - 1.0).abs() < 1e-6, "m = {m}: ∫ P cos dω = {s}");
    }
}

#[test]
fn grid_convention_and_sampling() {
    let t = bake_rho_dt(5, 4);
    assert_eq!((t.width, t.height, t.data.len()), (5, 4, 20));
    assert_eq!(t.x_of_column(0), 0.0);
    assert_eq!(t.x_of_column(4), 1.0);
    assert_eq!(t.m_of_row(0), 0.25);
    assert_eq!(t.m_of_row(3), 1.0);
    // Row j, column i holds ρdt(i/(W−1), (j+1)/H).
    assert!((t.get(2, 1) as f64 - lut::rho_dt(0.5, 0.5)).abs() < 1e-6);
    assert_eq!(t.sample(0.5, 0.5), t.get(2, 1));
    // Between grid points the sample is bilinear; below the first row it clamps.
    let mid = t.sample(0.625, 0.625) as f64;
    let quad = [t.get(2, 1), t.get(3, 1), t.get(2, 2), t.get(3, 2)].map(f64::from);
    assert!((mid - quad.iter().sum::<f64>() / 4.0).abs() < 1e-6);
    assert_eq!(t.sample(0.0, 0.01), t.get(0, 0));
}

#[test]
fn table_files_round_trip_and_bad_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let table = bake_beckmann(17, 9);
    let path = dir.path().join("b.dlut");
    table.save(&path).unwrap();
    assert_eq!(Table::load(&path).unwrap(), table);
    assert_eq!(std::fs::metadata(&path).unwrap().len(), 16 + 4 * 17 * 9);

    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.dlut");
    std::fs::write(&cut, &bytes[..bytes.len() - 4]).unwrap();
    let e = Table::load(&cut).unwrap_err().to_string();
    assert!(e.contains("cut.dlut") && e.contains("truncated"), "{e}");

    let png = dir.path().join("x.dlut");
    std::fs::write(&png, b"\x89PNG\r\n\x1a\n").unwrap();
    let e = Table::load(&png).unwrap_err().to_string();
    assert!(e.contains("x.dlut") && e.contains("DLUT"), "{e}");

    let e = Table::load(&dir.path().join("missing.dlut"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.dlut"), "{e}");
}

#[test]
fn brdf_pieces() {
    // F0 for a refractive index of 1.4 is 0.0278; the published code rounds to 0.028.
    assert!((F0_SKIN - ((1.4f64 - 1.0) / (1.4 + 1.0)).powi(2)).abs() < 3e-4);
    assert_eq!(fresnel_schlick(1.0, F0_SKIN), F0_SKIN);
    assert_eq!(fresnel_schlick(0.0, F0_SKIN), 1.0);
    assert!((fresnel_schlick(0.5, F0_SKIN) - (F0_SKIN + (1.0 - F0_SKIN) / 32.0)).abs() < 1e-15);
    // P at the mirror direction is 1/m², and the KSK BRDF there is P·F0/4 (|L + V|² = 4).
    assert_eq!(beckmann(1.0, 0.3), 1.0 / 0.09);
    assert_eq!(beckmann(0.0, 0.3), 0.0);
    let n = DVec3::Z;
    assert!((ksk_brdf(n, n, n, 0.3, F0_SKIN) - F0_SKIN / (4.0 * 0.09)).abs() < 1e-12);
    // Reciprocal in L and V; zero with either below the horizon.
    let l = DVec3::new(0.3, 0.2, 0.9).normalize();
    let v = DVec3::new(-0.5, 0.1, 0.7).normalize();
    assert!((ksk_brdf(n, l, v, 0.35, F0_SKIN) - ksk_brdf(n, v, l, 0.35, F0_SKIN)).abs() < 1e-15);
    assert_eq!(
        ksk_brdf(n, DVec3::new(0.0, 0.6, -0.8), v, 0.35, F0_SKIN),
        0.0
    );
    let e = 2.5;
    let spec = dermis::skin::brdf::ksk_specular(n, l, v, 0.35, 0.18, e);
    assert!((spec - e * n.dot(l) * 0.18 * ksk_brdf(n, l, v, 0.35, F0_SKIN)).abs() < 1e-15);
}
