//! The computation of an export study: the controller, its verification, its test runs and
//! what `check.c` measures of its double and float builds.

use super::results::ExportResults;
use super::spec::ExportStudy;
use crate::export::check::deviation;
use crate::study::fields::ModelSpec;

/// Runs an export study.
pub fn run(
    name: &str,
    title: &str,
    model: &ModelSpec,
    study: &ExportStudy,
) -> crate::Result<ExportResults> {
    let spec = study
        .request(model)
        .map_err(|e| crate::Error::invalid(e.path, "", e.message))?;
    let e = crate::export::run(&spec)?;
    let files = e.files()?;
    let text = |name: &str| {
        files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| t.clone())
            .unwrap_or_default()
    };
    let largest = |run: &str| crate::export::vectors::largest_bias_deg(&e.rows, run);
    Ok(ExportResults {
        name: name.to_string(),
        title: title.to_string(),
        entry: study.export.clone(),
        controller_json: text("controller.json"),
        vectors_csv: text("vectors.csv"),
        verification: e.verification.clone(),
        double: deviation::<f64>(&e.export.data, &e.rows),
        float: deviation::<f32>(&e.export.data, &e.rows),
        step_max_bias_deg: largest("step"),
        noisy_max_bias_deg: largest("noisy"),
    })
}
