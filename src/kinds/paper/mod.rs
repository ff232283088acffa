//! The paper reproduction: the model, the fin forcing, the zeros, and the eight cases of the
//! paper's Sec. 6 (optimal and inverse control × 8 and 6 Hz × d_cg = 0 and 0.15 m), each
//! simulated with the intersample motion, the paper's claims checked against them
//! ([`claims`]), the output-feedback section ([`output_feedback`]) and constrained tunings of
//! the LQR weights.
//!
//! [`spec`] is the payload of a `"kind": "paper"` study file, [`results`] what it stores,
//! [`compute`] the computation ([`run`]: a [`PaperStudy`] into [`PaperResults`]);
//! `report` presents the results.

pub mod claims;
pub mod compute;
pub mod output_feedback;
#[cfg(feature = "report")]
pub mod report;
pub mod results;
pub mod spec;

pub use compute::*;
pub use results::*;
pub use spec::*;

use crate::study::fields::{FieldError, ModelSpec};

/// The paper kind (`"kind": "paper"`).
pub struct Kind;

impl super::Kind for Kind {
    type Spec = PaperStudy;
    type Results = PaperResults;

    fn validate(spec: &PaperStudy) -> Result<(), FieldError> {
        spec.validate()
    }

    fn compute(
        name: &str,
        title: &str,
        model: &ModelSpec,
        spec: &PaperStudy,
    ) -> crate::Result<PaperResults> {
        run(name, title, model, spec)
    }

    fn check(results: &PaperResults) -> Result<(), FieldError> {
        results.validate()
    }

    fn name(results: &PaperResults) -> &str {
        &results.name
    }
}
