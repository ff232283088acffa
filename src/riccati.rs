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
//! why (an unstable mode that B cannot reach, a unit-circle mode that Q cannot see, no
//! convergence). When doubling stalls (Q blind to an unstable mode), Newton's method (Hewer)
//! from the solution for Q + εI finds the stabilizing solution if one exists.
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
    #[error(
        "no stabilizing solution: the mode λ = {re:.6}{im:+.6}i (|λ| ≥ 1) is not reachable from the input"
    )]
    NotStabilizable {
        /// Real part of λ.
        re: f64,
        /// Imaginary part of λ.
        im: f64,
    },
    /// A mode on the unit circle that Q does not weight: the optimal loop leaves it there.
    #[error(
        "no stabilizing solution: the mode λ = {re:.6}{im:+.6}i on the unit circle is not observable through Q"
    )]
    NotDetectable {
        /// Real part of λ.
        re: f64,
        /// Imaginary part of λ.
        im: f64,
    },
    /// No iterate both stabilizes and solves the equation to 1e-8 (relative residual).
    #[error(
        "no stabilizing solution found: best iterate has relative residual {residual:.2e} and closed-loop spectral radius {spectral_radius:.6}"
    )]
    NoConvergence {
        /// Spectral radius of A − BK at the best iterate (∞ when all diverged).
        spectral_radius: f64,
        /// Relative residual at the best iterate (∞ when all diverged).
        residual: f64,
    },
}

fn fro<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.norm()
}

fn eigenvalues<const N: usize>(m: &SMatrix<f64, N, N>) -> Vec<Complex<f64>> {
    crate::eig::eigenvalues_of(m).unwrap_or_else(|| vec![Complex::new(f64::NAN, f64::NAN); N])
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
    let Q = (Q + Q.transpose()) * 0.5;
    let Rchol = R.cholesky().ok_or(DareFailure::IndefiniteR)?;
    let mut G = B * Rchol.solve(&B.transpose());
    G = (G + G.transpose()) * 0.5;
    let problem = Problem { A, B, Q: &Q, R: &R };

    // Doubling, then Newton steps: a few to polish a converged answer, or more from an
    // iterate that stalled at the rounding floor (ill-conditioned I + GH).
    let mut iterations = 0;
    let mut best: Option<DareSolution<N, M>> = None;
    if let Some(run) = doubling(A, &G, &Q) {
        iterations = run.iterations;
        let steps = if run.converged { 3 } else { 60 };
        if let Some(sol) = problem.newton(run.H, steps, run.converged, iterations) {
            if sol.is_stabilizing() {
                return Ok(sol);
            }
            best = Some(sol);
        }
    }
    // Doubling converges to the stabilizing solution when Q sees every unstable mode; it can
    // stall otherwise (H stays on the unstable subspace's null space). If B reaches every
    // unstable mode, a solution for Q + εI gives a stabilizing gain, and Newton's method
    // (Hewer) from there converges to the stabilizing solution for Q whenever one exists.
    if let Some(f) = unreachable_mode(A, B) {
        return Err(f);
    }
    let eps = 1e-6 * (fro(&Q) + 1.0);
    let regularized = Q + SMatrix::<f64, N, N>::identity() * eps;
    if let Some(run) = doubling(A, &G, &regularized) {
        iterations += run.iterations;
        if let Some(sol) = problem.newton(run.H, 60, false, iterations) {
            if sol.is_stabilizing() {
                return Ok(sol);
            }
            if best.as_ref().is_none_or(|b| sol.residual < b.residual) {
                best = Some(sol);
            }
        }
    }
    Err(
        unobservable_circle_mode(A, &Q).unwrap_or(DareFailure::NoConvergence {
            spectral_radius: best.as_ref().map_or(f64::INFINITY, |b| b.spectral_radius()),
            residual: best.as_ref().map_or(f64::INFINITY, |b| b.residual),
        }),
    )
}

struct Problem<'a, const N: usize, const M: usize> {
    A: &'a SMatrix<f64, N, N>,
    B: &'a SMatrix<f64, N, M>,
    Q: &'a SMatrix<f64, N, N>,
    R: &'a SMatrix<f64, M, M>,
}

impl<const N: usize, const M: usize> Problem<'_, N, M>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    fn gain(&self, P: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, M, N>> {
        let btp = mm(&self.B.transpose(), P);
        (self.R + mm(&btp, self.B)).lu().solve(&mm(&btp, self.A))
    }

    fn residual(&self, P: &SMatrix<f64, N, N>, K: &SMatrix<f64, M, N>) -> SMatrix<f64, N, N> {
        let (A, B) = (self.A, self.B);
        let atp = mm(&A.transpose(), P);
        mm(&atp, A) - P - mm(&mm(&atp, B), K) + self.Q
    }

    /// Newton's method in correction form: X solves A_clᵀ X A_cl − X + Res(P) = 0 and
    /// P ← P + X. With `guard`, stops as soon as the residual stops shrinking (polishing);
    /// otherwise runs to convergence of P.
    fn newton(
        &self,
        mut P: SMatrix<f64, N, N>,
        max_steps: usize,
        guard: bool,
        iterations: usize,
    ) -> Option<DareSolution<N, M>> {
        if !P.iter().all(|x| x.is_finite()) {
            return None;
        }
        let mut K = self.gain(&P)?;
        let mut res = self.residual(&P, &K);
        for _ in 0..max_steps {
            // Already at the rounding floor: polishing cannot improve it.
            if guard && fro(&res) <= 1e-13 * fro(&P).max(1.0) {
                break;
            }
            let Some(X) = solve_stein(&(self.A - self.B * K), &res) else {
                break;
            };
            let P_next = P + (X + X.transpose()) * 0.5;
            let Some(K_next) = self.gain(&P_next) else {
                break;
            };
            let res_next = self.residual(&P_next, &K_next);
            if !res_next.iter().all(|x| x.is_finite()) || (guard && fro(&res_next) >= fro(&res)) {
                break;
            }
            let step = fro(&X);
            (P, K, res) = (P_next, K_next, res_next);
            if step <= 1e-15 * fro(&P) {
                break;
            }
        }
        Some(DareSolution {
            P,
            K,
            residual: fro(&res) / fro(&P).max(1.0),
            closed_loop_poles: eigenvalues(&(self.A - mm(self.B, &K))),
            iterations,
        })
    }
}

impl<const N: usize, const M: usize> DareSolution<N, M> {
    /// Largest closed-loop pole modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.closed_loop_poles.first().map_or(0.0, |z| z.norm())
    }

    fn is_stabilizing(&self) -> bool {
        self.spectral_radius() < 1.0 - 1e-10 && self.residual < 1e-8
    }
}

/// Outcome of the doubling iteration.
struct DoublingRun<const N: usize> {
    /// Last iterate H_k.
    H: SMatrix<f64, N, N>,
    /// Steps taken.
    iterations: usize,
    /// True when the step fell below 1e-14 ‖H‖; false when it stalled above that (rounding)
    /// or hit the iteration limit.
    converged: bool,
}

/// The doubling iteration; `None` if it diverged or broke down.
fn doubling<const N: usize>(
    A: &SMatrix<f64, N, N>,
    G: &SMatrix<f64, N, N>,
    Q: &SMatrix<f64, N, N>,
) -> Option<DoublingRun<N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let id = SMatrix::<f64, N, N>::identity();
    let (mut a, mut g, mut h) = (*A, *G, *Q);
    let mut last_step = f64::INFINITY;
    let mut stalls = 0;
    for it in 1..=MAX_ITERATIONS {
        let (wa, wg) = solve_two(&(id + mm(&g, &h)), &a, &g)?;
        let at = a.transpose();
        let h_next = h + mm(&mm(&at, &h), &wa);
        let g_next = g + mm(&mm(&a, &wg), &at);
        a = mm(&a, &wa);
        let h_next = (h_next + h_next.transpose()) * 0.5;
        g = (g_next + g_next.transpose()) * 0.5;
        let step = fro(&(h_next - h));
        h = h_next;
        if !(h.iter().all(|x| x.is_finite()) && g.iter().all(|x| x.is_finite())) {
            return None;
        }
        let size = fro(&h).max(1e-300);
        // Quadratic convergence: the step after this one is about step·(step/last)². Once
        // that is below 1e-15‖H‖ (the rounding floor) the iterate is final; the Newton polish
        // checks the residual either way.
        let ratio = step / last_step;
        let quadratic = ratio < 1e-2 && step <= 1e-6 * size;
        if step <= 1e-14 * size
            || (quadratic && step * ratio * ratio <= 1e-15 * size)
            || fro(&a) <= 1e-300
        {
            return Some(DoublingRun {
                H: h,
                iterations: it,
                converged: true,
            });
        }
        // Quadratic convergence means the step shrinks; once it stops shrinking near the
        // rounding floor, more doubling only adds noise.
        stalls = if step >= last_step && step <= 1e-6 * size {
            stalls + 1
        } else {
            0
        };
        if stalls >= 3 {
            return Some(DoublingRun {
                H: h,
                iterations: it,
                converged: false,
            });
        }
        last_step = step;
    }
    Some(DoublingRun {
        H: h,
        iterations: MAX_ITERATIONS,
        converged: false,
    })
}

/// The product of two small matrices, written out so that it unrolls.
#[inline(always)]
fn mm<const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<f64, R, K>,
    b: &SMatrix<f64, K, C>,
) -> SMatrix<f64, R, C> {
    // Column by column, as sums of columns of `a` (contiguous, so the inner loop vectorizes);
    // each entry still sums over k in order.
    let mut out = SMatrix::<f64, R, C>::zeros();
    for j in 0..C {
        for k in 0..K {
            let f = b[(k, j)];
            for i in 0..R {
                out[(i, j)] += a[(i, k)] * f;
            }
        }
    }
    out
}

/// Solves W X = A and W Y = G by Gaussian elimination with partial pivoting, on stack arrays;
/// `None` if a pivot vanishes or the result is not finite.
#[allow(clippy::needless_range_loop)] // rows c and r are updated together
fn solve_two<const N: usize>(
    W: &SMatrix<f64, N, N>,
    A: &SMatrix<f64, N, N>,
    G: &SMatrix<f64, N, N>,
) -> Option<(SMatrix<f64, N, N>, SMatrix<f64, N, N>)> {
    let rows = |m: &SMatrix<f64, N, N>| {
        let mut r = [[0.0; N]; N];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = m[(i, j)];
            }
        }
        r
    };
    let (mut w, mut x, mut y) = (rows(W), rows(A), rows(G));
    for c in 0..N {
        let mut p = c;
        for r in c + 1..N {
            if w[r][c].abs() > w[p][c].abs() {
                p = r;
            }
        }
        if w[p][c] == 0.0 {
            return None;
        }
        w.swap(c, p);
        x.swap(c, p);
        y.swap(c, p);
        let inv = 1.0 / w[c][c];
        for r in c + 1..N {
            let f = w[r][c] * inv;
            for k in c + 1..N {
                w[r][k] -= f * w[c][k];
            }
            for k in 0..N {
                x[r][k] -= f * x[c][k];
                y[r][k] -= f * y[c][k];
            }
        }
    }
    for c in (0..N).rev() {
        let inv = 1.0 / w[c][c];
        for k in 0..N {
            let (mut sx, mut sy) = (x[c][k], y[c][k]);
            for j in c + 1..N {
                sx -= w[c][j] * x[j][k];
                sy -= w[c][j] * y[j][k];
            }
            x[c][k] = sx * inv;
            y[c][k] = sy * inv;
        }
    }
    let (mut X, mut Y) = (SMatrix::<f64, N, N>::zeros(), SMatrix::<f64, N, N>::zeros());
    for i in 0..N {
        for j in 0..N {
            X[(i, j)] = x[i][j];
            Y[(i, j)] = y[i][j];
        }
    }
    (X.iter().chain(Y.iter()).all(|v| v.is_finite())).then_some((X, Y))
}

/// Solves the Stein equation Fᵀ X F − X + W = 0 for a stable F by Smith's doubling:
/// X = Σ_k (Fᵀ)^k W F^k, summed 2^j terms at a time. `None` if F is not stable enough for the
/// sum to converge within 64 doublings.
pub(crate) fn solve_stein<const N: usize>(
    F: &SMatrix<f64, N, N>,
    W: &SMatrix<f64, N, N>,
) -> Option<SMatrix<f64, N, N>> {
    let (mut f, mut x) = (*F, *W);
    for _ in 0..64 {
        let term = f.transpose() * x * f;
        x += term;
        f *= f;
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        if fro(&term) <= 1e-17 * fro(&x) || fro(&f) <= 1e-17 {
            return Some(x);
        }
    }
    None
}

/// An eigenvalue |λ| ≥ 1 of A with rank \[λI − A, B\] < n (PBH): not stabilizable.
fn unreachable_mode<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
) -> Option<DareFailure> {
    let scale = fro(A) + fro(B) + 1.0;
    eigenvalues(A)
        .into_iter()
        .filter(|l| l.norm() >= 1.0 - 1e-10)
        .find(|&lam| {
            let m = DMatrix::from_fn(N, N + M, |i, j| {
                if j < N {
                    shifted(A, lam, i, j)
                } else {
                    Complex::new(B[(i, j - N)], 0.0)
                }
            });
            smallest_singular(m) <= 1e-8 * scale
        })
        .map(|lam| DareFailure::NotStabilizable {
            re: lam.re,
            im: lam.im,
        })
}

/// An eigenvalue on the unit circle that Q cannot see: the optimal closed loop keeps it.
fn unobservable_circle_mode<const N: usize>(
    A: &SMatrix<f64, N, N>,
    Q: &SMatrix<f64, N, N>,
) -> Option<DareFailure> {
    let scale = fro(A) + fro(Q) + 1.0;
    eigenvalues(A)
        .into_iter()
        .filter(|l| (l.norm() - 1.0).abs() <= 1e-8)
        .find(|&lam| {
            let m = DMatrix::from_fn(2 * N, N, |i, j| {
                if i < N {
                    shifted(A, lam, i, j)
                } else {
                    Complex::new(Q[(i - N, j)], 0.0)
                }
            });
            smallest_singular(m) <= 1e-8 * scale
        })
        .map(|lam| DareFailure::NotDetectable {
            re: lam.re,
            im: lam.im,
        })
}

/// Entry (i, j) of λI − A.
fn shifted<const N: usize>(
    A: &SMatrix<f64, N, N>,
    lam: Complex<f64>,
    i: usize,
    j: usize,
) -> Complex<f64> {
    let d = if i == j { lam } else { Complex::new(0.0, 0.0) };
    d - Complex::new(A[(i, j)], 0.0)
}

fn smallest_singular(m: DMatrix<Complex<f64>>) -> f64 {
    m.singular_values()
        .iter()
        .fold(f64::INFINITY, |acc, &x| acc.min(x))
}
