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
//! Everything is computed from N and D, exactly, not read off a frequency grid. On the unit
//! circle every quantity needed is a polynomial in x = cos ω T*: with P(z) real,
//! |P(e^{jθ})|² = Σ c_k cos kθ = Σ c_k T_k(x) (Chebyshev), and Im N(e^{jθ}) D(e^{−jθ}) =
//! Σ s_k sin kθ = sin θ Σ s_k U_{k−1}(x). Real roots in \[−1, 1\] are isolated exactly (the
//! real roots of p lie one per monotone interval between consecutive real roots of p′,
//! recursively) and refined by safeguarded Newton steps to machine precision in x; the
//! crossover frequencies then take one Newton step in θ on the trigonometric form, which
//! removes the loss of precision of acos near θ = 0 and π.
//!
//! - **Gain crossovers** |L| = 1: roots of |N|² − |D|². The **phase margin** is the one of
//!   smallest magnitude, wrap(180° + ∠L) in (−180°, 180°], over all crossovers (MATLAB
//!   `margin`, python-control `stability_margins`); a rotation of L by that angle puts a
//!   closed-loop pole on the unit circle.
//! - **Phase crossovers** L real and negative: roots of Σ s_k U_{k−1}(x) with Re L < 0, and
//!   the ends ω = π/T* (where L is always real) and ω = 0 when L(1) is finite (a pole crossing
//!   at z = 1). At each, the gain factor g = 1/|L| puts a closed-loop pole on the circle, and
//!   no pole crosses the circle between two such factors, since the roots of D + gN move
//!   continuously and reach |z| = 1 only where L = −1/g. So, for a loop stable at g = 1, the
//!   stable gains form the interval (**lower**, **upper**) of the nearest factors below and
//!   above 1. `None` where none exists (the loop here is open-loop unstable, so reducing the
//!   gain destabilizes: a lower margin exists whenever a root must cross to reach the stable
//!   closed loop).
//! - **Delay margin**: a delay of τ multiplies L(e^{jωT*}) by e^{−jωτ}. At each gain
//!   crossover ω_c the lag that reaches −1 is φ = wrap(180° + ∠L), or φ + 360° if φ < 0; the
//!   margin is min φ/ω_c, in seconds and in samples (τ/T*). For a whole number of samples
//!   τ = mT*, e^{−jωτ} = z^{−m} exactly, and the margin is exact for the sampled loop: the loop
//!   with m samples of delay is stable for m below the margin, and a loop whose margin is a
//!   whole number m of samples has a closed-loop pole on the circle at z = e^{jω_c T*} with
//!   z^{−m} in the loop. For a fractional part it is the ideal (band-limited) fractional
//!   delay of the sampled loop, as in MATLAB `allmargin` for discrete systems. It is *not* the
//!   physical shift of the bias switching inside the fin stroke: that changes the input map
//!   (B_d splits into the parts before and after the switch, which depend on the fin forcing
//!   inside the sample and cannot be found from the discrete model alone).
//! - **Disk margin**, symmetric (skew σ = 0, as python-control `disk_margins` and MATLAB
//!   `diskmargin`): α = 1 / max_ω |S − ½| = 1 / max |D − N| / (2|D + N|). The loop stays stable
//!   for every simultaneous gain and phase change in the disk, so for gains in
//!   \[(1 − α/2)/(1 + α/2), (1 + α/2)/(1 − α/2)\] (the upper end infinite for α ≥ 2) and
//!   phases within ±2 atan(α/2).
//! - **Peaks** of |S| = |D/(D + N)| and |T| = |N/(D + N)| over 0 ≤ ω ≤ π/T*: extrema of a ratio
//!   of polynomials in x, at the roots of P′Q − PQ′ and at the ends. The peak frequency is 0
//!   when the supremum is the limit ω → 0 (|T| → 1 and |S − ½| → ½ with an integrator).
//!
//! Evaluated from the polynomials, L loses digits near a pole on the unit circle: next to
//! the double pole at z = 1 of the augmented loop (the heading integrates the yaw rate, x_I
//! the heading error) its relative error grows like ε/(ωT*)², about 10⁻⁹ at ω = 10⁻³ rad/s
//! for T* = 0.5 s. The margins lie far from there.
//!
//! Every margin presumes the closed loop is stable at gain 1; `closed_loop_stable` (the
//! Schur–Cohn test on D + N) says whether it is. For an unstable closed loop the disk margin
//! is 0.
#![allow(non_snake_case)]

use std::f64::consts::PI;

use nalgebra::{Complex, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::control::inverse::InverseDesign;
use crate::control::lqr::{LqrDesign, augment};
use crate::discretize::DiscreteModel;
use crate::error::{Error, Result, check_positive};

/// Largest loop order handled (states of the loop): room for the output-feedback loop of
/// [`crate::control::lqg`] (plant, estimator and integral state: 7).
pub const MAX_ORDER: usize = 7;

/// Room for polynomials in x = cos θ: products of two degree-MAX_ORDER polynomials.
const CAP: usize = 2 * MAX_ORDER + 1;

/// A sampled loop transfer L(z) = N(z)/D(z) with its sample period.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopTransfer {
    numerator: Vec<f64>,
    denominator: Vec<f64>,
    sample_period_s: f64,
}

impl LoopTransfer {
    /// L = N/D from descending coefficients: D monic after scaling, deg N ≤ deg D ≤
    /// [`MAX_ORDER`], all finite, T* > 0.
    pub fn new(numerator: &[f64], denominator: &[f64], sample_period_s: f64) -> Result<Self> {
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
        let mut c = self.denominator.clone();
        let off = c.len() - self.numerator.len();
        for (i, n) in self.numerator.iter().enumerate() {
            c[off + i] += n;
        }
        c
    }

    /// Coefficients ascending, padded to MAX_ORDER + 1: (D, N).
    fn ascending(&self) -> ([f64; MAX_ORDER + 1], [f64; MAX_ORDER + 1]) {
        let mut d = [0.0; MAX_ORDER + 1];
        let mut b = [0.0; MAX_ORDER + 1];
        for (i, c) in self.denominator.iter().rev().enumerate() {
            d[i] = *c;
        }
        for (i, c) in self.numerator.iter().rev().enumerate() {
            b[i] = *c;
        }
        (d, b)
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
    let (d, b) = feedback_coefficients(A, B, K);
    margins_of(&d, &b, N, sample_period_s)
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
pub fn of_lqr(design: &LqrDesign, model: &DiscreteModel) -> Margins {
    let (A_a, B_a) = augment(model);
    feedback_margins(&A_a, &B_a, &design.gain, model.period)
}

/// Margins of the inverse controller's feedback loop (see [`inverse_loop`]).
pub fn of_inverse(design: &InverseDesign, model: &DiscreteModel) -> Margins {
    let K = design.feedback_gain(model);
    feedback_margins(&model.A_d, &model.B_d, &K, model.period)
}

/// Stability margins of one loop (frequencies in rad/s, 0 < ω ≤ π/T*; see the module docs
/// for the definitions). `None` where the quantity does not exist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// Delay margin \[s\]: the smallest input delay e^{−jωτ} that puts L through −1.
    pub delay_margin_s: Option<f64>,
    /// Delay margin in samples, τ/T*.
    pub delay_margin_samples: Option<f64>,
    /// The gain crossover that sets the delay margin \[rad/s\].
    pub delay_crossover_rad_s: Option<f64>,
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
}

/// The loop's frequency response on a grid, for Bode and Nyquist figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    let (d, b) = l.ascending();
    margins_of(&d, &b, l.order(), l.sample_period_s)
}

/// The point e^{jθ} with cos θ = x (0 ≤ θ ≤ π), without trigonometric calls: sin θ =
/// √((1 − x)(1 + x)), and θ = atan2(sin θ, x) only where a frequency is reported.
fn on_circle(x: f64) -> Complex<f64> {
    let x = x.clamp(-1.0, 1.0);
    Complex::new(x, ((1.0 - x) * (1.0 + x)).sqrt())
}

/// Margins from ascending coefficients of D (monic, degree n) and N (degree ≤ n).
fn margins_of(d: &[f64; MAX_ORDER + 1], b: &[f64; MAX_ORDER + 1], n: usize, t: f64) -> Margins {
    let (d, b) = (&d[..=n], &b[..=n]);

    // Cosine and sine series on the unit circle (index k multiplies cos kθ or sin kθ).
    let dd = correlate(d, d).0;
    let bb = correlate(b, b).0;
    let (re_bd, im_bd) = correlate(b, d);
    let mut gain_series = [0.0; MAX_ORDER + 1];
    let mut closed = [0.0; MAX_ORDER + 1]; // |D + N|²
    let mut diff = [0.0; MAX_ORDER + 1]; // |D − N|²
    let mut cl = [0.0; MAX_ORDER + 1];
    for k in 0..=n {
        gain_series[k] = bb[k] - dd[k];
        closed[k] = dd[k] + bb[k] + 2.0 * re_bd[k];
        diff[k] = dd[k] + bb[k] - 2.0 * re_bd[k];
        cl[k] = d[k] + b[k];
    }
    let closed_loop_stable = schur_stable(&cl[..=n]);

    let eval = |z: Complex<f64>| (horner_asc(b, z), horner_asc(d, z));
    // Near θ = 0 and π, x = cos θ fixes θ poorly: one Newton step in θ restores it.
    let refine = |x: f64, polish: &dyn Fn(f64) -> f64| {
        let z = on_circle(x);
        if z.im > 0.1 {
            (z, z.im.atan2(z.re))
        } else {
            let theta = polish(z.im.atan2(z.re));
            (Complex::from_polar(1.0, theta), theta)
        }
    };

    // Gain crossovers: |N|² − |D|² = 0.
    let mut pm: Option<(f64, f64)> = None; // (signed margin [rad], θ)
    let mut dm: Option<(f64, f64)> = None; // (delay [samples], θ)
    let mut roots = [0.0; CAP];
    let g = cos_to_x(&gain_series[..=n]);
    let count = real_roots(&g[..=n], -1.0, 1.0, &mut roots);
    for &x in &roots[..count] {
        let (z, theta) = refine(x, &|th| polish_cos(&gain_series[..=n], th));
        if theta <= 0.0 {
            continue;
        }
        let (nz, dz) = eval(z);
        let phi = wrap(PI + (nz / dz).arg());
        if pm.is_none_or(|(p, _)| phi.abs() < p.abs()) {
            pm = Some((phi, theta));
        }
        let lag = if phi >= 0.0 { phi } else { phi + 2.0 * PI };
        let samples = lag / theta;
        if dm.is_none_or(|(s, _)| samples < s) {
            dm = Some((samples, theta));
        }
    }

    // Phase crossovers: L real and negative.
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
    let u = sin_to_x(&im_bd[..=n]);
    let count = real_roots(&u[..n], -1.0, 1.0, &mut roots);
    let end_tol = 1e-12;
    for &x in &roots[..count] {
        if x.abs() >= 1.0 - end_tol {
            continue; // the ends are taken below
        }
        let (z, theta) = refine(x, &|th| polish_sin(&im_bd[..=n], th));
        let (nz, dz) = eval(z);
        consider(nz, dz, theta);
    }
    let scale: f64 = d.iter().map(|c| c.abs()).sum();
    for (x, theta) in [(-1.0, PI), (1.0, 0.0)] {
        let (nz, dz) = eval(Complex::new(x, 0.0));
        // At z = 1 only a finite L(1) is a crossover (D(1) = 0 is a pole there).
        if x < 0.0 || dz.norm() > 1e-9 * scale {
            consider(nz, dz, theta);
        }
    }

    // Peaks of ratios P/Q with Q = |D + N|², over 0 ≤ θ ≤ π.
    let q = cos_to_x(&closed[..=n]);
    let peak = |p_series: &[f64], value: &dyn Fn(Complex<f64>, Complex<f64>) -> f64| {
        let p = cos_to_x(p_series);
        let w = extremum_polynomial(&p[..=n], &q[..=n]);
        let mut r = [0.0; CAP];
        let count = roots_where(&w[..2 * n], -1.0, 1.0, &mut r, true);
        let mut best = (f64::NEG_INFINITY, Complex::new(1.0, 0.0));
        for z in r[..count]
            .iter()
            .map(|&x| on_circle(x))
            .chain([Complex::new(1.0, 0.0), Complex::new(-1.0, 0.0)])
        {
            let (nz, dz) = eval(z);
            let v = value(nz, dz);
            if v > best.0 || v.is_nan() {
                best = (v, z);
            }
        }
        (best.0, best.1.im.atan2(best.1.re))
    };
    let s_peak = peak(&dd[..=n], &|nz, dz| (dz / (dz + nz)).norm());
    let t_peak = peak(&bb[..=n], &|nz, dz| (nz / (dz + nz)).norm());
    let disk_peak = peak(&diff[..=n], &|nz, dz| ((dz - nz) / (dz + nz)).norm() * 0.5);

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
    Margins {
        closed_loop_stable,
        phase_margin_deg: pm.map(|(p, _)| p.to_degrees()),
        gain_crossover_rad_s: pm.map(|(_, th)| th / t),
        gain_margin_lower: lower.map(|(f, _)| f),
        phase_crossover_lower_rad_s: lower.map(|(_, th)| th / t),
        gain_margin_upper: upper.map(|(f, _)| f),
        phase_crossover_upper_rad_s: upper.map(|(_, th)| th / t),
        delay_margin_s: dm.map(|(s, _)| s * t),
        delay_margin_samples: dm.map(|(s, _)| s),
        delay_crossover_rad_s: dm.map(|(_, th)| th / t),
        disk_margin: alpha,
        disk_margin_rad_s: disk_peak.1 / t,
        disk_gain_range,
        disk_phase_margin_deg: (2.0 * half.atan()).to_degrees(),
        sensitivity_peak: s_peak.0,
        sensitivity_peak_rad_s: s_peak.1 / t,
        complementary_sensitivity_peak: t_peak.0,
        complementary_sensitivity_peak_rad_s: t_peak.1 / t,
    }
}

/// Angle wrapped into (−π, π].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}

/// P(z) at z, ascending coefficients.
fn horner_asc(p: &[f64], z: Complex<f64>) -> Complex<f64> {
    p.iter()
        .rev()
        .fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
}

/// For ascending p, q: P(e^{jθ}) Q(e^{−jθ}) = Σ c_k cos kθ + j Σ s_k sin kθ.
fn correlate(p: &[f64], q: &[f64]) -> ([f64; MAX_ORDER + 1], [f64; MAX_ORDER + 1]) {
    let n = p.len();
    let mut c = [0.0; MAX_ORDER + 1];
    let mut s = [0.0; MAX_ORDER + 1];
    for i in 0..n {
        c[0] += p[i] * q[i];
    }
    for k in 1..n {
        let (mut fwd, mut back) = (0.0, 0.0);
        for i in 0..n - k {
            fwd += p[i + k] * q[i];
            back += p[i] * q[i + k];
        }
        c[k] = fwd + back;
        s[k] = fwd - back;
    }
    (c, s)
}

/// Monomial coefficients (ascending in x) of the Chebyshev polynomials T_k (first kind) and
/// U_k (second kind), k ≤ MAX_ORDER.
const fn chebyshev(second: bool) -> [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] {
    let mut t = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    t[0][0] = 1.0;
    if second {
        t[1][1] = 2.0;
    } else {
        t[1][1] = 1.0;
    }
    let mut k = 2;
    while k <= MAX_ORDER {
        let mut i = 0;
        while i <= MAX_ORDER {
            let up = if i > 0 { 2.0 * t[k - 1][i - 1] } else { 0.0 };
            t[k][i] = up - t[k - 2][i];
            i += 1;
        }
        k += 1;
    }
    t
}

const CHEB_T: [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] = chebyshev(false);
const CHEB_U: [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] = chebyshev(true);

/// Σ c_k cos kθ as a polynomial in x = cos θ (ascending).
fn cos_to_x(c: &[f64]) -> [f64; CAP] {
    let mut out = [0.0; CAP];
    for (k, ck) in c.iter().enumerate() {
        for i in 0..=k {
            out[i] += ck * CHEB_T[k][i];
        }
    }
    out
}

/// Σ_{k≥1} s_k sin kθ / sin θ as a polynomial in x = cos θ (ascending).
fn sin_to_x(s: &[f64]) -> [f64; CAP] {
    let mut out = [0.0; CAP];
    for (k, sk) in s.iter().enumerate().skip(1) {
        for i in 0..k {
            out[i] += sk * CHEB_U[k - 1][i];
        }
    }
    out
}

/// P′Q − PQ′ (ascending), whose roots are the extrema of P/Q.
fn extremum_polynomial(p: &[f64], q: &[f64]) -> [f64; CAP] {
    let mut w = [0.0; CAP];
    for i in 0..p.len() {
        for j in 0..q.len() {
            // d/dx (x^i) x^j − x^i d/dx (x^j) = (i − j) x^{i+j−1}
            if i != j {
                w[i + j - 1] += (i as f64 - j as f64) * p[i] * q[j];
            }
        }
    }
    w
}

/// One Newton step in θ on f(θ) = Σ c_k cos kθ from θ₀ (kept only if it is a small step).
fn polish_cos(c: &[f64], theta: f64) -> f64 {
    let (mut f, mut df) = (0.0, 0.0);
    for (k, ck) in c.iter().enumerate() {
        let kt = k as f64 * theta;
        f += ck * kt.cos();
        df -= k as f64 * ck * kt.sin();
    }
    newton_step(theta, f, df)
}

/// One Newton step in θ on g(θ) = Σ s_k sin kθ from θ₀ (kept only if it is a small step).
fn polish_sin(s: &[f64], theta: f64) -> f64 {
    let (mut f, mut df) = (0.0, 0.0);
    for (k, sk) in s.iter().enumerate() {
        let kt = k as f64 * theta;
        f += sk * kt.sin();
        df += k as f64 * sk * kt.cos();
    }
    newton_step(theta, f, df)
}

fn newton_step(theta: f64, f: f64, df: f64) -> f64 {
    let step = f / df;
    if step.is_finite() && step.abs() < 1e-6 {
        (theta - step).clamp(0.0, PI)
    } else {
        theta
    }
}

/// p(x) and p′(x), ascending coefficients.
fn eval_with_derivative(p: &[f64], x: f64) -> (f64, f64) {
    let (mut f, mut df) = (0.0, 0.0);
    for &c in p.iter().rev() {
        df = df * x + f;
        f = f * x + c;
    }
    (f, df)
}

/// The real roots of p (ascending coefficients) in \[lo, hi\], ascending, into `out`; returns
/// how many. Each lies in an interval between consecutive roots of p′ where p is monotone, so
/// a sign change brackets exactly one; it is refined by Newton steps kept inside the bracket
/// (bisection otherwise). A root where p touches zero without changing sign (even
/// multiplicity) is found only if p vanishes exactly there.
fn real_roots(p: &[f64], lo: f64, hi: f64, out: &mut [f64; CAP]) -> usize {
    roots_where(p, lo, hi, out, false)
}

/// As [`real_roots`]; with `falling`, only the roots where p changes from positive to
/// negative as x increases (the maxima in x of a ratio whose derivative's numerator is p).
fn roots_where(p: &[f64], lo: f64, hi: f64, out: &mut [f64; CAP], falling: bool) -> usize {
    let scale = p.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return 0;
    }
    let mut len = p.len();
    while len > 0 && p[len - 1].abs() <= 1e-14 * scale {
        len -= 1;
    }
    let p = &p[..len];
    match len {
        0 | 1 => 0,
        2 => {
            let x = -p[0] / p[1];
            if (lo..=hi).contains(&x) && !(falling && p[1] > 0.0) {
                out[0] = x;
                1
            } else {
                0
            }
        }
        3 if !falling => {
            // c₀ + c₁x + c₂x²: the cancellation-free quadratic formula.
            let (c0, c1, c2) = (p[0], p[1], p[2]);
            let disc = c1 * c1 - 4.0 * c2 * c0;
            if disc < 0.0 {
                return 0;
            }
            let q = -0.5 * (c1 + disc.sqrt().copysign(c1));
            let (mut r1, mut r2) = (q / c2, if q != 0.0 { c0 / q } else { q / c2 });
            if r1 > r2 {
                std::mem::swap(&mut r1, &mut r2);
            }
            let mut count = 0;
            for r in [r1, r2] {
                if (lo..=hi).contains(&r) && (count == 0 || r > out[0]) {
                    out[count] = r;
                    count += 1;
                }
            }
            count
        }
        _ => {
            let mut dp = [0.0; CAP];
            for i in 1..len {
                dp[i - 1] = i as f64 * p[i];
            }
            let mut crit = [0.0; CAP];
            let m = real_roots(&dp[..len - 1], lo, hi, &mut crit);
            let mut count = 0;
            let mut push = |x: f64, count: &mut usize| {
                if *count == 0 || x > out[*count - 1] {
                    out[*count] = x;
                    *count += 1;
                }
            };
            let (mut a, mut fa) = (lo, eval_with_derivative(p, lo).0);
            for &bnd in crit[..m].iter().chain(std::iter::once(&hi)) {
                let fb = eval_with_derivative(p, bnd).0;
                if fa == 0.0 {
                    if !falling {
                        push(a, &mut count);
                    }
                } else if fa * fb < 0.0 && !(falling && fa < 0.0) {
                    push(bracketed_root(p, a, bnd, fa, fb), &mut count);
                }
                a = bnd;
                fa = fb;
            }
            if fa == 0.0 && !falling {
                push(hi, &mut count);
            }
            count
        }
    }
}

/// The root of p in (a, b), where p(a) = fa and p(b) = fb have opposite signs: Newton steps
/// from the regula-falsi point, kept inside the shrinking bracket (bisection otherwise).
fn bracketed_root(p: &[f64], mut a: f64, mut b: f64, fa: f64, fb: f64) -> f64 {
    let neg_at_a = fa < 0.0;
    let mut x = a - fa * (b - a) / (fb - fa);
    if !(x > a && x < b) {
        x = 0.5 * (a + b);
    }
    for _ in 0..100 {
        let (f, df) = eval_with_derivative(p, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == neg_at_a {
            a = x;
        } else {
            b = x;
        }
        let mut next = x - f / df;
        if !(next > a && next < b) {
            next = 0.5 * (a + b);
        }
        if (next - x).abs() <= 2.0 * f64::EPSILON * x.abs().max(1e-3) || b - a <= f64::EPSILON {
            return next;
        }
        x = next;
    }
    x
}

/// Schur–Cohn test: every root of the real polynomial (ascending coefficients) strictly
/// inside the unit circle. Each step replaces p by (p_n p(z) − p₀ p̃(z))/z, p̃ the reversed
/// polynomial, which keeps the roots inside iff |p₀| < |p_n|.
fn schur_stable(p: &[f64]) -> bool {
    let mut a = [0.0; MAX_ORDER + 1];
    let mut len = p.len();
    a[..len].copy_from_slice(p);
    while len > 1 {
        let (lead, c0) = (a[len - 1], a[0]);
        if c0.abs() >= lead.abs() || c0.is_nan() {
            return false;
        }
        let mut next = [0.0; MAX_ORDER + 1];
        for i in 1..len {
            next[i - 1] = lead * a[i] - c0 * a[len - 1 - i];
        }
        len -= 1;
        let s = next[..len].iter().fold(0.0f64, |m, c| m.max(c.abs()));
        if s == 0.0 || !s.is_finite() {
            return false;
        }
        for (i, c) in next[..len].iter().enumerate() {
            a[i] = c / s;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chebyshev_tables() {
        // T_3 = 4x³ − 3x, U_3 = 8x³ − 4x.
        assert_eq!(&CHEB_T[3][..4], &[0.0, -3.0, 0.0, 4.0]);
        assert_eq!(&CHEB_U[3][..4], &[0.0, -4.0, 0.0, 8.0]);
    }

    #[test]
    fn real_roots_of_a_product() {
        // (x − 0.3)(x + 0.7)(x − 0.9)(x² + 1): three real roots in [−1, 1].
        let r = [
            Complex::new(0.3, 0.0),
            Complex::new(-0.7, 0.0),
            Complex::new(0.9, 0.0),
            Complex::new(0.0, 1.0),
            Complex::new(0.0, -1.0),
        ];
        let mut desc = crate::poly::from_roots(&r);
        desc.reverse();
        let mut out = [0.0; CAP];
        let n = real_roots(&desc, -1.0, 1.0, &mut out);
        assert_eq!(n, 3);
        for (x, want) in out[..3].iter().zip([-0.7, 0.3, 0.9]) {
            assert!((x - want).abs() < 1e-15, "{x} vs {want}");
        }
    }

    #[test]
    fn schur_cohn_agrees_with_roots() {
        assert!(schur_stable(&[0.25, -1.0, 1.0])); // (z − ½)²
        assert!(!schur_stable(&[-1.1, 1.0])); // z − 1.1
        assert!(!schur_stable(&[1.0, 0.0, 1.0])); // z² + 1: on the circle
        assert!(
            schur_stable(&[0.5, 0.2, 0.1, 1.0]) == {
                let r = crate::poly::roots(&[1.0, 0.1, 0.2, 0.5]);
                r.iter().all(|z| z.norm() < 1.0)
            }
        );
    }
}
