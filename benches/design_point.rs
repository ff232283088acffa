//! One full design point: discretization, zeros, DARE, gain, closed-loop poles and C_a; and
//! its parts.

use bauv::discretize::OperatingPoint;
use std::hint::black_box;

use bauv::PulseTransfer;
use bauv::analysis::{DesignSpec, analyze_model};
use bauv::control::lqr::{self, LqrController};
use bauv::discretize::PeriodMap;
use bauv::sim::HybridPlant;
use criterion::{Criterion, criterion_group, criterion_main};

fn design_point(c: &mut Criterion) {
    let spec = DesignSpec::default();
    let plant = spec.plant().unwrap();
    c.bench_function("design point (8 Hz, d_cg 0, n_s 4)", |b| {
        b.iter(|| black_box(black_box(&spec).analyze().unwrap()))
    });
    c.bench_function("one-period map (exponentials)", |b| {
        b.iter(|| black_box(PeriodMap::new(&plant, &spec.fins, black_box(8.0)).unwrap()))
    });
    let model = PeriodMap::new(&plant, &spec.fins, 8.0)
        .unwrap()
        .discrete(4, 0.0)
        .unwrap();
    c.bench_function(
        "analysis of a discrete model (zeros, DARE, K, poles, C_a)",
        |b| b.iter(|| black_box(analyze_model(black_box(&model), &spec.weights, &[]))),
    );
    c.bench_function("pulse transfer function (zeros, poles)", |b| {
        b.iter(|| black_box(PulseTransfer::new(black_box(&model))))
    });
    c.bench_function(
        "LQR with integral action (DARE, K, closed-loop poles)",
        |b| b.iter(|| black_box(lqr::design(black_box(&model), &spec.weights))),
    );
}

fn output_feedback(c: &mut Criterion) {
    use bauv::control::kalman::{self, EstimatorForm, Measurement, NoiseModel};
    use bauv::control::lqg;
    use bauv::feedback::{self, FeedbackSpec};
    let spec = DesignSpec::default();
    let fb = FeedbackSpec::default();
    c.bench_function(
        "output-feedback design point (heading only: design point, Kalman filter, LQG loop transfer, poles and separation residual)",
        |b| {
            b.iter(|| {
                let point = black_box(&spec).analyze().unwrap();
                black_box(feedback::design(&spec, &point, black_box(&fb)).unwrap())
            })
        },
    );
    let plant = spec.plant().unwrap();
    let point = spec.analyze().unwrap();
    let model = point.model;
    let lq = point.lqr.clone().unwrap();
    let cov = NoiseModel::default()
        .covariances(&plant, model.period)
        .unwrap();
    c.bench_function("Kalman filter (dual DARE, heading only)", |b| {
        b.iter(|| {
            black_box(
                kalman::design(
                    black_box(&model),
                    Measurement::Psi,
                    EstimatorForm::Current,
                    &cov,
                    0.0,
                )
                .unwrap(),
            )
        })
    });
    let kf = kalman::design(&model, Measurement::Psi, EstimatorForm::Current, &cov, 0.0)
        .unwrap()
        .unwrap();
    c.bench_function(
        "LQG closed loop (loop transfer, poles, separation residual)",
        |b| b.iter(|| black_box(lqg::design(black_box(&model), &lq, kf.clone()))),
    );
    let design = lqg::design(&model, &lq, kf);
    c.bench_function(
        "loop margins of the LQG loop (seventh order, every margin, exactly)",
        |b| b.iter(|| black_box(black_box(&design).margins())),
    );
}

fn simulation(c: &mut Criterion) {
    let spec = DesignSpec::default();
    let plant = spec.plant().unwrap();
    let point = spec.analyze().unwrap();
    let design = point.lqr.unwrap();
    let hp = HybridPlant::new(
        &plant,
        &spec.fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
        50,
    )
    .unwrap();
    c.bench_function(
        "hybrid simulation, 30 s at 8 Hz, 50 points per period",
        |b| {
            b.iter(|| {
                let mut ctrl = LqrController::new(&design, 15f64.to_radians());
                black_box(hp.simulate(&mut ctrl, 30.0).unwrap())
            })
        },
    );
}

criterion_group!(benches, design_point, output_feedback, simulation);
criterion_main!(benches);
