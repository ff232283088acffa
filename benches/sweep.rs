//! Design-space sweeps: a 20 × 20 × 8 grid (3 200 points) with every field, on all cores.

use std::hint::black_box;

use bauv::sweep::{Grid, SweepSettings, parse_values, run};
use criterion::{Criterion, criterion_group, criterion_main};

fn sweep(c: &mut Criterion) {
    let grid = Grid {
        freq: parse_values("freq", "2:12:20").unwrap(),
        d_cg: parse_values("dcg", "-0.3:0.3:20").unwrap(),
        n_s: (1..=8).collect(),
    };
    let settings = SweepSettings::default();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.bench_function("20 x 20 x 8 points, all fields", |b| {
        b.iter(|| {
            let mut n = 0usize;
            run(
                &grid,
                &settings,
                |r| {
                    n += black_box(r).n_s as usize;
                    Ok(())
                },
                |_| {},
            )
            .unwrap();
            n
        })
    });
    g.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
