//! The export study (`"kind": "export"`): the controller of a design point, or a schedule
//! over the fin frequency, taken to the vehicle as dependency-free C99 ([`crate::export`]),
//! its report beside the C files, so that a fork's CI ships them as an artifact.
//!
//! [`spec`] is the payload of the study file, [`results`] what it stores, [`compute`] the
//! computation; `report` presents the results and writes the files.

pub mod compute;
#[cfg(feature = "report")]
pub mod report;
pub mod results;
pub mod spec;

pub use compute::run;
pub use results::ExportResults;
pub use spec::{ExportEntry, ExportStudy, LawKind};

use crate::study::fields::{FieldError, ModelSpec};

/// The export kind (`"kind": "export"`).
pub struct Kind;

impl super::Kind for Kind {
    type Spec = ExportStudy;
    type Results = ExportResults;

    fn validate(spec: &ExportStudy) -> Result<(), FieldError> {
        spec.validate()
    }

    fn compute(
        name: &str,
        title: &str,
        model: &ModelSpec,
        spec: &ExportStudy,
    ) -> crate::Result<ExportResults> {
        run(name, title, model, spec)
    }

    fn check(results: &ExportResults) -> Result<(), FieldError> {
        results.validate()
    }

    fn name(results: &ExportResults) -> &str {
        &results.name
    }
}
