//! The whole paper report (eight simulated cases, tunings, 18 SVG figures, the HTML page),
//! its computation alone, and a redraw from the stored results (no numerics).

use std::hint::black_box;
use std::path::Path;

use bauv::study::Study;
use criterion::{Criterion, criterion_group, criterion_main};

fn report(c: &mut Criterion) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper.json");
    let study = Study::load(&file).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    let mut g = c.benchmark_group("paper report");
    g.sample_size(10);
    g.bench_function("study file to report folder", |b| {
        b.iter(|| {
            let study = Study::load(&file).unwrap();
            let results = bauv::run_study(&study).unwrap();
            black_box(bauv::write_report(&results, &out).unwrap())
        })
    });
    g.bench_function("computation only", |b| {
        b.iter(|| black_box(bauv::run_study(black_box(&study)).unwrap()))
    });
    let redrawn = dir.path().join("redrawn");
    g.bench_function("redraw from results.json", |b| {
        b.iter(|| black_box(bauv::redraw(&out, Some(&redrawn)).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, report);
criterion_main!(benches);
