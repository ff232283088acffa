//! The whole paper report: eight simulated cases, 17 SVG figures, the HTML page.

use std::hint::black_box;
use std::path::Path;

use bauv::report::write_paper_report;
use bauv::studies::paper;
use bauv::study::Study;
use criterion::{Criterion, criterion_group, criterion_main};

fn report(c: &mut Criterion) {
    let study =
        Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper.json")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    let mut g = c.benchmark_group("paper report");
    g.sample_size(10);
    g.bench_function("study file to report folder", |b| {
        b.iter(|| {
            let study =
                Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper.json"))
                    .unwrap();
            let results = paper::run(&study).unwrap();
            black_box(write_paper_report(&results, &out).unwrap())
        })
    });
    g.bench_function("computation only (eight cases, claims)", |b| {
        b.iter(|| black_box(paper::run(black_box(&study)).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, report);
criterion_main!(benches);
