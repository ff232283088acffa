//! The robustness study (`"kind": "robustness"`): Monte Carlo of several design points under
//! one stated uncertainty (each with the nominal LQR gain on every sampled plant), the fan of
//! sampled responses, the sensitivity ranking, the robust atlas of P(stable) and
//! P(nonminimum phase) over (f, d_cg), and robust tunings.
//!
//! [`spec`] is the payload of the study file, [`results`] what it stores, [`compute`] the
//! computation ([`run`]: a [`RobustnessStudy`] into [`RobustnessResults`]); `report`
//! presents the results.

pub mod compute;
#[cfg(feature = "report")]
pub mod report;
pub mod results;
pub mod spec;

pub use compute::*;
pub use results::*;
pub use spec::*;

use crate::study::fields::{FieldError, ModelSpec};

/// The robustness kind (`"kind": "robustness"`).
pub struct Kind;

impl super::Kind for Kind {
    type Spec = RobustnessStudy;
    type Results = RobustnessResults;

    fn validate(spec: &RobustnessStudy) -> Result<(), FieldError> {
        spec.validate()
    }

    fn compute(
        name: &str,
        title: &str,
        model: &ModelSpec,
        spec: &RobustnessStudy,
    ) -> crate::Result<RobustnessResults> {
        run(name, title, model, spec)
    }

    fn check(results: &RobustnessResults) -> Result<(), FieldError> {
        results.validate()
    }

    fn name(results: &RobustnessResults) -> &str {
        &results.name
    }
}
