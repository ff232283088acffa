//! Discrete algebraic Riccati equation on bare matrices.
//!
//! Solves, for the stabilizing P = Pᵀ ≥ 0,
//!
//! ```text
//! P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q
//! ```
//!
//! by the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005), which needs no
//! invertible A and converges quadratically when the stabilizing solution exists:
//!
//! ```text
//! A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q,  W = I + G_k H_k
//! A_{k+1} = A_k W⁻¹ A_k,  G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,  H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k
//! ```
//!
//! H_k → P. The answer is accepted only if A − BK is stable; otherwise a [`DareFailure`] says
//! why (an unstable mode that B cannot reach, one that Q cannot see, no convergence).
#![allow(non_snake_case)]

use nalgebra::{Complex, Const, DMatrix, DimMin, SMatrix};
use serde::Serialize;
use thiserror::Error;

/// Iteration limit of the doubling algorithm.
pub const MAX_ITERATIONS: usize = 100;

/// The stabilizing solution of the DARE.
#[derive(Debug, Clone, PartialEq)]
pub struct DareSolution<const N: usize, const M: usize> {
    /// P.
    pub P: SMatrix<f64, N, N>,
    /// Gain K = (R + BᵀPB)⁻¹BᵀPA, so that u = −Kx.
    pub K: SMatrix<f64, M, N>,
    /// Eigenvalues of A − BK, largest modulus first.
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// ‖AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q‖_F / max(1, ‖P‖_F).
    pub residual: f64,
    /// Doubling steps taken.
    pub iterations: usize,
}

/// Why no stabilizing solution was returned: a numerical status, not a misuse error.
#[derive(Debug, Clone, PartialEq, Error, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum DareFailure {
    /// R is not positive definite.
    #[error("R is not positive definite")]
    IndefiniteR,
    /// A mode with |λ| ≥ 1 that the input cannot reach (PBH rank test).
    #[error("no stabilizing solution: the mode λ = {re:.6}{im:+.6}i (|λ| ≥ 1) is not reachable from the input")]
    NotStabilizable {
        /// Real part of λ.
        re: f64,
        /// Imaginary part of λ.
        im: f64,
    },
    /// A mode with |λ| ≥ 1 that Q does not weight (the cost cannot see it).
    #[error("no stabilizing solution: the mode λ = {re:.6}{im:+.6}i (|λ| ≥ 1) is not observable through Q")]
    NotDetectable {
        /// Real part of λ.
        re: f64,
        /// Imaginary part of λ.
        im: f64,
    },
    /// The iteration did not converge, or its answer does not stabilize.
    #[error("no stabilizing solution: the doubling iteration did not converge (closed-loop spectral radius {spectral_radius:.6})")]
    NoConvergence {
        /// Spectral radius of A − BK at the last iterate (∞ when it diverged).
        spectral_radius: f64,
    },
}

fn fro<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.norm()
}

fn eigenvalues<const N: usize>(m: &SMatrix<f64, N, N>) -> Vec<Complex<f64>> {
    let mut e: Vec<_> = DMatrix::from_column_slice(N, N, m.as_slice())
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect();
    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    e
}

/// Spectral radius of a square matrix.
pub fn spectral_radius<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    eigenvalues(m).first().map_or(0.0, |z| z.norm())
}

/// Solves the DARE for the stabilizing solution, with residual and closed-loop poles.
pub fn solve_dare<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    R: &SMatrix<f64, M, M>,
) -> Result<DareSolution<N, M>, DareFailure>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    let R = (R + R.transpose()) * 0.5;
    let Rchol = R.cholesky().ok_or(DareFailure::IndefiniteR)?;
    let id = SMatrix::<f64, N, N>::identity();
    let mut a = *A;
    let mut g = B * Rchol.solve(&B.transpose());
    g = (g + g.transpose()) * 0.5;
    let mut h = (Q + Q.transpose()) * 0.5;
    let mut converged = false;
    let mut iterations = 0;
    for it in 1..=MAX_ITERATIONS {
        iterations = it;
        let lu = (id + g * h).lu();
        let (Some(wa), Some(wg)) = (lu.solve(&a), lu.solve(&g)) else {
            break;
        };
        let h_next = h + a.transpose() * h * wa;
        let g_next = g + a * wg * a.transpose();
        a *= wa;
        let h_next = (h_next + h_next.transpose()) * 0.5;
        g = (g_next + g_next.transpose()) * 0.5;
        let step = fro(&(h_next - h));
        h = h_next;
        if !h.iter().all(|x| x.is_finite()) {
            break;
        }
        if step <= 1e-14 * fro(&h).max(1e-300) || fro(&a) <= 1e-300 {
            converged = true;
            break;
        }
    }
    let gain = |P: &SMatrix<f64, N, N>| -> Option<SMatrix<f64, M, N>> {
        let btp = B.transpose() * P;
        (R + btp * B).lu().solve(&(btp * A))
    };
    let residual_of = |P: &SMatrix<f64, N, N>, K: &SMatrix<f64, M, N>| {
        A.transpose() * P * A - P - A.transpose() * P * B * K + Q
    };
    let finish = |mut P: SMatrix<f64, N, N>| -> Option<DareSolution<N, M>> {
        let mut K = gain(&P)?;
        let mut res = residual_of(&P, &K);
        // Newton (Hewer) refinement in correction form: the doubling step solves with
        // I + GH, whose conditioning grows with ‖P‖; a Stein solve with the stable
        // closed loop recovers the digits lost there.
        for _ in 0..3 {
            let Some(X) = solve_stein(&(A - B * K), &res) else {
                break;
            };
            let P_next = P + (X + X.transpose()) * 0.5;
            let Some(K_next) = gain(&P_next) else { break };
            let res_next = residual_of(&P_next, &K_next);
            if fro(&res_next) >= fro(&res) {
                break;
            }
            (P, K, res) = (P_next, K_next, res_next);
        }
        let closed_loop_poles = eigenvalues(&(A - B * K));
        Some(DareSolution {
            P,
            K,
            residual: fro(&res) / fro(&P).max(1.0),
            closed_loop_poles,
            iterations,
        })
    };
    let candidate = if h.iter().all(|x| x.is_finite()) {
        finish(h)
    } else {
        None
    };
    let radius = candidate
        .as_ref()
        .and_then(|s| s.closed_loop_poles.first())
        .map_or(f64::INFINITY, |z| z.norm());
    match candidate {
        Some(sol) if converged && radius < 1.0 - 1e-12 && sol.residual < 1e-8 => Ok(sol),
        _ => Err(diagnose(A, B, Q, radius)),
    }
}

/// Solves the Stein equation Fᵀ X F − X + W = 0 (F stable) by its Kronecker form.
fn solve_stein<const N: usize>(
    F: &SMatrix<f64, N, N>,
    W: &SMatrix<f64, N, N>,
) -> Option<SMatrix<f64, N, N>> {
    let n2 = N * N;
    // vec(Fᵀ X F) = (Fᵀ ⊗ Fᵀ) vec(X), column-major vec.
    let mut m = DMatrix::<f64>::identity(n2, n2);
    for j in 0..N {
        for i in 0..N {
            for l in 0..N {
                for k in 0..N {
                    // entry ((j,i) row index i + N j; (l,k) column index k + N l)
                    m[(i + N * j, k + N * l)] -= F[(k, i)] * F[(l, j)];
                }
            }
        }
    }
    let x = m.lu().solve(&nalgebra::DVector::from_column_slice(W.as_slice()))?;
    Some(SMatrix::<f64, N, N>::from_column_slice(x.as_slice()))
}

/// Names the obstruction: an unstable mode unreachable from B, or invisible to Q.
fn diagnose<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    spectral_radius: f64,
) -> DareFailure {
    let scale = fro(A) + fro(B) + 1.0;
    let qscale = fro(A) + fro(Q) + 1.0;
    for lam in eigenvalues(A) {
        if lam.norm() < 1.0 - 1e-12 {
            continue;
        }
        let shifted = DMatrix::from_fn(N, N, |i, j| {
            let d = if i == j { lam } else { Complex::new(0.0, 0.0) };
            d - Complex::new(A[(i, j)], 0.0)
        });
        let pbh_b = DMatrix::from_fn(N, N + M, |i, j| {
            if j < N {
                shifted[(i, j)]
            } else {
                Complex::new(B[(i, j - N)], 0.0)
            }
        });
        if smallest_singular(pbh_b) <= 1e-8 * scale {
            return DareFailure::NotStabilizable {
                re: lam.re,
                im: lam.im,
            };
        }
        let pbh_q = DMatrix::from_fn(2 * N, N, |i, j| {
            if i < N {
                shifted[(i, j)]
            } else {
                Complex::new(Q[(i - N, j)], 0.0)
            }
        });
        if smallest_singular(pbh_q) <= 1e-8 * qscale {
            return DareFailure::NotDetectable {
                re: lam.re,
                im: lam.im,
            };
        }
    }
    DareFailure::NoConvergence { spectral_radius }
}

fn smallest_singular(m: DMatrix<Complex<f64>>) -> f64 {
    m.singular_values()
        .iter()
        .fold(f64::INFINITY, |acc, &x| acc.min(x))
}
