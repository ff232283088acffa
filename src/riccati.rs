//! Discrete algebraic Riccati equation on bare matrices.
//!
//! Solves, for the stabilizing P = Pᵀ ≥ 0,
//!
//! ```text
//! P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q
//! ```
//!
//! Fast path: the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005), which
//! needs no invertible A and converges quadratically when the stabilizing solution exists,
//! polished by Newton steps:
//!
//! ```text
//! A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q,  W = I + G_k H_k
//! A_{k+1} = A_k W⁻¹ A_k,  G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,  H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k
//! ```
//!
//! H_k → P. Its answer is returned only when it certifies itself: a backward error (the
//! residual relative to the size of the equation's terms) at the rounding level, also after
//! amplification by 1/(1 − ρ²), a residual relative to P at that level, and a closed-loop
//! spectral radius clearly below one.
//!
//! Careful path, run only when the fast one cannot certify its answer:
//! 1. existence is decided by the structure, PBH rank tests with tolerances relative to the
//!    data: every mode with |λ| ≥ 1 reachable, every mode on the unit circle observable
//!    through Q. A refusal names the mode and its modulus.
//! 2. from a stabilizing gain (the fast path's, a pole placement, or the solution for
//!    Q + εI), Newton's method in Hewer's form (each step a Stein equation, solved directly
//!    by its Kronecker form) converges monotonically to the stabilizing solution.
//! 3. iterative refinement with the residual in double-double arithmetic, and acceptance by
//!    the backward error: at most [`BACKWARD_TOL`], or the floor that the closed-loop Stein
//!    operator's conditioning allows (64 ε κ, at most 1e-6); the solution states an estimate
//!    of its condition number.
//! 4. the gain itself is certified: the double-double iteration measures its noise floor,
//!    an a posteriori bound on K's relative error ([`DareSolution::gain_error`]); no
//!    refinement step may move K beyond it, and a gain is returned only with a bound of at
//!    most [`GAIN_ERROR_TOL`] ([`DareFailure::Uncertain`] otherwise). Next to a zero just
//!    outside z = 1 the optimal loop keeps a pole at 1/z, P grows like (1 − ρ)⁻³ and
//!    K = (R + BᵀPB)⁻¹BᵀPA cancels: P's backward error then says nothing about K.
//! 5. where no Newton–Hewer gain can be certified (there, even in double-double, its noise
//!    floor is 1e-6 and worse) and M = 1, the gain comes without P: the closed-loop poles
//!    are the stable roots of the return-difference polynomial, found in double-double in
//!    w = z + 1/z (where the reciprocal pair next to z = 1 is one simple root), and K from
//!    them by Ackermann's formula. Its bound is a posteriori: by the determinant lemma the
//!    computed K's closed-loop polynomial is affine in K, so its coefficient residual mapped
//!    through the Ackermann rows, with inclusion radii of the roots (Rouché, else Smith) and
//!    running bounds of every rounding (of the polynomial's coefficients too), bounds K's
//!    error (`spectral_factor_gain`, in `riccati/spectral.rs`). Next to w = 2, where q's
//!    coefficients cancel, the root near 1 is polished, and its radius bounded, through the
//!    return difference evaluated at z from φ and n themselves (which nearly vanish there,
//!    so their errors enter only times small factors). This route needs no
//!    reachability margin: it runs wherever no Newton–Hewer gain was certified, also after
//!    Newton–Hewer failed to converge and before a nearly unreachable mode is named. It too
//!    is returned only at a bound of at most [`GAIN_ERROR_TOL`]; above it the refusal is
//!    [`DareFailure::Uncertain`] with the smaller of the two routes' bounds. Only where
//!    neither route produced a stabilizing gain is the refusal the weakest PBH test
//!    ([`DareFailure::IllConditioned`], distance below 1e-8) or no convergence.
//!
//! [`gain_condition`] gives K's relative condition number for componentwise relative
//! perturbations of the data, the floor against which a computed gain is judged. For a gain
//! from the return-difference route, whose P is far too inaccurate for that formula (and
//! whose exact P leaves the formula's Stein solve with a condition number up to 1e49), the
//! solver measures it instead, by central differences of the route itself
//! ([`DareSolution::measured_condition`]).
//!
//! The weights are scaled by a power of two first (exact), so the size of Q and R does not
//! matter, only their ratio.
#![allow(non_snake_case)]

use nalgebra::{Complex, Const, DMatrix, DimMin, SMatrix};
use serde::Serialize;
use thiserror::Error;

mod spectral;
use spectral::{route_gain_condition, spectral_factor_gain};

/// Iteration limit of the doubling algorithm.
pub(crate) const MAX_ITERATIONS: usize = 100;

/// Backward error at or below which an answer is accepted (the residual relative to the sum
/// of the sizes of the equation's terms; rounding alone gives about 1e-16).
pub const BACKWARD_TOL: f64 = 1e-12;

/// Distance below one that the fast path needs of the closed-loop spectral radius before it
/// vouches for stability without the structural tests (about √ε: the error of an eigenvalue
/// in a 2×2 Jordan block).
pub(crate) const FAST_STABILITY_MARGIN: f64 = 1e-6;

/// Largest a posteriori relative error of K (see [`DareSolution::gain_error`]) at which the
/// careful path still returns its gain. Above it the answer is refused as uncertain, with
/// the bound; at or below it the bound is returned with the gain.
pub const GAIN_ERROR_TOL: f64 = 1e-6;

/// Relative PBH distance (smallest singular value of \[λI − A, B\] or \[λI − A; Q\] over the
/// norm of the block) at or below which a mode counts as unreachable or unobservable: the
/// rank deficiency is then within the rounding of the data.
pub(crate) const PBH_TOL: f64 = 1e-13;

/// The stabilizing solution of the DARE.
#[derive(Debug, Clone, PartialEq)]
pub struct DareSolution<const N: usize, const M: usize> {
    /// P.
    pub P: SMatrix<f64, N, N>,
    /// Gain K = (R + BᵀPB)⁻¹BᵀPA, so that u = −Kx.
    pub K: SMatrix<f64, M, N>,
    /// Eigenvalues of A − BK, largest modulus first.
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// ‖AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q‖_F / max(‖P‖_F, ‖Q‖_F).
    pub residual: f64,
    /// Backward error: ‖Res‖_F / (‖Q‖_F + ‖P‖_F + ‖AᵀPA‖_F + ‖AᵀPBK‖_F).
    pub backward_error: f64,
    /// Estimate of the relative condition number of P (first order, Frobenius norms), from
    /// the inverse of the closed-loop Stein operator; computed on the careful path only.
    pub condition: Option<f64>,
    /// A posteriori estimate of the relative error of K, ‖K − K_exact‖/‖K‖, from the
    /// double-double Newton–Hewer iteration of the careful path: its last step where it
    /// converged, the largest of its steps at the noise floor where it stalled. `None` on
    /// the fast path (whose answer is certified by its backward error alone).
    pub gain_error: Option<f64>,
    /// κ_K measured by the solver where [`gain_condition`]'s formula cannot be trusted: for
    /// a gain from the return-difference route (next to a zero at z = 1, where P is too large
    /// for the formula), by central differences of the route itself (see
    /// `route_gain_condition` in `riccati/spectral.rs`). `None` elsewhere; use
    /// [`gain_condition`] with P then.
    pub measured_condition: Option<f64>,
    /// Doubling steps taken (plus Newton–Hewer steps on the careful path).
    pub iterations: usize,
}

/// Which structural property fails, for [`DareFailure::IllConditioned`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NearlyLost {
    /// The mode is nearly unreachable from the input.
    Reachability,
    /// The unit-circle mode is nearly unobservable through Q.
    Observability,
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
        "no stabilizing solution: the mode λ = {re:.6}{im:+.6}i (|λ| = {modulus:.9}) is not reachable from the input"
    )]
    NotStabilizable {
        /// Real part of λ.
        re: f64,
        /// Imaginary part of λ.
        im: f64,
        /// |λ|.
        modulus: f64,
    },
    /// A mode on the unit circle that Q does not weight: the optimal loop leaves it there.
    #[error(
        "no stabilizing solution: the mode λ = {re:.6}{im:+.6}i on the unit circle (|λ| = {modulus:.9}) is not observable through Q"
    )]
    NotDetectable {
        /// Real part of λ.
        re: f64,
        /// Imaginary part of λ.
        im: f64,
        /// |λ|.
        modulus: f64,
    },
    /// No iterate both stabilizes and solves the equation to [`BACKWARD_TOL`].
    #[error("{}", no_convergence_text(*spectral_radius, *residual))]
    NoConvergence {
        /// Spectral radius of A − BK at the best iterate (∞ when none was computed).
        spectral_radius: f64,
        /// Backward error at the best iterate (∞ when none was computed).
        residual: f64,
    },
    /// A gain that stabilizes was found, but its error could not be brought below
    /// [`GAIN_ERROR_TOL`] (a nearly unreachable slow mode makes P huge and BᵀPA cancel): the
    /// smaller of the Newton–Hewer and the return-difference bounds, with its gain's ρ.
    #[error(
        "no stabilizing solution could be certified: the best gain gives closed-loop spectral radius {spectral_radius:.9} (1 − ρ = {:.1e}), but its relative error is only bounded by {gain_error:.1e}",
        1.0 - *spectral_radius
    )]
    Uncertain {
        /// Spectral radius of A − BK at that gain.
        spectral_radius: f64,
        /// The a posteriori bound on ‖K − K_exact‖/‖K‖.
        gain_error: f64,
    },
    /// A matrix has a non-finite entry, or the scaled problem overflows.
    #[error("the matrix {matrix} of the Riccati equation is not finite")]
    NonFinite {
        /// Which matrix: `A`, `B`, `Q`, `R` or `B R⁻¹ Bᵀ`.
        matrix: &'static str,
    },
    /// The structure admits a stabilizing solution, but a mode is so nearly unreachable (or,
    /// on the unit circle, unobservable) that none could be certified in double precision.
    #[error(
        "no stabilizing solution could be certified: the mode λ = {re:.6}{im:+.6}i (|λ| = {modulus:.9}) is nearly {} (relative PBH distance {distance:.2e})",
        match lost { NearlyLost::Reachability => "unreachable from the input", NearlyLost::Observability => "unobservable through Q" }
    )]
    IllConditioned {
        /// Real part of λ.
        re: f64,
        /// Imaginary part of λ.
        im: f64,
        /// |λ|.
        modulus: f64,
        /// Which property is nearly lost.
        lost: NearlyLost,
        /// Relative PBH distance of that mode.
        distance: f64,
    },
}

/// Reason text for [`DareFailure::NoConvergence`], with no NaN or ∞ in it.
fn no_convergence_text(spectral_radius: f64, residual: f64) -> String {
    if spectral_radius.is_finite() && residual.is_finite() {
        format!(
            "no stabilizing solution found: best iterate has backward error {residual:.2e} and closed-loop spectral radius {spectral_radius:.6}"
        )
    } else if spectral_radius.is_finite() {
        format!(
            "no stabilizing solution found: the best gain gives closed-loop spectral radius {spectral_radius:.6}, and its residual could not be evaluated"
        )
    } else {
        "no stabilizing solution found: every iteration diverged or broke down".to_string()
    }
}

fn fro<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.norm()
}

fn finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|x| x.is_finite())
}

fn eigenvalues<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<Vec<Complex<f64>>> {
    crate::eig::eigenvalues_of(m)
}

/// Spectral radius of a square matrix (∞ when it is not finite or its eigenvalues fail).
pub fn spectral_radius<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    eigenvalues(m).map_or(f64::INFINITY, |e| e.first().map_or(0.0, |z| z.norm()))
}

/// The power of two nearest 1/x (1 for x = 0 or non-finite x): an exact scale factor.
fn pow2_inverse(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let e = x.log2().round().clamp(-1000.0, 1000.0) as i32;
    2f64.powi(-e)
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
    for (name, ok) in [
        ("A", finite(A)),
        ("B", finite(B)),
        ("Q", finite(Q)),
        ("R", finite(R)),
    ] {
        if !ok {
            return Err(DareFailure::NonFinite { matrix: name });
        }
    }
    // P(sQ, sR) = s P(Q, R): with s a power of two the scaled problem rounds exactly alike.
    let amax = |m: &[f64]| m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let s = pow2_inverse(amax(Q.as_slice()).max(amax(R.as_slice())));
    let (R, Q) = (R * s, Q * s);
    let R = (R + R.transpose()) * 0.5;
    let Q = (Q + Q.transpose()) * 0.5;
    if !(finite(&Q) && finite(&R)) {
        return Err(DareFailure::NonFinite { matrix: "Q" });
    }
    // R and Q differ by more than the range of double precision: R is lost against Q.
    let Rchol = R.cholesky().ok_or(DareFailure::IndefiniteR)?;
    let mut G = B * Rchol.solve(&B.transpose());
    G = (G + G.transpose()) * 0.5;
    if !finite(&G) {
        return Err(DareFailure::NonFinite {
            matrix: "B R⁻¹ Bᵀ"
        });
    }
    let problem = Problem { A, B, Q: &Q, R: &R };
    let unscale = |mut sol: DareSolution<N, M>| {
        sol.P /= s;
        if finite(&sol.P) {
            Ok(sol)
        } else {
            Err(DareFailure::NonFinite { matrix: "P" })
        }
    };

    // Doubling, then Newton steps: a few to polish a converged answer, or more from an
    // iterate that stalled at the rounding floor (ill-conditioned I + GH).
    let mut iterations = 0;
    let mut best: Option<DareSolution<N, M>> = None;
    if let Some(run) = doubling(A, &G, &Q) {
        iterations = run.iterations;
        let steps = if run.converged { 3 } else { 60 };
        if let Some(sol) = problem.newton(run.H, steps, run.converged, iterations) {
            // The backward error bounds the error of P only through the conditioning of
            // the closed-loop Stein operator, at least 1/(1 − ρ²): a slow closed-loop pole
            // (next to a zero at z = 1) needs the careful path even at a small residual.
            let rho = sol.spectral_radius();
            // Over long samples AᵀPA dwarfs P, and a tiny backward error can hide a residual
            // as large as P's own digits: the residual relative to P must be small too.
            if sol.backward_error <= BACKWARD_TOL
                && rho < 1.0 - FAST_STABILITY_MARGIN
                && sol.backward_error <= BACKWARD_TOL * (1.0 - rho * rho)
                && sol.residual <= BACKWARD_TOL
            {
                return unscale(sol);
            }
            best = Some(sol);
        }
    }
    problem.careful(&G, best, iterations).and_then(unscale)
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
        (self.R + mm(&btp, self.B))
            .lu()
            .solve(&mm(&btp, self.A))
            .filter(finite)
    }

    /// The residual and the sum of the sizes of its terms (the backward-error scale).
    fn residual(&self, P: &SMatrix<f64, N, N>, K: &SMatrix<f64, M, N>) -> SMatrix<f64, N, N> {
        let (A, B) = (self.A, self.B);
        let atp = mm(&A.transpose(), P);
        mm(&atp, A) - P - mm(&mm(&atp, B), K) + self.Q
    }

    fn term_scale(&self, P: &SMatrix<f64, N, N>, K: &SMatrix<f64, M, N>) -> f64 {
        let (A, B) = (self.A, self.B);
        let atp = mm(&A.transpose(), P);
        fro(self.Q) + fro(P) + fro(&mm(&atp, A)) + fro(&mm(&mm(&atp, B), K))
    }

    fn solution(
        &self,
        P: SMatrix<f64, N, N>,
        K: SMatrix<f64, M, N>,
        res: f64,
        iterations: usize,
    ) -> DareSolution<N, M> {
        let scale = self.term_scale(&P, &K);
        let backward_error = if res == 0.0 { 0.0 } else { res / scale };
        let norm = fro(&P).max(fro(self.Q));
        DareSolution {
            P,
            K,
            residual: if res == 0.0 { 0.0 } else { res / norm },
            backward_error: if backward_error.is_nan() {
                f64::INFINITY
            } else {
                backward_error
            },
            condition: None,
            gain_error: None,
            measured_condition: None,
            closed_loop_poles: eigenvalues(&(self.A - mm(self.B, &K)))
                .unwrap_or_else(|| vec![Complex::new(f64::INFINITY, 0.0); N]),
            iterations,
        }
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
        if !finite(&P) {
            return None;
        }
        let mut K = self.gain(&P)?;
        let mut res = self.residual(&P, &K);
        for _ in 0..max_steps {
            // Already at the rounding floor: polishing cannot improve it.
            if guard && fro(&res) <= 1e-13 * fro(&P).max(fro(self.Q)) {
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
            if !finite(&res_next) || (guard && fro(&res_next) >= fro(&res)) {
                break;
            }
            let step = fro(&X);
            (P, K, res) = (P_next, K_next, res_next);
            if step <= 1e-15 * fro(&P) {
                break;
            }
        }
        Some(self.solution(P, K, fro(&res), iterations))
    }

    /// The careful path: structure first, then Newton–Hewer from stabilizing starts and
    /// refinement in double-double arithmetic.
    fn careful(
        &self,
        G: &SMatrix<f64, N, N>,
        best: Option<DareSolution<N, M>>,
        mut iterations: usize,
    ) -> Result<DareSolution<N, M>, DareFailure> {
        let (A, B, Q) = (self.A, self.B, self.Q);
        let Some(modes) = eigenvalues(A) else {
            return Err(DareFailure::NoConvergence {
                spectral_radius: f64::INFINITY,
                residual: f64::INFINITY,
            });
        };
        let structure = Structure::of(A, B, Q, &modes);
        if let Some(f) = structure.failure() {
            return Err(f);
        }
        let mut best_radius = f64::INFINITY;
        let mut best_backward = f64::INFINITY;
        let mut uncertain: Option<(f64, f64)> = None;
        let mut note = |sol: &DareSolution<N, M>| {
            if sol.spectral_radius() < best_radius
                || (sol.spectral_radius() < 1.0 && sol.backward_error < best_backward)
            {
                best_radius = sol.spectral_radius();
                best_backward = sol.backward_error;
            }
        };
        let mut starts: Vec<SMatrix<f64, M, N>> = Vec::new();
        if let Some(b) = &best {
            note(b);
            if b.spectral_radius() < 1.0 {
                starts.push(b.K);
            } else if let Some(K) = mirror_unstable_poles(A, B, &b.K) {
                // Next to a zero just outside the circle doubling can settle on the
                // solution that leaves the loop's slowest pole at the zero instead of its
                // mirror image: moving just that pole inside gives a stabilizing start.
                starts.push(K);
            }
        }
        if let Some(K) = pole_placement(A, B, &modes) {
            starts.push(K);
        }
        let mut tried_regularized = false;
        let mut k = 0;
        loop {
            if k == starts.len() {
                if tried_regularized {
                    break;
                }
                tried_regularized = true;
                // Q + εI sees every mode: doubling then converges whenever B reaches the
                // unstable ones, and its gain stabilizes.
                let eps = 1e-6 * (fro(Q) + 1.0);
                let regularized = Q + SMatrix::<f64, N, N>::identity() * eps;
                if let Some(run) = doubling(A, G, &regularized) {
                    iterations += run.iterations;
                    let reg = Problem {
                        Q: &regularized,
                        ..*self
                    };
                    if let Some(sol) = reg.newton(run.H, 60, false, iterations)
                        && sol.spectral_radius() < 1.0
                    {
                        starts.push(sol.K);
                    }
                }
                continue;
            }
            let K0 = starts[k];
            k += 1;
            let Some((sol, tol)) = self.hewer(K0, G, &mut iterations) else {
                continue;
            };
            note(&sol);
            let margin = closed_loop_margin(&sol.closed_loop_poles);
            // The gain is what is returned and used: it must be stable and known to its
            // bound. The backward error of P alone does not certify K where BᵀPA cancels,
            // and where P is huge it cannot reach the usual tolerance although K is accurate.
            let gain_error = sol.gain_error.unwrap_or(f64::INFINITY);
            if sol.spectral_radius() < 1.0 - margin {
                if gain_error <= GAIN_ERROR_TOL && (sol.backward_error <= tol || gain_error <= 1e-9)
                {
                    return Ok(sol);
                }
                if uncertain.is_none_or(|(_, e)| gain_error < e) {
                    uncertain = Some((sol.spectral_radius(), gain_error));
                }
            }
        }
        // Where P is too large for its gain to be certified, the gain from the stable
        // roots of the return-difference polynomial, which never forms P. Where its bound
        // is too large as well, the smaller of the two bounds is the refusal's reason.
        if let Some(sol) = self.factored(iterations) {
            let gain_error = sol.gain_error.unwrap_or(f64::INFINITY);
            if gain_error <= GAIN_ERROR_TOL {
                return Ok(sol);
            }
            if uncertain.is_none_or(|(_, e)| gain_error < e) {
                uncertain = Some((sol.spectral_radius(), gain_error));
            }
        }
        if let Some((spectral_radius, gain_error)) = uncertain
            && gain_error.is_finite()
        {
            return Err(DareFailure::Uncertain {
                spectral_radius,
                gain_error,
            });
        }
        Err(match structure.weakest() {
            Some(f) if structure.weakest_distance() < 1e-8 => f,
            _ => DareFailure::NoConvergence {
                spectral_radius: best_radius,
                residual: best_backward,
            },
        })
    }

    /// The gain of `spectral_factor_gain` as a solution with its bound, when it stabilizes
    /// clearly; P from the closed-loop Stein equation, the poles those of
    /// `spectral_factor_gain`, κ_K measured by `route_gain_condition` where the gain is
    /// returned.
    fn factored(&self, iterations: usize) -> Option<DareSolution<N, M>> {
        let (A, B, Q, R) = (self.A, self.B, self.Q, self.R);
        let (K, gain_error, poles) = spectral_factor_gain(A, B, Q, R)?;
        let F = A - mm(B, &K);
        let W = Q + K.transpose() * R * K;
        let (P, _) = stein_direct(&F, &W)?;
        let P = (P + P.transpose()) * 0.5;
        let res = residual_dd(A, B, Q, R, &P, &K);
        let mut sol = self.solution(P, K, fro(&res), iterations);
        sol.gain_error = Some(gain_error);
        sol.closed_loop_poles = poles;
        let margin = closed_loop_margin(&sol.closed_loop_poles);
        // NaN fails too.
        let stable = sol.spectral_radius() < 1.0 - margin;
        // P here comes from a Stein equation in double and is far from the exact one, so
        // gain_condition's formula cannot be used on it: κ_K from the route itself.
        if stable && gain_error <= GAIN_ERROR_TOL {
            sol.measured_condition = route_gain_condition(A, B, Q, R, &K, gain_error);
        }
        stable.then_some(sol)
    }

    /// Newton's method in Hewer's form from a stabilizing gain, P_k from the Stein equation
    /// (A − BK_k)ᵀ P_k (A − BK_k) − P_k + Q + K_kᵀ R K_k = 0 and K_{k+1} = gain(P_k); then
    /// refinement steps with the residual in double-double arithmetic.
    fn hewer(
        &self,
        K: SMatrix<f64, M, N>,
        G: &SMatrix<f64, N, N>,
        iterations: &mut usize,
    ) -> Option<(DareSolution<N, M>, f64)> {
        let (A, B, Q, R) = (self.A, self.B, self.Q, self.R);
        let (mut P, mut K, gain_error) = hewer_dd(A, B, Q, R, &K, iterations)?;
        let K_dd = K;
        // A refinement step may lower the residual of P while moving K: where P is large
        // and BᵀPA cancels (a nearly unreachable slow mode), a double-precision correction of
        // P moves K far beyond the double-double iterate's own error. Such a step is refused.
        let allowed = fro(&K_dd) * (2.0 * gain_error).max(16.0 * f64::EPSILON);
        // Refinement: Newton correction with an accurate residual.
        let mut res = residual_dd(A, B, Q, R, &P, &K);
        for _ in 0..4 {
            if !finite(&res) {
                return None;
            }
            if fro(&res) == 0.0 {
                break;
            }
            let F = A - mm(B, &K);
            let Some((X, _)) = stein_direct(&F, &res) else {
                break;
            };
            let P_next = P + (X + X.transpose()) * 0.5;
            let Some(K_next) = self.gain(&P_next) else {
                break;
            };
            let res_next = residual_dd(A, B, Q, R, &P_next, &K_next);
            if fro(&res_next).is_nan()
                || fro(&res_next) >= fro(&res)
                || fro(&(K_next - K_dd)) > allowed
            {
                break;
            }
            (P, K, res) = (P_next, K_next, res_next);
            *iterations += 1;
        }
        let mut sol = self.solution(P, K, fro(&res), *iterations);
        sol.gain_error = Some(gain_error.max(f64::EPSILON));
        let F = A - mm(B, &K);
        let mut tol = BACKWARD_TOL;
        if let Some((_, fact)) = stein_direct(&F, Q) {
            sol.condition = condition_estimate(&fact, A, &F, G, Q, &P);
            if let Some(inv) = fact.try_inverse() {
                // The Stein operator's condition number bounds how far any correction step
                // can push the residual down.
                let omega = (N as f64) + fro(&F).powi(2);
                tol = (64.0 * f64::EPSILON * omega * inv.norm()).clamp(BACKWARD_TOL, 1e-6);
            }
        }
        Some((sol, tol))
    }
}

impl<const N: usize, const M: usize> DareSolution<N, M> {
    /// Largest closed-loop pole modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.closed_loop_poles.first().map_or(0.0, |z| z.norm())
    }
}

/// How far below one the spectral radius must be before stability is certain: 1e-10, or √ε
/// times the pole when two closed-loop poles cluster near the circle (a nearly defective
/// pair, whose computed eigenvalues may be off by about √ε).
fn closed_loop_margin(poles: &[Complex<f64>]) -> f64 {
    let near: Vec<_> = poles.iter().filter(|z| z.norm() > 1.0 - 1e-4).collect();
    let clustered = near
        .iter()
        .enumerate()
        .any(|(i, a)| near[i + 1..].iter().any(|b| (*a - *b).norm() < 1e-6));
    if clustered { 1e-7 } else { 1e-10 }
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
/// sum to converge within 64 doublings. F is dimensionless (a transition matrix); X has the
/// units of W.
pub fn solve_stein<const N: usize>(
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

/// Solves the Stein equation Fᵀ X F − X + W = 0 directly, by Gaussian elimination on its
/// Kronecker form (I − Fᵀ⊗Fᵀ) vec X = vec W (N² unknowns), with the factorization for a
/// condition estimate. Valid for any F with no two eigenvalues λᵢλⱼ = 1; `None` otherwise.
fn stein_direct<const N: usize>(
    F: &SMatrix<f64, N, N>,
    W: &SMatrix<f64, N, N>,
) -> Option<(
    SMatrix<f64, N, N>,
    nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
)> {
    let n2 = N * N;
    let m = DMatrix::from_fn(n2, n2, |r, c| {
        let (i, j) = (r % N, r / N);
        let (k, l) = (c % N, c / N);
        f64::from(u8::from(r == c)) - F[(k, i)] * F[(l, j)]
    });
    let lu = m.clone().lu();
    let rhs = nalgebra::DVector::from_column_slice(W.as_slice());
    let mut x = lu.solve(&rhs)?;
    // One step of iterative refinement.
    let r = &rhs - &m * &x;
    if let Some(dx) = lu.solve(&r) {
        x += dx;
    }
    let X = SMatrix::<f64, N, N>::from_column_slice(x.as_slice());
    finite(&X).then_some((X, lu))
}

/// First-order relative condition estimate of P:
/// ‖Ω⁻¹‖ (‖Q‖ + 2‖A‖‖A_cl‖‖P‖ + ‖A_cl‖²‖P‖²‖G‖) / ‖P‖, Ω the closed-loop Stein operator.
fn condition_estimate<const N: usize>(
    lu: &nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    A: &SMatrix<f64, N, N>,
    F: &SMatrix<f64, N, N>,
    G: &SMatrix<f64, N, N>,
    Q: &SMatrix<f64, N, N>,
    P: &SMatrix<f64, N, N>,
) -> Option<f64> {
    let inv = lu.try_inverse()?;
    let p = fro(P);
    if p == 0.0 {
        return None;
    }
    let (a, f) = (fro(A), fro(F));
    let k = inv.norm() * (fro(Q) + 2.0 * a * f * p + f * f * p * p * fro(G)) / p;
    k.is_finite().then_some(k)
}

/// A stabilizing gain by pole placement (Ackermann's formula on the input direction B v):
/// unstable modes mirrored into the disk (λ → 1/λ̄), every pole then at most 0.9 in modulus.
/// `None` when the placement fails or does not stabilize.
fn pole_placement<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    modes: &[Complex<f64>],
) -> Option<SMatrix<f64, M, N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let v = nalgebra::SVector::<f64, M>::from_element(1.0 / (M as f64).sqrt());
    let b = B * v;
    let targets: Vec<Complex<f64>> = modes
        .iter()
        .map(|&l| {
            let mu = if l.norm() > 1.0 { 1.0 / l.conj() } else { l };
            if mu.norm() > 0.9 {
                mu * (0.9 / mu.norm())
            } else {
                mu
            }
        })
        .collect();
    let coeffs = crate::poly::from_roots(&targets);
    let mut phi = SMatrix::<f64, N, N>::identity();
    for &c in &coeffs[1..] {
        phi = phi * A + SMatrix::<f64, N, N>::identity() * c;
    }
    let mut ctrb = SMatrix::<f64, N, N>::zeros();
    let mut col = b;
    for j in 0..N {
        ctrb.set_column(j, &col);
        col = A * col;
    }
    let mut e = nalgebra::SVector::<f64, N>::zeros();
    e[N - 1] = 1.0;
    let y = ctrb.transpose().lu().solve(&e)?;
    let kb = y.transpose() * phi;
    let K = v * kb;
    (finite(&K) && spectral_radius(&(A - B * K)) < 1.0).then_some(K)
}

/// A stabilizing gain from a gain K whose loop has real poles outside the unit disk: each
/// such pole λ is moved to 1/λ by a rank-one change along its left eigenvector w of
/// F = A − BK (Brauer: F − B v c wᵀ keeps every other eigenvalue), v = Bᵀw. `None` when a
/// pole is complex, the change is not finite, or the result does not stabilize.
fn mirror_unstable_poles<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    K: &SMatrix<f64, M, N>,
) -> Option<SMatrix<f64, M, N>> {
    let mut K = *K;
    for _ in 0..N {
        let F = A - mm(B, &K);
        let poles = eigenvalues(&F)?;
        let Some(lam) = poles.iter().find(|z| z.norm() >= 1.0) else {
            return Some(K);
        };
        if lam.im != 0.0 {
            return None;
        }
        let lam = lam.re;
        // w spans the left null space of F − λI: the last right singular vector of (F − λI)ᵀ.
        let shifted = DMatrix::from_fn(N, N, |i, j| F[(j, i)] - if i == j { lam } else { 0.0 });
        let svd = shifted.svd(false, true);
        let vt = svd.v_t?;
        let (imin, _) = svd
            .singular_values
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))?;
        let w = nalgebra::SVector::<f64, N>::from_fn(|i, _| vt[(imin, i)]);
        let v = B.transpose() * w;
        let wbv = (w.transpose() * B * v)[0];
        if wbv == 0.0 || !wbv.is_finite() {
            return None;
        }
        let c = (lam - 1.0 / lam) / wbv;
        let K_next = K + v * w.transpose() * c;
        if !finite(&K_next) {
            return None;
        }
        K = K_next;
    }
    (spectral_radius(&(A - mm(B, &K))) < 1.0).then_some(K)
}

/// A double-double number hi + lo (|lo| ≤ ulp(hi)/2), for accurate residuals.
#[derive(Debug, Clone, Copy, Default)]
struct Dd(f64, f64);

impl Dd {
    fn new(x: f64) -> Self {
        Dd(x, 0.0)
    }

    fn add(self, o: Dd) -> Dd {
        let s = self.0 + o.0;
        let bb = s - self.0;
        let e = (self.0 - (s - bb)) + (o.0 - bb) + self.1 + o.1;
        let hi = s + e;
        Dd(hi, e - (hi - s))
    }

    fn mul(self, o: Dd) -> Dd {
        let p = self.0 * o.0;
        let e = two_product_error(self.0, o.0, p) + (self.0 * o.1 + self.1 * o.0);
        let hi = p + e;
        Dd(hi, e - (hi - p))
    }

    fn neg(self) -> Dd {
        Dd(-self.0, -self.1)
    }
}

/// The rounding error a·b − p of the product p = fl(a·b), exactly: the same value as
/// `a.mul_add(b, -p)`. Without a hardware FMA in the build target `mul_add` is a library
/// call; Dekker's product with Veltkamp's split is exact whenever neither factor overflows
/// the split and the product is far from underflow, and is then used instead.
#[inline]
fn two_product_error(a: f64, b: f64, p: f64) -> f64 {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    // An exact zero product of finite factors: the error is +0, as FMA gives (p and −p
    // are zeros of opposite signs).
    if (a == 0.0 || b == 0.0) && a.is_finite() && b.is_finite() {
        return 0.0;
    }
    if !(p.abs() > 1e-270 && a.abs() < 1e290 && b.abs() < 1e290) {
        return a.mul_add(b, -p);
    }
    let split = |x: f64| {
        let c = SPLIT * x;
        let hi = c - (c - x);
        (hi, x - hi)
    };
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    ((ah * bh - p) + ah * bl + al * bh) + al * bl
}

/// The residual Q − P + FᵀPF + KᵀRK, F = A − BK, in double-double arithmetic. At the
/// optimal K it equals the Riccati residual, and it is stationary in K there, so a K with
/// rounding errors changes it only to second order.
fn residual_dd<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    R: &SMatrix<f64, M, M>,
    P: &SMatrix<f64, N, N>,
    K: &SMatrix<f64, M, N>,
) -> SMatrix<f64, N, N> {
    let F: [[Dd; N]; N] = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            (0..M).fold(Dd::new(A[(i, j)]), |s, k| {
                s.add(Dd::new(B[(i, k)]).mul(Dd::new(K[(k, j)])).neg())
            })
        })
    });
    let T: [[Dd; N]; N] = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            (0..N).fold(Dd::default(), |s, k| s.add(Dd::new(P[(i, k)]).mul(F[k][j])))
        })
    });
    let RK: [[Dd; N]; M] = std::array::from_fn(|a| {
        std::array::from_fn(|j| {
            (0..M).fold(Dd::default(), |s, b| {
                s.add(Dd::new(R[(a, b)]).mul(Dd::new(K[(b, j)])))
            })
        })
    });
    let out = SMatrix::<f64, N, N>::from_fn(|i, j| {
        let mut s = Dd::new(Q[(i, j)]).add(Dd::new(-P[(i, j)]));
        for k in 0..N {
            s = s.add(F[k][i].mul(T[k][j]));
        }
        for a in 0..M {
            s = s.add(Dd::new(K[(a, i)]).mul(RK[a][j]));
        }
        s.0 + s.1
    });
    (out + out.transpose()) * 0.5
}

/// The result of the PBH tests on the modes that matter.
struct Structure {
    /// The first failing mode, as the refusal.
    failure: Option<DareFailure>,
    /// The passing mode with the smallest relative PBH distance.
    weakest: Option<(Complex<f64>, f64, NearlyLost)>,
}

impl Structure {
    fn of<const N: usize, const M: usize>(
        A: &SMatrix<f64, N, N>,
        B: &SMatrix<f64, N, M>,
        Q: &SMatrix<f64, N, N>,
        modes: &[Complex<f64>],
    ) -> Self {
        let mut s = Structure {
            failure: None,
            weakest: None,
        };
        for &lam in modes.iter().filter(|l| l.im >= 0.0) {
            let m = lam.norm();
            // A computed eigenvalue on the circle may be off it by up to √ε (a Jordan
            // block); test at its projection onto the circle.
            let on_circle = (m - 1.0).abs() <= 1e-6;
            let at = if on_circle {
                if lam.im.abs() <= 1e-7 {
                    Complex::new(lam.re.signum(), 0.0)
                } else {
                    lam / m
                }
            } else {
                lam
            };
            if m >= 1.0 - 1e-6 {
                let d = pbh_distance(A, B.as_slice(), M, at, false);
                if d <= PBH_TOL {
                    s.failure.get_or_insert(DareFailure::NotStabilizable {
                        re: lam.re,
                        im: lam.im,
                        modulus: m,
                    });
                } else {
                    s.note(lam, d, NearlyLost::Reachability);
                }
            }
            if on_circle {
                let d = pbh_distance(A, Q.as_slice(), N, at, true);
                if d <= PBH_TOL {
                    s.failure.get_or_insert(DareFailure::NotDetectable {
                        re: lam.re,
                        im: lam.im,
                        modulus: m,
                    });
                } else {
                    s.note(lam, d, NearlyLost::Observability);
                }
            }
        }
        s
    }

    fn note(&mut self, lam: Complex<f64>, d: f64, lost: NearlyLost) {
        if self.weakest.is_none_or(|(_, w, _)| d < w) {
            self.weakest = Some((lam, d, lost));
        }
    }

    fn failure(&self) -> Option<DareFailure> {
        self.failure.clone()
    }

    fn weakest_distance(&self) -> f64 {
        self.weakest.map_or(f64::INFINITY, |(_, d, _)| d)
    }

    fn weakest(&self) -> Option<DareFailure> {
        self.weakest
            .map(|(lam, distance, lost)| DareFailure::IllConditioned {
                re: lam.re,
                im: lam.im,
                modulus: lam.norm(),
                lost,
                distance,
            })
    }
}

/// Smallest singular value of \[λI − A, βX\] (or of \[λI − A; βX\] when `stacked`), X with
/// `cols` columns (column-major slice), β = ‖A‖/‖X‖ so that both blocks weigh alike,
/// relative to ‖A‖ + |λ|. Finite input only (checked by the caller).
fn pbh_distance<const N: usize>(
    A: &SMatrix<f64, N, N>,
    X: &[f64],
    cols: usize,
    lam: Complex<f64>,
    stacked: bool,
) -> f64 {
    let xn = X.iter().map(|x| x * x).sum::<f64>().sqrt();
    let an = fro(A);
    let beta = if xn > 0.0 { an.max(1.0) / xn } else { 0.0 };
    let scale = an + lam.norm();
    if scale == 0.0 {
        return 0.0;
    }
    let x = |i: usize, j: usize| X[i + N * j] * beta;
    let (r, c) = if stacked { (2 * N, N) } else { (N, N + cols) };
    let entry = |i: usize, j: usize| -> Complex<f64> {
        if i < N && j < N {
            let d = if i == j { lam } else { Complex::new(0.0, 0.0) };
            (d - Complex::new(A[(i, j)], 0.0)) / scale
        } else if stacked {
            // X is N × N here, rows N.. of the stacked block.
            Complex::new(x(i - N, j) / scale, 0.0)
        } else {
            Complex::new(x(i, j - N) / scale, 0.0)
        }
    };
    let smallest = if lam.im == 0.0 {
        DMatrix::from_fn(r, c, |i, j| entry(i, j).re)
            .singular_values()
            .iter()
            .fold(f64::INFINITY, |a, &s| a.min(s))
    } else {
        DMatrix::from_fn(r, c, entry)
            .singular_values()
            .iter()
            .fold(f64::INFINITY, |a, &s| a.min(s))
    };
    // A wide block has N singular values, a tall one N: the smallest is the rank test.
    smallest
}

impl Dd {
    fn sub(self, o: Dd) -> Dd {
        self.add(o.neg())
    }

    fn div(self, o: Dd) -> Dd {
        let q1 = self.0 / o.0;
        let r = self.sub(o.mul(Dd::new(q1)));
        let q2 = r.0 / o.0;
        let r = r.sub(o.mul(Dd::new(q2)));
        let q3 = r.0 / o.0;
        Dd::new(q1).add(Dd::new(q2)).add(Dd::new(q3))
    }

    fn abs(self) -> f64 {
        self.0.abs()
    }
}

/// I − Fᵀ⊗Fᵀ (row-major, N² × N²) of the Stein equation P − FᵀPF = W in double-double, for
/// vec P by columns: unknown (k, l) at k + N l; F row-major N × N.
fn stein_matrix<const N: usize>(F: &[Dd]) -> Vec<Dd> {
    let n2 = N * N;
    let mut kron = vec![Dd::default(); n2 * n2];
    for r in 0..n2 {
        let (i, j) = (r % N, r / N);
        for c in 0..n2 {
            let (k, l) = (c % N, c / N);
            let v = F[k * N + i].mul(F[l * N + j]).neg();
            kron[r * n2 + c] = if r == c { v.add(Dd::new(1.0)) } else { v };
        }
    }
    kron
}

/// Solves the dense system `a` x = b (n × n, row-major, with `k` right-hand sides in
/// row-major `b`) in double-double arithmetic by Gaussian elimination with partial pivoting.
fn solve_dd(mut a: Vec<Dd>, mut b: Vec<Dd>, n: usize, k: usize) -> Option<Vec<Dd>> {
    for c in 0..n {
        let p = (c..n).max_by(|&x, &y| a[x * n + c].abs().total_cmp(&a[y * n + c].abs()))?;
        if a[p * n + c].0 == 0.0 || !a[p * n + c].0.is_finite() {
            return None;
        }
        if p != c {
            for j in 0..n {
                a.swap(p * n + j, c * n + j);
            }
            for j in 0..k {
                b.swap(p * k + j, c * k + j);
            }
        }
        let piv = a[c * n + c];
        // Rows below the pivot row, updated element by element (slices: no index checks).
        let (top, below) = a.split_at_mut((c + 1) * n);
        let pivot_row = &top[c * n + c + 1..];
        let (b_top, b_below) = b.split_at_mut((c + 1) * k);
        let b_pivot = &b_top[c * k..];
        for (row, b_row) in below.chunks_exact_mut(n).zip(b_below.chunks_exact_mut(k)) {
            let f = row[c].div(piv);
            if f.0 == 0.0 {
                continue;
            }
            for (x, &y) in row[c + 1..].iter_mut().zip(pivot_row) {
                *x = x.sub(f.mul(y));
            }
            for (x, &y) in b_row.iter_mut().zip(b_pivot) {
                *x = x.sub(f.mul(y));
            }
        }
    }
    for c in (0..n).rev() {
        for j in 0..k {
            let mut s = b[c * k + j];
            for i in c + 1..n {
                s = s.sub(a[c * n + i].mul(b[i * k + j]));
            }
            b[c * k + j] = s.div(a[c * n + c]);
        }
    }
    b.iter().all(|x| x.0.is_finite()).then_some(b)
}

/// Hewer's iteration in double-double arithmetic from a stabilizing gain K₀: each step solves
/// the Stein equation (A − BK)ᵀ P (A − BK) − P + Q + KᵀRK = 0 (Kronecker form) and sets
/// K ← (R + BᵀPB)⁻¹BᵀPA. In exact arithmetic every iterate stabilizes and P decreases
/// monotonically to the stabilizing solution; in double precision a nearly unreachable mode
/// can make the gain's cancellation flip an iterate to the wrong side of the circle, which
/// the extra precision prevents. `None` if a solve breaks down or the iterates diverge.
fn hewer_dd<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    R: &SMatrix<f64, M, M>,
    K0: &SMatrix<f64, M, N>,
    iterations: &mut usize,
) -> Option<(SMatrix<f64, N, N>, SMatrix<f64, M, N>, f64)> {
    let d = Dd::new;
    // K row-major M × N.
    let mut K: Vec<Dd> = (0..M * N).map(|i| d(K0[(i / N, i % N)])).collect();
    let mut P: Vec<Dd> = vec![Dd::default(); N * N];
    let mut last_step = f64::INFINITY;
    // Steps taken at the noise floor, and the largest of them relative to K: the estimate
    // of the error that the floor leaves.
    let mut noisy = 0;
    let mut error = f64::INFINITY;
    for _ in 0..100 {
        *iterations += 1;
        // F = A − BK (row-major N × N), W = Q + KᵀRK.
        let F: Vec<Dd> = (0..N * N)
            .map(|x| {
                let (i, j) = (x / N, x % N);
                (0..M).fold(d(A[(i, j)]), |s, k| s.sub(d(B[(i, k)]).mul(K[k * N + j])))
            })
            .collect();
        let W: Vec<Dd> = (0..N * N)
            .map(|x| {
                let (i, j) = (x / N, x % N);
                let mut s = d(Q[(i, j)]);
                for a in 0..M {
                    for b in 0..M {
                        s = s.add(K[a * N + i].mul(d(R[(a, b)])).mul(K[b * N + j]));
                    }
                }
                s
            })
            .collect();
        // (I − Fᵀ⊗Fᵀ) vec P = vec W, vec by columns: unknown (k, l) at k + N l.
        let n2 = N * N;
        let kron = stein_matrix::<N>(&F);
        let rhs: Vec<Dd> = (0..n2).map(|r| W[(r % N) * N + r / N]).collect();
        let x = solve_dd(kron, rhs, n2, 1)?;
        // Row-major P, symmetrized.
        for i in 0..N {
            for j in 0..N {
                let (a, b) = (x[i + N * j], x[j + N * i]);
                P[i * N + j] = a.add(b).mul(d(0.5));
            }
        }
        // K_next = (R + BᵀPB)⁻¹ BᵀPA.
        let BtP: Vec<Dd> = (0..M * N)
            .map(|x| {
                let (a, j) = (x / N, x % N);
                (0..N).fold(Dd::default(), |s, i| s.add(d(B[(i, a)]).mul(P[i * N + j])))
            })
            .collect();
        let S: Vec<Dd> = (0..M * M)
            .map(|x| {
                let (a, b) = (x / M, x % M);
                (0..N).fold(d(R[(a, b)]), |s, j| s.add(BtP[a * N + j].mul(d(B[(j, b)]))))
            })
            .collect();
        let T: Vec<Dd> = (0..M * N)
            .map(|x| {
                let (a, j) = (x / N, x % N);
                (0..N).fold(Dd::default(), |s, k| {
                    s.add(BtP[a * N + k].mul(d(A[(k, j)])))
                })
            })
            .collect();
        let K_next = solve_dd(S, T, M, N)?;
        let (mut step, mut size) = (0.0f64, 0.0f64);
        for (a, b) in K_next.iter().zip(&K) {
            let diff = a.sub(*b);
            step = step.max(diff.0.abs());
            size = size.max(a.0.abs());
        }
        K = K_next;
        // Converged to the extra precision: Newton's next step is far below this one, which
        // bounds the error.
        if step <= 1e-30 * size {
            error = step / size;
            break;
        }
        // Or at the floor the conditioning of the Stein equation leaves (near a nearly
        // unreachable mode, where P is huge and BᵀPA cancels, that floor can be far above
        // double precision): quadratic convergence would shrink the step by far more than
        // a quarter, so a small step that does not is noise. A few more steps measure it.
        if noisy > 0 || (step <= 1e-8 * size && step > 0.25 * last_step) {
            noisy += 1;
            error = if noisy == 1 {
                (step / size).max(last_step / size)
            } else {
                error.max(step / size)
            };
            if noisy >= 4 {
                break;
            }
        }
        last_step = step;
    }
    if !error.is_finite() {
        // The iteration limit: the last steps are the only evidence.
        error = last_step / K.iter().fold(0.0f64, |a, x| a.max(x.0.abs())).max(1e-300);
    }
    let Pm = SMatrix::<f64, N, N>::from_fn(|i, j| P[i * N + j].0 + P[i * N + j].1);
    let Km = SMatrix::<f64, M, N>::from_fn(|a, j| K[a * N + j].0 + K[a * N + j].1);
    (finite(&Pm) && finite(&Km) && error.is_finite()).then_some((Pm, Km, error))
}

/// First-order relative condition number of the gain K = (R + BᵀPB)⁻¹BᵀPA of the
/// stabilizing solution, for componentwise relative perturbations of the data: with every
/// nonzero entry x of A, B, Q and R moved to x(1 + δ), |δ| ≤ η, the gain moves by at most
/// about κ η ‖K‖ (Frobenius norms). So κ ε is the error that the rounding of the data alone
/// leaves in K, the floor against which a computed gain is judged.
///
/// Each entry's derivative comes from the perturbed equations (F = A − BK, S = R + BᵀPB)
///
/// ```text
/// dP − Fᵀ dP F = dQ + Kᵀ dR K + (dA − dB K)ᵀ P F + Fᵀ P (dA − dB K)
/// S dK = dBᵀ P F + Bᵀ dP F + Bᵀ P (dA − dB K) − dR K
/// ```
///
/// solved in double-double arithmetic (the Stein operator by its Kronecker form), since where
/// P is huge BᵀdP cancels. `None` if a solve breaks down or K is zero. It needs the exact P
/// to about the Stein operator's condition number: next to a zero at z = 1 (the gains of the
/// return-difference route) neither the given P nor double-double suffice, and
/// [`DareSolution::measured_condition`] is the value to use there.
pub fn gain_condition<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    R: &SMatrix<f64, M, M>,
    P: &SMatrix<f64, N, N>,
    K: &SMatrix<f64, M, N>,
) -> Option<f64> {
    let d = Dd::new;
    let kn = fro(K);
    if !(kn > 0.0 && kn.is_finite()) {
        return None;
    }
    // Row-major dd copies.
    let Pd: Vec<Dd> = (0..N * N).map(|x| d(P[(x / N, x % N)])).collect();
    let F: Vec<Dd> = (0..N * N)
        .map(|x| {
            let (i, j) = (x / N, x % N);
            (0..M).fold(d(A[(i, j)]), |s, k| s.sub(d(B[(i, k)]).mul(d(K[(k, j)]))))
        })
        .collect();
    let mul = |a: &[Dd], b: &[Dd], r: usize, k: usize, c: usize| -> Vec<Dd> {
        (0..r * c)
            .map(|x| {
                let (i, j) = (x / c, x % c);
                (0..k).fold(Dd::default(), |s, l| s.add(a[i * k + l].mul(b[l * c + j])))
            })
            .collect()
    };
    let tr = |a: &[Dd], r: usize, c: usize| -> Vec<Dd> {
        (0..r * c).map(|x| a[(x % r) * c + x / r]).collect()
    };
    let PF = mul(&Pd, &F, N, N, N);
    let Bd: Vec<Dd> = (0..N * M).map(|x| d(B[(x / M, x % M)])).collect();
    let Kd: Vec<Dd> = (0..M * N).map(|x| d(K[(x / N, x % N)])).collect();
    let Bt = tr(&Bd, N, M);
    let BtP = mul(&Bt, &Pd, M, N, N);
    let S: Vec<Dd> = {
        let BtPB = mul(&BtP, &Bd, M, N, M);
        (0..M * M)
            .map(|x| BtPB[x].add(d(R[(x / M, x % M)])))
            .collect()
    };
    let dirs = perturbation_directions(A, B, Q, R);
    let np = dirs.len();
    if np == 0 {
        return None;
    }
    // For each direction: E = dA − dB K (N × N), and the Stein right-hand side.
    let mut Es: Vec<Vec<Dd>> = Vec::with_capacity(np);
    let n2 = N * N;
    let mut rhs = vec![Dd::default(); n2 * np];
    for (p, &(m, i, j, v)) in dirs.iter().enumerate() {
        let mut E = vec![Dd::default(); N * N];
        let mut W = vec![Dd::default(); N * N];
        match m {
            0 => E[i * N + j] = d(v),
            1 => {
                for c in 0..N {
                    E[i * N + c] = d(v).mul(Kd[j * N + c]).neg();
                }
            }
            2 => W[i * N + j] = d(v),
            _ => {
                for r in 0..N {
                    for c in 0..N {
                        W[r * N + c] = W[r * N + c].add(Kd[i * N + r].mul(d(v)).mul(Kd[j * N + c]));
                    }
                }
            }
        }
        if m <= 1 {
            // Eᵀ P F + Fᵀ P E = Eᵀ (PF) + (Eᵀ (PF))ᵀ.
            let T = mul(&tr(&E, N, N), &PF, N, N, N);
            for r in 0..N {
                for c in 0..N {
                    W[r * N + c] = W[r * N + c].add(T[r * N + c]).add(T[c * N + r]);
                }
            }
        }
        for r in 0..n2 {
            rhs[r * np + p] = W[(r % N) * N + r / N];
        }
        Es.push(E);
    }
    let kron = stein_matrix::<N>(&F);
    let x = solve_dd(kron, rhs, n2, np)?;
    // S dK = dBᵀ P F + Bᵀ dP F + Bᵀ P E − dR K, for every direction at once (M × N·np).
    let mut T = vec![Dd::default(); M * N * np];
    for (p, &(m, i, j, v)) in dirs.iter().enumerate() {
        let dP: Vec<Dd> = (0..N * N)
            .map(|x2| x[((x2 / N) + N * (x2 % N)) * np + p])
            .collect();
        let BtdPF = mul(&mul(&Bt, &dP, M, N, N), &F, M, N, N);
        let BtPE = mul(&BtP, &Es[p], M, N, N);
        for a in 0..M {
            for c in 0..N {
                let mut s = BtdPF[a * N + c].add(BtPE[a * N + c]);
                if m == 1 && a == j {
                    s = s.add(d(v).mul(PF[i * N + c]));
                }
                if m == 3 && a == i {
                    s = s.sub(d(v).mul(Kd[j * N + c]));
                }
                T[a * (N * np) + p * N + c] = s;
            }
        }
    }
    let dK = solve_dd(S, T, M, N * np)?;
    let mut total = 0.0f64;
    for a in 0..M {
        for c in 0..N {
            let s: f64 = (0..np).map(|p| dK[a * (N * np) + p * N + c].0.abs()).sum();
            total += s * s;
        }
    }
    let k = total.sqrt() / kn;
    k.is_finite().then_some(k)
}

/// The perturbation directions of the gain's condition number: (matrix, row, column, value)
/// of every nonzero entry of A (0), B (1), Q (2) and R (3), in the order both
/// [`gain_condition`] and the return-difference route's measured estimate sum them.
pub(crate) fn perturbation_directions<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    R: &SMatrix<f64, M, M>,
) -> Vec<(u8, usize, usize, f64)> {
    let mut dirs: Vec<(u8, usize, usize, f64)> = Vec::new();
    for i in 0..N {
        for j in 0..N {
            if A[(i, j)] != 0.0 {
                dirs.push((0, i, j, A[(i, j)]));
            }
            if Q[(i, j)] != 0.0 {
                dirs.push((2, i, j, Q[(i, j)]));
            }
        }
        for j in 0..M {
            if B[(i, j)] != 0.0 {
                dirs.push((1, i, j, B[(i, j)]));
            }
        }
    }
    for i in 0..M {
        for j in 0..M {
            if R[(i, j)] != 0.0 {
                dirs.push((3, i, j, R[(i, j)]));
            }
        }
    }
    dirs
}
