//! The convex QP/LP solver: box-constrained programs with known optima, and infeasibility.

use bauv::convex::{Qp, QpFailure};

#[test]
fn box_constrained_lp_and_qp() {
    // minimize x − y over the box [−1, 1]²: x = −1, y = 1.
    let mut lp = Qp::new(2);
    lp.add_linear(0, 1.0);
    lp.add_linear(1, -1.0);
    lp.bound(0, -1.0, 1.0);
    lp.bound(1, -1.0, 1.0);
    let s = lp.solve().unwrap();
    assert!((s.x[0] + 1.0).abs() < 1e-7 && (s.x[1] - 1.0).abs() < 1e-7);
    assert!((s.objective + 2.0).abs() < 1e-7);

    // minimize ½‖x − (2, 0.5)‖² with x ≤ 1 and x₀ + x₁ = 1.2: x = (1, 0.2).
    let mut qp = Qp::new(2);
    qp.add_quadratic(0, 0, 1.0);
    qp.add_quadratic(1, 1, 1.0);
    qp.add_linear(0, -2.0);
    qp.add_linear(1, -0.5);
    qp.bound(0, f64::NEG_INFINITY, 1.0);
    qp.bound(1, f64::NEG_INFINITY, 1.0);
    qp.equal(vec![1.0, 1.0], 1.2);
    let s = qp.solve().unwrap();
    assert!((s.x[0] - 1.0).abs() < 1e-7 && (s.x[1] - 0.2).abs() < 1e-7);
}

#[test]
fn infeasible_is_reported() {
    let mut lp = Qp::new(1);
    lp.bound(0, 2.0, 1.0);
    assert_eq!(lp.solve(), Err(QpFailure::Infeasible));
}
