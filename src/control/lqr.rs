//! Optimal set-point control with integral action (paper Eqs. 14–20).
//!
//! ```text
//! x_I[k+1] = ψ* − y[k] + x_I[k],   x_a = (x, x_I)
//! A_a = [[A_d, 0], [−C, 1]],  B_a = [B_d; 0]
//! β_k = −K x_a,  K = (μ + B_aᵀ P B_a)⁻¹ B_aᵀ P A_a,   J = Σ x_aᵀ Q x_a + μ β²
//! ```
#![allow(non_snake_case)]

use nalgebra::{Complex, Matrix1, Matrix4, RowVector4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::control::Controller;
use crate::discretize::DiscreteModel;
use crate::error::{Error, Result, check_finite, check_positive};
use crate::riccati::{DareFailure, solve_dare};
use crate::vehicle::C;

/// Diagonal state weights Q = diag(q) on x_a = (v, r, ψ, x_I) and the bias weight μ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct LqrWeights {
    /// Diagonal of Q (non-negative).
    pub q: [f64; 4],
    /// Weight μ on β² (positive).
    pub mu: f64,
}

impl Default for LqrWeights {
    /// The paper's Q = 1000·I₄, μ = 1.5.
    fn default() -> Self {
        LqrWeights {
            q: [1000.0; 4],
            mu: 1.5,
        }
    }
}

impl LqrWeights {
    /// Validated weights.
    pub fn new(q: [f64; 4], mu: f64) -> Result<Self> {
        let w = LqrWeights { q, mu };
        w.validate()?;
        Ok(w)
    }

    /// Checks 0 ≤ q ≤ [`MAX_WEIGHT`] and [`MIN_MU`] ≤ μ ≤ [`MAX_WEIGHT`].
    pub fn validate(&self) -> Result<()> {
        for (i, &q) in self.q.iter().enumerate() {
            check_finite(&format!("q[{i}]"), q)?;
            if q < 0.0 {
                return Err(Error::invalid(format!("q[{i}]"), q, "must be non-negative"));
            }
            if q > MAX_WEIGHT {
                return Err(Error::invalid(
                    format!("q[{i}]"),
                    crate::error::format_value(q),
                    format!("must be at most {MAX_WEIGHT:e} (only the ratio q/μ matters)"),
                ));
            }
        }
        check_positive("mu", self.mu)?;
        if !(MIN_MU..=MAX_WEIGHT).contains(&self.mu) {
            return Err(Error::invalid(
                "mu",
                crate::error::format_value(self.mu),
                format!("must lie in [{MIN_MU:e}, {MAX_WEIGHT:e}] (only the ratio q/μ matters)"),
            ));
        }
        Ok(())
    }
}

pub use crate::sizing::MAX_WEIGHT;

/// Smallest accepted μ.
pub const MIN_MU: f64 = 1e-100;

/// The integral-augmented model (A_a, B_a).
pub fn augment(model: &DiscreteModel) -> (Matrix4<f64>, Vector4<f64>) {
    let mut A_a = Matrix4::zeros();
    A_a.fixed_view_mut::<3, 3>(0, 0).copy_from(&model.A_d);
    A_a.fixed_view_mut::<1, 3>(3, 0).copy_from(&(-C));
    A_a[(3, 3)] = 1.0;
    let B_a = Vector4::new(model.B_d[0], model.B_d[1], model.B_d[2], 0.0);
    (A_a, B_a)
}

/// A converged LQR design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqrDesign {
    /// The weights used.
    pub weights: LqrWeights,
    /// K, with β = −K x_a.
    pub gain: RowVector4<f64>,
    /// Stabilizing Riccati solution P.
    pub P: Matrix4<f64>,
    /// Eigenvalues of A_a − B_a K, largest modulus first.
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// Relative Riccati residual (see [`crate::riccati::DareSolution::residual`]).
    pub riccati_residual: f64,
    /// Doubling iterations.
    pub iterations: usize,
    /// A posteriori bound on the relative error of the gain where the DARE's careful path
    /// produced it (see [`crate::riccati::DareSolution::gain_error`]); `None` on the fast path.
    pub gain_error: Option<f64>,
    /// κ_K as the DARE solver measured it where the formula on P cannot be trusted (see
    /// [`crate::riccati::DareSolution::measured_condition`]); `None` otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured_condition: Option<f64>,
}

impl LqrDesign {
    /// Largest closed-loop pole modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.closed_loop_poles.first().map_or(0.0, |z| z.norm())
    }

    /// The gain's relative condition number for componentwise relative perturbations of
    /// A_a, B_a, Q and μ ([`crate::riccati::gain_condition`]): the solver's measured value
    /// where it has one, else the formula on P.
    pub fn gain_condition(&self, model: &DiscreteModel) -> Option<f64> {
        if self.measured_condition.is_some() {
            return self.measured_condition;
        }
        let (A_a, B_a) = augment(model);
        let Q = Matrix4::from_diagonal(&Vector4::from(self.weights.q));
        let R = Matrix1::new(self.weights.mu);
        crate::riccati::gain_condition(&A_a, &B_a, &Q, &R, &self.P, &self.gain)
    }
}

/// Designs the gain; a missing stabilizing solution is returned as a [`DareFailure`].
pub fn design(
    model: &DiscreteModel,
    weights: &LqrWeights,
) -> std::result::Result<LqrDesign, DareFailure> {
    let (A_a, B_a) = augment(model);
    let Q = Matrix4::from_diagonal(&Vector4::from(weights.q));
    let R = Matrix1::new(weights.mu);
    let sol = solve_dare(&A_a, &B_a, &Q, &R)?;
    Ok(LqrDesign {
        weights: *weights,
        gain: sol.K,
        P: sol.P,
        closed_loop_poles: sol.closed_loop_poles,
        riccati_residual: sol.residual,
        iterations: sol.iterations,
        gain_error: sol.gain_error,
        measured_condition: sol.measured_condition,
    })
}

/// The set-point controller β_k = −K x_a\[k\] with its integral state.
#[derive(Debug, Clone)]
pub struct LqrController {
    gain: RowVector4<f64>,
    setpoint: f64,
    x_i: f64,
}

impl LqrController {
    /// Controller for heading set point `setpoint` \[rad\], integral state starting at zero.
    pub fn new(design: &LqrDesign, setpoint: f64) -> Self {
        LqrController {
            gain: design.gain,
            setpoint,
            x_i: 0.0,
        }
    }
}

impl Controller for LqrController {
    fn bias(&mut self, _k: usize, x: &Vector3<f64>) -> f64 {
        let xa = Vector4::new(x[0], x[1], x[2], self.x_i);
        let beta = -(self.gain * xa)[0];
        // Eq. (14): the integral state sees the sample just taken.
        self.x_i += self.setpoint - x[2];
        beta
    }

    fn setpoint(&self) -> Option<f64> {
        Some(self.setpoint)
    }
}
