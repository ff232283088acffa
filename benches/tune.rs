//! Tune runs at 8 Hz, d_cg = 0, n_s = 4: settle within 4 s with |β| ≤ 1.2° (met), 3 s with
//! |β| ≤ 1.2° (not met: the best design and the LP's nearest values), 2 s (infeasible); and
//! tune against a random search with the same closed-loop evaluations at the paper's four
//! design points (printed as a table before the timings).

use std::hint::black_box;
use std::time::Instant;

use bauv::DesignSpec;
use bauv::tune::{TuneSettings, TuneSpecs, random_search, tune};
use criterion::{Criterion, criterion_group, criterion_main};

fn point(freq: f64, d_cg: f64) -> DesignSpec {
    DesignSpec {
        freq,
        d_cg,
        n_s: 4,
        ..DesignSpec::default()
    }
}

fn compare() {
    let s = |settle: Option<f64>, bias: f64, under: Option<f64>| TuneSpecs {
        settle_s: settle,
        max_bias_deg: Some(bias),
        max_undershoot_deg: under,
        ..TuneSpecs::default()
    };
    let cases = [
        (
            "8 Hz, d_cg 0: settle 3 s, |β| 1.2°",
            point(8.0, 0.0),
            s(Some(3.0), 1.2, None),
        ),
        (
            "8 Hz, d_cg 0.15: settle 4 s, |β| 3°, swing 2°",
            point(8.0, 0.15),
            s(Some(4.0), 3.0, Some(2.0)),
        ),
        (
            "6 Hz, d_cg 0: settle 5 s, |β| 1.5°",
            point(6.0, 0.0),
            s(Some(5.0), 1.5, None),
        ),
        (
            "6 Hz, d_cg 0.15: |β| 2°, swing 3°",
            point(6.0, 0.15),
            s(None, 2.0, Some(3.0)),
        ),
    ];
    let settings = TuneSettings::default();
    println!(
        "| design point and specs | tune: evaluations, time, worst violation | random search (seeds 1, 2, 3): time, worst violation |"
    );
    println!("|---|---|---|");
    for (name, p, specs) in cases {
        let t0 = Instant::now();
        let t = tune(&p, &specs, &settings).unwrap();
        let dt = t0.elapsed().as_secs_f64();
        let mut cells = Vec::new();
        for seed in 1..=3 {
            let t0 = Instant::now();
            let r = random_search(&p, &specs, &settings, t.evaluations, seed).unwrap();
            cells.push(format!(
                "{:.2} s, {:+.4}",
                t0.elapsed().as_secs_f64(),
                r.worst_violation
            ));
        }
        println!(
            "| {name} | {}, {dt:.2} s, {:+.4} ({:?}) | {} |",
            t.evaluations,
            t.worst_violation,
            t.status,
            cells.join("; ")
        );
    }
}

fn bench(c: &mut Criterion) {
    compare();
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
    g.bench_function("settle 3 s, |β| ≤ 1.2° (not met)", |b| {
        b.iter(|| black_box(run(black_box(3.0))))
    });
    g.bench_function("settle 2 s, |β| ≤ 1.2° (infeasible)", |b| {
        b.iter(|| black_box(run(black_box(2.0))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
