//! Monte Carlo of one design point: 10 000 samples with every figure (each sample
//! re-discretized, its step judged on the intersample heading, its loop margins), on all
//! cores; and the same run in 4 shards merged.

use std::hint::black_box;

use bauv::analysis::DesignSpec;
use bauv::robust::{Distribution, RobustRequest, Shard, Uncertainty, merge, run, run_shard};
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
}

criterion_group!(benches, robust);
criterion_main!(benches);
