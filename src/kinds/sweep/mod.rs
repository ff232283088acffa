//! The design-space atlas (`"kind": "sweep"`): where the pulse transfer function becomes
//! nonminimum phase as the fin frequency, the fin position d_cg and the sampling multiple n_s
//! vary, and what the choice costs in gains, closed-loop speed, bias, intersample ripple and
//! loop margins (the LQR loop broken at the fin input β, from the sweep records).
//!
//! [`spec`] is the payload of the study file, [`results`] what it stores, [`compute`] the
//! computation ([`run`]: a [`SweepStudy`] into [`SweepResults`]); `report` presents the
//! results.

pub mod compute;
#[cfg(feature = "report")]
pub mod report;
pub mod results;
pub mod spec;

pub use compute::*;
pub use results::*;
pub use spec::*;

use crate::study::fields::{FieldError, ModelSpec};

/// The sweep kind (`"kind": "sweep"`).
pub struct Kind;

impl super::Kind for Kind {
    type Spec = SweepStudy;
    type Results = SweepResults;

    fn validate(spec: &SweepStudy) -> Result<(), FieldError> {
        spec.validate()
    }

    fn compute(
        name: &str,
        title: &str,
        model: &ModelSpec,
        spec: &SweepStudy,
    ) -> crate::Result<SweepResults> {
        run(name, title, model, spec)
    }

    fn check(results: &SweepResults) -> Result<(), FieldError> {
        results.validate()
    }

    fn name(results: &SweepResults) -> &str {
        &results.name
    }
}
