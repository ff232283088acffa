//! The results of a paper study: the model, the fin forcing, each case's figures of merit,
//! trace and flags, the tunings and the claims, as plain numbers that serialize both ways;
//! their checks when read back.

use super::*;

use serde::{Deserialize, Serialize};

use super::claims::ClaimResult;
use crate::analysis::{Cx, DesignSummary};
use crate::control::lqr::LqrWeights;
use crate::margins::{self, FrequencyResponse, Margins};
use crate::sim::step::StepFigures;
use crate::study::fields::{FieldError, check_name, check_robust_outcome, check_trace, too_many};
use crate::trace::Trace;
use crate::tune::{self, TuneOutcome};
use crate::vehicle::Vehicle;

impl PaperResults {
    /// Checks results read from a file anyone may have edited (`bauv redraw`): every name
    /// that becomes a file name, the figures' files distinct, and the arrays a figure draws
    /// of matching lengths.
    pub fn validate(&self) -> Result<(), FieldError> {
        check_name("name", &self.name)?;
        too_many("cases", self.cases.len())?;
        too_many("probes", self.probes.len())?;
        too_many("tuning", self.tuning.len())?;
        for (i, c) in self.cases.iter().enumerate() {
            check_name(&format!("cases[{i}].spec.name"), &c.spec.name)?;
        }
        for (i, t) in self.tuning.iter().enumerate() {
            check_name(&format!("tuning[{i}].spec.name"), &t.spec.name)?;
            if let Some(r) = &t.robust {
                check_robust_outcome(&format!("tuning[{i}].robust"), r)?;
            }
        }
        if let Some(f) = &self.output_feedback {
            too_many("output_feedback.cases", f.cases.len())?;
            for (i, c) in f.cases.iter().enumerate() {
                let p = format!("output_feedback.cases[{i}]");
                check_name(&format!("{p}.name"), &c.name)?;
                too_many(&format!("{p}.loops"), c.loops.len())?;
                too_many(&format!("{p}.recovery"), c.recovery.len())?;
                for (j, l) in c.loops.iter().enumerate() {
                    for (name, curve) in [
                        ("heading_deg", &l.heading_deg),
                        ("bias_deg", &l.bias_deg),
                        ("heading_error_deg", &l.heading_error_deg),
                        ("sway_error_mps", &l.sway_error_mps),
                    ] {
                        if let Some(k) = curve {
                            crate::study::fields::length(
                                &format!("{p}.loops[{j}].{name}.y"),
                                k.y.len(),
                                k.x.len(),
                            )?;
                        }
                    }
                }
            }
        }
        figure_stems(
            self.cases.iter().map(|c| c.spec.name.as_str()),
            self.tuning.iter().map(|t| t.spec.name.as_str()),
            self.output_feedback
                .iter()
                .flat_map(|f| f.cases.iter().map(|c| c.name.as_str())),
            ".spec",
        )
        .map_err(|mut e| {
            e.path = e.path.replacen("tune[", "tuning[", 1);
            e
        })?;
        let traces = self
            .cases
            .iter()
            .enumerate()
            .filter_map(|(i, c)| Some((format!("cases[{i}].trace"), c.trace.as_ref()?)))
            .chain(self.tuning.iter().enumerate().flat_map(|(i, t)| {
                [
                    (format!("tuning[{i}].tuned_trace"), t.tuned_trace.as_ref()),
                    (
                        format!("tuning[{i}].reference_trace"),
                        t.reference_trace.as_ref(),
                    ),
                    (format!("tuning[{i}].robust_trace"), t.robust_trace.as_ref()),
                ]
                .into_iter()
                .filter_map(|(p, t)| Some((p, t?)))
            }));
        for (p, t) in traces {
            check_trace(&p, t)?;
        }
        let f = &self.fin_forcing;
        let (k, m) = (f.bias_deg.len(), f.phase.len());
        for (name, rows) in [
            ("fin_force", &f.fin_force),
            ("fin_moment", &f.fin_moment),
            ("pair_force", &f.pair_force),
            ("pair_moment", &f.pair_moment),
        ] {
            crate::study::fields::shape(&format!("fin_forcing.{name}"), rows, k, m)?;
        }
        crate::study::fields::length("fin_forcing.mean_fin_force", f.mean_fin_force.len(), k)?;
        crate::study::fields::length("fin_forcing.mean_fin_moment", f.mean_fin_moment.len(), k)?;
        Ok(())
    }
}

/// Everything the paper report shows, as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PaperResults {
    /// Study name.
    pub name: String,
    /// Report title.
    pub title: String,
    /// Sections to draw, in order.
    pub sections: Vec<Section>,
    /// Output points per fin period of the simulations.
    pub points_per_period: usize,
    /// The continuous model.
    pub model: ModelData,
    /// Fin forcing over one period.
    pub fin_forcing: FinForcingData,
    /// The paper's CFD tables.
    pub cfd_tables: CfdTables,
    /// The cases, in study order.
    pub cases: Vec<CaseResult>,
    /// Cases the claims need beyond the study's ([`claims::PROBES`]), simulated but not drawn.
    pub probes: Vec<CaseResult>,
    /// The paper's claims against the measurements (those whose cases the study simulates).
    pub claims: Vec<ClaimResult>,
    /// Claims left out because they need a case the study does not have.
    pub claims_left_out: usize,
    /// Tuned weights against the study's, one per `tune` entry.
    pub tuning: Vec<TuningResult>,
    /// The output-feedback comparison (when the section is drawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_feedback: Option<super::output_feedback::OutputFeedbackResults>,
}

/// One constrained tuning, with the study's weights at the same design point for comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TuningResult {
    /// What was asked.
    pub spec: TuneSpec,
    /// What the tuner returned.
    pub outcome: TuneOutcome,
    /// The study's weights at this design point.
    pub reference_weights: LqrWeights,
    /// Their gain (`None` without a stabilizing solution).
    pub reference_gain: Option<[f64; 4]>,
    /// Their closed-loop poles, largest modulus first.
    pub reference_poles: Vec<Cx>,
    /// Their step figures, judged like the tuned ones.
    pub reference: Option<StepFigures>,
    /// Their closed-loop spectral radius.
    pub reference_spectral_radius: Option<f64>,
    /// Margins of their LQR loop, broken at β.
    #[serde(default)]
    pub reference_margins: Option<Margins>,
    /// The tuned step, as drawn (not for infeasible specs, where nothing was tuned).
    pub tuned_trace: Option<Trace>,
    /// The step with the study's weights, as drawn.
    pub reference_trace: Option<Trace>,
    /// The robust tuning, for an entry with a `robust` block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<tune::RobustTuneOutcome>,
    /// The step with the robust weights, as drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_trace: Option<Trace>,
}

/// The vehicle model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ModelData {
    /// Parameters.
    pub vehicle: Vehicle,
    /// A, row by row.
    pub a: [[f64; 3]; 3],
    /// B0, row by row.
    pub b0: [[f64; 2]; 3],
    /// Eigenvalues of A, largest real part first.
    pub open_loop_poles: Vec<Cx>,
    /// Those in the right half-plane.
    pub unstable_poles: Vec<Cx>,
    /// True when some pole has a positive real part.
    pub directionally_unstable: bool,
}

/// Fin force and moment over one fin period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FinForcingData {
    /// Frequency \[Hz\].
    pub freq: f64,
    /// Fin position for the pair's moment \[m\].
    pub d_cg: f64,
    /// Bias angles \[deg\].
    pub bias_deg: Vec<f64>,
    /// Phase t/T_f, 0 to 1.
    pub phase: Vec<f64>,
    /// One fin's sway force f_y \[N\], per bias.
    pub fin_force: Vec<Vec<f64>>,
    /// One fin's yaw moment m_y \[N·m\], per bias.
    pub fin_moment: Vec<Vec<f64>>,
    /// The pair's F_y \[N\], per bias.
    pub pair_force: Vec<Vec<f64>>,
    /// The pair's M_z \[N·m\] at d_cg, per bias.
    pub pair_moment: Vec<Vec<f64>>,
    /// Period means of f_y \[N\], per bias.
    pub mean_fin_force: Vec<f64>,
    /// Period means of m_y \[N·m\], per bias.
    pub mean_fin_moment: Vec<f64>,
}

/// The paper's CFD tables (dimensionless coefficients, as printed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CfdTables {
    /// Table 1: (bias \[deg\], mean C_Y, mean C_M).
    pub mean_coefficients: Vec<[f64; 3]>,
    /// Table 2: harmonic n and four coefficients (force ×2, moment ×2) at β = 0°.
    pub harmonics_bias_0: Vec<[f64; 5]>,
    /// Table 3: the same at β = 20°.
    pub harmonics_bias_20: Vec<[f64; 5]>,
}

impl Default for CfdTables {
    fn default() -> Self {
        CfdTables {
            mean_coefficients: vec![[0.0, 0.0, 0.0], [10.0, 1.52, -0.14], [20.0, 2.74, -0.26]],
            harmonics_bias_0: vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, -5.62, -5.16, 0.90, 1.11],
                [2.0, 0.08, -0.05, -0.01, 0.0],
                [3.0, -1.31, 0.8, -0.17, 0.0],
                [4.0, 0.09, -0.02, -0.01, 0.01],
            ],
            harmonics_bias_20: vec![
                [0.0, 2.74, 0.0, -0.26, 0.0],
                [1.0, -6.75, -4.98, 0.75, 0.65],
                [2.0, -0.68, 2.54, 0.01, -0.14],
                [3.0, -1.1, 0.63, -0.13, 0.04],
                [4.0, 0.15, 0.14, -0.03, 0.04],
            ],
        }
    }
}

/// Figures of merit of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CaseMetrics {
    /// Largest |β| \[deg\].
    pub max_abs_bias_deg: f64,
    /// Largest |F_y| of the pair \[N\].
    pub max_abs_force_pair: f64,
    /// Largest |M_z| of the pair \[N·m\].
    pub max_abs_moment_pair: f64,
    /// Largest |f_y| of one fin \[N\].
    pub max_abs_force_fin: f64,
    /// Largest |m_y| of one fin \[N·m\].
    pub max_abs_moment_fin: f64,
    /// Largest distance of the intersample heading from the line through the samples, after
    /// the first two samples \[deg\].
    pub intersample_deg: f64,
    /// Largest sideslip angle of the vehicle's mean motion, atan(|v̄|/U) with v̄ the mean of v
    /// over each whole fin period \[deg\]: what the small-motion question is about.
    pub max_mean_sideslip_deg: f64,
    /// Largest instantaneous sideslip angle atan(|v|/U), the fin-period oscillation included
    /// \[deg\].
    pub max_instantaneous_sideslip_deg: f64,
    /// Largest |r̄| of the fin-period means of r \[deg/s\].
    pub max_mean_yaw_rate_degps: f64,
    /// Largest instantaneous |r| \[deg/s\].
    pub max_abs_yaw_rate_degps: f64,
    /// Step response (optimal cases).
    pub step: Option<CaseStep>,
    /// Tracking (inverse cases).
    pub tracking: Option<TrackingFigures>,
}

/// Step-response figures of a case, in degrees: the crate's step figures
/// ([`crate::sim::step::StepFigures`], the one definition, settling rule included) that the
/// report shows, with the set point and the intersample mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CaseStep {
    /// Set point \[deg\].
    pub setpoint_deg: f64,
    /// ±2 % settling time of the intersample heading \[s\].
    pub settling_time: Option<f64>,
    /// Largest heading opposite to the set point \[deg\].
    pub wrong_way_deg: f64,
    /// First-sample heading y\[1\] \[deg\].
    pub first_sample_deg: f64,
    /// Overshoot \[deg\].
    pub overshoot_deg: f64,
    /// Peak-to-peak heading over the last 5 s \[deg\].
    pub ripple_deg: f64,
    /// Largest |ψ\[k\] − ψ*| over the samples of the last 5 s \[deg\].
    pub terminal_sample_error_deg: f64,
    /// Mean of the intersample heading over the whole fin periods of the last 5 s \[deg\].
    pub intersample_mean_deg: f64,
}

/// Tracking figures, in degrees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrackingFigures {
    /// First sample counted (the relative degree).
    pub from_sample: usize,
    /// max |y_a\[k\] − y_r\[k\]| \[deg\].
    pub sample_error_deg: f64,
    /// max |ψ(t) − y_r(t)| over t ≥ `from_sample`·T* \[deg\].
    pub heading_error_deg: f64,
    /// max |ψ(t) − y_r(t)| over the whole run, the initial intervals included \[deg\].
    pub heading_error_run_deg: f64,
    /// max |ψ(t) − y_a(t)| over the whole run \[deg\].
    pub modified_output_gap_deg: f64,
    /// R² of a sinusoid at ω_r fitted to the sampled v over the last reference period.
    pub v_sinusoid_r2: f64,
    /// R² of a sinusoid at ω_r fitted to the sampled r over the last reference period.
    pub r_sinusoid_r2: f64,
}

/// One simulated case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CaseResult {
    /// The case as specified.
    pub spec: CaseSpec,
    /// T* \[s\].
    pub sample_period_s: f64,
    /// The design point.
    pub design: DesignSummary,
    /// Largest zero modulus.
    pub max_zero_modulus: f64,
    /// Largest distance from a zero the paper prints to the nearest zero computed here
    /// (`None` when the case gives none).
    pub paper_zero_error: Option<f64>,
    /// Closed-loop poles of this case's controller.
    pub closed_loop_poles: Vec<Cx>,
    /// Why the controller could not be designed, if so.
    pub failure: Option<String>,
    /// Figures of merit (absent when the controller failed).
    pub metrics: Option<CaseMetrics>,
    /// Where the case leaves the model's validity or hides something, as numbers.
    pub flags: Vec<Flag>,
    /// The time response as drawn (absent when the controller failed).
    pub trace: Option<Trace>,
    /// Frequency response of this case's loop, broken at the fin input β (the LQR loop
    /// L = K_a (zI − A_a)⁻¹ B_a for optimal cases, the inverse controller's feedback loop
    /// L = K (zI − A_d)⁻¹ B_d for inverse cases), on [`LOOP_RESPONSE_POINTS`] log-spaced
    /// frequencies up to π/T* plus the margins' frequencies; absent when the controller failed
    /// or the `margins` section is not drawn. Its margins are [`CaseResult::loop_margins`].
    #[serde(default)]
    pub loop_response: Option<FrequencyResponse>,
}

/// Log-spaced frequencies of a case's loop response, over [`LOOP_RESPONSE_DECADES`] decades
/// below π/T*.
pub const LOOP_RESPONSE_POINTS: usize = 300;
/// Decades below π/T* where a case's loop response starts.
pub const LOOP_RESPONSE_DECADES: f64 = 2.5;

impl CaseResult {
    /// The margins of this case's loop, broken at β: `design.margins` (LQR) for an optimal
    /// case, `design.inverse.margins` for an inverse one.
    pub fn loop_margins(&self) -> Option<&Margins> {
        match self.spec.controller {
            ControllerKind::Optimal => self.design.margins.as_ref(),
            ControllerKind::Inverse => self.design.inverse.margins.as_ref(),
        }
    }

    /// The sampled-data delay margin of the same loop, where the margins section computed it.
    pub fn loop_sampled_delay(&self) -> Option<&margins::SampledDelayMargin> {
        match self.spec.controller {
            ControllerKind::Optimal => self.design.sampled_delay_margin.as_ref(),
            ControllerKind::Inverse => self.design.inverse.sampled_delay_margin.as_ref(),
        }
    }
}

/// Sideslip above which the linear small-motion model is in doubt \[deg\].
pub(crate) const SIDESLIP_LIMIT_DEG: f64 = 10.0;
/// Largest bias of the CFD data the fin model is fitted to \[deg\].
pub(crate) const CFD_BIAS_LIMIT_DEG: f64 = 20.0;
/// Fraction of [`CFD_BIAS_LIMIT_DEG`] from which a bias is near the edge of the data.
pub(crate) const CFD_NEAR: f64 = 0.75;
/// Offset of the intersample mean from the set point worth saying \[deg\].
pub(crate) const MEAN_OFFSET_DEG: f64 = 0.05;
/// Distance from the stabilizability line worth saying \[m\].
pub(crate) const STABILIZABILITY_NEAR_M: f64 = 0.05;

/// Something a reader of a case must know, with its numbers (the report words it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "flag", rename_all = "snake_case")]
pub enum Flag {
    /// The mean motion's sideslip leaves the small-motion model.
    Sideslip {
        /// Largest atan(|v̄|/U) of the fin-period means of v \[deg\].
        max_mean_deg: f64,
        /// Largest instantaneous atan(|v|/U), fin-period oscillation included \[deg\].
        max_instantaneous_deg: f64,
        /// Largest |r̄| of the fin-period means of r \[deg/s\].
        max_mean_yaw_rate_degps: f64,
        /// The limit \[deg\].
        limit_deg: f64,
    },
    /// |β| near or beyond the CFD data's largest bias.
    BiasOutsideData {
        /// Largest |β| \[deg\].
        max_deg: f64,
        /// The data's largest bias \[deg\].
        limit_deg: f64,
    },
    /// The intersample heading's mean sits off the set point while the samples are on it.
    MeanOffset {
        /// The intersample mean over the last 5 s \[deg\].
        mean_deg: f64,
        /// The set point \[deg\].
        setpoint_deg: f64,
    },
    /// The design point is near where the unstable mode becomes unreachable.
    NearUnreachable {
        /// d_cg of the line \[m\].
        line_m: f64,
        /// The design point's distance from it \[m\].
        distance_m: f64,
    },
}
