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
/// force, so where in the stroke it switches matters). The past biases are extra states; the
/// loop's spectral radius is scanned over τ (64 steps per sample, B_late by the exact
/// recursion J(τ + h) = e^{Ah} J(τ) + F_b(h) φ(τ)) and its first crossing of 1 located to
/// 1e-12 s (false position with the Illinois step, every third step a bisection). For a whole number of samples it is the discrete delay z^{−m}, the same as
/// [`Margins::pm_over_crossover_samples`](super::Margins::pm_over_crossover_samples) gives; between, it differs from that ideal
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

/// Most samples of delay searched.
pub const MAX_DELAY_SAMPLES: usize = 16;

const DELAY_STEPS: usize = 64;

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
