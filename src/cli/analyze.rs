//! `bauv analyze`: one design point as a table or the `analyze --json` object.

use std::io::Write;

use bauv::analysis::{self, DesignSpec};
use bauv::report::text;
use clap::Args;

use super::args::{DesignArgs, EstimatorArgs};
use super::error::{CommandError, CommandResult, design_error, feedback_error};
use super::terminal::out;

#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    design: DesignArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
}

/// `bauv analyze`: the table (or the `analyze --json` object) of one design point; with an
/// output-feedback design (`--measure psi` or `psi,r`), then the estimator block (the
/// object's `estimator` member).
pub fn analyze(
    spec: &DesignSpec,
    feedback: Option<&bauv::feedback::FeedbackSpec>,
    json: bool,
    stdout: &mut dyn Write,
) -> CommandResult<()> {
    if let Some(fb) = feedback {
        fb.validate().map_err(feedback_error)?;
    }
    let point = spec.analyze().map_err(design_error)?;
    let block = match feedback {
        Some(fb) => bauv::feedback::summary(spec, &point, fb)?,
        None => None,
    };
    let summary = analysis::json::summary(spec, &point).map_err(design_error)?;
    let text = match (json, &block) {
        (true, b) => analysis::json::to_json(&summary, b.as_ref())
            .map_err(|e| CommandError::Failed(e.to_string()))?,
        (false, None) => text::design_table(&summary),
        (false, Some(b)) => {
            text::design_table(&summary)
                + &text::feedback_table(b, std::f64::consts::PI / summary.sample_period_s)
        }
    };
    out(stdout, &text)
}

/// Runs `bauv analyze`.
pub fn run(a: AnalyzeArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let feedback = a.estimator.spec()?;
    analyze(&a.design.spec(), feedback.as_ref(), a.json, stdout)
}
