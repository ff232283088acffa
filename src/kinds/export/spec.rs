//! The payload of a `"kind": "export"` study file and its validation.

use serde::{Deserialize, Serialize};

use crate::analysis::DesignSpec;
use crate::export::{ExportSpec, FreqSchedule, Law, RunSpec};
use crate::feedback::FeedbackSpec;
use crate::study::fields::{FieldError, ModelSpec};

/// The law of an exported controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// LQR with integral action (the study's `weights`).
    #[default]
    Optimal,
    /// The inverse (trajectory-tracking) law.
    Inverse,
}

/// The controller to export: a design point (the study's vehicle, fins and weights), its law,
/// what the vehicle measures and, optionally, a schedule over the fin frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ExportEntry {
    /// Design fin frequency f \[Hz\] (with a schedule, one of its frequencies).
    pub freq: f64,
    /// Fin position d_cg \[m\].
    pub d_cg: f64,
    /// Fin periods per sample (default 4).
    #[serde(default = "four")]
    pub n_s: u32,
    /// `optimal` (default) or `inverse`.
    #[serde(default)]
    pub law: LawKind,
    /// The optimal law's test runs step to this heading \[deg\] (default 15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setpoint_deg: Option<f64>,
    /// The inverse law's reference amplitude d* \[deg\] (default 15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_deg: Option<f64>,
    /// The inverse law's reference frequency ω_r \[rad/s\] (default 0.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega_r: Option<f64>,
    /// The inverse law's tracking polynomial \[p_{r−1}, …, p₀\] (default deadbeat).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tracking: Vec<f64>,
    /// Output feedback: what is measured and the filter's noise (default: the whole state).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<FeedbackSpec>,
    /// A schedule over the fin frequency (optimal law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<FreqSchedule>,
    /// Verification frequencies between two nodes of the schedule (default 8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify_points: Option<usize>,
    /// The test runs of `vectors.csv`.
    #[serde(default)]
    pub runs: RunSpec,
}

fn four() -> u32 {
    4
}

/// The payload of an export study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ExportStudy {
    /// The controller to export.
    pub export: ExportEntry,
}

/// The study-file path of a field of [`ExportSpec`].
fn path_of(field: &str) -> String {
    let f = match field {
        "schedule_freq" => "schedule",
        "duration" => "runs.duration_s",
        "noise_deg" => "runs.noise_deg",
        "gyro_noise_degps" => "runs.gyro_noise_degps",
        f if f.starts_with("q") || f == "mu" => return format!("weights.{f}"),
        f if f.starts_with("vehicle") || f.starts_with("fins") || f.starts_with("weights") => {
            return f.to_string();
        }
        "freq" | "d_cg" | "n_s" | "setpoint_deg" | "amplitude_deg" | "omega_r" | "tracking"
        | "verify_points" => field,
        f => {
            return format!("export.{f}");
        }
    };
    format!("export.{f}")
}

impl ExportStudy {
    /// The library request: the study's model with the entry.
    pub fn request(&self, model: &ModelSpec) -> Result<ExportSpec, FieldError> {
        let e = &self.export;
        let given = |name: &str, v: Option<f64>| -> Result<(), FieldError> {
            match v {
                Some(v) => Err(FieldError::bad(
                    &format!("export.{name}"),
                    v,
                    &format!("does not apply to the {} law", law_name(e.law)),
                )),
                None => Ok(()),
            }
        };
        let law = match e.law {
            LawKind::Optimal => {
                given("amplitude_deg", e.amplitude_deg)?;
                given("omega_r", e.omega_r)?;
                if let Some(p) = e.tracking.first() {
                    return Err(FieldError::bad(
                        "export.tracking",
                        p,
                        "does not apply to the optimal law",
                    ));
                }
                Law::Optimal {
                    setpoint_deg: e.setpoint_deg.unwrap_or(15.0),
                }
            }
            LawKind::Inverse => {
                given("setpoint_deg", e.setpoint_deg)?;
                Law::Inverse {
                    amplitude_deg: e.amplitude_deg.unwrap_or(15.0),
                    omega_r: e.omega_r.unwrap_or(0.2),
                }
            }
        };
        if let (None, Some(v)) = (&e.schedule, e.verify_points) {
            return Err(FieldError::bad(
                "export.verify_points",
                v,
                "applies to a schedule (export.schedule)",
            ));
        }
        let feedback = e.feedback.clone();
        Ok(ExportSpec {
            design: DesignSpec {
                vehicle: model.vehicle.clone(),
                fins: model.fins.clone(),
                freq: e.freq,
                d_cg: e.d_cg,
                n_s: e.n_s,
                weights: model.weights,
                tracking: e.tracking.clone(),
            },
            law,
            feedback,
            schedule: e.schedule,
            runs: e.runs,
            verify_points: e.verify_points.unwrap_or(8),
        })
    }

    /// Checks every value of the entry (and sizes the work); the study's model is checked
    /// with the study.
    pub fn validate(&self) -> Result<(), FieldError> {
        let spec = self.request(&ModelSpec::default())?;
        spec.validate().map_err(|e| {
            let mut f = FieldError::from_lib("", e);
            f.path = path_of(&f.path);
            f
        })
    }
}

/// `optimal` or `inverse`.
pub fn law_name(l: LawKind) -> &'static str {
    match l {
        LawKind::Optimal => "optimal",
        LawKind::Inverse => "inverse",
    }
}
