//! LQR with integral action (Eqs. 14–20): the gain against the paper's, the Riccati
//! equation it solves, the closed loop it makes, and the invariances of the weights.

use crate::common::model;
use bauv::control::lqr::{self, LqrController, LqrWeights, augment};
use bauv::sim::Controller;
use nalgebra::{Matrix4, Vector3, Vector4};

fn design(freq: f64, d_cg: f64, w: &LqrWeights) -> (lqr::LqrDesign, Matrix4<f64>, Vector4<f64>) {
    let m = model(freq, d_cg, 4);
    let (a, b) = augment(&m);
    (lqr::design(&m, w).expect("stabilizing"), a, b)
}

#[test]
fn the_paper_gains_at_6_and_8_hz() {
    let w = LqrWeights::default();
    let (d6, _, _) = design(6.0, 0.0, &w);
    let k6 = [0.284009, -0.384639, -0.395810, 0.099261];
    for (i, k) in k6.iter().enumerate() {
        assert!((d6.gain[i] - k).abs() < 5e-6, "K6[{i}] = {}", d6.gain[i]);
    }
    let (d8, _, _) = design(8.0, 0.0, &w);
    let k8 = [0.335937, -0.535156, -0.674929, 0.156258];
    for (i, k) in k8.iter().enumerate() {
        assert!((d8.gain[i] - k).abs() < 5e-6, "K8[{i}] = {}", d8.gain[i]);
    }
}

#[test]
fn the_gain_solves_the_riccati_equation_and_stabilizes() {
    for (f, d) in [(8.0, 0.0), (8.0, 0.15), (6.0, 0.0), (6.0, 0.15)] {
        let w = LqrWeights::default();
        let (des, a, b) = design(f, d, &w);
        let p = des.P;
        let q = Matrix4::from_diagonal(&Vector4::from(w.q));
        let btpb = (b.transpose() * p * b)[(0, 0)] + w.mu;
        // K = (μ + BᵀPB)⁻¹ BᵀPA.
        let k = (b.transpose() * p * a) / btpb;
        assert!(
            (k - des.gain).norm() < 1e-10 * des.gain.norm(),
            "{f} Hz, {d} m"
        );
        // AᵀPA − P − AᵀPB (μ + BᵀPB)⁻¹ BᵀPA + Q = 0, relative to its terms.
        let atpa = a.transpose() * p * a;
        let res = atpa - p - a.transpose() * p * b * k + q;
        let scale = atpa.norm() + p.norm() + q.norm();
        assert!(
            res.norm() < 1e-12 * scale,
            "{f} Hz, {d} m: {}",
            res.norm() / scale
        );
        assert!((p - p.transpose()).norm() < 1e-12 * p.norm());
        // The closed-loop poles are the eigenvalues of A_a − B_a K, all inside the circle.
        let acl = a - b * des.gain;
        let ev = acl.complex_eigenvalues();
        let mut moduli: Vec<f64> = ev.iter().map(|z| z.norm()).collect();
        moduli.sort_by(|x, y| y.total_cmp(x));
        assert!(moduli[0] < 1.0);
        assert!((des.spectral_radius() - moduli[0]).abs() < 1e-10);
    }
}

#[test]
fn only_the_ratio_q_over_mu_matters() {
    let w = LqrWeights::default();
    let (a, _, _) = design(8.0, 0.0, &w);
    for c in [1e-6, 1e-2, 37.0, 1e6] {
        let scaled = LqrWeights {
            q: w.q.map(|q| q * c),
            mu: w.mu * c,
        };
        let (b, _, _) = design(8.0, 0.0, &scaled);
        assert!((a.gain - b.gain).norm() < 1e-9 * a.gain.norm(), "c = {c}");
    }
}

#[test]
fn a_dearer_input_gives_a_smaller_gain_and_slower_poles() {
    let cheap = design(8.0, 0.0, &LqrWeights::new([1000.0; 4], 0.1).unwrap()).0;
    let dear = design(8.0, 0.0, &LqrWeights::new([1000.0; 4], 100.0).unwrap()).0;
    assert!(dear.gain.norm() < cheap.gain.norm());
    assert!(dear.spectral_radius() > cheap.spectral_radius());
}

#[test]
fn the_augmented_model_adds_the_heading_integrator() {
    let m = model(8.0, 0.0, 4);
    let (a, b) = augment(&m);
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(a[(i, j)], m.A_d[(i, j)]);
        }
        assert_eq!(b[i], m.B_d[i]);
    }
    // x_I[k+1] = x_I[k] − ψ[k] (+ ψ* from outside): the row (0, 0, −1, 1), no input.
    assert_eq!(
        [a[(3, 0)], a[(3, 1)], a[(3, 2)], a[(3, 3)]],
        [0.0, 0.0, -1.0, 1.0]
    );
    assert_eq!(b[3], 0.0);
}

#[test]
fn the_controller_applies_minus_k_x_and_integrates_the_error() {
    let w = LqrWeights::default();
    let (des, _, _) = design(8.0, 0.0, &w);
    let sp = 15f64.to_radians();
    let mut c = LqrController::new(&des, sp);
    let x = Vector3::new(0.01, -0.02, 0.1);
    let k = des.gain;
    // At the first sample the integral state is zero: β₀ = −K (x, 0).
    let b0 = c.bias(0, &x);
    assert!((b0 + (k[0] * x[0] + k[1] * x[1] + k[2] * x[2])).abs() < 1e-15);
    // Then it holds ψ* − ψ[0]: β₁ = −K (x, ψ* − ψ[0]).
    let b1 = c.bias(1, &x);
    assert!((b1 - b0 + k[3] * (sp - x[2])).abs() < 1e-15);
}
