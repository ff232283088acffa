//! One tune run: 8 Hz, d_cg = 0, n_s = 4, settle within 4 s with |β| ≤ 1.2° (met), and an
//! infeasible request (settle within 2 s with |β| ≤ 1.2°: LPs for the nearest values).

use std::hint::black_box;

use bauv::DesignSpec;
use bauv::tune::{TuneSettings, TuneSpecs, tune};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let point = DesignSpec::default();
    let run = |settle: f64| {
        let specs = TuneSpecs {
            settle_s: Some(settle),
            max_bias_deg: Some(1.2),
            ..TuneSpecs::default()
        };
        tune(&point, &specs, &TuneSettings::default()).unwrap()
    };
    let mut g = c.benchmark_group("tune");
    g.sample_size(10);
    g.bench_function("settle 4 s, |β| ≤ 1.2° (met)", |b| {
        b.iter(|| black_box(run(black_box(4.0))))
    });
    g.bench_function("settle 2 s, |β| ≤ 1.2° (infeasible)", |b| {
        b.iter(|| black_box(run(black_box(2.0))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
