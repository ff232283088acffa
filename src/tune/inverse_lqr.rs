//! Inverse LQR: the weights whose LQR gain best reproduces a gain K, from the optimality
//! condition B_aᵀ P (A_a − B_a K) = μ K, linear in (q, μ) once P = Σ qᵢ Pᵢ + μ P_K is written
//! with the Stein solutions Pᵢ (a non-negative least-squares QP, μ = 1); and the least-squares
//! K that reproduces a bias sequence along its transient.
#![allow(non_snake_case)]

use nalgebra::{Matrix4, RowVector4, Vector3, Vector4};

use super::grid::Grid;
use crate::control::lqr::{self, LqrWeights};
use crate::convex::Qp;
use crate::discretize::DiscreteModel;

/// Least-squares K with β_k ≈ −K x_a\[k\] along the transient of the sequence,
/// 1 ≤ k ≤ `last` (the settled tail would only repeat the equilibrium row).
pub(super) fn fit_gain(grid: &Grid, beta: &[f64], last: usize) -> Option<RowVector4<f64>> {
    let n = beta.len().min(last);
    let mut x = Vector3::zeros();
    let mut x_i = 0.0;
    let mut normal = Matrix4::zeros();
    let mut rhs = Vector4::zeros();
    for k in 0..=n {
        let b = if k == 0 { 0.0 } else { beta[k - 1] };
        let xa = Vector4::new(x[0], x[1], x[2], x_i);
        if k >= 1 {
            normal += xa * xa.transpose();
            rhs += xa * (-b);
        }
        x_i += grid.setpoint - x[2];
        x = grid.model.A_d * x + grid.model.B_d * b + grid.model.d;
    }
    // Scale columns so the normal equations are well posed.
    let d = Vector4::from_fn(|i, _| normal[(i, i)].sqrt().max(1e-300));
    let scaled = Matrix4::from_fn(|i, j| normal[(i, j)] / (d[i] * d[j]));
    let k = scaled.cholesky()?.solve(&rhs.component_div(&d));
    Some(k.component_div(&d).transpose())
}

/// The symmetric Stein solution P = A_cᵀ P A_c + W.
fn stein(Ac: &Matrix4<f64>, W: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    let P = crate::riccati::solve_stein(Ac, W)?;
    Some((P + P.transpose()) * 0.5)
}

/// Diagonal Q ≥ 0 (μ = 1) whose LQR gain best reproduces `k`: non-negative least squares on
/// the optimality condition B_aᵀ P (A_a − B_a K) = μ K. `k` is a gain on the integral-augmented
/// state x_a = (v, r, ψ, x_I) of [`lqr::augment`] (β = −k x_a, in the model's units); the
/// weights are those of [`LqrWeights`]. `None` if A_a − B_a k is not stable or the least
/// squares fail.
pub fn inverse_lqr(model: &DiscreteModel, k: &RowVector4<f64>) -> Option<LqrWeights> {
    let (A, B) = lqr::augment(model);
    let Ac = A - B * k;
    if crate::riccati::spectral_radius(&Ac) >= 1.0 {
        return None;
    }
    let mut columns = Vec::with_capacity(4);
    for i in 0..4 {
        let mut W = Matrix4::zeros();
        W[(i, i)] = 1.0;
        let P = stein(&Ac, &W)?;
        columns.push((B.transpose() * P * Ac).transpose());
    }
    let PK = stein(&Ac, &(k.transpose() * k))?;
    let r: Vector4<f64> = k.transpose() - (B.transpose() * PK * Ac).transpose();
    // Columns scaled to unit norm; q = scaled q / norm.
    let norms: Vec<f64> = columns.iter().map(|c| c.norm().max(1e-300)).collect();
    let mut qp = Qp::new(4);
    for i in 0..4 {
        for j in i..4 {
            let v = columns[i].dot(&columns[j]) / (norms[i] * norms[j]);
            qp.add_quadratic(i, j, v);
        }
        qp.add_linear(i, -columns[i].dot(&r) / norms[i]);
        qp.bound(i, 0.0, f64::INFINITY);
    }
    let sol = qp.solve().ok()?;
    // An interior-point answer sits a hair inside an active bound q ≥ 0: those are zeros.
    let top = sol.x[..4].iter().fold(0.0f64, |m, &x| m.max(x));
    let q = [0, 1, 2, 3].map(|i| {
        if sol.x[i] <= 1e-7 * top {
            0.0
        } else {
            sol.x[i] / norms[i]
        }
    });
    LqrWeights::new(q, 1.0).ok()
}
