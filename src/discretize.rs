//! Exact discretization with the periodic fin forcing (paper Eqs. 10–13).
//!
//! β is held over T* = n_s/f (n_s whole fin periods):
//!
//! ```text
//! x[k+1] = A_d x[k] + B_d β_k + d,   A_d = e^{A T*}
//! B_d = ∫₀^{T*} e^{A(T*−s)} B0 P_b φ(s) ds,   d = the same with P_c
//! ```
//!
//! φ obeys φ̇ = Ω φ, so every integral is a block of a matrix exponential (Van Loan):
//! `exp([[A, G], [0, H]] τ) = [[e^{Aτ}, ∫₀^τ e^{A(τ−s)} G e^{Hs} ds], [0, e^{Hτ}]]`.
//!
//! The fast route works one harmonic at a time over one fin period T_f, which gives
//! L_j = ∫₀^{T_f} e^{A(T_f−s)} b_j φ(s)ᵀ ds for the two columns b_j of B0: the constant term
//! and Φ from one 5×5 block exponential, each harmonic from the exact resolvent formula
//! (with a 7×7 block exponential near a resonance; see `harmonic_response`). B_d and d are then affine in d_cg, and n_s periods follow from powers of the
//! one-period map Φ = e^{A T_f}, because φ is T_f-periodic:
//! `A_d = Φ^{n_s}`, `B_d = (Σ_{m<n_s} Φ^m) B_d⁽¹⁾`.
//! [`discretize_direct`] is the plain route, one exponential over T*, kept as a cross-check.
#![allow(non_snake_case)]

use std::f64::consts::PI;

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};
use serde::Serialize;

use crate::error::{Error, Result, check_finite, check_positive};
use crate::expm::{expm, expm_dyn};
use crate::fin::{FinData, PairCoefficients};
use crate::vehicle::YawModel;

/// The discrete-time design model x\[k+1\] = A_d x\[k\] + B_d β_k + d.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiscreteModel {
    /// Fin frequency f \[Hz\].
    pub freq: f64,
    /// Fin periods per sample, n_s.
    pub n_s: u32,
    /// Fin position d_cg \[m\].
    pub d_cg: f64,
    /// Sample period T* = n_s / f \[s\].
    pub period: f64,
    /// A_d = e^{A T*}.
    pub A_d: Matrix3<f64>,
    /// Input vector B_d (per radian of bias).
    pub B_d: Vector3<f64>,
    /// Drift d from the zero-bias fin forcing.
    pub d: Vector3<f64>,
}

/// `operating_point(&self) -> OperatingPoint` for types with `freq`, `n_s` and `d_cg`
/// fields (a design spec, a study's case, a discrete model).
macro_rules! has_operating_point {
    ($($t:ty),+ $(,)?) => {
        $(impl $t {
            /// Its design point (f, n_s, d_cg).
            pub fn operating_point(&self) -> $crate::discretize::OperatingPoint {
                $crate::discretize::OperatingPoint {
                    freq: self.freq,
                    n_s: self.n_s,
                    d_cg: self.d_cg,
                }
            }
        })+
    };
}
pub(crate) use has_operating_point;

has_operating_point!(DiscreteModel);

/// A vector affine in d_cg: `base + d_cg · slope`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AffineInDcg {
    /// Value at d_cg = 0.
    pub base: Vector3<f64>,
    /// Derivative with respect to d_cg.
    pub slope: Vector3<f64>,
}

impl AffineInDcg {
    /// Value at `d_cg`.
    pub fn at(&self, d_cg: f64) -> Vector3<f64> {
        self.base + self.slope * d_cg
    }
}

/// The exact response over one fin period, for a vehicle, fin data and frequency; independent
/// of d_cg and n_s, so a sweep computes it once per frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeriodMap {
    /// Fin frequency f \[Hz\].
    pub freq: f64,
    /// Φ = e^{A T_f}, T_f = 1/f.
    pub Phi: Matrix3<f64>,
    /// One-period B_d as a function of d_cg.
    pub B: AffineInDcg,
    /// One-period d as a function of d_cg.
    pub d: AffineInDcg,
}

/// Powers of the one-period map for n_s periods: A_d = Φ^{n_s}, S = Σ_{m<n_s} Φ^m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultiPeriod {
    /// n_s.
    pub n_s: u32,
    /// Φ^{n_s}.
    pub A_d: Matrix3<f64>,
    /// Σ_{m<n_s} Φ^m.
    pub S: Matrix3<f64>,
}

pub use crate::sizing::MAX_DCG;

pub use crate::sizing::MAX_GROWTH;

/// One design point of the discrete model: fin frequency f, sampling multiple n_s (β is held
/// over T* = n_s/f) and fin position d_cg — the triple every discretization, simulation and
/// robustness run starts from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OperatingPoint {
    /// Fin frequency f \[Hz\].
    pub freq: f64,
    /// Fin periods per sample, n_s ≥ 1.
    pub n_s: u32,
    /// Fin position d_cg \[m\] (positive: fins forward of the centre of gravity).
    pub d_cg: f64,
}

impl OperatingPoint {
    /// A checked design point ([`OperatingPoint::validate`]).
    pub fn new(freq: f64, n_s: u32, d_cg: f64) -> Result<Self> {
        let p = OperatingPoint { freq, n_s, d_cg };
        p.validate()?;
        Ok(p)
    }

    /// Checks the point against the model's limits: f within [`crate::sizing::MAX_FREQ_HZ`],
    /// n_s ≥ 1, |d_cg| ≤ [`MAX_DCG`]; the fields are named `freq`, `n_s` and `d_cg`.
    pub fn validate(&self) -> Result<()> {
        crate::sizing::freq("freq", self.freq)?;
        if self.n_s == 0 {
            return Err(Error::invalid(
                "n_s",
                self.n_s,
                "must be a whole number ≥ 1",
            ));
        }
        check_finite("d_cg", self.d_cg)?;
        if self.d_cg.abs() > MAX_DCG {
            return Err(Error::invalid(
                "d_cg",
                crate::error::format_value(self.d_cg),
                format!("must lie within ±{MAX_DCG} m"),
            ));
        }
        Ok(())
    }

    /// The sample period T* = n_s/f \[s\].
    pub fn sample_period(&self) -> f64 {
        self.n_s as f64 / self.freq
    }
}

/// Rejects a transition matrix that overflowed or grew past [`MAX_GROWTH`], naming `field`.
fn check_growth(field: &str, value: impl ToString, span_s: f64, m: &Matrix3<f64>) -> Result<()> {
    let growth = m.norm();
    if !growth.is_finite() {
        return Err(Error::invalid(
            field,
            value,
            format!(
                "e^(A·{span_s:.6e} s) overflows: the unstable vehicle mode grows past double range"
            ),
        ));
    }
    if growth > MAX_GROWTH {
        return Err(Error::invalid(
            field,
            value,
            format!(
                "‖e^(A·{span_s:.6e} s)‖ = {growth:.3e} exceeds {MAX_GROWTH:e}: rounding swamps the poles and zeros near the unit circle"
            ),
        ));
    }
    Ok(())
}

impl PeriodMap {
    /// Computes the one-period map exactly.
    pub fn new(model: &YawModel, fins: &FinData, freq: f64) -> Result<Self> {
        crate::sizing::freq("freq", freq)?;
        fins.validate()?;
        let tf = 1.0 / freq;
        let omega = 2.0 * PI * freq;
        let (A, B0) = (model.A, model.B0);
        let n = fins.harmonics();

        // Constant term: exp([[A, B0], [0, 0]] T_f).
        let mut m0 = SMatrix::<f64, 5, 5>::zeros();
        m0.fixed_view_mut::<3, 3>(0, 0).copy_from(&A);
        m0.fixed_view_mut::<3, 2>(0, 3).copy_from(&B0);
        let e0 = expm(&(m0 * tf)).ok_or_else(|| {
            Error::invalid(
                "freq",
                freq,
                format!(
                    "e^(A·{tf:.6e} s) overflows: the unstable vehicle mode grows past double range"
                ),
            )
        })?;
        let Phi: Matrix3<f64> = e0.fixed_view::<3, 3>(0, 0).into_owned();
        check_growth("freq", freq, tf, &Phi)?;

        // L[j] column h: ∫ e^{A(T_f−s)} b_j φ_h(s) ds.
        let mut l1 = vec![Vector3::zeros(); 2 * n + 1];
        let mut l2 = vec![Vector3::zeros(); 2 * n + 1];
        l1[0] = e0.fixed_view::<3, 1>(0, 3).into_owned();
        l2[0] = e0.fixed_view::<3, 1>(0, 4).into_owned();

        for h in 1..=n {
            let w = h as f64 * omega;
            let [(s1, c1), (s2, c2)] = harmonic_response(model, &Phi, w, tf)
                .ok_or_else(|| Error::invalid("freq", freq, "matrix exponential not finite"))?;
            (l1[2 * h - 1], l1[2 * h], l2[2 * h - 1], l2[2 * h]) = (s1, c1, s2, c2);
        }
        let dot = |l: &[Vector3<f64>], w: &[f64]| -> Vector3<f64> {
            l.iter().zip(w).map(|(l, w)| l * *w).sum()
        };
        // B_d = 2 L1 f_b + 2 L2 (d_cg f_b + m_b); d likewise with f_c, m_c.
        let B = AffineInDcg {
            base: 2.0 * (dot(&l1, &fins.f_b) + dot(&l2, &fins.m_b)),
            slope: 2.0 * dot(&l2, &fins.f_b),
        };
        let d = AffineInDcg {
            base: 2.0 * (dot(&l1, &fins.f_c) + dot(&l2, &fins.m_c)),
            slope: 2.0 * dot(&l2, &fins.f_c),
        };
        let all = B.base.iter().chain(&B.slope).chain(&d.base).chain(&d.slope);
        if !all.into_iter().all(|x| x.is_finite()) {
            return Err(Error::invalid(
                "freq",
                freq,
                "the one-period input integrals are not finite",
            ));
        }
        Ok(PeriodMap { freq, Phi, B, d })
    }

    /// Φ^{n_s} and Σ_{m<n_s} Φ^m, by binary powering (O(log n_s) products).
    pub fn multi(&self, n_s: u32) -> MultiPeriod {
        // Doubling: (P_{2k}, S_{2k}) = (P_k², S_k + P_k S_k); adding one period:
        // (P_{k+1}, S_{k+1}) = (Φ P_k, I + Φ S_k).
        let mut p = Matrix3::identity();
        let mut s = Matrix3::zeros();
        for bit in (0..32 - n_s.leading_zeros()).rev() {
            s += p * s;
            p *= p;
            if n_s >> bit & 1 == 1 {
                s = Matrix3::identity() + self.Phi * s;
                p = self.Phi * p;
            }
        }
        MultiPeriod { n_s, A_d: p, S: s }
    }

    /// The discrete model for `n_s` periods per sample and fins at `d_cg`.
    pub fn discrete(&self, n_s: u32, d_cg: f64) -> Result<DiscreteModel> {
        OperatingPoint {
            freq: self.freq,
            n_s,
            d_cg,
        }
        .validate()?;
        let mp = self.multi(n_s);
        check_growth("n_s", n_s, n_s as f64 / self.freq, &mp.A_d)?;
        let model = self.discrete_with(&mp, d_cg);
        if !model.B_d.iter().chain(&model.d).all(|x| x.is_finite()) {
            return Err(Error::invalid("d_cg", d_cg, "B_d or d is not finite"));
        }
        Ok(model)
    }

    /// The discrete model from precomputed powers (no validation; for sweeps).
    pub(crate) fn discrete_with(&self, mp: &MultiPeriod, d_cg: f64) -> DiscreteModel {
        DiscreteModel {
            freq: self.freq,
            n_s: mp.n_s,
            d_cg,
            period: mp.n_s as f64 / self.freq,
            A_d: mp.A_d,
            B_d: mp.S * self.B.at(d_cg),
            d: mp.S * self.d.at(d_cg),
        }
    }
}

/// Sine and cosine responses of both input columns over one fin period (see
/// [`harmonic_by_resolvent`]).
pub(crate) type HarmonicResponse = [(Vector3<f64>, Vector3<f64>); 2];

/// The resolvent route, falling back to the block exponential near a resonance.
fn harmonic_response(
    model: &YawModel,
    Phi: &Matrix3<f64>,
    w: f64,
    tf: f64,
) -> Option<HarmonicResponse> {
    harmonic_by_resolvent(model, Phi, w).or_else(|| harmonic_by_exponential(model, w, tf))
}

/// ∫₀^{T_f} e^{A(T_f−s)} b_j (sin ws, cos ws) ds for both columns b_j of B0, with w a
/// multiple of 2π/T_f and Φ = e^{A T_f}.
///
/// Because e^{iwT_f} = 1, the integral of e^{A(T_f−s)} e^{iws} is (iwI − A)⁻¹(I − Φ) exactly;
/// its imaginary and real parts are the sine and cosine columns. `None` when iw is close to
/// an eigenvalue of A (a resonance), where this solve is ill-conditioned.
pub fn harmonic_by_resolvent(
    model: &YawModel,
    Phi: &Matrix3<f64>,
    w: f64,
) -> Option<HarmonicResponse> {
    use nalgebra::Complex;
    let shifted: Matrix3<Complex<f64>> =
        Matrix3::from_fn(|i, j| Complex::new(-model.A[(i, j)], if i == j { w } else { 0.0 }));
    let rhs = (Matrix3::identity() - Phi) * model.B0;
    let z = shifted.lu().solve(&rhs.map(|x| Complex::new(x, 0.0)))?;
    // ‖(iwI − A)⁻¹‖ ≈ 1/w away from resonance; a much larger growth means one is near.
    let growth = z.norm() / rhs.norm().max(1e-300);
    if !(z.iter().all(|v| v.re.is_finite() && v.im.is_finite()) && growth * w < 1e6) {
        return None;
    }
    let col =
        |j: usize, im: bool| Vector3::from_fn(|i, _| if im { z[(i, j)].im } else { z[(i, j)].re });
    Some([(col(0, true), col(0, false)), (col(1, true), col(1, false))])
}

/// The same integrals as [`harmonic_by_resolvent`] from the block exponential
/// exp([[A, b₁ρ₀ᵀ, b₂ρ₀ᵀ], \[0, Ω_wᵀ, 0\], \[0, 0, Ω_wᵀ\]] T_f), ρ = (sin, cos), ρ₀ = (0, 1),
/// Ω_w = [[0, w], \[−w, 0\]]; valid at any w, resonant or not.
pub fn harmonic_by_exponential(model: &YawModel, w: f64, tf: f64) -> Option<HarmonicResponse> {
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&model.A);
    for j in 0..2 {
        let c = 3 + 2 * j;
        // b_j ρ0ᵀ has b_j in the cos column.
        m.fixed_view_mut::<3, 1>(0, c + 1)
            .copy_from(&model.B0.column(j));
        m[(c, c + 1)] = -w;
        m[(c + 1, c)] = w;
    }
    let e = expm(&(m * tf))?;
    let v = |c: usize| e.fixed_view::<3, 1>(0, c).into_owned();
    Some([(v(3), v(4)), (v(5), v(6))])
}

/// The discrete model at one design point (fast route).
pub fn discretize(
    model: &YawModel,
    fins: &FinData,
    point: OperatingPoint,
) -> Result<DiscreteModel> {
    point.validate()?;
    let OperatingPoint { freq, n_s, d_cg } = point;
    PeriodMap::new(model, fins, freq)?.discrete(n_s, d_cg)
}

/// The generator Ω of φ̇ = Ω φ for `n` harmonics at `omega` \[rad/s\].
pub(crate) fn basis_generator(n: usize, omega: f64) -> DMatrix<f64> {
    let mut om = DMatrix::zeros(2 * n + 1, 2 * n + 1);
    for h in 1..=n {
        let (s, c) = (2 * h - 1, 2 * h);
        om[(s, c)] = h as f64 * omega;
        om[(c, s)] = -(h as f64) * omega;
    }
    om
}

/// Exact propagation over an interval τ under the fin forcing with β held:
/// `x(t+τ) = E x(t) + (F_c + β F_b) φ(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedStep {
    /// e^{Aτ}.
    pub E: Matrix3<f64>,
    /// ∫₀^τ e^{A(τ−s)} B0 P_c e^{Ωs} ds, 3 × (2N+1).
    pub F_c: DMatrix<f64>,
    /// ∫₀^τ e^{A(τ−s)} B0 P_b e^{Ωs} ds, 3 × (2N+1).
    pub F_b: DMatrix<f64>,
}

impl ForcedStep {
    /// Computes the step by two Van Loan exponentials of size 3 + 2N + 1.
    pub fn new(model: &YawModel, pair: &PairCoefficients, freq: f64, tau: f64) -> Result<Self> {
        crate::sizing::freq("freq", freq)?;
        check_positive("tau", tau)?;
        let k = pair.force_c.len();
        let n = k / 2;
        let om = basis_generator(n, 2.0 * PI * freq);
        let b0 = DMatrix::from_column_slice(3, 2, model.B0.as_slice());
        let p = |f: &[f64], m: &[f64]| {
            let mut p = DMatrix::zeros(2, k);
            for i in 0..k {
                p[(0, i)] = f[i];
                p[(1, i)] = m[i];
            }
            &b0 * p
        };
        let block = |g: DMatrix<f64>| -> Result<(Matrix3<f64>, DMatrix<f64>)> {
            let mut m = DMatrix::zeros(3 + k, 3 + k);
            m.view_mut((0, 0), (3, 3)).copy_from(&model.A);
            m.view_mut((0, 3), (3, k)).copy_from(&g);
            m.view_mut((3, 3), (k, k)).copy_from(&om);
            let e = expm_dyn(&(m * tau)).ok_or_else(|| Error::invalid("tau", tau, "not finite"))?;
            Ok((
                e.fixed_view::<3, 3>(0, 0).into_owned(),
                e.view((0, 3), (3, k)).into_owned(),
            ))
        };
        let (E, F_c) = block(p(&pair.force_c, &pair.moment_c))?;
        let (_, F_b) = block(p(&pair.force_b, &pair.moment_b))?;
        Ok(ForcedStep { E, F_c, F_b })
    }
}

/// The discrete model by one Van Loan exponential over the whole T* (reference route).
pub fn discretize_direct(
    model: &YawModel,
    fins: &FinData,
    point: OperatingPoint,
) -> Result<DiscreteModel> {
    point.validate()?;
    let OperatingPoint { freq, n_s, d_cg } = point;
    fins.validate()?;
    let period = n_s as f64 / freq;
    let step = ForcedStep::new(model, &fins.pair(d_cg), freq, period)?;
    check_growth("n_s", n_s, period, &step.E)?;
    let phi0 = DMatrix::from_iterator(
        fins.len(),
        1,
        (0..fins.len()).map(|i| if i == 0 || i % 2 == 0 { 1.0 } else { 0.0 }),
    );
    let b = &step.F_b * &phi0;
    let d = &step.F_c * &phi0;
    Ok(DiscreteModel {
        freq,
        n_s,
        d_cg,
        period,
        A_d: step.E,
        B_d: Vector3::new(b[0], b[1], b[2]),
        d: Vector3::new(d[0], d[1], d[2]),
    })
}
