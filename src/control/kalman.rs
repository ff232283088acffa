//! Steady-state discrete Kalman filter for the design model, from the DARE of the dual
//! problem.
//!
//! The plant with its noises, per sample (β held over T*, the fin forcing d known):
//!
//! ```text
//! x[k+1] = A_d x[k] + B_d β_k + d + G w_k,    w_k ~ N(0, W)   (process noise, 2 channels)
//! y_k    = C_m x[k] + v_k,                    v_k ~ N(0, V)   (measurement noise)
//! ```
//!
//! The steady-state prior error covariance P = cov(x\[k\] − x̂\[k|k−1\]) is the stabilizing
//! solution of the filter Riccati equation, which is the control DARE of
//! [`crate::riccati::solve_dare`] for the dual data (Aᵀ, Cᵀ, Q_f, V):
//!
//! ```text
//! P = A_d P A_dᵀ − A_d P C_mᵀ (C_m P C_mᵀ + V)⁻¹ C_m P A_dᵀ + Q_f,   Q_f = G W Gᵀ + q B_d B_dᵀ
//! L = A_d P C_mᵀ (C_m P C_mᵀ + V)⁻¹        predictor gain (the dual gain, transposed)
//! M = P C_mᵀ (C_m P C_mᵀ + V)⁻¹            innovation gain
//! Z = (I − M C_m) P                        posterior covariance cov(x[k] − x̂[k|k])
//! ```
//!
//! These are MATLAB's `kalman(sys, Qn, Rn)` with N = 0 (outputs L, P, M, Z) and python-control's
//! `dlqe(A, G, C, QN, RN)` (outputs L, P and the estimator poles E = eig(A_d − L C_m)). The
//! term q B_d B_dᵀ is the fictitious process noise on the input of loop transfer recovery
//! ([`crate::control::lqg`]); q = 0 for the filter proper.
//!
//! Two forms, as MATLAB's `kalman(…, 'delayed')` and `kalman(…, 'current')`:
//!
//! ```text
//! predictor:  x̂[k+1|k] = A_d x̂[k|k−1] + B_d β_k + d + L (y_k − C_m x̂[k|k−1]),  β_k from x̂[k|k−1]
//! current:    x̂[k|k]   = x̂[k|k−1] + M (y_k − C_m x̂[k|k−1]),                   β_k from x̂[k|k]
//!             x̂[k+1|k] = A_d x̂[k|k] + B_d β_k + d
//! ```
//!
//! The known periodic fin forcing d is part of the prediction, so the estimation error
//! e = x − x̂ obeys e\[k+1\] = (A_d − L C_m) e\[k\] + G w_k − L v_k with no term in d: the
//! estimate carries no bias from it. Both forms have the estimator poles eig(A_d − L C_m)
//! (for the current form, eig(A_d (I − M C_m)) with L = A_d M).
//!
//! **Measured outputs** ([`Measurement`]): `psi` (compass: C_m = \[0 0 1\]), `psi,r` (compass and
//! gyro: rows ψ, r), `full` (the whole state, exactly: no estimator; every result is the LQR's).
//!
//! **Noise model and its defaults** ([`NoiseModel`]):
//! - V = diag(σ_ψ² + q_ψ²/12, σ_r²): heading sensor noise σ_ψ and the variance q_ψ²/12 of a
//!   uniform quantization error of step q_ψ (the `--noise-deg` and `--quantization-deg` of the
//!   realism options), gyro noise σ_r. Defaults σ_ψ = 0.5°, q_ψ = 0, σ_r = 0.1°/s.
//! - W = diag(σ_Y², σ_N²) on a sway force Y_d \[N\] and a yaw moment N_d \[N·m\] held over each
//!   sample, entering as the fins' force does: G = ∫₀^{T*} e^{A s} ds B0 (from one Van Loan
//!   exponential of \[\[A, B0\], \[0, 0\]\] T*). With wave or current disturbances in the realism
//!   options, σ² on each axis is their mean square (current² + Σ amplitude²/2 over the waves
//!   and the noise sinusoids, [`NoiseModel::from_realism`]); without them σ_Y = 1 N,
//!   σ_N = 0.1 N·m.
//!
//! Statuses are the LQR's ([`DareFailure`]), each reason restated for the filter: a mode not
//! observable from the measured outputs is the dual of an unreachable one, and a unit-circle
//! mode the process noise does not excite (W = 0) is the dual of one Q does not weight.
#![allow(non_snake_case)]

use nalgebra::{
    Complex, DMatrix, Matrix1, Matrix2, Matrix3, Matrix3x1, Matrix3x2, RowVector3, SMatrix,
};
use serde::{Deserialize, Serialize};

use crate::discretize::DiscreteModel;
use crate::error::{Error, Result, check_finite};
use crate::riccati::{DareFailure, DareSolution, NearlyLost, solve_dare};
use crate::vehicle::YawModel;

/// Which outputs the vehicle measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Measurement {
    /// Heading only (compass), C_m = \[0 0 1\].
    #[serde(rename = "psi")]
    Psi,
    /// Heading and yaw rate (compass and gyro), rows ψ and r.
    #[serde(rename = "psi,r")]
    PsiR,
    /// The whole state, exactly: no estimator (the LQR of the paper).
    #[serde(rename = "full")]
    Full,
}

impl Measurement {
    /// From `psi`, `psi,r` (or `r,psi`) and `full`.
    pub fn parse(text: &str) -> Option<Self> {
        let t: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        match t.as_str() {
            "psi" => Some(Measurement::Psi),
            "psi,r" | "r,psi" => Some(Measurement::PsiR),
            "full" => Some(Measurement::Full),
            _ => None,
        }
    }

    /// The name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Measurement::Psi => "psi",
            Measurement::PsiR => "psi,r",
            Measurement::Full => "full",
        }
    }

    /// Number of measured outputs.
    pub fn outputs(self) -> usize {
        match self {
            Measurement::Psi => 1,
            Measurement::PsiR => 2,
            Measurement::Full => 3,
        }
    }

    /// The rows of C_m (ψ first, then r, then v for `full`).
    pub fn rows(self) -> Vec<RowVector3<f64>> {
        let psi = RowVector3::new(0.0, 0.0, 1.0);
        let r = RowVector3::new(0.0, 1.0, 0.0);
        let v = RowVector3::new(1.0, 0.0, 0.0);
        match self {
            Measurement::Psi => vec![psi],
            Measurement::PsiR => vec![psi, r],
            Measurement::Full => vec![psi, r, v],
        }
    }
}

/// Where the estimate the control law uses comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum EstimatorForm {
    /// β_k from the prediction x̂\[k|k−1\] (MATLAB `'delayed'`, python-control `dlqe`'s form).
    Predictor,
    /// β_k from the filtered estimate x̂\[k|k\], which already uses y_k (MATLAB `'current'`).
    Current,
}

impl EstimatorForm {
    /// From `predictor` or `current`.
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim() {
            "predictor" => Some(EstimatorForm::Predictor),
            "current" => Some(EstimatorForm::Current),
            _ => None,
        }
    }

    /// The name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            EstimatorForm::Predictor => "predictor",
            EstimatorForm::Current => "current",
        }
    }
}

/// Default heading sensor noise σ_ψ \[deg\].
pub const DEFAULT_HEADING_NOISE_DEG: f64 = 0.5;
/// Default gyro noise σ_r \[deg/s\].
pub const DEFAULT_GYRO_NOISE_DEGPS: f64 = 0.1;
/// Default RMS of the sway force disturbance held over a sample \[N\].
pub const DEFAULT_SWAY_FORCE_N: f64 = 1.0;
/// Default RMS of the yaw moment disturbance held over a sample \[N·m\].
pub const DEFAULT_YAW_MOMENT_NM: f64 = 0.1;

/// The noise the filter is designed for (see the module docs for W, V and G).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct NoiseModel {
    /// Heading sensor noise σ_ψ \[deg\].
    pub heading_noise_deg: f64,
    /// Heading quantization step q_ψ \[deg\] (variance q_ψ²/12).
    pub quantization_deg: f64,
    /// Gyro noise σ_r \[deg/s\] (used with `psi,r`).
    pub gyro_noise_degps: f64,
    /// RMS σ_Y of the sway force disturbance, held over each sample \[N\].
    pub sway_force_n: f64,
    /// RMS σ_N of the yaw moment disturbance, held over each sample \[N·m\].
    pub yaw_moment_nm: f64,
}

impl Default for NoiseModel {
    fn default() -> Self {
        NoiseModel {
            heading_noise_deg: DEFAULT_HEADING_NOISE_DEG,
            quantization_deg: 0.0,
            gyro_noise_degps: DEFAULT_GYRO_NOISE_DEGPS,
            sway_force_n: DEFAULT_SWAY_FORCE_N,
            yaw_moment_nm: DEFAULT_YAW_MOMENT_NM,
        }
    }
}

/// The covariances of one filter problem: G (3×2), W (2×2) and V (p×p in the top-left corner
/// of a 2×2; the ψ channel first).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Covariances {
    /// Process noise input G.
    pub G: Matrix3x2<f64>,
    /// Process noise covariance W.
    pub W: Matrix2<f64>,
    /// Measurement noise covariance V (ψ, then r).
    pub V: Matrix2<f64>,
}

impl NoiseModel {
    /// Checks every value finite and non-negative, and V positive definite for `measurement`
    /// (σ_ψ² + q_ψ²/12 > 0; σ_r > 0 with the gyro).
    pub fn validate(&self, measurement: Measurement) -> Result<()> {
        for (name, v) in [
            ("heading_noise_deg", self.heading_noise_deg),
            ("quantization_deg", self.quantization_deg),
            ("gyro_noise_degps", self.gyro_noise_degps),
            ("sway_force_n", self.sway_force_n),
            ("yaw_moment_nm", self.yaw_moment_nm),
        ] {
            check_finite(name, v)?;
            if v < 0.0 {
                return Err(Error::invalid(name, v, "must be ≥ 0"));
            }
            if v > 1e100 {
                return Err(Error::invalid(
                    name,
                    crate::error::format_value(v),
                    "must be at most 1e100",
                ));
            }
        }
        if measurement != Measurement::Full {
            if self.heading_noise_deg == 0.0 && self.quantization_deg == 0.0 {
                return Err(Error::invalid(
                    "heading_noise_deg",
                    0,
                    "the filter needs a heading noise or quantization above zero (V > 0)",
                ));
            }
            if measurement == Measurement::PsiR && self.gyro_noise_degps == 0.0 {
                return Err(Error::invalid(
                    "gyro_noise_degps",
                    0,
                    "the filter needs a gyro noise above zero when it measures r (V > 0)",
                ));
            }
        }
        Ok(())
    }

    /// W, V and G for the plant `plant` sampled at `period` \[s\].
    pub fn covariances(&self, plant: &YawModel, period: f64) -> Result<Covariances> {
        let q = self.quantization_deg.to_radians();
        let V = Matrix2::new(
            self.heading_noise_deg.to_radians().powi(2) + q * q / 12.0,
            0.0,
            0.0,
            self.gyro_noise_degps.to_radians().powi(2),
        );
        let W = Matrix2::new(
            self.sway_force_n.powi(2),
            0.0,
            0.0,
            self.yaw_moment_nm.powi(2),
        );
        Ok(Covariances {
            G: process_input(plant, period)?,
            W,
            V,
        })
    }
}

/// G = ∫₀^T e^{A s} ds B0: a force and moment held over one sample, as the fins' are.
pub fn process_input(plant: &YawModel, period: f64) -> Result<Matrix3x2<f64>> {
    crate::error::check_positive("period", period)?;
    let mut m = SMatrix::<f64, 5, 5>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(plant.A * period));
    m.fixed_view_mut::<3, 2>(0, 3)
        .copy_from(&(plant.B0 * period));
    let e = crate::expm::expm(&m)
        .ok_or_else(|| Error::invalid("period", period, "the exponential is not finite"))?;
    Ok(e.fixed_view::<3, 2>(0, 3).into_owned())
}

/// A steady-state Kalman filter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KalmanDesign {
    /// The measured outputs.
    pub measurement: Measurement,
    /// The form the control law uses.
    pub form: EstimatorForm,
    /// C_m (p×3).
    pub C: DMatrix<f64>,
    /// Predictor gain L = A_d P C_mᵀ (C_m P C_mᵀ + V)⁻¹ (3×p).
    pub L: DMatrix<f64>,
    /// Innovation gain M = P C_mᵀ (C_m P C_mᵀ + V)⁻¹ (3×p).
    pub M: DMatrix<f64>,
    /// L C_m (3×3).
    pub LC: Matrix3<f64>,
    /// M C_m (3×3).
    pub MC: Matrix3<f64>,
    /// Prior error covariance P = cov(x\[k\] − x̂\[k|k−1\]).
    pub P: Matrix3<f64>,
    /// Posterior error covariance Z = (I − M C_m) P = cov(x\[k\] − x̂\[k|k\]).
    pub Z: Matrix3<f64>,
    /// Q_f = G W Gᵀ + q B_d B_dᵀ, the process noise covariance the filter was designed for.
    pub Qf: Matrix3<f64>,
    /// V (p×p).
    pub V: DMatrix<f64>,
    /// Fictitious input noise q of loop transfer recovery (0 for the filter proper).
    pub ltr_q: f64,
    /// Estimator poles eig(A_d − L C_m), largest modulus first.
    pub poles: Vec<Complex<f64>>,
    /// Relative residual of the dual DARE ([`crate::riccati::DareSolution::residual`]).
    pub riccati_residual: f64,
    /// Iterations of the dual DARE.
    pub iterations: usize,
}

impl KalmanDesign {
    /// Largest estimator pole modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.poles.first().map_or(0.0, |z| z.norm())
    }
}

/// Why no filter was returned: the dual DARE's status, with its reason stated for the filter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KalmanFailure {
    /// The dual DARE's status.
    pub dare: DareFailure,
    /// The reason, in terms of the filter.
    pub reason: String,
}

impl std::fmt::Display for KalmanFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}

fn restate(dare: DareFailure, measurement: Measurement) -> KalmanFailure {
    let mode =
        |re: f64, im: f64, modulus: f64| format!("λ = {re:.6}{im:+.6}i (|λ| = {modulus:.9})");
    let reason = match &dare {
        DareFailure::IndefiniteR => {
            "no stabilizing filter: the measurement noise covariance V is not positive definite"
                .to_string()
        }
        DareFailure::NotStabilizable { re, im, modulus } => format!(
            "no stabilizing filter: the mode {} is not observable from the measured outputs ({})",
            mode(*re, *im, *modulus),
            measurement.name()
        ),
        DareFailure::NotDetectable { re, im, modulus } => format!(
            "no stabilizing filter: the mode {} on the unit circle is not excited by the process noise G W Gᵀ",
            mode(*re, *im, *modulus)
        ),
        DareFailure::IllConditioned {
            re,
            im,
            modulus,
            lost,
            distance,
        } => format!(
            "no stabilizing filter could be certified: the mode {} is nearly {} (relative PBH distance {distance:.2e})",
            mode(*re, *im, *modulus),
            match lost {
                NearlyLost::Reachability => "unobservable from the measured outputs",
                NearlyLost::Observability => "unexcited by the process noise",
            }
        ),
        other => format!("no stabilizing filter: {other}"),
    };
    KalmanFailure { dare, reason }
}

/// Designs the filter for `measurement` (`psi` or `psi,r`; `full` needs none and is refused
/// with an [`Error`]) with fictitious input noise `ltr_q` ≥ 0 added to the process noise.
pub fn design(
    model: &DiscreteModel,
    measurement: Measurement,
    form: EstimatorForm,
    cov: &Covariances,
    ltr_q: f64,
) -> Result<std::result::Result<KalmanDesign, KalmanFailure>> {
    check_finite("ltr_q", ltr_q)?;
    if ltr_q < 0.0 {
        return Err(Error::invalid("ltr_q", ltr_q, "must be ≥ 0"));
    }
    let B = model.B_d;
    let Qf = cov.G * cov.W * cov.G.transpose() + B * B.transpose() * ltr_q;
    let Qf = (Qf + Qf.transpose()) * 0.5;
    Ok(match measurement {
        Measurement::Psi => {
            let C = SMatrix::<f64, 1, 3>::new(0.0, 0.0, 1.0);
            let V = Matrix1::new(cov.V[(0, 0)]);
            solve_dare(&model.A_d.transpose(), &C.transpose(), &Qf, &V)
                .map_err(|e| restate(e, measurement))
                .and_then(|sol| finish(measurement, form, &C, &V, &Qf, ltr_q, sol))
        }
        Measurement::PsiR => {
            let C = SMatrix::<f64, 2, 3>::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0);
            solve_dare(&model.A_d.transpose(), &C.transpose(), &Qf, &cov.V)
                .map_err(|e| restate(e, measurement))
                .and_then(|sol| finish(measurement, form, &C, &cov.V, &Qf, ltr_q, sol))
        }
        Measurement::Full => {
            return Err(Error::invalid(
                "measurement",
                "full",
                "the whole state is measured: there is no filter to design",
            ));
        }
    })
}

/// The gains and covariances from the dual DARE's solution.
fn finish<const P: usize>(
    measurement: Measurement,
    form: EstimatorForm,
    C: &SMatrix<f64, P, 3>,
    V: &SMatrix<f64, P, P>,
    Qf: &Matrix3<f64>,
    ltr_q: f64,
    sol: DareSolution<3, P>,
) -> std::result::Result<KalmanDesign, KalmanFailure> {
    let Pm = sol.P;
    let L: SMatrix<f64, 3, P> = sol.K.transpose();
    // M = P Cᵀ S⁻¹ with S = C P Cᵀ + V symmetric positive definite.
    let S = C * Pm * C.transpose() + V;
    let PCt = Pm * C.transpose();
    let M: SMatrix<f64, 3, P> = match S.cholesky() {
        Some(ch) => ch.solve(&PCt.transpose()).transpose(),
        None => {
            return Err(restate(DareFailure::IndefiniteR, measurement));
        }
    };
    let LC = L * C;
    let MC = M * C;
    let Z = (Matrix3::identity() - MC) * Pm;
    let Z = (Z + Z.transpose()) * 0.5;
    Ok(KalmanDesign {
        measurement,
        form,
        C: DMatrix::from_column_slice(P, 3, C.as_slice()),
        L: DMatrix::from_column_slice(3, P, L.as_slice()),
        M: DMatrix::from_column_slice(3, P, M.as_slice()),
        LC,
        MC,
        P: Pm,
        Z,
        Qf: *Qf,
        V: DMatrix::from_column_slice(P, P, V.as_slice()),
        ltr_q,
        poles: sol.closed_loop_poles,
        riccati_residual: sol.residual,
        iterations: sol.iterations,
    })
}

/// One step of the filter in the chosen form, for a simulation: holds x̂\[k|k−1\].
#[derive(Debug, Clone)]
pub struct Estimator {
    A: Matrix3<f64>,
    B: Matrix3x1<f64>,
    d: Matrix3x1<f64>,
    L: DMatrix<f64>,
    M: DMatrix<f64>,
    C: DMatrix<f64>,
    form: EstimatorForm,
    prior: Matrix3x1<f64>,
}

impl Estimator {
    /// The filter of `design` on `model`, starting from the prediction `x0`.
    pub fn new(design: &KalmanDesign, model: &DiscreteModel, x0: Matrix3x1<f64>) -> Self {
        Estimator {
            A: model.A_d,
            B: model.B_d,
            d: model.d,
            L: design.L.clone(),
            M: design.M.clone(),
            C: design.C.clone(),
            form: design.form,
            prior: x0,
        }
    }

    /// The prediction x̂\[k|k−1\].
    pub fn prior(&self) -> Matrix3x1<f64> {
        self.prior
    }

    /// The estimate the control law uses at sample k from the measurements `y` (ψ first):
    /// x̂\[k|k−1\] for the predictor form, x̂\[k|k\] for the current form.
    pub fn estimate(&self, y: &[f64]) -> Matrix3x1<f64> {
        match self.form {
            EstimatorForm::Predictor => self.prior,
            EstimatorForm::Current => self.prior + fixed3(&(&self.M * self.innovation(y))),
        }
    }

    fn innovation(&self, y: &[f64]) -> nalgebra::DVector<f64> {
        let p = self.C.nrows();
        let yv = nalgebra::DVector::from_column_slice(&y[..p]);
        yv - &self.C * self.prior
    }

    /// Advances to x̂\[k+1|k\] after the law chose `beta` from the measurements `y`.
    pub fn update(&mut self, y: &[f64], beta: f64) {
        let innov = self.innovation(y);
        self.prior = match self.form {
            EstimatorForm::Predictor => {
                self.A * self.prior + self.B * beta + self.d + fixed3(&(&self.L * innov))
            }
            EstimatorForm::Current => {
                let post = self.prior + fixed3(&(&self.M * innov));
                self.A * post + self.B * beta + self.d
            }
        };
    }
}

fn fixed3(v: &nalgebra::DVector<f64>) -> Matrix3x1<f64> {
    Matrix3x1::new(v[0], v[1], v[2])
}
