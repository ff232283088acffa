//! Inverse (trajectory-tracking) control (paper Eqs. 21–33).
//!
//! Each zero z_u of G(z) outside the unit disk is replaced by its low-frequency factor
//! (z − z_u) → (1 − z_u), which keeps the DC gain:
//! G_a(z) = k_p Π_u (1 − z_u) Π_s (z − z_s) / A(z). The modified output y_a = C_a x realises it,
//! C_a (zI − A_d)⁻¹ B_d = G_a(z), found from the Leverrier expansion (Eq. 25):
//! C_a \[N₀B_d, N₁B_d, N₂B_d\] = numerator coefficients of G_a.
//!
//! With relative degree r (C_a A_d^j B_d = 0 for j < r − 1) the control
//!
//! ```text
//! β_k = (C_a A_d^{r−1} B_d)⁻¹ [ v_k − C_a A_d^r x_k − C_a Σ_{j<r} A_d^j d ]
//! v_k = y_r[k+r] − Σ_{i<r} p_i (ŷ_a[k+i] − y_r[k+i]),  ŷ_a[k+i] = C_a A_d^i x_k + C_a Σ_{j<i} A_d^j d
//! ```
//!
//! makes e = y_a − y_r obey e\[k+r\] + p_{r−1} e\[k+r−1\] + … + p₀ e\[k\] = 0 (Eq. 32 for r = 2).
//! A minimum-phase G needs no approximation: C_a = C.
#![allow(non_snake_case)]

use nalgebra::{Complex, RowVector3, Vector3};
use serde::Serialize;
use thiserror::Error;

use crate::control::Controller;
use crate::control::reference::CommandGenerator;
use crate::discretize::DiscreteModel;
use crate::poly;
use crate::transfer::{PulseTransfer, ZeroLocation, leverrier_columns};
use crate::vehicle::C;

/// Why no inverse controller exists for this plant: a numerical status.
#[derive(Debug, Clone, PartialEq, Error, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum InverseFailure {
    /// A zero on the unit circle cannot be removed or kept.
    #[error("a zero lies on the unit circle (z = {re:.9}{im:+.9}i): no inverse controller")]
    ZeroOnUnitCircle {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// A zero so close to the unit circle that its side cannot be decided: removing or keeping
    /// it would rest on rounding.
    #[error(
        "the zero z = {re:.9}{im:+.9}i lies within its error bound ({bound:.1e}) of the unit circle: no inverse controller can be certified"
    )]
    ZeroUndecided {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// Error bound of the zero.
        bound: f64,
    },
    /// (A_d, B_d) is not controllable, so C_a is not determined.
    #[error("(A_d, B_d) is not controllable: the modified output C_a is not determined")]
    Uncontrollable,
    /// G(z) ≡ 0.
    #[error("the pulse transfer function is identically zero")]
    ZeroTransfer,
    /// The tracking polynomial does not match the relative degree.
    #[error(
        "the tracking polynomial needs {expected} coefficients for relative degree {expected}, got {got}"
    )]
    TrackingLength {
        /// Relative degree r.
        expected: usize,
        /// Coefficients given.
        got: usize,
    },
    /// The tracking polynomial has a root on or outside the unit circle.
    #[error("the tracking-error polynomial has a root of modulus {} ≥ 1", crate::error::format_value(*modulus))]
    TrackingUnstable {
        /// Largest root modulus.
        modulus: f64,
    },
}

/// The inverse design for one plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InverseDesign {
    /// Modified output row C_a.
    pub c_a: RowVector3<f64>,
    /// Zeros outside the unit disk that were replaced by (1 − z_u).
    pub removed_zeros: Vec<Complex<f64>>,
    /// Zeros kept (inside the disk): the zero dynamics of the closed loop.
    pub kept_zeros: Vec<Complex<f64>>,
    /// Numerator of G_a(z), descending powers.
    pub numerator: Vec<f64>,
    /// Relative degree r of G_a.
    pub relative_degree: usize,
    /// Tracking-error polynomial coefficients \[p_{r−1}, …, p₀\].
    pub tracking: Vec<f64>,
    /// C_a A_d^{r−1} B_d, the first nonzero Markov parameter.
    pub markov: f64,
}

/// Designs C_a and the tracking law. `tracking` = \[p_{r−1}, …, p₀\]; empty means deadbeat.
pub fn design(
    model: &DiscreteModel,
    tf: &PulseTransfer,
    tracking: &[f64],
) -> Result<InverseDesign, InverseFailure> {
    if tf.numerator.is_empty() {
        return Err(InverseFailure::ZeroTransfer);
    }
    let locations = tf.locations();
    for (i, (&z, &l)) in tf.zeros.iter().zip(&locations).enumerate() {
        match l {
            ZeroLocation::OnCircle => {
                return Err(InverseFailure::ZeroOnUnitCircle { re: z.re, im: z.im });
            }
            ZeroLocation::Undecided => {
                let bound = tf.zero_bounds.get(i).copied().unwrap_or(0.0);
                return Err(InverseFailure::ZeroUndecided {
                    re: z.re,
                    im: z.im,
                    bound: if bound.is_finite() { bound } else { f64::MAX },
                });
            }
            _ => {}
        }
    }
    let pick = |want: ZeroLocation| -> Vec<Complex<f64>> {
        tf.zeros
            .iter()
            .zip(&locations)
            .filter(|(_, l)| **l == want)
            .map(|(z, _)| *z)
            .collect()
    };
    let (removed, kept) = (pick(ZeroLocation::Outside), pick(ZeroLocation::Inside));
    let (c_a, numerator) = if removed.is_empty() {
        (C, tf.numerator.clone())
    } else {
        // k_p Π(1 − z_u): real, since removed zeros come in conjugate pairs.
        let factor = removed
            .iter()
            .fold(Complex::new(tf.gain(), 0.0), |acc, z| acc * (1.0 - z))
            .re;
        let numerator = poly::mul(&[factor], &poly::from_roots(&kept));
        let mut target = [0.0; 3];
        target[3 - numerator.len()..].copy_from_slice(&numerator);
        let cols = leverrier_columns(&model.A_d, &model.B_d, &tf.denominator);
        // Scale-aware controllability check before solving C_a · cols = target.
        let lu = cols.transpose().lu();
        let det = cols.determinant().abs();
        let scale: f64 = cols.column_iter().map(|c| c.norm()).product();
        if det.is_nan() || det <= 1e-12 * scale {
            return Err(InverseFailure::Uncontrollable);
        }
        let c = lu
            .solve(&Vector3::from(target))
            .ok_or(InverseFailure::Uncontrollable)?;
        (c.transpose(), numerator)
    };
    let relative_degree = 3 - (numerator.len() - 1);
    let tracking = if tracking.is_empty() {
        vec![0.0; relative_degree]
    } else {
        tracking.to_vec()
    };
    if tracking.len() != relative_degree {
        return Err(InverseFailure::TrackingLength {
            expected: relative_degree,
            got: tracking.len(),
        });
    }
    // All roots inside the unit disk bound every coefficient (Vieta): |p_{r−k}| ≤ C(r, k).
    // A coefficient past it proves a root of modulus ≥ (|p_{r−k}| / C(r, k))^{1/k} > 1, and
    // is refused before the root finder, which drops a monic leading 1 that is negligible
    // against the rest.
    let mut monic = vec![1.0];
    monic.extend_from_slice(&tracking);
    let largest_root = || {
        poly::roots(&monic)
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    };
    let mut binomial = 1.0;
    for (j, &p) in tracking.iter().enumerate() {
        let k = j + 1;
        binomial = binomial * (relative_degree + 1 - k) as f64 / k as f64;
        if !p.is_finite() || p.abs() > binomial {
            // The bound is a root's modulus at least; where the coefficients are finite the
            // root finder's largest modulus is the figure (never below the bound).
            let bound = (p.abs() / binomial).powf(1.0 / k as f64);
            let found = if tracking.iter().all(|x| x.is_finite()) {
                largest_root()
            } else {
                0.0
            };
            let modulus = if found.is_finite() {
                bound.max(found)
            } else {
                bound
            };
            return Err(InverseFailure::TrackingUnstable {
                modulus: if modulus.is_finite() {
                    modulus
                } else {
                    f64::MAX
                },
            });
        }
    }
    let modulus = largest_root();
    if modulus >= 1.0 {
        return Err(InverseFailure::TrackingUnstable { modulus });
    }
    let mut row = c_a;
    for _ in 1..relative_degree {
        row *= model.A_d;
    }
    let markov = (row * model.B_d)[0];
    Ok(InverseDesign {
        c_a,
        removed_zeros: removed,
        kept_zeros: kept,
        numerator,
        relative_degree,
        tracking,
        markov,
    })
}

impl InverseDesign {
    /// The state-feedback part of the law, β_k = −K x_k + (reference terms):
    /// K = (C_a A_d^r + Σ_{i<r} p_i C_a A_d^i) / (C_a A_d^{r−1} B_d).
    pub fn feedback_gain(&self, model: &DiscreteModel) -> RowVector3<f64> {
        let r = self.relative_degree;
        let mut rows = vec![self.c_a];
        for i in 0..r {
            rows.push(rows[i] * model.A_d);
        }
        // tracking = [p_{r−1}, …, p₀]; p_i multiplies C_a A^i.
        let mut k = rows[r];
        for (i, p) in self.tracking.iter().rev().enumerate() {
            k += rows[i] * *p;
        }
        k / self.markov
    }

    /// Eigenvalues of A_d − B_d K: the roots of the tracking polynomial and the kept zeros
    /// (the zero dynamics), largest modulus first.
    pub fn closed_loop_poles(&self, model: &DiscreteModel) -> Vec<Complex<f64>> {
        let a = model.A_d - model.B_d * self.feedback_gain(model);
        crate::eig::eigenvalues(&nalgebra::DMatrix::from_column_slice(3, 3, a.as_slice()))
            .unwrap_or_else(|| vec![Complex::new(f64::NAN, f64::NAN); 3])
    }
}

/// The tracking controller for a reference sequence y_r.
#[derive(Debug, Clone)]
pub struct InverseController {
    c_a: RowVector3<f64>,
    /// C_a A_d^i, i = 0..=r.
    rows: Vec<RowVector3<f64>>,
    /// C_a Σ_{j<i} A_d^j d, i = 0..=r.
    drift: Vec<f64>,
    /// \[p₀, …, p_{r−1}\].
    p: Vec<f64>,
    markov: f64,
    reference: Vec<f64>,
}

impl InverseController {
    /// Controller tracking `reference` (y_r\[k\], k = 0, 1, …; extended by its last value).
    pub fn new(model: &DiscreteModel, design: &InverseDesign, reference: Vec<f64>) -> Self {
        let r = design.relative_degree;
        let mut rows = vec![design.c_a];
        let mut drift = vec![0.0];
        for i in 0..r {
            drift.push(drift[i] + (rows[i] * model.d)[0]);
            rows.push(rows[i] * model.A_d);
        }
        InverseController {
            c_a: design.c_a,
            rows,
            drift,
            p: design.tracking.iter().rev().copied().collect(),
            markov: design.markov,
            reference,
        }
    }

    /// Controller for the command generator's sinusoid over `samples` samples.
    pub fn with_generator(
        model: &DiscreteModel,
        design: &InverseDesign,
        generator: &CommandGenerator,
        samples: usize,
    ) -> Self {
        let reference = generator.sequence(samples + design.relative_degree + 1, model.period);
        Self::new(model, design, reference)
    }

    fn y_r(&self, k: usize) -> f64 {
        self.reference
            .get(k)
            .or(self.reference.last())
            .copied()
            .unwrap_or(0.0)
    }
}

impl Controller for InverseController {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let r = self.p.len();
        let predicted = |i: usize| (self.rows[i] * x)[0] + self.drift[i];
        let v = self.y_r(k + r)
            - (0..r)
                .map(|i| self.p[i] * (predicted(i) - self.y_r(k + i)))
                .sum::<f64>();
        (v - predicted(r)) / self.markov
    }

    fn modified_output(&self) -> Option<RowVector3<f64>> {
        Some(self.c_a)
    }

    fn reference(&self, k: usize) -> Option<f64> {
        Some(self.y_r(k))
    }
}
