//! Monte Carlo of one design point: 10 000 samples with every figure (each sample
//! re-discretized, its step judged on the intersample heading, its loop margins), on all
//! cores; the same run in 4 shards merged; and, on one thread, the cost of one sample against
//! one `bauv sweep` point at the same design point (alone, and amortized over 200 fin
//! positions that share the frequency's maps).

use std::hint::black_box;

use bauv::analysis::DesignSpec;
use bauv::robust::{
    Distribution, Evaluator, RobustRequest, Shard, Uncertainty, merge, run, run_shard,
};
use bauv::sweep::{Grid, SweepSettings};
use criterion::{Criterion, criterion_group, criterion_main};

fn request() -> RobustRequest {
    let mut uncertainty = Uncertainty::none();
    uncertainty
        .push_list(
            Distribution::Uniform,
            "y_v=0.1,y_r=0.1,n_v=0.1,n_r=0.1,f_b=0.05,m_b=0.05",
        )
        .unwrap();
    RobustRequest {
        design: DesignSpec::default(),
        uncertainty,
        samples: 10_000,
        seed: 1,
        ..RobustRequest::default()
    }
}

fn robust(c: &mut Criterion) {
    let req = request();
    let mut g = c.benchmark_group("robust");
    g.sample_size(10);
    g.bench_function("10000 samples, 8 Hz, d_cg 0, every figure", |b| {
        b.iter(|| black_box(run(&req).unwrap()).stable_count)
    });
    g.bench_function("10000 samples in 4 shards, merged", |b| {
        b.iter(|| {
            let shards: Vec<_> = (0..4)
                .map(|k| run_shard(&req, Shard { k, m: 4 }).unwrap())
                .collect();
            black_box(merge(&shards).unwrap()).stable_count
        })
    });
    g.finish();

    // One thread: a sample against a sweep point with the same step and margins (the sweep
    // point also designs the inverse controller and its margins).
    let ev = Evaluator::new(&req).unwrap();
    let sweep = |d_cg: Vec<f64>| {
        let grid = Grid {
            freq: vec![8.0],
            d_cg,
            n_s: vec![4],
        };
        move || {
            let mut n = 0usize;
            bauv::sweep::run(
                &grid,
                &SweepSettings::default(),
                |r| {
                    n += black_box(r).n_s as usize;
                    Ok(())
                },
                |_| {},
            )
            .unwrap();
            n
        }
    };
    let one = sweep(vec![0.0]);
    let many = sweep(bauv::sweep::parse_values("dcg", "-0.3:0.3:200").unwrap());
    let mut g = c.benchmark_group("per point");
    g.sample_size(20);
    let mut i = 0u64;
    g.bench_function("one Monte Carlo sample, 8 Hz, d_cg 0", |b| {
        b.iter(|| {
            i += 1;
            black_box(ev.sample(i).unwrap()).draws
        })
    });
    g.bench_function("one sweep point, 8 Hz, d_cg 0 (its own maps)", |b| {
        b.iter(&one)
    });
    g.bench_function(
        "200 sweep points, 8 Hz, d_cg -0.3..0.3 (maps shared)",
        |b| b.iter(&many),
    );
    g.finish();
}

criterion_group!(benches, robust);
criterion_main!(benches);
