//! The results of a robustness study: each point's Monte Carlo summary, its fan of responses
//! and distributions, the robust atlas and the robust tunings; their checks when read back.

use super::*;

use serde::{Deserialize, Serialize};

use crate::robust::Uncertainty;
use crate::robust::atlas::RobustAtlas;
use crate::robust::montecarlo::{Figure, RobustSummary};
use crate::study::fields::{FieldError, check_name};
use crate::trace::Trace;
use crate::tune::RobustTuneOutcome;

/// A robust tuning's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RobustTuneResult {
    /// What was asked.
    pub spec: RobustTuneEntry,
    /// What it returned.
    pub outcome: RobustTuneOutcome,
    /// The step of the robust weights on the nominal plant, as drawn.
    pub robust_trace: Option<Trace>,
    /// The step of the nominal tune's weights, as drawn.
    pub nominal_trace: Option<Trace>,
}

/// A sampled response of the fan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FanTrace {
    /// Sample index.
    pub index: u64,
    /// Stable loop.
    pub stable: bool,
    /// Times of the heading \[s\] (decimated to its envelope).
    pub t: Vec<f64>,
    /// Heading \[deg\].
    pub psi_deg: Vec<f64>,
    /// Bias at each sample \[deg\], at t = kT*.
    pub beta_deg: Vec<f64>,
}

/// A figure's empirical CDF: its values at probabilities 0, 1/(CDF_POINTS − 1), …, 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Cdf {
    /// The figure.
    pub figure: Figure,
    /// Values (type-7 quantiles); empty when no sample has the figure.
    pub values: Vec<f64>,
}

/// One design point's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PointResults {
    /// Name.
    pub name: String,
    /// T* \[s\].
    pub period: f64,
    /// The Monte Carlo summary.
    pub summary: RobustSummary,
    /// Empirical CDFs of the figures.
    pub cdfs: Vec<Cdf>,
    /// The fan.
    pub fan: Vec<FanTrace>,
}

/// Everything the robustness report shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RobustnessResults {
    /// Study name.
    pub name: String,
    /// Report title.
    pub title: String,
    /// The uncertainty.
    pub uncertainty: Uncertainty,
    /// Samples per point.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Heading set point \[deg\].
    pub setpoint_deg: f64,
    /// The design points.
    pub points: Vec<PointResults>,
    /// The robust atlas.
    pub atlas: Option<RobustAtlas>,
    /// The robust tunings.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tuning: Vec<RobustTuneResult>,
}

/// The figures whose CDFs are stored.
pub const CDF_FIGURES: [Figure; 8] = [
    Figure::SpectralRadius,
    Figure::SettlingS,
    Figure::MaxBiasDeg,
    Figure::WrongWayDeg,
    Figure::RippleDeg,
    Figure::DiskMargin,
    Figure::GainMarginUpper,
    Figure::PhaseMarginDeg,
];

/// A point's name: a plain file name, unlike every name before it (it names the point's
/// figures).
pub(super) fn point_name<'a>(
    field: &str,
    name: &str,
    mut before: impl Iterator<Item = &'a str>,
) -> Result<(), FieldError> {
    check_name(field, name)?;
    if before.any(|q| q == name) {
        return Err(FieldError::bad(field, name, "names must be unique"));
    }
    Ok(())
}

impl RobustnessResults {
    /// Checks results read from a file anyone may have edited (`bauv redraw`): names that
    /// become file names (each point's fan), counts within the study limits, every CDF empty
    /// or of [`CDF_POINTS`] values, each fan trace's heading one value per time, and the
    /// robust atlas's maps of its axes' shape.
    pub fn validate(&self) -> Result<(), FieldError> {
        use crate::study::fields::{length, shape};
        check_name("name", &self.name)?;
        if self.points.len() > MAX_POINTS {
            return Err(FieldError::bad(
                "points",
                format!("{} points", self.points.len()),
                &format!("at most {MAX_POINTS}"),
            ));
        }
        if self.samples > MAX_STUDY_SAMPLES {
            return Err(FieldError::bad(
                "samples",
                self.samples,
                &format!("at most {MAX_STUDY_SAMPLES}"),
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            let at = |f: &str| format!("points[{i}].{f}");
            point_name(
                &at("name"),
                &p.name,
                self.points[..i].iter().map(|q| q.name.as_str()),
            )?;
            if p.fan.len() > MAX_FAN {
                return Err(FieldError::bad(
                    &at("fan"),
                    format!("{} traces", p.fan.len()),
                    &format!("at most {MAX_FAN}"),
                ));
            }
            for (j, c) in p.cdfs.iter().enumerate() {
                if !c.values.is_empty() {
                    length(
                        &format!("points[{i}].cdfs[{j}].values"),
                        c.values.len(),
                        CDF_POINTS,
                    )?;
                }
            }
            for (j, f) in p.fan.iter().enumerate() {
                length(
                    &format!("points[{i}].fan[{j}].psi_deg"),
                    f.psi_deg.len(),
                    f.t.len(),
                )?;
            }
        }
        if let Some(a) = &self.atlas {
            let (nf, nd) = (a.freq.len(), a.d_cg.len());
            for (path, n) in [("atlas.freq", nf), ("atlas.d_cg", nd)] {
                if n == 0 || n > crate::kinds::sweep::MAX_AXIS {
                    return Err(FieldError::bad(
                        path,
                        format!("an axis of {n} values"),
                        &format!("must hold 1 to {} values", crate::kinds::sweep::MAX_AXIS),
                    ));
                }
            }
            shape("atlas.stable", &a.stable, nf, nd)?;
            shape("atlas.nonminimum_phase", &a.nonminimum_phase, nf, nd)?;
        }
        if self.tuning.len() > MAX_TUNINGS {
            return Err(FieldError::bad(
                "tuning",
                format!("{} tunings", self.tuning.len()),
                &format!("at most {MAX_TUNINGS}"),
            ));
        }
        for (i, t) in self.tuning.iter().enumerate() {
            point_name(
                &format!("tuning[{i}].spec.name"),
                &t.spec.name,
                self.tuning[..i].iter().map(|q| q.spec.name.as_str()),
            )?;
            crate::study::fields::check_robust_outcome(
                &format!("tuning[{i}].outcome"),
                &t.outcome,
            )?;
            for (name, tr) in [
                ("robust_trace", &t.robust_trace),
                ("nominal_trace", &t.nominal_trace),
            ] {
                if let Some(tr) = tr {
                    crate::study::fields::check_trace(&format!("tuning[{i}].{name}"), tr)?;
                }
            }
        }
        Ok(())
    }
}
