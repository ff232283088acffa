//! The payload of a `"kind": "robustness"` study file and its validation.

use super::*;

use serde::{Deserialize, Serialize};

use crate::analysis::DesignSpec;
use crate::robust::montecarlo::{SearchSettings, Spec};
use crate::robust::{Realism, RobustRequest, Uncertainty};
use crate::sim::step::StepSpec;
use crate::study::fields::Axis;
use crate::study::fields::{FieldError, ModelSpec, at_least_one, finite, positive};
use crate::tune::{Objective, RobustTuning, TuneSettings, TuneSpecs};

crate::discretize::has_operating_point!(RobustTuneEntry);

pub use crate::sizing::MAX_FAN;
pub use crate::sizing::MAX_ROBUSTNESS_POINTS as MAX_POINTS;
pub use crate::sizing::MAX_ROBUSTNESS_STUDY_SAMPLES as MAX_STUDY_SAMPLES;
/// Probabilities at which each figure's empirical CDF is stored.
pub const CDF_POINTS: usize = 101;

/// One design point of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RobustPoint {
    /// Name (unique; names its files).
    pub name: String,
    /// f \[Hz\].
    pub freq: f64,
    /// Nominal d_cg \[m\].
    pub d_cg: f64,
    /// n_s (default 4).
    #[serde(default = "four")]
    pub n_s: u32,
}

fn four() -> u32 {
    4
}

/// A robust tuning at one design point, under the study's uncertainty, realism and seed (the
/// validation stream is the study's samples' stream): [`crate::tune::tune_robust`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RobustTuneEntry {
    /// Name (unique; names its figures).
    pub name: String,
    /// f \[Hz\].
    pub freq: f64,
    /// Nominal d_cg \[m\].
    pub d_cg: f64,
    /// n_s (default 4).
    #[serde(default = "four")]
    pub n_s: u32,
    /// The tuning specs, nominal and per sample.
    pub specs: TuneSpecs,
    /// Numerical settings of the nominal tuner.
    #[serde(default)]
    pub settings: TuneSettings,
    /// What is optimized.
    #[serde(default)]
    pub objective: Objective,
    /// The required probability (with `min_probability`).
    #[serde(default)]
    pub min_probability: Option<f64>,
    /// Confidence of the lower bounds.
    #[serde(default = "confidence")]
    pub confidence: f64,
    /// Initial scenarios (default: from the sample-size bound).
    #[serde(default)]
    pub scenarios: Option<usize>,
    /// Analysis samples per round.
    #[serde(default = "thousand")]
    pub analysis_samples: usize,
    /// Rounds at most.
    #[serde(default = "rounds")]
    pub max_rounds: usize,
    /// Validation samples.
    #[serde(default = "validation_samples")]
    pub validation_samples: usize,
    /// Seed of the tuning and analysis streams.
    #[serde(default = "two")]
    pub tuning_seed: u64,
}

fn confidence() -> f64 {
    0.95
}
fn thousand() -> usize {
    1000
}
fn rounds() -> usize {
    4
}
fn validation_samples() -> usize {
    20_000
}
fn two() -> u64 {
    2
}

impl RobustTuneEntry {
    /// The robust tuning request under the study's uncertainty, realism and seed.
    pub fn tuning(&self, study: &RobustnessStudy) -> RobustTuning {
        RobustTuning {
            uncertainty: study.uncertainty.clone(),
            realism: study.realism.clone(),
            objective: self.objective,
            min_probability: self.min_probability,
            confidence: self.confidence,
            scenarios: self.scenarios,
            analysis_samples: self.analysis_samples,
            max_rounds: self.max_rounds,
            validation_samples: self.validation_samples,
            seed: study.seed,
            tuning_seed: self.tuning_seed,
            feedback: study.feedback.clone(),
        }
    }

    pub(super) fn point(&self, model: &ModelSpec) -> DesignSpec {
        DesignSpec {
            vehicle: model.vehicle.clone(),
            fins: model.fins.clone(),
            freq: self.freq,
            d_cg: self.d_cg,
            n_s: self.n_s,
            weights: model.weights,
            tracking: Vec::new(),
        }
    }
}

pub use crate::sizing::MAX_TUNINGS;

/// The robust atlas of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RobustAtlasSpec {
    /// Frequencies \[Hz\].
    pub freq: Axis,
    /// Nominal fin positions \[m\].
    pub d_cg: Axis,
    /// n_s (default 4).
    #[serde(default = "four")]
    pub n_s: u32,
    /// Samples per grid point.
    pub samples: usize,
}

/// The payload of a `"kind": "robustness"` study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RobustnessStudy {
    /// The uncertain parameters.
    pub uncertainty: Uncertainty,
    /// The design points.
    pub points: Vec<RobustPoint>,
    /// Samples per design point.
    pub samples: usize,
    /// Seed.
    #[serde(default = "one")]
    pub seed: u64,
    /// The set-point step (default: 15°, 30 s, 20 points per fin period).
    #[serde(default)]
    pub step: StepSpec,
    /// Actuator and sensor effects in the step (default: none).
    #[serde(default)]
    pub realism: Realism,
    /// Specs whose probability is estimated.
    #[serde(default)]
    pub specs: Vec<Spec>,
    /// The worst-case search.
    #[serde(default)]
    pub search: SearchSettings,
    /// Sampled responses drawn in each point's fan (default 24).
    #[serde(default = "fan")]
    pub fan: usize,
    /// The robust atlas (none by default).
    #[serde(default)]
    pub atlas: Option<RobustAtlasSpec>,
    /// Robust tunings (none by default).
    #[serde(default)]
    pub tune: Vec<RobustTuneEntry>,
    /// Output feedback at the points and in the tunings: the LQR on a Kalman estimate from
    /// these measurements, the filter designed on the nominal model (`bauv robust --measure`,
    /// `bauv tune --robust --measure`; none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackSpec>,
}

fn one() -> u64 {
    1
}

fn fan() -> usize {
    24
}

impl RobustnessStudy {
    pub(super) fn request(&self, model: &ModelSpec, p: &RobustPoint) -> RobustRequest {
        RobustRequest {
            design: DesignSpec {
                vehicle: model.vehicle.clone(),
                fins: model.fins.clone(),
                freq: p.freq,
                d_cg: p.d_cg,
                n_s: p.n_s,
                weights: model.weights,
                tracking: Vec::new(),
            },
            uncertainty: self.uncertainty.clone(),
            samples: self.samples,
            seed: self.seed,
            step: self.step,
            realism: self.realism.clone(),
            specs: self.specs.clone(),
            search: self.search,
            feedback: self.feedback.clone(),
        }
    }

    /// Checks every value and the size of the work.
    pub fn validate(&self) -> Result<(), FieldError> {
        let lib = FieldError::from_lib;
        self.uncertainty
            .validate()
            .map_err(|e| lib("uncertainty", e))?;
        if self.points.is_empty() || self.points.len() > MAX_POINTS {
            return Err(FieldError::bad(
                "points",
                format!("{} points", self.points.len()),
                &format!("needs 1 to {MAX_POINTS} points"),
            ));
        }
        if self.samples == 0 || self.samples > MAX_STUDY_SAMPLES {
            return Err(FieldError::bad(
                "samples",
                self.samples,
                &format!("must be 1 to {MAX_STUDY_SAMPLES}"),
            ));
        }
        if self.fan > MAX_FAN {
            return Err(FieldError::bad(
                "fan",
                self.fan,
                &format!("at most {MAX_FAN}"),
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            let at = |f: &str| format!("points[{i}].{f}");
            point_name(
                &at("name"),
                &p.name,
                self.points[..i].iter().map(|q| q.name.as_str()),
            )?;
            positive(&at("freq"), p.freq)?;
            finite(&at("d_cg"), p.d_cg)?;
            at_least_one(&at("n_s"), p.n_s)?;
            if p.n_s > 1000 {
                return Err(FieldError::bad(&at("n_s"), p.n_s, "at most 1000"));
            }
            self.step
                .validate_per_sample("", p.freq)
                .map_err(|e| lib("step", e))?;
        }
        self.realism.validate().map_err(|e| lib("realism", e))?;
        if let Some(fb) = &self.feedback {
            fb.validate_for("a robustness study")
                .map_err(|e| lib("feedback", e))?;
            if self.atlas.is_some() {
                return Err(FieldError::bad(
                    "feedback",
                    fb.measurement.name(),
                    "applies to the points and the tunings; the robust atlas designs for the measured state (leave it out, or the feedback block)",
                ));
            }
        }
        let estimating = self
            .feedback
            .as_ref()
            .is_some_and(|f| f.measurement == crate::control::kalman::Measurement::PsiR);
        if self.realism.gyro_noise_degps > 0.0 && !estimating {
            return Err(FieldError::bad(
                "realism.gyro_noise_degps",
                self.realism.gyro_noise_degps,
                "the gyro is read only by an estimator that measures psi,r (a feedback block)",
            ));
        }
        if self.realism.disturbance.varies() {
            for p in &self.points {
                let points = self.step.output_points(p.freq);
                crate::sizing::disturbed_run(
                    self.samples,
                    points,
                    self.realism.disturbance.component_count(),
                )
                .map_err(|e| lib("", e))?;
            }
        }
        if self.tune.len() > MAX_TUNINGS {
            return Err(FieldError::bad(
                "tune",
                format!("{} tunings", self.tune.len()),
                &format!("at most {MAX_TUNINGS}"),
            ));
        }
        for (i, t) in self.tune.iter().enumerate() {
            let at = |f: &str| format!("tune[{i}].{f}");
            point_name(
                &at("name"),
                &t.name,
                self.tune[..i].iter().map(|q| q.name.as_str()),
            )?;
            positive(&at("freq"), t.freq)?;
            finite(&at("d_cg"), t.d_cg)?;
            at_least_one(&at("n_s"), t.n_s)?;
            t.operating_point()
                .validate()
                .map_err(|e| lib(&format!("tune[{i}]"), e))?;
            t.specs
                .validate(&at("specs"))
                .map_err(|e| lib(&at("specs"), e))?;
            t.settings
                .validate(&at("settings"))
                .map_err(|e| lib(&at("settings"), e))?;
            if t.settings.family != crate::tune::Family::Diagonal {
                return Err(FieldError::bad(
                    &at("settings.family"),
                    "\"full\"",
                    "robust tuning searches the diagonal family only",
                ));
            }
            crate::sizing::tune(
                t.freq,
                t.n_s,
                t.settings.duration,
                t.settings.points_per_period,
            )
            .map_err(|e| lib(&at("settings"), e))?;
            t.tuning(self)
                .validate(&format!("tune[{i}]"))
                .map_err(|e| lib(&format!("tune[{i}]"), e))?;
        }
        if let Some(a) = &self.atlas {
            for (name, axis) in [("atlas.freq", &a.freq), ("atlas.d_cg", &a.d_cg)] {
                let v = axis.values();
                if v.is_empty() || v.len() > 200 {
                    return Err(FieldError::bad(name, v.len(), "needs 1 to 200 values"));
                }
                for x in v {
                    finite(name, x)?;
                    if name == "atlas.freq" {
                        positive(name, x)?;
                    }
                }
            }
            at_least_one("atlas.n_s", a.n_s)?;
            let work = a.freq.values().len() * a.d_cg.values().len() * a.samples;
            if a.samples == 0 || work > crate::robust::atlas::MAX_EVALUATIONS {
                return Err(FieldError::bad(
                    "atlas.samples",
                    a.samples,
                    &format!(
                        "must be at least 1, with frequencies × fin positions × samples at most {}",
                        crate::robust::atlas::MAX_EVALUATIONS
                    ),
                ));
            }
        }
        Ok(())
    }
}
