//! One design point as `bauv analyze` reports it: the [`DesignSummary`] with the
//! stabilizability distance and the sampled-data delay margins ([`summary`]), and the
//! `analyze --json` object ([`AnalyzeJson`], [`to_json`]).

use serde::Serialize;

use super::{DesignPoint, DesignSpec, DesignSummary};
use crate::feedback::FeedbackSummary;

/// Distance from the stabilizability line within which `bauv analyze` reports it \[m\].
pub const STABILIZABILITY_WITHIN: f64 = 0.05;

/// The `format_version` of the `analyze --json` object; it changes when a member is renamed,
/// removed or changes meaning (not when one is added).
pub const ANALYZE_FORMAT_VERSION: &str = "2";

/// The `coefficient_order` of `numerator` and `denominator` in `analyze --json`.
pub const COEFFICIENT_ORDER: &str = "descending powers of z";

/// The `analyze --json` object: the version, the members of [`DesignSummary`], the output
/// equation ψ = c x + D β of the discrete model x⁺ = A_d x + B_d β + d (`c` the output row,
/// `output_feedthrough` D = 0; `discrete.d` is the drift vector, not D), the order of the
/// transfer function's coefficients and, with an output-feedback design, `estimator`.
#[derive(Serialize)]
pub struct AnalyzeJson<'a> {
    format_version: &'static str,
    #[serde(flatten)]
    design: &'a DesignSummary,
    c: [f64; 3],
    output_feedthrough: f64,
    coefficient_order: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    estimator: Option<&'a FeedbackSummary>,
}

impl<'a> AnalyzeJson<'a> {
    /// The object of `design`, with the estimator block of an output-feedback design.
    pub fn new(design: &'a DesignSummary, estimator: Option<&'a FeedbackSummary>) -> Self {
        let c = crate::vehicle::C;
        AnalyzeJson {
            format_version: ANALYZE_FORMAT_VERSION,
            design,
            c: [c[0], c[1], c[2]],
            output_feedthrough: 0.0,
            coefficient_order: COEFFICIENT_ORDER,
            estimator,
        }
    }
}

/// The summary of `point` (designed from `spec`) as `bauv analyze` reports it: it carries
/// `stabilizability` when the point is within [`STABILIZABILITY_WITHIN`] of the line where
/// the unstable mode becomes unreachable, and the sampled-data delay margins.
pub fn summary(spec: &DesignSpec, point: &DesignPoint) -> crate::Result<DesignSummary> {
    let mut summary = point.summary(&spec.weights);
    let map = crate::discretize::PeriodMap::new(&spec.plant()?, &spec.fins, spec.freq)?;
    summary.stabilizability =
        crate::reachability::near(&map, spec.n_s, spec.d_cg, STABILIZABILITY_WITHIN);
    point.add_sampled_delay_margins(&mut summary, &spec.plant()?, &spec.fins);
    Ok(summary)
}

/// The `analyze --json` text: the pretty-printed [`AnalyzeJson`] and a newline.
pub fn to_json(
    design: &DesignSummary,
    estimator: Option<&FeedbackSummary>,
) -> serde_json::Result<String> {
    Ok(serde_json::to_string_pretty(&AnalyzeJson::new(design, estimator))? + "\n")
}
