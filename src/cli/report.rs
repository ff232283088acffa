//! `bauv report`: a study file's computation and its report.

use std::path::{Path, PathBuf};

use bauv::report;
use bauv::store;
use bauv::study::Study;
use clap::Args;

use super::error::{CommandError, CommandResult};
use super::terminal::note;

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// The study file (JSON; see studies/README.md)
    study: PathBuf,
    /// Output folder [default: reports/<study name>/]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// `bauv report`: runs a study file and writes its report; the folder and the figure count.
pub fn report(study: &Path, out: Option<&Path>) -> CommandResult<(PathBuf, usize)> {
    let study_file = study;
    let study = Study::load(study_file)?;
    let dir = out.map_or_else(
        || PathBuf::from("reports").join(&study.name),
        Path::to_path_buf,
    );
    // Refuse before computing: the folder must be one bauv may replace, and replacing it
    // must not remove the study file.
    if store::inside(study_file, &dir) {
        return Err(CommandError::OutputIsInput {
            output: "the report folder".into(),
            input: format!("study file {}", study_file.display()),
            path: dir.display().to_string(),
        });
    }
    store::may_replace(&dir)?;
    let results = bauv::study::run_study(&study)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", study_file.display())))?;
    let written = report::write_report(&results, &dir)?;
    Ok((written.dir, written.figures.len()))
}

/// Runs `bauv report`.
pub fn run(a: ReportArgs) -> CommandResult<()> {
    let (dir, figures) = report(&a.study, a.out.as_deref())?;
    note(&format!(
        "wrote {} ({figures} figures)",
        dir.join("index.html").display()
    ));
    Ok(())
}
