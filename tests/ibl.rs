//! Image-based lighting on the CPU, against closed forms and independent estimates: the
//! spherical-harmonic irradiance of a constant sky and of a cosine lobe, the pre-integrated
//! specular table (the KSK lobe's directional albedo) against a Monte Carlo estimate, and ambient
//! occlusion on an open patch, in an open box and in a bowl against their analytic visible
//! fractions.

use std::f64::consts::PI;

use dermis::ibl::occlusion::{Occluders, RAYS, hemisphere_pattern, vertex_occlusion};
use dermis::ibl::sh;
use dermis::scene::environment::{Environment, row_solid_angle};
use dermis::scene::procedural::{flat_patch, uv_sphere};
use glam::{DVec3, Vec3};

fn normals() -> Vec<Vec3> {
    [
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::X,
        Vec3::new(0.3, -0.5, 0.8),
        Vec3::new(-0.7, 0.2, -0.4),
        Vec3::new(0.1, 0.9, -0.3),
    ]
    .map(|n| n.normalize())
    .to_vec()
}

#[test]
fn a_constant_sky_gives_its_radiance_as_irradiance_everywhere() {
    // In the lights' units a white Lambertian surface under uniform radiance L shows L.
    let env = Environment::uniform([0.8, 0.5, 0.25]);
    for rotate in [0.0, 37.0] {
        let irr = sh::Irradiance::from_radiance(&sh::project(&env, rotate), 0.3);
        for n in normals() {
            let e = irr.irradiance.eval(n);
            for (c, want) in [0.8, 0.5, 0.25].into_iter().enumerate() {
                assert!(
                    (e[c] - want).abs() < 0.01 * want,
                    "n = {n}, channel {c}: {} against {want}",
                    e[c]
                );
            }
        }
    }
}

/// (1/π) ∫ max(ω·a, 0) max(ω·n, 0) dω for unit a, n at angle α: ((π − α) cos α + sin α)·2/(3π).
fn two_cosines(alpha: f64) -> f64 {
    2.0 * ((PI - alpha) * alpha.cos() + alpha.sin()) / (3.0 * PI)
}

#[test]
fn a_cosine_lobe_sky_gives_the_exact_irradiance_within_one_percent_of_its_peak() {
    let axis = Vec3::new(0.2, 0.9, 0.3).normalize();
    let env = Environment::from_fn("lobe", 1024, 512, |d| {
        let c = d.dot(axis).max(0.0);
        [c, 0.5 * c, 0.25 * c]
    });
    // The closed form against a direct quadrature over the panorama, so that it is itself checked.
    let quadrature = |n: Vec3| {
        let mut sum = 0.0;
        for y in 0..env.height {
            let dw = row_solid_angle(env.width, env.height, y);
            for x in 0..env.width {
                let d = dermis::scene::environment::direction(
                    (x as f32 + 0.5) / env.width as f32,
                    (y as f32 + 0.5) / env.height as f32,
                );
                sum += env.texels[(y * env.width + x) as usize][0] as f64
                    * d.dot(n).max(0.0) as f64
                    * dw;
            }
        }
        sum / PI
    };
    let irr = sh::Irradiance::from_radiance(&sh::project(&env, 0.0), 0.3);
    let peak = two_cosines(0.0);
    for n in normals().into_iter().chain([axis, -axis]) {
        let alpha = (n.dot(axis) as f64).clamp(-1.0, 1.0).acos();
        let exact = two_cosines(alpha);
        let q = quadrature(n);
        assert!(
            (q - exact).abs() < 2e-3 * peak,
            "quadrature {q} against {exact}"
        );
        let e = irr.irradiance.eval(n);
        assert!(
            (e[0] - exact).abs() < 0.01 * peak,
            "α = {:.1}°: SH {} against {exact}",
            alpha.to_degrees(),
            e[0]
        );
        assert!((e[1] - 0.5 * exact).abs() < 0.01 * 0.5 * peak);
    }
}

#[test]
fn the_light_entering_the_skin_under_a_uniform_sky_is_the_cosine_average_of_rho_dt() {
    // E − ρs·E_a for uniform L is L·(1 − ρs·2∫μ a(μ) dμ): check the kernel against a direct
    // Riemann sum of the same integral.
    let (m, rho_s) = (0.3, 0.18);
    let env = Environment::uniform([1.0; 3]);
    let irr = sh::Irradiance::from_radiance(&sh::project(&env, 0.0), m);
    let steps = 4000;
    let share: f64 = (0..steps)
        .map(|i| {
            let mu = (i as f64 + 0.5) / steps as f64;
            2.0 * mu * dermis::skin::lut::specular_albedo(mu, m) / steps as f64
        })
        .sum();
    let e = irr.entering(Vec3::Y, rho_s, true)[0];
    assert!(
        (e - (1.0 - rho_s * share)).abs() < 1e-4,
        "{e} against {}",
        1.0 - rho_s * share
    );
    assert!(share > 0.02 && share < 0.2, "{share}");
}

/// The KSK lobe's directional albedo a(μ, m) = (1/π) ∫ f cosθ_L dω_L by Monte Carlo: half
/// vectors drawn from the Beckmann distribution (tan²θh = −m² ln u), stratified, so that
/// f cosθ_L / pdf(L) = π F(H·V) cosθ_L / ((H·V) cosθ_h).
fn albedo_monte_carlo(mu: f64, m: f64, n: usize) -> f64 {
    let v = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let u1 = (i as f64 + 0.5) / n as f64;
            let u2 = (j as f64 + 0.5) / n as f64;
            let tan2 = -m * m * u1.ln();
            let cos_h = 1.0 / (1.0 + tan2).sqrt();
            let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
            let phi = 2.0 * PI * u2;
            let h = DVec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
            let hv = h.dot(v);
            if hv <= 0.0 {
                continue;
            }
            let l = 2.0 * hv * h - v;
            if l.z <= 0.0 {
                continue;
            }
            let f = dermis::skin::fresnel_schlick(hv, dermis::skin::F0_SKIN);
            sum += f * l.z / (hv * cos_h);
        }
    }
    sum / (n * n) as f64
}

#[test]
fn the_pre_integrated_specular_table_matches_monte_carlo_within_1e_3() {
    // What the GPU reads for the environment's specular: 1 − ρdt from the baked table.
    let table = dermis::skin::bake_rho_dt(256, 256);
    for &m in &[0.15, 0.3, 0.5] {
        for &mu in &[0.1, 0.3, 0.5, 0.8, 1.0] {
            let mc = albedo_monte_carlo(mu, m, 600);
            let from_table = 1.0 - table.sample(mu, m) as f64;
            assert!(
                (mc - from_table).abs() < 1e-3,
                "μ = {mu}, m = {m}: table {from_table:.5}, Monte Carlo {mc:.5}"
            );
        }
    }
}

#[test]
fn occlusion_is_one_on_an_open_flat_patch() {
    let patch = flat_patch(20.0, 8, 1.0);
    let occlusion = vertex_occlusion(&patch);
    let all: Vec<f32> = occlusion.iter().flatten().copied().collect();
    assert!(!all.is_empty());
    assert!(all.iter().all(|&a| a == 1.0), "{all:?}");
}

/// The inside of an open box: a floor of side 2 (a fan round its centre vertex) and four walls of
/// height h, open at the top.
fn open_box(h: f32) -> Vec<[Vec3; 3]> {
    let c = [
        Vec3::new(-1.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(-1.0, 0.0, 1.0),
    ];
    let mut tris = Vec::new();
    for i in 0..4 {
        let (a, b) = (c[i], c[(i + 1) % 4]);
        tris.push([Vec3::ZERO, a, b]);
        let up = Vec3::Y * h;
        tris.push([a, b, b + up]);
        tris.push([a, b + up, a + up]);
    }
    tris
}

#[test]
fn occlusion_at_the_bottom_of_an_open_box_is_its_view_factor_to_the_opening() {
    for h in [0.5f32, 1.0, 2.0] {
        // View factor from a point to the coaxial square opening (half side 1) at height h: four
        // rectangles with a corner above the point, X = Y = 1/h.
        let x = 1.0 / h as f64;
        let corner =
            (2.0 * x / (1.0 + x * x).sqrt() * (x / (1.0 + x * x).sqrt()).atan()) / (2.0 * PI);
        let exact = 4.0 * corner;
        let occ = Occluders::new(&open_box(h));
        let a = occ.visible_fraction(Vec3::ZERO, Vec3::Y, &hemisphere_pattern(RAYS)) as f64;
        assert!(
            (a - exact).abs() < 0.03 * exact,
            "h = {h}: {a:.4} against {exact:.4}"
        );
    }
}

#[test]
fn occlusion_at_the_bottom_of_a_bowl_is_one_half() {
    // The lower half of a sphere of radius R seen from its lowest point: the opening is a disc of
    // radius R at height R, whose view factor is R²/(R² + R²) = 1/2.
    let sphere = uv_sphere(10.0, 96, 48);
    let p = &sphere.primitives[0];
    let tris: Vec<[Vec3; 3]> = p
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]].map(|i| Vec3::from(p.vertices[i as usize].position)))
        .filter(|t| t.iter().all(|v| v.y <= 1e-4))
        .collect();
    let occ = Occluders::new(&tris);
    let a = occ.visible_fraction(
        Vec3::new(0.0, -10.0, 0.0),
        Vec3::Y,
        &hemisphere_pattern(RAYS),
    );
    assert!((a - 0.5).abs() < 0.03 * 0.5, "{a}");
}

#[test]
fn sources_taken_out_of_the_studio_keep_its_energy_and_point_at_its_lights() {
    use dermis::ibl::extract::extract;
    let env = dermis::scene::environment::studio().downsampled(256, 128);
    let (sources, rest) = extract(&env, 3);
    eprintln!(
        "studio sources: {:?}",
        sources
            .iter()
            .map(|s| (s.direction, s.irradiance, s.share))
            .collect::<Vec<_>>()
    );
    // The key (radiance 2.5, 16°), the rim (3.0, 10°) and the fill (1.2, 22°) stand out, the most
    // energetic first; the top panel (0.35) stays in the harmonics.
    assert_eq!(sources.len(), 3, "{sources:?}");
    let key = Vec3::new(-0.62, 0.5, 0.6).normalize();
    let rim = Vec3::new(0.1, 0.55, -0.83).normalize();
    let fill = Vec3::new(0.8, 0.1, 0.6).normalize();
    for (s, want) in sources.iter().zip([key, fill, rim]) {
        let angle = s.direction.dot(want).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(angle < 2.0, "a source is {angle:.1}° off its light");
    }
    // ∫ L dω of the panorama = π·Σ E of the sources + ∫ L dω of the rest, per channel.
    let total = env.mean_radiance();
    let left = rest.mean_radiance();
    for c in 0..3 {
        let taken: f64 = sources.iter().map(|s| PI * s.irradiance[c] as f64).sum();
        let sum = left[c] * 4.0 * PI + taken;
        assert!(
            (sum / (total[c] * 4.0 * PI) - 1.0).abs() < 1e-4,
            "channel {c}: {sum} against {}",
            total[c] * 4.0 * PI
        );
    }
}
