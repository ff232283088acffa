//! Loop margins of one design point: what they add to the analysis.

use std::hint::black_box;

use bauv::analysis::{DesignSpec, analyze_model};
use bauv::margins;
use criterion::{Criterion, criterion_group, criterion_main};

fn margins_bench(c: &mut Criterion) {
    let spec = DesignSpec::default();
    let point = spec.analyze().unwrap();
    let model = point.model;
    let design = point.lqr.clone().unwrap();
    let inverse = point.inverse.clone().unwrap();
    c.bench_function("margins of the LQR loop (8 Hz, d_cg 0, n_s 4)", |b| {
        b.iter(|| black_box(margins::of_lqr(black_box(&design), black_box(&model))))
    });
    c.bench_function("margins of the inverse feedback loop", |b| {
        b.iter(|| black_box(margins::of_inverse(black_box(&inverse), black_box(&model))))
    });
    c.bench_function(
        "analysis of a discrete model with both loops' margins",
        |b| {
            b.iter(|| {
                let p = analyze_model(black_box(&model), &spec.weights, &[]);
                black_box((p.lqr_margins(), p.inverse_margins()))
            })
        },
    );
    let plant = spec.plant().unwrap();
    c.bench_function("sampled-data delay margin of the LQR loop", |b| {
        b.iter(|| {
            black_box(
                margins::DelayedLoop::lqr(&plant, &spec.fins, black_box(&model), &design)
                    .margin(Some(0.19)),
            )
        })
    });
    c.bench_function("analysis of a discrete model (without margins)", |b| {
        b.iter(|| black_box(analyze_model(black_box(&model), &spec.weights, &[])))
    });
}

criterion_group!(benches, margins_bench);
criterion_main!(benches);
