//! The payload of a `"kind": "sweep"` study file and its validation.

use serde::{Deserialize, Serialize};

use crate::sim::step::StepSpec;
pub use crate::study::fields::Axis;
use crate::study::fields::{FieldError, at_least_one, finite, positive};

pub use crate::sizing::MAX_AXIS;
pub use crate::sizing::MAX_BOUNDARY_FREQS;
pub use crate::sizing::MAX_DURATION;

/// The payload of a `"kind": "sweep"` study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SweepStudy {
    /// Heading set point of the steps \[deg\].
    #[serde(default = "default_setpoint_deg")]
    pub setpoint_deg: f64,
    /// The atlas.
    pub sweep: SweepSpec,
    /// Output feedback: also map the margins of the LQR loop with a Kalman filter from these
    /// measurements in it (`bauv sweep --measure`; none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackSpec>,
}

fn default_setpoint_deg() -> f64 {
    15.0
}

/// The design-space atlas: where the zeros leave the unit disk and what that costs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct SweepSpec {
    /// Fin frequencies of the maps \[Hz\].
    pub freq: Axis,
    /// Fin positions of the maps \[m\].
    pub d_cg: Axis,
    /// Sampling multiples, one map each.
    pub n_s: Vec<u32>,
    /// Frequencies at which the minimum-phase boundary is located (finer than the map).
    pub boundary_freq_count: usize,
    /// n_s of the zero trajectories and gain curves.
    pub trajectory_n_s: u32,
    /// Frequencies of the zero trajectories against d_cg \[Hz\].
    pub trajectory_freqs: Vec<f64>,
    /// Fin positions of the zero trajectories against frequency \[m\].
    pub trajectory_dcgs: Vec<f64>,
    /// Design point of the n_s trade-off: frequency \[Hz\].
    pub tradeoff_freq: f64,
    /// Design point of the n_s trade-off: fin position \[m\].
    pub tradeoff_d_cg: f64,
    /// n_s values of the trade-off.
    pub tradeoff_n_s: Vec<u32>,
    /// Simulated time of the set-point steps \[s\].
    pub duration: f64,
    /// Intersample points per fin period of the step figures.
    pub points_per_period: usize,
}

impl Default for SweepSpec {
    fn default() -> Self {
        SweepSpec {
            freq: Axis::Range {
                start: 2.0,
                stop: 12.0,
                count: 41,
            },
            d_cg: Axis::Range {
                start: -0.3,
                stop: 0.3,
                count: 41,
            },
            n_s: vec![1, 2, 4, 8],
            boundary_freq_count: 201,
            trajectory_n_s: 4,
            trajectory_freqs: vec![6.0, 8.0],
            trajectory_dcgs: vec![0.0, 0.15],
            tradeoff_freq: 8.0,
            tradeoff_d_cg: 0.0,
            tradeoff_n_s: vec![1, 2, 3, 4, 5, 6, 7, 8],
            duration: 30.0,
            points_per_period: 20,
        }
    }
}

impl SweepSpec {
    /// The set-point step at every point of the atlas.
    pub fn step(&self, setpoint_deg: f64) -> StepSpec {
        StepSpec {
            setpoint_deg,
            horizon: self.duration,
            points_per_period: self.points_per_period,
            ..StepSpec::default()
        }
    }
}

impl SweepStudy {
    /// Checks every value the atlas will use, before anything is computed.
    pub fn validate(&self) -> Result<(), FieldError> {
        let a = &self.sweep;
        crate::sizing::heading_deg("setpoint_deg", self.setpoint_deg)
            .map_err(|e| FieldError::from_lib("", e))?;
        if let Some(fb) = &self.feedback {
            fb.validate_for("an atlas")
                .map_err(|e| FieldError::from_lib("feedback", e))?;
            if fb.measurement == crate::control::kalman::Measurement::Full {
                return Err(FieldError::bad(
                    "feedback.measurement",
                    "full",
                    "the full state is the atlas's own margin maps; measure psi or psi,r",
                ));
            }
        }
        for (name, axis) in [("sweep.freq", &a.freq), ("sweep.d_cg", &a.d_cg)] {
            let n = match axis {
                Axis::Range { count, .. } => *count,
                Axis::List(v) => v.len(),
            };
            if n > MAX_AXIS {
                return Err(FieldError::bad(
                    name,
                    format!("{n} values"),
                    &format!("at most {MAX_AXIS} values per axis"),
                ));
            }
            if let Axis::Range { start, stop, .. } = axis {
                finite(&format!("{name}.start"), *start)?;
                finite(&format!("{name}.stop"), *stop)?;
            }
            let v = axis.values();
            if v.len() < 2 {
                return Err(FieldError::bad(name, v.len(), "needs at least two values"));
            }
            for x in v {
                finite(name, x)?;
                if name == "sweep.freq" {
                    positive(name, x)?;
                }
            }
        }
        for (name, list) in [
            ("sweep.n_s", &a.n_s),
            ("sweep.tradeoff_n_s", &a.tradeoff_n_s),
        ] {
            if list.is_empty() {
                return Err(FieldError::bad(name, "[]", "needs at least one value"));
            }
            if list.len() > 64 {
                return Err(FieldError::bad(
                    name,
                    format!("a list of {}", list.len()),
                    "at most 64 values",
                ));
            }
            for (i, &n) in list.iter().enumerate() {
                at_least_one(&format!("{name}[{i}]"), n)?;
                if n > 1000 {
                    return Err(FieldError::bad(&format!("{name}[{i}]"), n, "at most 1000"));
                }
            }
        }
        at_least_one("sweep.trajectory_n_s", a.trajectory_n_s)?;
        if !(2..=MAX_BOUNDARY_FREQS).contains(&a.boundary_freq_count) {
            return Err(FieldError::bad(
                "sweep.boundary_freq_count",
                a.boundary_freq_count,
                &format!("must be 2 to {MAX_BOUNDARY_FREQS}"),
            ));
        }
        for (name, list) in [
            ("sweep.trajectory_freqs", &a.trajectory_freqs),
            ("sweep.trajectory_dcgs", &a.trajectory_dcgs),
        ] {
            if list.len() > 10 {
                return Err(FieldError::bad(
                    name,
                    format!("a list of {}", list.len()),
                    "at most 10 values",
                ));
            }
        }
        for (i, f) in a.trajectory_freqs.iter().enumerate() {
            positive(&format!("sweep.trajectory_freqs[{i}]"), *f)?;
        }
        for (i, d) in a.trajectory_dcgs.iter().enumerate() {
            finite(&format!("sweep.trajectory_dcgs[{i}]"), *d)?;
        }
        positive("sweep.tradeoff_freq", a.tradeoff_freq)?;
        finite("sweep.tradeoff_d_cg", a.tradeoff_d_cg)?;
        positive("sweep.duration", a.duration)?;
        if a.duration > MAX_DURATION {
            return Err(FieldError::bad(
                "sweep.duration",
                a.duration,
                &format!("at most {MAX_DURATION} s"),
            ));
        }
        if a.points_per_period == 0 || a.points_per_period > 1000 {
            return Err(FieldError::bad(
                "sweep.points_per_period",
                a.points_per_period,
                "must be 1 to 1000",
            ));
        }
        Ok(())
    }
}
