//! RENDER HTML: a report is a folder with `index.html`, one SVG per figure with the JSON of
//! what it draws beside it, and `results.json`, the study's results as stored.
//!
//! [`write_report`] renders from the results *as stored* (rounded and read back, see
//! [`crate::store::round_trip`]), so [`redraw`] of a report folder's `results.json` gives the
//! same bytes without computing anything. Each study kind has its module here (template
//! context from results: formatting only, through [`mod@format`]) and its template in
//! `templates/`; [`text`] holds the terminal tables and CSV of the command line.

pub mod atlas;
pub mod format;
pub mod paper;
pub mod robustness;
pub mod text;

use std::path::{Path, PathBuf};

use serde::Serialize;
use tera::Tera;

use crate::figures::FigureError;
use crate::store::{self, StoreError};
use crate::studies::Results;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Drawing or writing a figure failed.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// Storing or reading results or files failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A template failed to render.
    #[error("template: {0}")]
    Template(String),
}

/// The templates, compiled into the binary from `templates/`.
pub fn templates() -> Result<Tera, ReportError> {
    let mut tera = Tera::default();
    tera.add_raw_templates(vec![
        ("base.html", include_str!("../../templates/base.html")),
        ("paper.html", include_str!("../../templates/paper.html")),
        ("atlas.html", include_str!("../../templates/atlas.html")),
        (
            "robustness.html",
            include_str!("../../templates/robustness.html"),
        ),
    ])
    .map_err(|e| ReportError::Template(format!("{e:?}")))?;
    Ok(tera)
}

/// Renders `template` with `context` into `dir/index.html`.
fn write_page<C: Serialize>(dir: &Path, template: &str, context: &C) -> Result<(), ReportError> {
    let tera = templates()?;
    let html = tera
        .render(
            template,
            &tera::Context::from_serialize(context)
                .map_err(|e| ReportError::Template(e.to_string()))?,
        )
        .map_err(|e| ReportError::Template(format!("{e:?}")))?;
    let path = dir.join("index.html");
    std::fs::write(&path, html).map_err(store::io_error(&path))?;
    Ok(())
}

/// A figure on a page: its files, caption and display size (from the figure kind's size).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureFile {
    /// SVG file.
    pub file: String,
    /// Data file beside it.
    pub data: String,
    /// Caption.
    pub caption: String,
    /// Width in px.
    pub width: u32,
    /// Height in px.
    pub height: u32,
}

impl FigureFile {
    /// The figure `stem`.svg with its data `stem`.json.
    pub fn new(stem: &str, caption: String, size: (u32, u32)) -> Self {
        FigureFile {
            file: format!("{stem}.svg"),
            data: format!("{stem}.json"),
            caption,
            width: size.0,
            height: size.1,
        }
    }

    /// Writes the data beside the figure.
    fn write_data<T: Serialize>(&self, dir: &Path, data: &T) -> Result<(), ReportError> {
        Ok(store::write_data(data, &dir.join(&self.data))?)
    }
}

/// What a written report holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The report folder.
    pub dir: PathBuf,
    /// The figures, as listed on the page.
    pub figures: Vec<FigureFile>,
}

/// Writes the report of `results` into `out`, replacing an earlier report there as a whole
/// (never a folder bauv did not write).
pub fn write_report(results: &Results, out: &Path) -> Result<Written, ReportError> {
    let (stored, json) = store::round_trip(results)?;
    let figures = store::atomic_dir(out, |dir| -> Result<_, ReportError> {
        let figures = match &stored {
            Results::Paper(r) => paper::render(r, dir)?,
            Results::Sweep(r) => atlas::render(r, dir)?,
            Results::Robustness(r) => robustness::render(r, dir)?,
        };
        let path = dir.join("results.json");
        std::fs::write(&path, &json).map_err(store::io_error(&path))?;
        Ok(figures)
    })?;
    Ok(Written {
        dir: out.to_path_buf(),
        figures,
    })
}

/// Reads the results stored in a report folder.
pub fn read_results(report_dir: &Path) -> Result<Results, ReportError> {
    Ok(store::read_json(&report_dir.join("results.json"))?)
}

/// Re-renders the report in `report_dir` from its `results.json` into `out` (the same folder
/// when `None`), computing nothing: the bytes equal those of the report that stored them.
pub fn redraw(report_dir: &Path, out: Option<&Path>) -> Result<Written, ReportError> {
    let results = read_results(report_dir)?;
    write_report(&results, out.unwrap_or(report_dir))
}
