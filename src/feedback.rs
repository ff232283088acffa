//! The output-feedback block of one design point, as typed results and as plain data (the
//! `estimator` object of `bauv analyze --measure psi|psi,r --json`): the Kalman filter of
//! [`crate::control::kalman`], the LQG loop of [`crate::control::lqg`] and, when asked, the
//! loop transfer recovery curve.
//!
//! Every margin here is of a loop broken at the fin input β: `lqg.margins` of the loop with
//! the estimator in it, L_LQG(z) = K_L (zI − A_L)⁻¹ B_L, and `lqg.full_state_margins` of the
//! paper's full-state loop L(z) = K_a (zI − A_a)⁻¹ B_a (the design summary's `margins`), so
//! the two stand side by side.

use serde::{Deserialize, Serialize};

use crate::analysis::{Cx, DesignPoint, DesignSpec};
use crate::control::kalman::{self, EstimatorForm, Measurement, NoiseModel};
use crate::control::lqg::{self, LqgDesign};
use crate::error::Result;
use crate::margins::Margins;

/// What the output-feedback design uses. Defaults: heading only, current form, the default
/// noise model, no recovery curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct FeedbackSpec {
    /// The measured outputs.
    pub measurement: Measurement,
    /// The estimator form the law uses.
    pub form: EstimatorForm,
    /// The noise the filter is designed for.
    pub noise: NoiseModel,
    /// Fictitious input noise values q of the recovery curve (empty: no curve).
    pub ltr: Vec<f64>,
}

impl Default for FeedbackSpec {
    fn default() -> Self {
        FeedbackSpec {
            measurement: Measurement::Psi,
            form: EstimatorForm::Current,
            noise: NoiseModel::default(),
            ltr: Vec::new(),
        }
    }
}

impl FeedbackSpec {
    /// Checks the noise model for the measurement and the recovery values (each finite, ≥ 0,
    /// at most [`lqg::MAX_LTR_Q`], at most [`lqg::MAX_LTR_POINTS`] of them).
    pub fn validate(&self) -> Result<()> {
        self.noise.validate(self.measurement)?;
        if self.ltr.len() > lqg::MAX_LTR_POINTS {
            return Err(crate::Error::invalid(
                "ltr",
                format!("{} values", self.ltr.len()),
                format!("at most {} values", lqg::MAX_LTR_POINTS),
            ));
        }
        for &q in &self.ltr {
            crate::error::check_finite("ltr", q)?;
            if !(0.0..=lqg::MAX_LTR_Q).contains(&q) {
                return Err(crate::Error::invalid(
                    "ltr",
                    crate::error::format_value(q),
                    format!("each q must lie in [0, {:e}]", lqg::MAX_LTR_Q),
                ));
            }
        }
        Ok(())
    }
}

impl FeedbackSpec {
    /// [`FeedbackSpec::validate`] for a run over many plants or points (`what`: "a sweep",
    /// "a tuning", …): a recovery curve is refused there, it belongs to one design point.
    pub fn validate_for(&self, what: &str) -> Result<()> {
        self.validate()?;
        if let Some(q) = self.ltr.first() {
            return Err(crate::Error::invalid(
                "ltr",
                crate::error::format_value(*q),
                format!(
                    "the recovery curve belongs to one design point (`bauv analyze`), not to {what}"
                ),
            ));
        }
        Ok(())
    }
}

/// The filter a run used, in brief (Monte Carlo summaries, tuning outcomes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct FeedbackNote {
    /// The measured outputs.
    pub measurement: Measurement,
    /// The estimate the law uses.
    pub form: EstimatorForm,
    /// Largest estimator pole modulus (on the model the filter was designed on).
    pub estimator_spectral_radius: f64,
}

impl FeedbackNote {
    /// The note of a filter.
    pub fn of(k: &crate::control::kalman::KalmanDesign) -> Self {
        FeedbackNote {
            measurement: k.measurement,
            form: k.form,
            estimator_spectral_radius: k.spectral_radius(),
        }
    }
}

/// The filter alone for a design point's model (`Ok(None)` for full measurement), or why
/// there is none.
pub fn filter(
    spec: &DesignSpec,
    model: &crate::discretize::DiscreteModel,
    fb: &FeedbackSpec,
) -> Result<std::result::Result<Option<crate::control::kalman::KalmanDesign>, String>> {
    fb.validate()?;
    if fb.measurement == Measurement::Full {
        return Ok(Ok(None));
    }
    let cov = fb.noise.covariances(&spec.plant()?, model.period)?;
    Ok(kalman::design(model, fb.measurement, fb.form, &cov, 0.0)?
        .map(Some)
        .map_err(|e| e.reason))
}

/// The output-feedback design at a design point, or why there is none.
pub fn design(
    spec: &DesignSpec,
    point: &DesignPoint,
    fb: &FeedbackSpec,
) -> Result<std::result::Result<LqgDesign, String>> {
    fb.validate()?;
    let cov = fb.noise.covariances(&spec.plant()?, point.model.period)?;
    let lqr = match &point.lqr {
        Ok(d) => d,
        Err(e) => return Ok(Err(format!("no LQR design: {e}"))),
    };
    Ok(
        match kalman::design(&point.model, fb.measurement, fb.form, &cov, 0.0)? {
            Ok(k) => Ok(lqg::design(&point.model, lqr, k)),
            Err(e) => Err(e.reason),
        },
    )
}

/// The filter as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct EstimatorSummary {
    /// Predictor gain L, row by row (3 rows, one column per measured output, ψ first).
    pub gain_l: Vec<Vec<f64>>,
    /// Innovation gain M, row by row.
    pub gain_m: Vec<Vec<f64>>,
    /// Prior error covariance P = cov(x − x̂\[k|k−1\]) (rad, rad/s, m/s).
    pub error_covariance: [[f64; 3]; 3],
    /// Posterior error covariance Z = cov(x − x̂\[k|k\]).
    pub posterior_covariance: [[f64; 3]; 3],
    /// Estimator poles eig(A_d − L C_m), largest modulus first.
    pub poles: Vec<Cx>,
    /// Largest estimator pole modulus.
    pub spectral_radius: f64,
    /// Relative residual of the dual DARE.
    pub riccati_residual: f64,
}

/// The LQG loop as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LqgSummary {
    /// Eigenvalues of the 7 × 7 closed loop, largest modulus first.
    pub closed_loop_poles: Vec<Cx>,
    /// Largest closed-loop pole modulus.
    pub spectral_radius: f64,
    /// Largest distance between the closed-loop poles and the union of the LQR and
    /// estimator poles, matched pole by pole (the separation check).
    pub separation_error: f64,
    /// The separation identity on the characteristic polynomial
    /// ([`LqgDesign::separation_residual`]).
    pub separation_residual: f64,
    /// Margins of the loop with the estimator, broken at β.
    pub margins: Margins,
    /// Margins of the full-state loop, broken at β.
    pub full_state_margins: Margins,
}

/// One point of the recovery curve as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RecoveryPointSummary {
    /// Fictitious input noise q.
    pub q: f64,
    /// Why there is no filter at this q.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Estimator poles.
    pub estimator_poles: Vec<Cx>,
    /// Relative residual of the filter's dual DARE.
    pub riccati_residual: Option<f64>,
    /// Margins of the loop with the estimator, broken at β.
    pub margins: Option<Margins>,
    /// max_ω |L_LQG − L_LQR| / |1 + L_LQR| on the grid.
    pub loop_gap: Option<f64>,
}

/// The recovery curve as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RecoverySummary {
    /// Zeros of the transfer from β to the measurements (see [`lqg::measured_zeros`]).
    pub measured_zeros: Vec<Cx>,
    /// Those outside the unit circle: they stop the recovery.
    pub blocking_zeros: Vec<Cx>,
    /// For heading alone, the estimator poles the recovery tends to
    /// ([`lqg::recovery_limit_poles`]); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit_poles: Option<Vec<Cx>>,
    /// The curve, in the order of the q given.
    pub points: Vec<RecoveryPointSummary>,
    /// Disk margin at the largest q over the full-state loop's.
    pub disk_margin_recovered: Option<f64>,
}

/// The `estimator` object of `bauv analyze --measure`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FeedbackSummary {
    /// `psi` or `psi,r`.
    pub measurement: String,
    /// `predictor` or `current`.
    pub form: String,
    /// The noise model.
    pub noise: NoiseModel,
    /// Process noise covariance W on (sway force \[N\], yaw moment \[N·m\]).
    pub w: [[f64; 2]; 2],
    /// Process noise input G = ∫₀^{T*} e^{As} ds B0, row by row.
    pub g: [[f64; 2]; 3],
    /// Measurement noise covariance V (rad², (rad/s)²), row by row.
    pub v: Vec<Vec<f64>>,
    /// `stabilizing` or `no_stabilizing_solution`.
    pub status: String,
    /// Why there is no design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The filter.
    pub estimator: Option<EstimatorSummary>,
    /// The LQG loop.
    pub lqg: Option<LqgSummary>,
    /// The recovery curve, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recovery: Option<RecoverySummary>,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn m3(m: &nalgebra::Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn cxs(v: &[nalgebra::Complex<f64>]) -> Vec<Cx> {
    v.iter().map(|&z| z.into()).collect()
}

/// The output-feedback block of a design point; `None` for `full` (nothing to estimate).
pub fn summary(
    spec: &DesignSpec,
    point: &DesignPoint,
    fb: &FeedbackSpec,
) -> Result<Option<FeedbackSummary>> {
    if fb.measurement == Measurement::Full {
        return Ok(None);
    }
    let design = design(spec, point, fb)?;
    let plant = spec.plant()?;
    let cov = fb.noise.covariances(&plant, point.model.period)?;
    let p = fb.measurement.outputs();
    let mut s = FeedbackSummary {
        measurement: fb.measurement.name().into(),
        form: fb.form.name().into(),
        noise: fb.noise,
        w: std::array::from_fn(|i| std::array::from_fn(|j| cov.W[(i, j)])),
        g: std::array::from_fn(|i| std::array::from_fn(|j| cov.G[(i, j)])),
        v: (0..p)
            .map(|i| (0..p).map(|j| cov.V[(i, j)]).collect())
            .collect(),
        status: "stabilizing".into(),
        reason: None,
        estimator: None,
        lqg: None,
        recovery: None,
    };
    match &design {
        Ok(d) => {
            let k = &d.kalman;
            s.estimator = Some(EstimatorSummary {
                gain_l: rows(&k.L),
                gain_m: rows(&k.M),
                error_covariance: m3(&k.P),
                posterior_covariance: m3(&k.Z),
                poles: cxs(&k.poles),
                spectral_radius: k.spectral_radius(),
                riccati_residual: k.riccati_residual,
            });
            let eig = d.closed_loop_eigenvalues(&point.model);
            s.lqg = Some(LqgSummary {
                spectral_radius: eig.first().map_or(0.0, |z| z.norm()),
                separation_error: lqg::match_error(&d.closed_loop_poles, &eig),
                separation_residual: d.separation_residual,
                closed_loop_poles: cxs(&eig),
                margins: d.margins_sampled(&point.model, &plant, &spec.fins),
                full_state_margins: point
                    .lqr
                    .as_ref()
                    .map(|l| crate::margins::of_lqr_sampled(l, &point.model, &plant, &spec.fins))
                    .expect("an LQG design has an LQR design"),
            });
        }
        Err(reason) => {
            s.status = "no_stabilizing_solution".into();
            s.reason = Some(reason.clone());
        }
    }
    if let (false, Ok(lqr)) = (fb.ltr.is_empty(), &point.lqr) {
        let points = lqg::recovery(&point.model, lqr, fb.measurement, fb.form, &cov, &fb.ltr)?;
        let zeros = lqg::measured_zeros(&point.model, fb.measurement);
        let full = crate::margins::of_lqr(lqr, &point.model);
        let largest = points
            .iter()
            .filter(|p| p.margins.is_some())
            .max_by(|a, b| a.q.total_cmp(&b.q));
        s.recovery = Some(RecoverySummary {
            blocking_zeros: cxs(&zeros
                .iter()
                .copied()
                .filter(|z| z.norm() >= 1.0)
                .collect::<Vec<_>>()),
            measured_zeros: cxs(&zeros),
            limit_poles: (fb.measurement == Measurement::Psi)
                .then(|| cxs(&lqg::recovery_limit_poles(&point.model))),
            disk_margin_recovered: largest
                .and_then(|p| p.margins)
                .map(|m| m.disk_margin / full.disk_margin),
            points: points
                .into_iter()
                .map(|p| RecoveryPointSummary {
                    q: p.q,
                    reason: p.reason,
                    estimator_poles: cxs(&p.estimator_poles),
                    riccati_residual: p.riccati_residual,
                    margins: p.margins,
                    loop_gap: p.loop_gap,
                })
                .collect(),
        });
    }
    Ok(Some(s))
}
