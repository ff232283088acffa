//! COMPUTE: one module per study kind, each turning its payload of a [`crate::study::Study`]
//! into plain result data (numbers only, `Serialize + Deserialize`). Figures and reports
//! present that data and never compute it.

pub mod atlas;
pub mod claims;
pub mod output_feedback;
pub mod paper;
pub mod robustness;

use serde::{Deserialize, Serialize};

use crate::study::{Study, StudyKind};

/// The `format_version` of a report's `results.json`, the stored [`Results`]: it changes when a
/// member is renamed, removed or changes meaning (not when one is added).
pub const RESULTS_FORMAT_VERSION: &str = "1";

/// The results of a study, one variant per kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Results {
    /// A paper reproduction.
    Paper(Box<paper::PaperResults>),
    /// A design-space atlas.
    Sweep(Box<atlas::AtlasResults>),
    /// A robustness study.
    Robustness(Box<robustness::RobustnessResults>),
}

impl Results {
    /// Checks results read from a file anyone may have edited (a `results.json` handed to
    /// `bauv redraw`) as a study file is checked: every name that becomes a file name, array
    /// shapes against the grids they claim, sizes within the study limits. The error names
    /// the field path (`cases[0].spec.name`).
    pub fn validate(&self) -> Result<(), crate::study::fields::FieldError> {
        match self {
            Results::Paper(r) => r.validate(),
            Results::Sweep(r) => r.validate(),
            Results::Robustness(r) => r.validate(),
        }
    }

    /// The study's name.
    pub fn name(&self) -> &str {
        match self {
            Results::Paper(r) => &r.name,
            Results::Sweep(r) => &r.name,
            Results::Robustness(r) => &r.name,
        }
    }
}

/// Runs a study: validates it (a `Study` built by hand may not be) and computes its results.
pub fn run_study(study: &Study) -> crate::Result<Results> {
    study
        .validate()
        .map_err(|e| crate::Error::invalid(e.path, "", e.message))?;
    let (name, title, model) = (&study.name, &study.title, &study.model);
    Ok(match &study.kind {
        StudyKind::Paper(p) => Results::Paper(Box::new(paper::run(name, title, model, p)?)),
        StudyKind::Sweep(a) => Results::Sweep(Box::new(atlas::run(name, title, model, a)?)),
        StudyKind::Robustness(r) => {
            Results::Robustness(Box::new(robustness::run(name, title, model, r)?))
        }
    })
}
