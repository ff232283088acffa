//! The sampled-data delay margin: the actuator delay at which the sampled loop itself loses
//! stability, with the fin forcing inside the sample (see [`SampledDelayMargin`]).
#![allow(non_snake_case)]

use std::f64::consts::PI;

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use crate::control::inverse::InverseDesign;
use crate::control::lqr::{LqrDesign, augment};
use crate::discretize::DiscreteModel;

/// The sampled-data delay margin of a state-feedback loop: the smallest actuator delay τ
/// (the bias commanded at kT* acts from kT* + τ on) at which the sampled loop loses
/// stability.
///
/// With τ = mT* + τ_f (0 ≤ τ_f < T*), sample k sees the older bias β_{k−m−1} until τ_f into
/// the sample and β_{k−m} after it, so
///
/// ```text
/// x[k+1] = A_d x[k] + B_late(τ_f) β_{k−m−1} + (B_d − B_late(τ_f)) β_{k−m} + d
/// B_late(τ_f) = e^{A(T*−τ_f)} ∫₀^{τ_f} e^{A(τ_f−s)} B0 P_b φ(s) ds
/// ```
///
/// exactly, the fin forcing inside the sample included (the bias scales the fins' periodic
/// force, so where in the stroke it switches matters). The past biases are extra states, and
/// the loop's characteristic polynomial is affine in B_late:
///
/// ```text
/// det(zI − F_aug) = z^{m+1} d(z) + z g(z) B_d + (1 − z) g(z) B_late(τ_f)
/// d(z) = det(zI − F),  g_i(z) = det(zI − F + e_i K) − d(z)
/// ```
///
/// (computed once per loop; only z^{m+1} d moves with m). τ is scanned at 32 steps per fin
/// period (at least 64 per sample, so the stroke's harmonics are resolved at any n_s), B_late
/// on the grid by the exact recursion B_late(τ + h) = B_late(τ) + e^{A(T*−τ−h)} F_b(h) φ(τ),
/// each step a Schur–Cohn test of that polynomial instead of an eigenvalue problem. At the
/// first step it fails, and the eigenvalues confirm, the crossing is located to 1e-12 s:
/// false position (the Illinois step, every third step a bisection) on |z| − 1 of the
/// crossing root (followed by Newton's iteration on the polynomial from the largest
/// eigenvalue at the step's end), B_late inside the step by its Taylor series; then the eigenvalues at both ends of the final bracket confirm it (or close it on
/// ρ − 1 where they differ at rounding level), and give the crossing frequency.
/// [`DelayedLoop::margin_by_eigenvalues`] is the former route (ρ by eigenvalues at 64 steps per
/// sample), kept as the reference. For a whole number of samples it is the discrete delay
/// z^{−m}, the same as [`Margins::pm_over_crossover_samples`](super::Margins::pm_over_crossover_samples) gives; between, it differs from that ideal
/// fractional delay PM/ω_c, in either direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SampledDelayMargin {
    /// τ \[s\]; `None` when no delay up to `searched_s` destabilizes the loop.
    pub delay_s: Option<f64>,
    /// τ/T*.
    pub delay_samples: Option<f64>,
    /// Where the closed-loop pole crosses the unit circle at τ \[rad/s\], arg z / T*.
    pub crossover_rad_s: Option<f64>,
    /// The delays searched, 0 to this \[s\].
    pub searched_s: f64,
}

/// The loop a delay acts on: state x (the plant's three states first, then any controller
/// states), x\[k+1\] = F x\[k\] + \[B; 0\] β_applied, β_k = −K x\[k\].
pub struct DelayedLoop<'a> {
    /// The continuous vehicle model.
    pub plant: &'a crate::vehicle::YawModel,
    /// The fins' coefficients.
    pub fins: &'a crate::fin::FinData,
    /// The discrete model the design was made on.
    pub model: &'a DiscreteModel,
    /// The loop's state matrix F (n × n, n ≥ 3; the first three rows and columns the plant).
    pub state: nalgebra::DMatrix<f64>,
    /// The gain K (1 × n).
    pub gain: nalgebra::DMatrix<f64>,
}

pub use crate::sizing::MAX_DELAY_SAMPLES;

const DELAY_STEPS: usize = 64;

/// Steps of the scan per fin period (the stroke's harmonics resolved however many fin
/// periods a sample holds).
const STEPS_PER_FIN_PERIOD: usize = 32;

/// Fewest steps of the scan per sample.
const MIN_STEPS_PER_SAMPLE: usize = 64;

impl DelayedLoop<'_> {
    /// The LQR loop: F = A_a, K = K_a.
    pub fn lqr<'a>(
        plant: &'a crate::vehicle::YawModel,
        fins: &'a crate::fin::FinData,
        model: &'a DiscreteModel,
        design: &LqrDesign,
    ) -> DelayedLoop<'a> {
        let (A_a, _) = augment(model);
        DelayedLoop {
            plant,
            fins,
            model,
            state: nalgebra::DMatrix::from_column_slice(4, 4, A_a.as_slice()),
            gain: nalgebra::DMatrix::from_row_slice(1, 4, design.gain.as_slice()),
        }
    }

    /// Any loop whose first three states are the plant's and whose plant rows of `state` hold
    /// A_d alone (β enters through B_d): F = `state`, K = `gain` (e.g. the output-feedback
    /// loop (A_L, K_L) of [`crate::control::lqg::loop_matrices_on`]).
    pub fn of_loop<'a, const N: usize>(
        plant: &'a crate::vehicle::YawModel,
        fins: &'a crate::fin::FinData,
        model: &'a DiscreteModel,
        state: &nalgebra::SMatrix<f64, N, N>,
        gain: &nalgebra::SMatrix<f64, 1, N>,
    ) -> DelayedLoop<'a> {
        DelayedLoop {
            plant,
            fins,
            model,
            state: nalgebra::DMatrix::from_column_slice(N, N, state.as_slice()),
            gain: nalgebra::DMatrix::from_row_slice(1, N, gain.as_slice()),
        }
    }

    /// The inverse controller's feedback loop: F = A_d, K its feedback gain.
    pub fn inverse<'a>(
        plant: &'a crate::vehicle::YawModel,
        fins: &'a crate::fin::FinData,
        model: &'a DiscreteModel,
        design: &InverseDesign,
    ) -> DelayedLoop<'a> {
        let k = design.feedback_gain(model);
        DelayedLoop {
            plant,
            fins,
            model,
            state: nalgebra::DMatrix::from_column_slice(3, 3, model.A_d.as_slice()),
            gain: nalgebra::DMatrix::from_row_slice(1, 3, k.as_slice()),
        }
    }

    /// Spectral radius (and the argument of the largest pole) of the loop with delay
    /// τ = m T* + τ_f, given B_late(τ_f).
    fn radius(&self, m: usize, late: &nalgebra::Vector3<f64>) -> Option<(f64, f64)> {
        use nalgebra::DMatrix;
        let n = self.state.nrows();
        let size = n + m + 1;
        let mut a = DMatrix::zeros(size, size);
        let b = self.model.B_d;
        let early = b - late;
        a.view_mut((0, 0), (n, n)).copy_from(&self.state);
        // Plant rows: the bias of m samples ago (after the switch) and of m + 1 (before it).
        for i in 0..3 {
            if m == 0 {
                for j in 0..n {
                    a[(i, j)] -= early[i] * self.gain[j];
                }
            } else {
                a[(i, n + m - 1)] += early[i];
            }
            a[(i, n + m)] += late[i];
        }
        for j in 0..n {
            a[(n, j)] = -self.gain[j];
        }
        for i in 1..=m {
            a[(n + i, n + i - 1)] = 1.0;
        }
        largest(&a)
    }

    /// The sampled-data delay margin (see [`SampledDelayMargin`]); `None` when the fin
    /// integrals cannot be formed or an eigenvalue iteration fails.
    pub fn margin(&self, ideal_samples: Option<f64>) -> Option<SampledDelayMargin> {
        let t = self.model.period;
        let n_s = (self.model.n_s as usize).max(1);
        let per_period = STEPS_PER_FIN_PERIOD.max(MIN_STEPS_PER_SAMPLE.div_ceil(n_s));
        let steps = per_period * n_s;
        let h = t / steps as f64;
        let pair = self.fins.pair(self.model.d_cg);
        let omega = 2.0 * PI * self.model.freq;
        let phi = |tau: f64| basis(pair.force_b.len(), omega, tau);
        let samples_cap = ideal_samples
            .map_or(MAX_DELAY_SAMPLES, |s| (3.0 * s + 2.0).ceil() as usize)
            .min(MAX_DELAY_SAMPLES);
        let zero = nalgebra::Vector3::zeros();
        let poly = LoopPolynomial::new(self)?;
        let mut scratch = (Vec::new(), Vec::new());
        if !schur_stable(&poly.base(0), &mut scratch) && self.radius(0, &zero)?.0 >= 1.0 {
            return Some(SampledDelayMargin {
                delay_s: Some(0.0),
                delay_samples: Some(0.0),
                crossover_rad_s: None,
                searched_s: 0.0,
            });
        }
        let terms = forcing_terms(self.plant, &pair, omega, h)?;
        let E = crate::expm::expm(&(self.plant.A * h))?;
        let mut integral = terms[0].clone();
        for term in &terms[1..] {
            for (s, x) in integral.iter_mut().zip(term) {
                *s += x;
            }
        }
        // B_late on the grid τ_i = i h: B_late(τ) = ∫₀^τ e^{A(T−s)} B0 P_b φ(s) ds, so
        // B_late(τ_{i+1}) = B_late(τ_i) + e^{A(T−τ_{i+1})} F_b(h) φ(τ_i), with φ(τ_i) periodic
        // in i (per_period steps to a fin period) and e^{A(T−τ_i)} = E^{steps−i}: products of
        // e^{Ah} alone, no inverse.
        let forcing: Vec<nalgebra::Vector3<f64>> = (0..per_period)
            .map(|r| E * combine(&integral, &phi(r as f64 * h)))
            .collect();
        let mut powers = vec![Matrix3::identity(); steps + 1];
        for i in (0..steps).rev() {
            powers[i] = E * powers[i + 1];
        }
        let mut lates = Vec::with_capacity(steps + 1);
        lates.push(zero);
        for i in 0..steps {
            let next = lates[i] + powers[i + 1] * forcing[i % per_period];
            lates.push(next);
        }
        lates[steps] = self.model.B_d;
        let mut char_poly = Vec::new();
        for m in 0..samples_cap {
            let base = poly.base(m);
            // τ_f = 0 of this m is the previous m's whole sample, already found stable.
            for i in 0..steps {
                poly.at(&base, &lates[i + 1], &mut char_poly);
                if schur_stable(&char_poly, &mut scratch) {
                    continue;
                }
                // Confirm by the eigenvalues, as the reference route decides at a step.
                let (r1, a1) = self.radius(m, &lates[i + 1])?;
                if r1 < 1.0 {
                    continue;
                }
                let tau0 = i as f64 * h;
                let (tau_f, arg) = self.crossing(
                    &poly,
                    &base,
                    m,
                    h,
                    LateSeries::new(&terms, h, &lates[i], &powers[i], &phi(tau0)),
                    (r1, a1),
                )?;
                let tau = m as f64 * t + tau0 + tau_f;
                return Some(SampledDelayMargin {
                    delay_s: Some(tau),
                    delay_samples: Some(tau / t),
                    crossover_rad_s: Some(arg / t),
                    searched_s: tau,
                });
            }
        }
        Some(SampledDelayMargin {
            delay_s: None,
            delay_samples: None,
            crossover_rad_s: None,
            searched_s: samples_cap as f64 * t,
        })
    }

    /// The first ρ = 1 in the step (τ0, τ0 + h) of delay m T* + τ0 (ρ < 1 at τ0, ρ(τ0 + h) =
    /// `end`.0 ≥ 1), as (τ_f − τ0, arg z): false position on |z| − 1 of the crossing root z of
    /// the characteristic polynomial, followed by Newton in z from the eigenvalue at τ0 + h,
    /// then the final bracket confirmed by the eigenvalues at both ends. When that
    /// confirmation fails, false position on ρ − 1 by the eigenvalues over the whole step.
    /// B_late(τ0 + δ) by its Taylor series in δ from τ0 (`start`: B_late(τ0), e^{A(T−τ0)},
    /// φ(τ0)).
    fn crossing(
        &self,
        poly: &LoopPolynomial,
        base: &[f64],
        m: usize,
        h: f64,
        late: LateSeries,
        end: (f64, f64),
    ) -> Option<(f64, f64)> {
        let t = self.model.period;
        let tol = 1e-12 * t.max(1.0);
        let mut c = Vec::new();
        let mut z = nalgebra::Complex::from_polar(end.0, end.1);
        let mut by_roots = |d: f64| -> Option<(f64, f64)> {
            poly.at(base, &late.at(d), &mut c);
            z = newton_root(&c, z)?;
            Some((z.norm() - 1.0, 0.0))
        };
        let by_eigenvalues = |d: f64| self.radius(m, &late.at(d)).map(|(r, a)| (r - 1.0, a));
        let located = by_roots(h).and_then(|(fb, _)| {
            let (fa, _) = by_roots(0.0)?;
            if !(fa < 0.0 && fb >= 0.0) {
                return None;
            }
            let (mut a, mut b, _) = false_position(0.0, h, fa, fb, 0.0, tol, &mut by_roots)?;
            // The eigenvalues' crossing lies within rounding of the roots': widen the bracket
            // where they disagree (a stable end becoming the new a), then close it on ρ − 1.
            let (mut fa, _) = by_eigenvalues(a)?;
            let (mut fb, mut arg) = by_eigenvalues(b)?;
            let mut w = tol;
            for _ in 0..30 {
                if fb >= 0.0 || b >= h {
                    break;
                }
                (a, fa) = (b, fb);
                b = (b + w).min(h);
                (fb, arg) = by_eigenvalues(b)?;
                w *= 4.0;
            }
            for _ in 0..30 {
                if fa < 0.0 || a <= 0.0 {
                    break;
                }
                (b, fb) = (a, fa);
                a = (a - w).max(0.0);
                (fa, _) = by_eigenvalues(a)?;
                w *= 4.0;
            }
            if !(fa < 0.0 && fb >= 0.0) {
                return None;
            }
            let (_, b, arg) = false_position(a, b, fa, fb, arg, tol, by_eigenvalues)?;
            Some((b, arg))
        });
        if located.is_some() {
            return located;
        }
        let (ra, _) = self.radius(m, &late.late0)?;
        let (_, b, arg) =
            false_position(0.0, h, ra - 1.0, end.0 - 1.0, end.1, tol, by_eigenvalues)?;
        Some((b, arg))
    }

    /// The spectral radius and |arg| of the largest pole of the loop with delay τ, directly:
    /// B_late(τ_f) by the block generator's Taylor propagation from 0 and a 3 × 3
    /// exponential, the eigenvalues of the loop with the past biases as states.
    pub fn spectral_radius(&self, tau: f64) -> Option<(f64, f64)> {
        let t = self.model.period;
        if !(tau >= 0.0 && tau.is_finite()) {
            return None;
        }
        let m = (tau / t).floor() as usize;
        let tau_f = (tau - m as f64 * t).clamp(0.0, t);
        let pair = self.fins.pair(self.model.d_cg);
        let omega = 2.0 * PI * self.model.freq;
        let generator = Generator::new(self.plant, &pair, omega);
        let mut w0 = vec![0.0; 3];
        w0.extend(basis(pair.force_b.len(), omega, 0.0).iter());
        let w = generator.apply(tau_f, &w0)?;
        let j = nalgebra::Vector3::new(w[0], w[1], w[2]);
        let rest = crate::expm::expm(&(self.plant.A * (t - tau_f)))?;
        self.radius(m, &(rest * j))
    }

    /// The reference route to [`DelayedLoop::margin`]: ρ by eigenvalues at each of 64 steps
    /// per sample, then the same refinement on ρ − 1 with the Taylor propagation of the block
    /// generator and a 3 × 3 exponential at each point. Several times slower; the tests
    /// compare the two.
    pub fn margin_by_eigenvalues(&self, ideal_samples: Option<f64>) -> Option<SampledDelayMargin> {
        let t = self.model.period;
        let pair = self.fins.pair(self.model.d_cg);
        let h = t / DELAY_STEPS as f64;
        let omega = 2.0 * PI * self.model.freq;
        let phi = |tau: f64| {
            nalgebra::DVector::from_fn(pair.force_b.len(), |i, _| {
                if i == 0 {
                    1.0
                } else {
                    let k = i.div_ceil(2) as f64 * omega * tau;
                    if i % 2 == 1 { k.sin() } else { k.cos() }
                }
            })
        };
        let step =
            crate::discretize::ForcedStep::new(self.plant, &pair, self.model.freq, h).ok()?;
        let generator = Generator::new(self.plant, &pair, omega);
        let to_vec = |v: nalgebra::DVector<f64>| nalgebra::Vector3::new(v[0], v[1], v[2]);
        // B_late(τ_f) from J(τ_f) and E(τ_f) = e^{Aτ_f}: e^{A(T−τ_f)} = A_d E(τ_f)⁻¹.
        let late =
            |j: &nalgebra::Vector3<f64>, e: &Matrix3<f64>| -> Option<nalgebra::Vector3<f64>> {
                Some(self.model.A_d * e.try_inverse()? * j)
            };
        let samples_cap = ideal_samples
            .map_or(MAX_DELAY_SAMPLES, |s| (3.0 * s + 2.0).ceil() as usize)
            .min(MAX_DELAY_SAMPLES);
        let zero = nalgebra::Vector3::zeros();
        let (r0, _) = self.radius(0, &zero)?;
        if r0 >= 1.0 {
            return Some(SampledDelayMargin {
                delay_s: Some(0.0),
                delay_samples: Some(0.0),
                crossover_rad_s: None,
                searched_s: 0.0,
            });
        }
        let mut r_prev = r0;
        for m in 0..samples_cap {
            // r_prev is ρ at τ_f = 0 of this m: the previous m's ρ at a whole sample (the
            // same loop with one more state that holds a bias no row reads).
            let (mut j, mut e) = (zero, Matrix3::identity());
            for i in 0..DELAY_STEPS {
                let tau0 = i as f64 * h;
                let j1 = step.E * j + to_vec(&step.F_b * phi(tau0));
                let e1 = step.E * e;
                let l1 = if i + 1 == DELAY_STEPS {
                    self.model.B_d
                } else {
                    late(&j1, &e1)?
                };
                let (r1, a1) = self.radius(m, &l1)?;
                if r1 >= 1.0 {
                    // Locate ρ = 1 on τ_f in (τ0, τ0 + h), stepping exactly from (J, φ) at τ0
                    // by the block generator: false position with the Illinois correction,
                    // every third step a bisection, so the bracket shrinks like bisection's
                    // at worst.
                    let mut w0 = Vec::with_capacity(generator.n);
                    w0.extend(j.iter());
                    w0.extend(phi(tau0).iter());
                    let at = |dt: f64| -> Option<(f64, f64)> {
                        let w = generator.apply(dt, &w0)?;
                        let jm = nalgebra::Vector3::new(w[0], w[1], w[2]);
                        let rest = crate::expm::expm(&(self.plant.A * (t - tau0 - dt)))?;
                        self.radius(m, &(rest * jm))
                    };
                    let (mut a, mut b) = (0.0, h);
                    let (mut fa, mut fb) = (r_prev - 1.0, r1 - 1.0);
                    let mut arg = a1;
                    let mut side = 0i8;
                    for iteration in 0..100 {
                        if b - a <= 1e-12 * t.max(1.0) {
                            break;
                        }
                        let mid = if iteration % 3 == 2 || !(fb - fa).is_normal() {
                            0.5 * (a + b)
                        } else {
                            let c = b - fb * (b - a) / (fb - fa);
                            // Keep the point strictly inside, off the ends by a rounding margin.
                            let pad = 1e-3 * (b - a);
                            c.clamp(a + pad, b - pad)
                        };
                        let (rm, am) = at(mid)?;
                        let fm = rm - 1.0;
                        if fm >= 0.0 {
                            (b, fb, arg) = (mid, fm, am);
                            if side == 1 {
                                fa *= 0.5;
                            }
                            side = 1;
                        } else {
                            (a, fa) = (mid, fm);
                            if side == -1 {
                                fb *= 0.5;
                            }
                            side = -1;
                        }
                    }
                    let tau = m as f64 * t + tau0 + b;
                    return Some(SampledDelayMargin {
                        delay_s: Some(tau),
                        delay_samples: Some(tau / t),
                        crossover_rad_s: Some(arg / t),
                        searched_s: tau,
                    });
                }
                (j, e) = (j1, e1);
                r_prev = r1;
            }
        }
        Some(SampledDelayMargin {
            delay_s: None,
            delay_samples: None,
            crossover_rad_s: None,
            searched_s: samples_cap as f64 * t,
        })
    }
}

/// The block generator M = [[A, B0 P_b], [0, Ω]] of (J, φ): J̇ = A J + B0 P_b φ, φ̇ = Ω φ,
/// so that J(τ + δ) is the top of e^{Mδ} (J(τ), φ(τ)).
struct Generator {
    n: usize,
    /// Row-major n × n.
    m: Vec<f64>,
    norm1: f64,
}

impl Generator {
    fn new(
        plant: &crate::vehicle::YawModel,
        pair: &crate::fin::PairCoefficients,
        omega: f64,
    ) -> Generator {
        let k = pair.force_b.len();
        let n = 3 + k;
        let om = crate::discretize::basis_generator(k / 2, omega);
        let mut m = vec![0.0; n * n];
        for i in 0..3 {
            for j in 0..3 {
                m[i * n + j] = plant.A[(i, j)];
            }
            for c in 0..k {
                m[i * n + 3 + c] =
                    plant.B0[(i, 0)] * pair.force_b[c] + plant.B0[(i, 1)] * pair.moment_b[c];
            }
        }
        for r in 0..k {
            for c in 0..k {
                m[(3 + r) * n + 3 + c] = om[(r, c)];
            }
        }
        let norm1 = (0..n)
            .map(|c| (0..n).map(|r| m[r * n + c].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        Generator { n, m, norm1 }
    }

    /// e^{Mδ} w for δ ≥ 0: the Taylor series on substeps of ‖Mδ/s‖₁ ≤ 1/2, each summed until
    /// a term falls below the rounding of the sum (at most 40 terms: 2⁻⁴⁰/40! is far below
    /// it). `None` for non-finite input.
    fn apply(&self, delta: f64, w: &[f64]) -> Option<Vec<f64>> {
        let n = self.n;
        let scaled = self.norm1 * delta;
        if !(scaled.is_finite() && delta >= 0.0) || w.len() != n {
            return None;
        }
        let s = (2.0 * scaled).ceil().max(1.0) as usize;
        let d = delta / s as f64;
        let mut v = w.to_vec();
        let (mut term, mut next) = (vec![0.0; n], vec![0.0; n]);
        for _ in 0..s {
            term.copy_from_slice(&v);
            for k in 1..=40 {
                let f = d / k as f64;
                for (r, x) in next.iter_mut().enumerate() {
                    let row = &self.m[r * n..(r + 1) * n];
                    *x = f * row.iter().zip(&term).map(|(a, b)| a * b).sum::<f64>();
                }
                std::mem::swap(&mut term, &mut next);
                let (mut tmax, mut vmax) = (0.0f64, 0.0f64);
                for (x, t) in v.iter_mut().zip(&term) {
                    *x += t;
                    tmax = tmax.max(t.abs());
                    vmax = vmax.max(x.abs());
                }
                if tmax <= 0.25 * f64::EPSILON * vmax {
                    break;
                }
            }
        }
        v.iter().all(|x| x.is_finite()).then_some(v)
    }
}

/// The largest-modulus eigenvalue of a small square matrix as (|z|, |arg z|): the
/// stack-array Hessenberg QR up to 8 × 8, the bounded Schur iteration when that does not
/// converge or beyond.
fn largest(a: &nalgebra::DMatrix<f64>) -> Option<(f64, f64)> {
    fn fixed<const N: usize>(a: &nalgebra::DMatrix<f64>) -> Option<(f64, f64)> {
        let arr: [[f64; N]; N] = std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)]));
        let e = crate::eig::hessenberg_qr(arr)?;
        let z = e
            .iter()
            .max_by(|x, y| x.norm_sqr().total_cmp(&y.norm_sqr()))?;
        Some((z.norm(), z.arg().abs()))
    }
    let quick = match a.nrows() {
        4 => fixed::<4>(a),
        5 => fixed::<5>(a),
        6 => fixed::<6>(a),
        7 => fixed::<7>(a),
        8 => fixed::<8>(a),
        _ => None,
    };
    quick.or_else(|| {
        let e = crate::eig::eigenvalues(a)?;
        Some((e[0].norm(), e[0].arg().abs()))
    })
}

/// The fin basis φ(τ) = (1, sin ωτ, cos ωτ, sin 2ωτ, …) of length k, the harmonics by angle
/// addition from the first.
fn basis(k: usize, omega: f64, tau: f64) -> nalgebra::DVector<f64> {
    let (s1, c1) = (omega * tau).sin_cos();
    let mut v = nalgebra::DVector::zeros(k);
    let (mut s, mut c) = (s1, c1);
    for i in 0..k {
        v[i] = match i {
            0 => 1.0,
            _ if i % 2 == 1 => s,
            _ => {
                let x = c;
                (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
                x
            }
        };
    }
    v
}

/// det(zI − F_aug) of the loop with delay m T* + τ_f, affine in B_late(τ_f):
/// z^{m+1} d(z) + z g(z) B_d + (1 − z) g(z) B_late, with d(z) = det(zI − F) and
/// g(z) = K adj(zI − F) P (P the plant rows), g_i = det(zI − F + e_i K) − d.
/// Coefficients in ascending powers.
struct LoopPolynomial {
    n: usize,
    d: Vec<f64>,
    /// z-free part of z g(z) B_d: g(z) B_d, length n.
    gb: Vec<f64>,
    /// (1 − z) g_i(z), length n + 1.
    q: [Vec<f64>; 3],
}

impl LoopPolynomial {
    fn new(l: &DelayedLoop) -> Option<LoopPolynomial> {
        let n = l.state.nrows();
        let d = characteristic(&l.state)?;
        let mut gb = vec![0.0; n];
        let mut q: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n + 1]);
        for (i, qi) in q.iter_mut().enumerate() {
            let mut f = l.state.clone();
            for j in 0..n {
                f[(i, j)] -= l.gain[j];
            }
            let p = characteristic(&f)?;
            let g: Vec<f64> = (0..n).map(|j| p[j] - d[j]).collect();
            for j in 0..n {
                gb[j] += l.model.B_d[i] * g[j];
                qi[j] += g[j];
                qi[j + 1] -= g[j];
            }
        }
        Some(LoopPolynomial { n, d, gb, q })
    }

    /// The B_late-free part for m whole samples: z^{m+1} d(z) + z g(z) B_d.
    fn base(&self, m: usize) -> Vec<f64> {
        let mut c = vec![0.0; self.n + m + 2];
        for (j, x) in self.d.iter().enumerate() {
            c[j + m + 1] += x;
        }
        for (j, x) in self.gb.iter().enumerate() {
            c[j + 1] += x;
        }
        c
    }

    /// The whole polynomial at B_late into `out`.
    fn at(&self, base: &[f64], late: &nalgebra::Vector3<f64>, out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(base);
        let [q0, q1, q2] = &self.q;
        for j in 0..=self.n {
            out[j] += late[0] * q0[j] + late[1] * q1[j] + late[2] * q2[j];
        }
    }
}

/// det(zI − M) in ascending powers: the Hessenberg form and the recurrence on its leading
/// principal minors. `None` for non-finite input.
fn characteristic(m: &nalgebra::DMatrix<f64>) -> Option<Vec<f64>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    let n = m.nrows();
    let h = nalgebra::linalg::Hessenberg::new(m.clone()).h();
    let mut p: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
    p.push(vec![1.0]);
    for k in 1..=n {
        let mut next = vec![0.0; k + 1];
        for (j, x) in p[k - 1].iter().enumerate() {
            next[j + 1] += x;
            next[j] -= h[(k - 1, k - 1)] * x;
        }
        let mut prod = 1.0;
        for i in (1..k).rev() {
            prod *= h[(i, i - 1)];
            let f = h[(i - 1, k - 1)] * prod;
            for (j, x) in p[i - 1].iter().enumerate() {
                next[j] -= f * x;
            }
        }
        p.push(next);
    }
    p.pop()
}

/// Whether every root of the real polynomial (ascending powers, leading coefficient
/// positive) lies strictly inside the unit circle: the Schur–Cohn recursion
/// p ← (p − k p*)/z, k = p(0)/lead, stable if and only if |k| < 1 at every degree.
fn schur_stable(c: &[f64], buf: &mut (Vec<f64>, Vec<f64>)) -> bool {
    let (a, b) = buf;
    a.clear();
    a.extend_from_slice(c);
    while a.len() > 1 {
        let n = a.len() - 1;
        let k = a[0] / a[n];
        if k.is_nan() || k.abs() >= 1.0 {
            return false;
        }
        b.clear();
        b.extend((1..=n).map(|j| a[j] - k * a[n - j]));
        std::mem::swap(a, b);
    }
    true
}

/// The root of the real polynomial (ascending powers) that Newton's iteration reaches from
/// z: until the step falls to the rounding of z, or stops shrinking below 1e-9 |z|.
fn newton_root(c: &[f64], mut z: nalgebra::Complex<f64>) -> Option<nalgebra::Complex<f64>> {
    use nalgebra::Complex;
    let (top, rest) = c.split_last()?;
    let mut last = f64::INFINITY;
    for _ in 0..50 {
        let (mut p, mut dp) = (Complex::new(*top, 0.0), Complex::new(0.0, 0.0));
        for &x in rest.iter().rev() {
            dp = dp * z + p;
            p = p * z + x;
        }
        if p == Complex::new(0.0, 0.0) {
            return Some(z);
        }
        let dz = p / dp;
        if !(dz.re.is_finite() && dz.im.is_finite()) {
            return None;
        }
        z -= dz;
        let s = dz.norm();
        if s <= 4.0 * f64::EPSILON * z.norm() || (s >= last && s <= 1e-9 * z.norm()) {
            return Some(z);
        }
        last = s;
    }
    None
}

/// ∫₀^h e^{−Au} B0 P_b e^{Ωu} du (3 × k, as columns) by its Taylor series: the terms
/// T_j = Y_j h^{j+1}/(j+1)!, Y₀ = B0 P_b, Y_{j+1} = −A Y_j + Y_j Ω, until a term falls below
/// the rounding of the sum (at most 80). `None` when they do not fall.
fn forcing_terms(
    plant: &crate::vehicle::YawModel,
    pair: &crate::fin::PairCoefficients,
    omega: f64,
    h: f64,
) -> Option<Vec<Vec<nalgebra::Vector3<f64>>>> {
    use nalgebra::Vector3;
    let k = pair.force_b.len();
    let b0 = Vector3::new(plant.B0[(0, 0)], plant.B0[(1, 0)], plant.B0[(2, 0)]);
    let b1 = Vector3::new(plant.B0[(0, 1)], plant.B0[(1, 1)], plant.B0[(2, 1)]);
    let mut y: Vec<Vector3<f64>> = (0..k)
        .map(|c| (b0 * pair.force_b[c] + b1 * pair.moment_b[c]) * h)
        .collect();
    let mut terms = Vec::with_capacity(40);
    let mut scale = 0.0f64;
    for j in 0..80 {
        let size = y.iter().fold(0.0f64, |m, v| m.max(v.amax()));
        scale = scale.max(size);
        let last = j >= 2 && size <= 0.25 * f64::EPSILON * scale;
        let f = h / (j + 2) as f64;
        let next: Vec<Vector3<f64>> = (0..k)
            .map(|c| {
                let mut x = -(plant.A * y[c]);
                if c > 0 {
                    let harmonic = c.div_ceil(2) as f64 * omega;
                    x += if c % 2 == 1 {
                        -y[c + 1] * harmonic
                    } else {
                        y[c - 1] * harmonic
                    };
                }
                x * f
            })
            .collect();
        terms.push(std::mem::replace(&mut y, next));
        if last {
            return Some(terms);
        }
    }
    None
}

/// Σ_c columns[c] w[c].
fn combine(
    columns: &[nalgebra::Vector3<f64>],
    w: &nalgebra::DVector<f64>,
) -> nalgebra::Vector3<f64> {
    columns
        .iter()
        .zip(w.iter())
        .fold(nalgebra::Vector3::zeros(), |s, (c, x)| s + c * *x)
}

/// B_late(τ0 + δ) = B_late(τ0) + e^{A(T−τ0)} ∫₀^δ e^{−Au} B0 P_b e^{Ωu} du φ(τ0) for
/// 0 ≤ δ ≤ h, a polynomial in δ/h from the terms of [`forcing_terms`].
struct LateSeries {
    late0: nalgebra::Vector3<f64>,
    h: f64,
    /// The coefficients of (δ/h)^{j+1}.
    coeffs: Vec<nalgebra::Vector3<f64>>,
}

impl LateSeries {
    fn new(
        terms: &[Vec<nalgebra::Vector3<f64>>],
        h: f64,
        late0: &nalgebra::Vector3<f64>,
        rest: &Matrix3<f64>,
        phi0: &nalgebra::DVector<f64>,
    ) -> LateSeries {
        LateSeries {
            late0: *late0,
            h,
            coeffs: terms.iter().map(|t| rest * combine(t, phi0)).collect(),
        }
    }

    fn at(&self, delta: f64) -> nalgebra::Vector3<f64> {
        let x = delta / self.h;
        let mut s = nalgebra::Vector3::zeros();
        for c in self.coeffs.iter().rev() {
            s = s * x + c;
        }
        self.late0 + s * x
    }
}

/// False position on f over (a, b), f(a) = fa < 0 ≤ fb = f(b), with the Illinois correction
/// and every third step a bisection, until b − a ≤ tol: (a, b, the second value of f at b).
fn false_position(
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    mut arg: f64,
    tol: f64,
    mut f: impl FnMut(f64) -> Option<(f64, f64)>,
) -> Option<(f64, f64, f64)> {
    let mut side = 0i8;
    for iteration in 0..100 {
        if b - a <= tol {
            break;
        }
        let mid = if iteration % 3 == 2 || !(fb - fa).is_normal() {
            0.5 * (a + b)
        } else {
            let c = b - fb * (b - a) / (fb - fa);
            // Keep the point strictly inside, off the ends by a rounding margin.
            let pad = 1e-3 * (b - a);
            c.clamp(a + pad, b - pad)
        };
        let (rm, am) = f(mid)?;
        if rm >= 0.0 {
            (b, fb, arg) = (mid, rm, am);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            (a, fa) = (mid, rm);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    Some((a, b, arg))
}
