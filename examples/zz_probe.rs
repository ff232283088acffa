use bauv::analysis::DesignSpec;
use bauv::control::kalman::{self, EstimatorForm, Measurement, NoiseModel};
use bauv::control::lqg;
use std::hint::black_box;
use std::time::Instant;
fn main() {
    let spec = DesignSpec::default();
    let plant = spec.plant().unwrap();
    let point = spec.analyze().unwrap();
    let m = point.model;
    let lq = point.lqr.clone().unwrap();
    let cov = NoiseModel::default().covariances(&plant, m.period).unwrap();
    let kf = kalman::design(&m, Measurement::Psi, EstimatorForm::Current, &cov, 0.0)
        .unwrap()
        .unwrap();
    let n = 20000;
    let t = Instant::now();
    for _ in 0..n {
        black_box(lqg::loop_matrices(black_box(&m), &lq.gain, &kf));
    }
    println!(
        "loop matrices {:.3} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let (al, bl, kl) = lqg::loop_matrices(&m, &lq.gain, &kf);
    let t = Instant::now();
    for _ in 0..n {
        black_box(bauv::eig::eigenvalues_of(black_box(&(al - bl * kl))));
    }
    println!(
        "eig 7x7 {:.3} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let acl = al - bl * kl;
    let t = Instant::now();
    for _ in 0..n {
        let a: [[f64; 7]; 7] = std::array::from_fn(|i| std::array::from_fn(|j| acl[(i, j)]));
        black_box(bauv::eig::hessenberg_qr(black_box(a)));
    }
    println!(
        "hqr 7x7 {:.3} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let a: [[f64; 7]; 7] = std::array::from_fn(|i| std::array::from_fn(|j| acl[(i, j)]));
    println!(
        "{:?}",
        bauv::eig::hessenberg_qr(a).map(|v| v.iter().map(|z| z.norm()).collect::<Vec<_>>())
    );
    let t = Instant::now();
    for _ in 0..n {
        black_box(
            bauv::margins::LoopTransfer::state_feedback(black_box(&al), &bl, &kl, 0.5).unwrap(),
        );
    }
    println!(
        "loop transfer {:.3} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let l = bauv::margins::LoopTransfer::state_feedback(&al, &bl, &kl, 0.5).unwrap();
    let t = Instant::now();
    for _ in 0..n {
        black_box(bauv::margins::margins(black_box(&l)));
    }
    println!(
        "margins 7th {:.3} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let t = Instant::now();
    for _ in 0..n {
        black_box(bauv::margins::of_lqr(black_box(&lq), &m));
    }
    println!(
        "of_lqr {:.3} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let t = Instant::now();
    for _ in 0..n {
        black_box(kalman::process_input(black_box(&plant), 0.5).unwrap());
    }
    println!(
        "process input {:.3} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
}
