//! CPU benchmarks of the skin optics: baking the lookup tables at 512² (rayon, all cores) and
//! fitting six Gaussians to the skin1 dipole. Figures are recorded in docs/PERFORMANCE.md.
//!
//! `cargo bench --bench skin` (add `-- --warm-up-time 1 --measurement-time 3` for a quick run;
//! the slow benchmarks then stretch their time to fit their 10 or 20 samples).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use dermis::skin::dipole::Medium;
use dermis::skin::fit::fit_medium;
use dermis::skin::kernel::BlurKernel;
use dermis::skin::lut::{bake_beckmann, bake_rho_dt};

fn tables(c: &mut Criterion) {
    let mut g = c.benchmark_group("tables");
    g.sample_size(20);
    g.bench_function("bake_beckmann_512", |b| {
        b.iter(|| bake_beckmann(black_box(512), 512))
    });
    g.bench_function("bake_rho_dt_512", |b| {
        b.iter(|| bake_rho_dt(black_box(512), 512))
    });
    g.bench_function("bake_both_512", |b| {
        b.iter(|| {
            (
                bake_beckmann(black_box(512), 512),
                bake_rho_dt(black_box(512), 512),
            )
        })
    });
    g.finish();
}

fn fit(c: &mut Criterion) {
    let mut g = c.benchmark_group("fit");
    g.sample_size(10);
    g.bench_function("fit_skin1_6_gaussians", |b| {
        b.iter(|| fit_medium(black_box(&Medium::skin1()), 6, 16.0))
    });
    g.finish();
}

fn kernels(c: &mut Criterion) {
    c.bench_function("blur_kernel_exact_sigma_8", |b| {
        b.iter(|| BlurKernel::exact(black_box(8.0)))
    });
}

criterion_group!(benches, tables, fit, kernels);
criterion_main!(benches);
