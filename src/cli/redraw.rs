//! `bauv redraw`: a report re-rendered from its stored results.

use std::path::{Path, PathBuf};

use bauv::report;
use bauv::store;
use clap::Args;

use super::error::{CommandError, CommandResult};
use super::terminal::note;

#[derive(Args, Debug)]
pub struct RedrawArgs {
    /// A report folder written by `bauv report` (it holds results.json)
    report: PathBuf,
    /// Output folder [default: the report folder itself]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// `bauv redraw`: re-renders a report from its `results.json`, computing nothing.
pub fn redraw(report_dir: &Path, out: Option<&Path>) -> CommandResult<(PathBuf, usize)> {
    // In place is the usual redraw; another folder must not hold the report being read.
    if let Some(out) = out
        && !store::same_file(out, report_dir)
        && (store::inside(report_dir, out) || store::inside(out, report_dir))
    {
        return Err(CommandError::OutputIsInput {
            output: "the output folder".into(),
            input: format!("report {}", report_dir.display()),
            path: out.display().to_string(),
        });
    }
    store::may_replace(out.unwrap_or(report_dir))?;
    let written = report::redraw(report_dir, out)?;
    Ok((written.dir, written.figures.len()))
}

/// Runs `bauv redraw`.
pub fn run(a: RedrawArgs) -> CommandResult<()> {
    let (dir, figures) = redraw(&a.report, a.out.as_deref())?;
    note(&format!(
        "wrote {} ({figures} figures)",
        dir.join("index.html").display()
    ));
    Ok(())
}
