//! Loop margins and frequency response of a sampled state-feedback loop.
//!
//! The loop is broken at the fin input β. With the plant and the (negative) feedback
//!
//! ```text
//! x[k+1] = A x[k] + B β_k,   β_k = −K x[k]
//! L(z) = K (zI − A)⁻¹ B = N(z) / D(z),   D(z) = det(zI − A),   z = e^{jωT*},  0 < ω ≤ π/T*
//! 1 + L(z) = det(zI − A + BK) / D(z),   S = 1/(1 + L),   T = L/(1 + L)
//! ```
//!
//! For the optimal controller ([`of_lqr`]) the loop is the integral-augmented one,
//! L(z) = K_a (zI − A_a)⁻¹ B_a with A_a, B_a from [`crate::control::lqr::augment`] (paper
//! Eqs. 14–20). For the inverse controller ([`of_inverse`]) it is the state-feedback part of
//! its law, β_k = −K x_k + (reference terms) with K from
//! [`InverseDesign::feedback_gain`](crate::control::inverse::InverseDesign::feedback_gain),
//! L(z) = K (zI − A_d)⁻¹ B_d (Eqs. 30–32); the reference terms do not enter the loop.
//!
//! Everything is computed from N and D, exactly, not read off a frequency grid. The loop's
//! polynomials are taken in w = z − 1 (by Faddeev–LeVerrier on A − I for a state feedback,
//! or by a Taylor shift of given coefficients), where the cluster of integrator poles at z = 1
//! sits at the origin. On the unit circle w = e^{jθ} − 1 has w w̄ = 2s and w + w̄ = −2s with
//! s = 1 − cos θ ∈ \[0, 2\], so every quantity needed is a polynomial in s: |P(e^{jθ})|² and
//! Re P Q̄ from Re w^m = R_m(s), Im P Q̄ = sin θ Σ … F_m(s). Unlike a polynomial in cos θ, one in
//! s keeps its relative accuracy next to z = 1, where closed-loop poles near the integrators
//! put the low-frequency peaks (at θ = 0.04 the values there are 10⁻²⁰ against coefficients
//! of order 1, lost in cos θ, kept in s). Real roots in \[0, 2\] are isolated exactly (the
//! real roots of p lie one per monotone interval between consecutive real roots of p′,
//! recursively) and refined by safeguarded Newton steps to machine precision in s; θ =
//! 2 asin √(s/2) keeps its relative accuracy at both ends.
//!
//! For a long sample (T* of 10 s and more) e^{AT*} has entries of 10⁵ and eigenvalues from
//! 10⁻¹⁰ to 10⁵, and Faddeev–LeVerrier loses every digit of D + N (its errors grow like
//! ε‖A‖^N). There D and D + N come from the eigenvalues of A and of A − BK (backward stable),
//! N = (D + N) − D, and the closed loop's stability from its eigenvalues. D + N is kept apart
//! from D and N throughout (gain crossovers from |D + N|² − 2 Re (D + N) D̄, phase crossovers
//! from Im (D + N) D̄), so that no large |D|² cancels. The margins come with a bound on the
//! relative error of |1 + L| where the loop comes closest to −1, from the coefficients'
//! error; above [`MAX_MARGIN_UNCERTAINTY`] they are withheld ([`Margins::unavailable`]).
//!
//! - **Gain crossovers** |L| = 1: roots of |N|² − |D|². The **phase margin** is the one of
//!   smallest magnitude, wrap(180° + ∠L) in (−180°, 180°], over all crossovers (MATLAB
//!   `margin`, python-control `stability_margins`); a rotation of L by that angle puts a
//!   closed-loop pole on the unit circle.
//! - **Phase crossovers** L real and negative: roots of Im (D + N) D̄ / sin θ with Re L < 0, and
//!   the ends ω = π/T* (where L is always real) and ω = 0 when L(1) is finite (a pole crossing
//!   at z = 1). At each, the gain factor g = 1/|L| puts a closed-loop pole on the circle, and
//!   no pole crosses the circle between two such factors, since the roots of D + gN move
//!   continuously and reach |z| = 1 only where L = −1/g. So, for a loop stable at g = 1, the
//!   stable gains form the interval (**lower**, **upper**) of the nearest factors below and
//!   above 1. `None` where none exists (the loop here is open-loop unstable, so reducing the
//!   gain destabilizes: a lower margin exists whenever a root must cross to reach the stable
//!   closed loop).
//! - **Delay margin**, two of them. The headline `delay_margin_s` is the *sampled-data*
//!   delay margin ([`DelayedLoop`]): the smallest actuator delay at which the sampled loop
//!   loses stability, the bias switching τ late inside the fin stroke (B_d splits into the
//!   parts before and after the switch, which depend on the fin forcing inside the sample and
//!   cannot be found from the discrete model alone). It needs the continuous plant and the
//!   fins, so the polynomial route leaves it `None` and [`Margins::with_sampled_delay`] sets
//!   it. The loop's frequency response gives **PM/ω_c** (`pm_over_crossover_s`): a delay of τ
//!   multiplies L(e^{jωT*}) by e^{−jωτ}; at each gain crossover ω_c the lag that reaches −1 is
//!   φ = wrap(180° + ∠L), or φ + 360° if φ < 0, and PM/ω_c is min φ/ω_c, in seconds and in
//!   samples (τ/T*). For a whole number of samples τ = mT*, e^{−jωτ} = z^{−m} exactly, and
//!   the two agree; for a fractional part PM/ω_c is the ideal (band-limited) fractional delay
//!   of the sampled loop, as in MATLAB `allmargin` for discrete systems, and the sampled-data
//!   margin differs from it in either direction.
//! - **Disk margin**, symmetric (skew σ = 0, as python-control `disk_margins` and MATLAB
//!   `diskmargin`): α = 1 / max_ω |S − ½| = 1 / max |D − N| / (2|D + N|). The loop stays stable
//!   for every simultaneous gain and phase change in the disk, so for gains in
//!   \[(1 − α/2)/(1 + α/2), (1 + α/2)/(1 − α/2)\] (the upper end infinite for α ≥ 2) and
//!   phases within ±2 atan(α/2).
//! - **Peaks** of |S| = |D/(D + N)| and |T| = |N/(D + N)| over 0 ≤ ω ≤ π/T*: extrema of a ratio
//!   of polynomials in s, at the roots of P′Q − PQ′ and at the ends. The peak frequency is 0
//!   when the supremum is the limit ω → 0 (|T| → 1 and |S − ½| → ½ with an integrator).
//!
//! [`frequency_response`] evaluates L from its coefficients in z, for figures: next to the
//! double pole at z = 1 of the augmented loop (the heading integrates the yaw rate, x_I the
//! heading error) its relative error grows like ε/(ωT*)², about 10⁻⁹ at ω = 10⁻³ rad/s for
//! T* = 0.5 s. The margins do not use it.
//!
//! Every margin presumes the closed loop is stable at gain 1; `closed_loop_stable` (the
//! Schur–Cohn test on D + N, or the closed-loop eigenvalues for a long sample) says whether
//! it is. For an unstable closed loop the disk margin
//! is 0.
#![allow(non_snake_case)]

use std::f64::consts::PI;

use nalgebra::{Complex, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::control::inverse::InverseDesign;
use crate::control::lqr::{LqrDesign, augment};
use crate::discretize::DiscreteModel;
use crate::error::{Error, Result, check_positive};

pub mod circle;
pub mod delay;
pub mod roots;

use circle::{at_s, horner_asc, products, taylor_shift};
pub use delay::{DelayedLoop, MAX_DELAY_SAMPLES, SampledDelayMargin};
use roots::{extremum_polynomial, real_roots, roots_where, schur_stable};

/// Largest loop order handled (states of the loop): room for the output-feedback loop of
/// [`crate::control::lqg`] (plant, estimator and integral state: 7).
pub const MAX_ORDER: usize = 7;

/// Room for polynomials in s = 1 − cos θ: products of two degree-MAX_ORDER polynomials (the
/// length of the polynomials [`circle::products`] returns and of the root buffer
/// [`roots::real_roots`] fills).
pub const CAP: usize = 2 * MAX_ORDER + 1;

/// A sampled loop transfer L(z) = N(z)/D(z) with its sample period.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopTransfer {
    numerator: Vec<f64>,
    denominator: Vec<f64>,
    /// D + N, descending, held separately: where D and N are large on the unit circle and
    /// D + N is small (a long sample), their sum loses the digits D + N needs.
    #[serde(skip)]
    closed_loop: Vec<f64>,
    sample_period_s: f64,
}

impl LoopTransfer {
    /// L = N/D from descending coefficients: D monic after scaling, deg N ≤ deg D ≤
    /// [`MAX_ORDER`], all finite, T* > 0.
    pub fn new(numerator: &[f64], denominator: &[f64], sample_period_s: f64) -> Result<Self> {
        let mut l = Self::unchecked_sum(numerator, denominator, sample_period_s)?;
        l.closed_loop = sum_descending(&l.denominator, &l.numerator);
        Ok(l)
    }

    /// As [`LoopTransfer::new`], with the closed-loop polynomial D + N given (descending,
    /// monic, of D's degree) where it is known more accurately than the sum of N and D (from
    /// the closed-loop poles or a factorization).
    pub(crate) fn with_closed_loop(
        numerator: &[f64],
        denominator: &[f64],
        closed_loop: &[f64],
        sample_period_s: f64,
    ) -> Result<Self> {
        let mut l = Self::unchecked_sum(numerator, denominator, sample_period_s)?;
        let first = closed_loop
            .iter()
            .position(|&c| c != 0.0)
            .unwrap_or(closed_loop.len());
        let cl = &closed_loop[first..];
        if cl.len() != l.denominator.len() || !cl.iter().all(|c| c.is_finite()) {
            return Err(Error::invalid(
                "closed_loop",
                format!("{cl:?}"),
                "must be finite and of the denominator's degree",
            ));
        }
        l.closed_loop = cl.iter().map(|c| c / cl[0]).collect();
        Ok(l)
    }

    fn unchecked_sum(numerator: &[f64], denominator: &[f64], sample_period_s: f64) -> Result<Self> {
        check_positive("sample_period_s", sample_period_s)?;
        let first = denominator
            .iter()
            .position(|&c| c != 0.0)
            .ok_or_else(|| Error::invalid("denominator", "0", "must not be identically zero"))?;
        let den = &denominator[first..];
        if den.len() - 1 > MAX_ORDER {
            return Err(Error::invalid(
                "denominator",
                den.len() - 1,
                format!("degree must be at most {MAX_ORDER}"),
            ));
        }
        let lead = den[0];
        let first_n = numerator
            .iter()
            .position(|&c| c != 0.0)
            .unwrap_or(numerator.len());
        let num = &numerator[first_n..];
        if num.len() > den.len() {
            return Err(Error::invalid(
                "numerator",
                num.len().saturating_sub(1),
                "degree must not exceed the denominator's (a proper loop)",
            ));
        }
        for (name, c) in [("numerator", num), ("denominator", den)] {
            if !c.iter().all(|x| x.is_finite()) {
                return Err(Error::invalid(name, format!("{c:?}"), "must be finite"));
            }
        }
        Ok(LoopTransfer {
            numerator: num.iter().map(|c| c / lead).collect(),
            denominator: den.iter().map(|c| c / lead).collect(),
            closed_loop: Vec::new(),
            sample_period_s,
        })
    }

    /// L(z) = K (zI − A)⁻¹ B of the state feedback β = −K x, by the Faddeev–LeVerrier
    /// recursion: adj(zI − A) = Σ_k M_k z^{n−k}, M₁ = I, M_k = A M_{k−1} + c_{n−k+1} I,
    /// c_{n−k} = −tr(A M_k)/k, det(zI − A) = Σ c_k z^k.
    pub fn state_feedback<const N: usize>(
        A: &SMatrix<f64, N, N>,
        B: &SVector<f64, N>,
        K: &SMatrix<f64, 1, N>,
        sample_period_s: f64,
    ) -> Result<Self> {
        if N == 0 || N > MAX_ORDER {
            return Err(Error::invalid(
                "A",
                format!("{N}×{N}"),
                format!("the loop order must be 1 to {MAX_ORDER}"),
            ));
        }
        if !well_scaled(A, B, K) {
            let c = shifted_feedback(A, B, K);
            let back = |p: &[f64; MAX_ORDER + 1], len: usize| -> Vec<f64> {
                let mut q = [0.0; MAX_ORDER + 1];
                q[..len].copy_from_slice(&p[..len]);
                taylor_shift(&mut q[..len], -1.0);
                q[..len].iter().rev().copied().collect()
            };
            let den = back(&c.d, N + 1);
            let num = back(&c.n, N);
            let cl = back(&c.cl, N + 1);
            return Self::with_closed_loop(&num, &den, &cl, sample_period_s);
        }
        let (d, b) = feedback_coefficients(A, B, K);
        let den: Vec<f64> = d[..=N].iter().rev().copied().collect();
        let num: Vec<f64> = b[..N].iter().rev().copied().collect();
        Self::new(&num, &den, sample_period_s)
    }

    /// Numerator of L, descending powers of z.
    pub fn numerator(&self) -> &[f64] {
        &self.numerator
    }

    /// Monic denominator of L, descending powers of z.
    pub fn denominator(&self) -> &[f64] {
        &self.denominator
    }

    /// T* \[s\].
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }

    /// The Nyquist frequency π/T* \[rad/s\].
    pub fn nyquist_rad_s(&self) -> f64 {
        PI / self.sample_period_s
    }

    /// Loop order (degree of D).
    pub fn order(&self) -> usize {
        self.denominator.len() - 1
    }

    /// L(z) at a complex point.
    pub fn eval_z(&self, z: Complex<f64>) -> Complex<f64> {
        crate::poly::eval(&self.numerator, z) / crate::poly::eval(&self.denominator, z)
    }

    /// L(e^{jωT*}) at ω \[rad/s\].
    pub fn at(&self, omega: f64) -> Complex<f64> {
        self.eval_z(Complex::from_polar(1.0, omega * self.sample_period_s))
    }

    /// D + N, descending: the closed-loop characteristic polynomial det(zI − A + BK).
    pub fn closed_loop_polynomial(&self) -> Vec<f64> {
        self.closed_loop.clone()
    }

    /// The loop's polynomials in w = z − 1, ascending (see [`Shifted`]).
    fn shifted(&self) -> Shifted {
        let asc = |p: &[f64]| {
            let mut a = [0.0; MAX_ORDER + 1];
            for (i, c) in p.iter().rev().enumerate() {
                a[i] = *c;
            }
            taylor_shift(&mut a[..p.len()], 1.0);
            a
        };
        let mut cl = [0.0; MAX_ORDER + 1];
        for (i, c) in self.closed_loop.iter().rev().enumerate() {
            cl[i] = *c;
        }
        let stable = schur_stable(&cl[..self.closed_loop.len()]);
        let scale = self
            .denominator
            .iter()
            .chain(&self.numerator)
            .chain(&self.closed_loop)
            .fold(1.0f64, |m, c| m.max(c.abs()));
        Shifted {
            d: asc(&self.denominator),
            n: asc(&self.numerator),
            cl: asc(&self.closed_loop),
            order: self.order(),
            stable,
            coefficient_error: 4.0
                * (self.order() + 1) as f64
                * f64::EPSILON
                * scale
                * 2f64.powi(self.order() as i32),
        }
    }
}

/// D + N of descending D and N (deg N ≤ deg D).
fn sum_descending(d: &[f64], n: &[f64]) -> Vec<f64> {
    let mut c = d.to_vec();
    let off = c.len() - n.len();
    for (i, x) in n.iter().enumerate() {
        c[off + i] += x;
    }
    c
}

/// A loop's polynomials in w = z − 1 (ascending): D̃(w) = D(w + 1), Ñ, and the closed-loop
/// C̃L = D̃ + Ñ held separately. In w the integrators' cluster at z = 1 sits at the origin,
/// where the polynomials keep their relative accuracy.
struct Shifted {
    d: [f64; MAX_ORDER + 1],
    n: [f64; MAX_ORDER + 1],
    cl: [f64; MAX_ORDER + 1],
    order: usize,
    /// Whether every closed-loop pole lies inside the unit circle.
    stable: bool,
    /// A bound on the absolute error of each coefficient of C̃L.
    coefficient_error: f64,
}

/// ‖M‖_∞, the largest absolute row sum.
fn norm_inf<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Largest entry scale (‖A − I‖_∞ and ‖B‖_∞‖K‖_∞) at which Faddeev–LeVerrier on A − I keeps
/// every coefficient to an absolute error of about 1e-12 (its errors grow like ε s^N).
fn feedback_scale<const N: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SVector<f64, N>,
    K: &SMatrix<f64, 1, N>,
) -> f64 {
    let shifted = A - SMatrix::<f64, N, N>::identity();
    norm_inf(&shifted).max(norm_inf(B) * norm_inf(K)).max(1.0)
}

fn well_scaled<const N: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SVector<f64, N>,
    K: &SMatrix<f64, 1, N>,
) -> bool {
    feedback_scale(A, B, K).powi(N as i32) * f64::EPSILON <= 1e-12
}

/// The state feedback's polynomials in w = z − 1. Well scaled (short samples), by
/// Faddeev–LeVerrier on A − I; otherwise (a long sample: e^{AT*} with entries of 10⁵ and
/// eigenvalues from 10⁻¹⁰ to 10⁵, where the recursion's errors grow like ε‖A‖^N) from the
/// eigenvalues of A and of A − BK, each computed backward stably: D̃ and C̃L from their roots,
/// Ñ = C̃L − D̃, and stability from the closed-loop eigenvalues themselves.
fn shifted_feedback<const N: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SVector<f64, N>,
    K: &SMatrix<f64, 1, N>,
) -> Shifted {
    let eye = SMatrix::<f64, N, N>::identity();
    let scale = feedback_scale(A, B, K);
    let fl = || {
        let (d, n) = feedback_coefficients(&(A - eye), B, K);
        let mut cl = [0.0; MAX_ORDER + 1];
        for k in 0..=N {
            cl[k] = d[k] + n[k];
        }
        let mut z = cl;
        taylor_shift(&mut z[..=N], -1.0);
        Shifted {
            d,
            n,
            cl,
            order: N,
            stable: schur_stable(&z[..=N]),
            coefficient_error: 4.0 * (N + 1) as f64 * f64::EPSILON * scale.powi(N as i32),
        }
    };
    if well_scaled(A, B, K) {
        return fl();
    }
    let open = crate::eig::eigenvalues_of(A);
    let closed = crate::eig::eigenvalues_of(&(A - B * K));
    let (Some(open), Some(closed)) = (open, closed) else {
        return fl();
    };
    let shifted_poly = |roots: &[Complex<f64>]| {
        let r: Vec<Complex<f64>> = roots.iter().map(|z| z - 1.0).collect();
        let desc = crate::poly::from_roots(&r);
        let mut a = [0.0; MAX_ORDER + 1];
        for (i, c) in desc.iter().rev().enumerate() {
            a[i] = *c;
        }
        // The error of the expanded coefficients: ε times the coefficients of ∏ (w + |rᵢ|).
        let mags: Vec<Complex<f64>> = r.iter().map(|z| Complex::new(-z.norm(), 0.0)).collect();
        let bound = crate::poly::from_roots(&mags)
            .iter()
            .fold(0.0f64, |m, c| m.max(c.abs()));
        (a, bound)
    };
    let (d, _) = shifted_poly(&open);
    let (cl, cl_bound) = shifted_poly(&closed);
    let mut n = [0.0; MAX_ORDER + 1];
    for k in 0..N {
        n[k] = cl[k] - d[k];
    }
    // Backward-stable eigenvalues are exact for A − BK + E, ‖E‖ ≈ ε‖A − BK‖.
    let spread = norm_inf(&(A - B * K)).max(1.0);
    Shifted {
        d,
        n,
        cl,
        order: N,
        stable: closed.iter().all(|z| z.norm() < 1.0),
        coefficient_error: 8.0 * (N + 1) as f64 * f64::EPSILON * spread * cl_bound,
    }
}

/// Ascending coefficients of D = det(zI − A) and N = K adj(zI − A) B (Faddeev–LeVerrier),
/// for N ≤ MAX_ORDER.
fn feedback_coefficients<const N: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SVector<f64, N>,
    K: &SMatrix<f64, 1, N>,
) -> ([f64; MAX_ORDER + 1], [f64; MAX_ORDER + 1]) {
    let mut d = [0.0; MAX_ORDER + 1];
    let mut b = [0.0; MAX_ORDER + 1];
    d[N] = 1.0;
    let mut M = SMatrix::<f64, N, N>::identity();
    for k in 1..=N {
        if k > 1 {
            M = A * M;
            for i in 0..N {
                M[(i, i)] += d[N - k + 1];
            }
        }
        b[N - k] = (K * (M * B))[0];
        d[N - k] = -(A * M).trace() / k as f64;
    }
    (d, b)
}

/// Margins straight from a state feedback of order N ≤ MAX_ORDER (no allocation).
fn feedback_margins<const N: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SVector<f64, N>,
    K: &SMatrix<f64, 1, N>,
    sample_period_s: f64,
) -> Margins {
    margins_of(&shifted_feedback(A, B, K), sample_period_s)
}

/// The loop of the optimal controller, broken at β: L(z) = K_a (zI − A_a)⁻¹ B_a.
pub fn lqr_loop(design: &LqrDesign, model: &DiscreteModel) -> LoopTransfer {
    let (A_a, B_a) = augment(model);
    LoopTransfer::state_feedback(&A_a, &B_a, &design.gain, model.period)
        .expect("a converged LQR design has a finite gain on a fourth-order loop")
}

/// The loop of the inverse controller's state feedback, broken at β:
/// L(z) = K (zI − A_d)⁻¹ B_d with K = [`InverseDesign::feedback_gain`].
pub fn inverse_loop(design: &InverseDesign, model: &DiscreteModel) -> LoopTransfer {
    let K = design.feedback_gain(model);
    LoopTransfer::state_feedback(&model.A_d, &model.B_d, &K, model.period)
        .expect("an inverse design has a finite gain on a third-order loop")
}

/// Margins of the optimal controller's loop (see [`lqr_loop`]).
///
/// The design's closed loop is stable (its poles are those of the DARE solution, computed
/// and checked by the solver). Where the Schur–Cohn test on D + N in double precision says
/// otherwise (a pole within about ε‖K‖ of the unit circle, next to a zero crossing), that
/// test cannot resolve the loop: the margins are withheld as
/// [`Unavailable::Unresolved`], with the closed loop stable as the design says.
pub fn of_lqr(design: &LqrDesign, model: &DiscreteModel) -> Margins {
    let (A_a, B_a) = augment(model);
    let m = feedback_margins(&A_a, &B_a, &design.gain, model.period);
    if m.closed_loop_stable {
        return m;
    }
    Margins {
        closed_loop_stable: true,
        ..m.withheld(Unavailable::Unresolved {
            spectral_radius: design.spectral_radius(),
        })
    }
}

/// Margins of the inverse controller's feedback loop (see [`inverse_loop`]).
pub fn of_inverse(design: &InverseDesign, model: &DiscreteModel) -> Margins {
    let K = design.feedback_gain(model);
    feedback_margins(&model.A_d, &model.B_d, &K, model.period)
}

/// [`of_lqr`] with the loop's sampled-data delay margin ([`DelayedLoop::lqr`]), from the
/// continuous plant and the fins the model was made from.
pub fn of_lqr_sampled(
    design: &LqrDesign,
    model: &DiscreteModel,
    plant: &crate::vehicle::YawModel,
    fins: &crate::fin::FinData,
) -> Margins {
    let m = of_lqr(design, model);
    let d = DelayedLoop::lqr(plant, fins, model, design).margin(m.pm_over_crossover_samples);
    m.with_sampled_delay(d.as_ref())
}

/// [`of_inverse`] with the loop's sampled-data delay margin ([`DelayedLoop::inverse`]).
pub fn of_inverse_sampled(
    design: &InverseDesign,
    model: &DiscreteModel,
    plant: &crate::vehicle::YawModel,
    fins: &crate::fin::FinData,
) -> Margins {
    let m = of_inverse(design, model);
    let d = DelayedLoop::inverse(plant, fins, model, design).margin(m.pm_over_crossover_samples);
    m.with_sampled_delay(d.as_ref())
}

/// Stability margins of one loop (frequencies in rad/s, 0 < ω ≤ π/T*; see the module docs
/// for the definitions). `None` where the quantity does not exist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Margins {
    /// Whether the closed loop (gain 1) is stable: every root of D + N inside the unit circle.
    /// The margins presume it.
    pub closed_loop_stable: bool,
    /// Phase margin \[deg\]: wrap(180° + ∠L) at the gain crossover where it is smallest in
    /// magnitude; `None` if |L| never equals 1.
    pub phase_margin_deg: Option<f64>,
    /// The gain crossover of the phase margin \[rad/s\].
    pub gain_crossover_rad_s: Option<f64>,
    /// Lower gain margin: the largest factor below 1 at which a closed-loop pole reaches the
    /// unit circle.
    pub gain_margin_lower: Option<f64>,
    /// Phase crossover of the lower gain margin \[rad/s\].
    pub phase_crossover_lower_rad_s: Option<f64>,
    /// Upper gain margin: the smallest factor above 1 at which a closed-loop pole reaches the
    /// unit circle.
    pub gain_margin_upper: Option<f64>,
    /// Phase crossover of the upper gain margin \[rad/s\].
    pub phase_crossover_upper_rad_s: Option<f64>,
    /// The sampled-data delay margin \[s\]: the smallest actuator delay at which the sampled
    /// loop loses stability, the fin forcing inside the sample included
    /// ([`SampledDelayMargin`]; set by [`Margins::with_sampled_delay`] where the plant is
    /// known). `None` when no delay up to `delay_margin_searched_s` destabilizes the loop, or
    /// when it was not computed (`delay_margin_searched_s` is `None` then).
    #[serde(default)]
    pub delay_margin_s: Option<f64>,
    /// The delays the sampled-data margin searched, 0 to this \[s\]; `None`: not computed
    /// for this loop.
    #[serde(default)]
    pub delay_margin_searched_s: Option<f64>,
    /// Where a closed-loop pole crosses the unit circle at that delay \[rad/s\].
    #[serde(default)]
    pub delay_crossover_rad_s: Option<f64>,
    /// PM/ω_c \[s\]: the smallest ideal delay e^{−jωτ} that puts the loop's frequency
    /// response through −1 (the continuous-loop formula; the sampled loop's own delay margin
    /// is `delay_margin_s`, smaller or larger).
    pub pm_over_crossover_s: Option<f64>,
    /// PM/ω_c in samples, τ/T*.
    pub pm_over_crossover_samples: Option<f64>,
    /// The gain crossover that sets PM/ω_c \[rad/s\].
    pub pm_over_crossover_rad_s: Option<f64>,
    /// Symmetric disk margin α = 1 / max |S − ½| (skew 0).
    pub disk_margin: f64,
    /// Where |S − ½| peaks \[rad/s\].
    pub disk_margin_rad_s: f64,
    /// Gain factors guaranteed by the disk, \[(1 − α/2)/(1 + α/2), (1 + α/2)/(1 − α/2)\]; the
    /// upper end `None` (unbounded) for α ≥ 2.
    pub disk_gain_range: (f64, Option<f64>),
    /// Phase change guaranteed by the disk, 2 atan(α/2) \[deg\].
    pub disk_phase_margin_deg: f64,
    /// max |S|, S = 1/(1 + L).
    pub sensitivity_peak: f64,
    /// Where |S| peaks \[rad/s\].
    pub sensitivity_peak_rad_s: f64,
    /// max |T|, T = L/(1 + L).
    pub complementary_sensitivity_peak: f64,
    /// Where |T| peaks \[rad/s\] (0 when the supremum is the limit ω → 0).
    pub complementary_sensitivity_peak_rad_s: f64,
    /// Set when the margins are withheld (and why); the margins are then `None`, the disk 0
    /// and the peaks `f64::MAX`, so that nothing reads them as a pass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unavailable: Option<Unavailable>,
}

/// The loop's frequency response on a grid, for Bode and Nyquist figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FrequencyResponse {
    /// ω \[rad/s\].
    pub omega_rad_s: Vec<f64>,
    /// Re L(e^{jωT*}).
    pub re: Vec<f64>,
    /// Im L(e^{jωT*}).
    pub im: Vec<f64>,
    /// |L|.
    pub magnitude: Vec<f64>,
    /// ∠L \[deg\], unwrapped along the grid from its first value in (−180°, 180°].
    pub phase_deg: Vec<f64>,
    /// |S| = |1/(1 + L)|.
    pub sensitivity: Vec<f64>,
    /// |T| = |L/(1 + L)|.
    pub complementary_sensitivity: Vec<f64>,
}

/// L, |L|, ∠L, |S| and |T| at each ω \[rad/s\] of `omega`.
pub fn frequency_response(l: &LoopTransfer, omega: &[f64]) -> FrequencyResponse {
    let n = omega.len();
    let mut r = FrequencyResponse {
        omega_rad_s: omega.to_vec(),
        re: Vec::with_capacity(n),
        im: Vec::with_capacity(n),
        magnitude: Vec::with_capacity(n),
        phase_deg: Vec::with_capacity(n),
        sensitivity: Vec::with_capacity(n),
        complementary_sensitivity: Vec::with_capacity(n),
    };
    let mut last: Option<f64> = None;
    for &w in omega {
        let z = Complex::from_polar(1.0, w * l.sample_period_s);
        let (nz, dz) = (
            crate::poly::eval(&l.numerator, z),
            crate::poly::eval(&l.denominator, z),
        );
        let v = nz / dz;
        let mut phase = v.arg().to_degrees();
        if let Some(p) = last {
            phase += 360.0 * ((p - phase) / 360.0).round();
        }
        last = Some(phase);
        r.re.push(v.re);
        r.im.push(v.im);
        r.magnitude.push(v.norm());
        r.phase_deg.push(phase);
        r.sensitivity.push((dz / (dz + nz)).norm());
        r.complementary_sensitivity.push((nz / (dz + nz)).norm());
    }
    r
}

/// `n` frequencies from `lo` to `hi` \[rad/s\], evenly spaced in log ω (both ends included).
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![lo],
        _ => {
            let (a, b) = (lo.ln(), hi.ln());
            (0..n)
                .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp())
                .collect()
        }
    }
}

/// Stability margins of L (see the module docs).
pub fn margins(l: &LoopTransfer) -> Margins {
    margins_of(&l.shifted(), l.sample_period_s)
}

/// Margins from a loop's polynomials in w = z − 1 (see [`Shifted`]). Every quantity on the
/// unit circle is a polynomial in s = 1 − cos θ: with w = e^{jθ} − 1, w w̄ = 2s and
/// w + w̄ = −2s, so w^j w̄^k = (2s)^{min(j,k)} w^{±|j−k|}, Re w^m = R_m(s) and
/// Im w^m = sin θ F_m(s) (both by the recursion m ↦ −2s (· _{m−1} + · _{m−2})).
fn margins_of(p: &Shifted, t: f64) -> Margins {
    let n = p.order;
    let (d, b, cl) = (&p.d[..=n], &p.n[..=n], &p.cl[..=n]);
    let mut dn = [0.0; MAX_ORDER + 1]; // D − N
    for k in 0..=n {
        dn[k] = d[k] - b[k];
    }
    let dn = &dn[..=n];
    let closed_loop_stable = p.stable;

    // |D|², |N|², |D + N|², |D − N|², Re and Im/sin θ of (D + N) D̄, in s.
    let dd = products(d, d).0;
    let bb = products(b, b).0;
    let closed = products(cl, cl).0;
    let diff = products(dn, dn).0;
    let (re_cd, im_cd) = products(cl, d);
    let eval = |w: Complex<f64>| (horner_asc(b, w), horner_asc(d, w), horner_asc(cl, w));

    // Gain crossovers: |N|² − |D|² = |D + N|² − 2 Re (D + N) D̄ = 0 (no |D|² to cancel).
    let mut gain_series = [0.0; CAP];
    for k in 0..=n {
        gain_series[k] = closed[k] - 2.0 * re_cd[k];
    }
    let mut pm: Option<(f64, f64)> = None; // (signed margin [rad], θ)
    let mut dm: Option<(f64, f64)> = None; // (delay [samples], θ)
    let mut roots = [0.0; CAP];
    let count = real_roots(&gain_series[..=n], 0.0, 2.0, &mut roots);
    for &s in &roots[..count] {
        let (w, theta) = at_s(s);
        if theta <= 0.0 {
            continue;
        }
        let (nz, dz, _) = eval(w);
        let phi = wrap(PI + (nz / dz).arg());
        if pm.is_none_or(|(q, _)| phi.abs() < q.abs()) {
            pm = Some((phi, theta));
        }
        let lag = if phi >= 0.0 { phi } else { phi + 2.0 * PI };
        let samples = lag / theta;
        if dm.is_none_or(|(q, _)| samples < q) {
            dm = Some((samples, theta));
        }
    }

    // Phase crossovers: L real and negative, Im N D̄ = Im (D + N) D̄ = 0.
    let mut lower: Option<(f64, f64)> = None; // (factor, θ)
    let mut upper: Option<(f64, f64)> = None;
    let mut consider = |nz: Complex<f64>, dz: Complex<f64>, theta: f64| {
        let v = nz / dz;
        if v.re < 0.0 && v.re.is_finite() {
            let factor = 1.0 / v.norm();
            if factor < 1.0 && lower.is_none_or(|(f, _)| factor > f) {
                lower = Some((factor, theta));
            } else if factor > 1.0 && upper.is_none_or(|(f, _)| factor < f) {
                upper = Some((factor, theta));
            }
        }
    };
    let count = real_roots(&im_cd[..n.max(1)], 0.0, 2.0, &mut roots);
    let end_tol = 1e-12;
    for &s in &roots[..count] {
        if s <= end_tol || s >= 2.0 - end_tol {
            continue; // the ends are taken below
        }
        let (w, theta) = at_s(s);
        let (nz, dz, _) = eval(w);
        consider(nz, dz, theta);
    }
    let scale: f64 = d.iter().map(|c| c.abs()).sum();
    for (s, theta) in [(2.0, PI), (0.0, 0.0)] {
        let (nz, dz, _) = eval(Complex::new(-s, 0.0));
        // At z = 1 only a finite L(1) is a crossover (D(1) = 0 is a pole there).
        if s > 0.0 || dz.norm() > 1e-9 * scale {
            consider(nz, dz, theta);
        }
    }

    // Peaks of ratios P/Q with Q = |D + N|², over 0 ≤ s ≤ 2 (θ increases with s).
    let q = &closed[..=n];
    let mut uncertain = 0.0f64;
    let mut peak =
        |p_series: &[f64], value: &dyn Fn(Complex<f64>, Complex<f64>, Complex<f64>) -> f64| {
            let w = extremum_polynomial(p_series, q);
            let mut r = [0.0; CAP];
            let count = roots_where(&w[..2 * n], 0.0, 2.0, &mut r, true);
            let mut best = (f64::NEG_INFINITY, Complex::new(0.0, 0.0), 0.0);
            for (wz, theta) in r[..count]
                .iter()
                .map(|&s| at_s(s))
                .chain([(Complex::new(0.0, 0.0), 0.0), (Complex::new(-2.0, 0.0), PI)])
            {
                let (nz, dz, cz) = eval(wz);
                let v = value(nz, dz, cz);
                if v > best.0 || v.is_nan() {
                    best = (v, wz, theta);
                }
            }
            // How well D + N is known there: its coefficients' error against its value.
            let (wz, cz) = (best.1, horner_asc(cl, best.1));
            let reach: f64 = (0..=n).map(|k| wz.norm().powi(k as i32)).sum();
            uncertain = uncertain.max(p.coefficient_error * reach / cz.norm());
            (best.0, best.2)
        };
    let s_peak = peak(&dd[..=n], &|_, dz, cz| (dz / cz).norm());
    let t_peak = peak(&bb[..=n], &|nz, _, cz| (nz / cz).norm());
    let disk_peak = peak(&diff[..=n], &|nz, dz, cz| ((dz - nz) / cz).norm() * 0.5);

    let alpha = if closed_loop_stable {
        1.0 / disk_peak.0
    } else {
        0.0
    };
    let half = alpha / 2.0;
    let disk_gain_range = (
        ((1.0 - half) / (1.0 + half)).max(0.0),
        (half < 1.0).then(|| (1.0 + half) / (1.0 - half)),
    );
    let m = Margins {
        closed_loop_stable,
        phase_margin_deg: pm.map(|(p, _)| p.to_degrees()),
        gain_crossover_rad_s: pm.map(|(_, th)| th / t),
        gain_margin_lower: lower.map(|(f, _)| f),
        phase_crossover_lower_rad_s: lower.map(|(_, th)| th / t),
        gain_margin_upper: upper.map(|(f, _)| f),
        phase_crossover_upper_rad_s: upper.map(|(_, th)| th / t),
        delay_margin_s: None,
        delay_margin_searched_s: None,
        delay_crossover_rad_s: None,
        pm_over_crossover_s: dm.map(|(s, _)| s * t),
        pm_over_crossover_samples: dm.map(|(s, _)| s),
        pm_over_crossover_rad_s: dm.map(|(_, th)| th / t),
        disk_margin: alpha,
        disk_margin_rad_s: disk_peak.1 / t,
        disk_gain_range,
        disk_phase_margin_deg: (2.0 * half.atan()).to_degrees(),
        sensitivity_peak: s_peak.0,
        sensitivity_peak_rad_s: s_peak.1 / t,
        complementary_sensitivity_peak: t_peak.0,
        complementary_sensitivity_peak_rad_s: t_peak.1 / t,
        unavailable: None,
    };
    if uncertain > MAX_MARGIN_UNCERTAINTY || !uncertain.is_finite() {
        return m.withheld(Unavailable::Inaccurate {
            relative_error: uncertain,
        });
    }
    m
}

/// Largest relative error bound of |D + N| at a peak for which the margins are reported.
pub const MAX_MARGIN_UNCERTAINTY: f64 = 1e-6;

/// Why a loop's margins are not reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Unavailable {
    /// Where the loop comes closest to −1, the closed-loop polynomial is known only to this
    /// relative error (above [`MAX_MARGIN_UNCERTAINTY`]): the margins would be guesses.
    Inaccurate {
        /// The relative error bound of |1 + L| there.
        relative_error: f64,
    },
    /// The design's closed loop is stable, with this spectral radius, but the closed-loop
    /// polynomial D + N in double precision places a root on or outside the unit circle:
    /// the loop is too close to the circle for the margins' polynomials to resolve it.
    Unresolved {
        /// The design's closed-loop spectral radius.
        spectral_radius: f64,
    },
}

impl std::fmt::Display for Unavailable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unavailable::Inaccurate { relative_error } => write!(
                f,
                "margins unavailable: |1 + L| is known only to {relative_error:.1e} relative where the loop comes closest to −1"
            ),
            Unavailable::Unresolved { spectral_radius } => write!(
                f,
                "margins unavailable: the closed loop's spectral radius is {spectral_radius} (1 − {:.1e}), too close to the unit circle for the loop's polynomials in double precision to resolve",
                1.0 - spectral_radius
            ),
        }
    }
}

impl Margins {
    /// These margins with the loop's sampled-data delay margin (`None`: not computed). Margins
    /// withheld stay withheld: no delay margin either.
    pub fn with_sampled_delay(self, delay: Option<&SampledDelayMargin>) -> Margins {
        match delay.filter(|_| self.unavailable.is_none()) {
            Some(d) => Margins {
                delay_margin_s: d.delay_s,
                delay_margin_searched_s: Some(d.searched_s),
                delay_crossover_rad_s: d.crossover_rad_s,
                ..self
            },
            None => Margins {
                delay_margin_s: None,
                delay_margin_searched_s: None,
                delay_crossover_rad_s: None,
                ..self
            },
        }
    }

    /// The margins withheld: none of the margins, a disk of 0 and unbounded peaks, so that no
    /// check passes on them; the stability flag (from the closed loop itself) is kept.
    fn withheld(self, why: Unavailable) -> Margins {
        Margins {
            phase_margin_deg: None,
            gain_crossover_rad_s: None,
            gain_margin_lower: None,
            phase_crossover_lower_rad_s: None,
            gain_margin_upper: None,
            phase_crossover_upper_rad_s: None,
            delay_margin_s: None,
            delay_margin_searched_s: None,
            delay_crossover_rad_s: None,
            pm_over_crossover_s: None,
            pm_over_crossover_samples: None,
            pm_over_crossover_rad_s: None,
            disk_margin: 0.0,
            disk_gain_range: (1.0, Some(1.0)),
            disk_phase_margin_deg: 0.0,
            sensitivity_peak: f64::MAX,
            complementary_sensitivity_peak: f64::MAX,
            unavailable: Some(why),
            ..self
        }
    }
}

/// Angle wrapped into (−π, π].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}
