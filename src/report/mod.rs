//! RENDER HTML: a report is a folder with `index.html`, one SVG per figure with the JSON of
//! what it draws beside it, and `results.json`, the study's results as stored.
//!
//! [`write_report`] renders from the results *as stored* (rounded and read back, see
//! [`crate::store::round_trip`]), so [`redraw`] of a report folder's `results.json` gives the
//! same bytes without computing anything. Each study kind has its module here (template
//! context from results: formatting only, through [`mod@format`]) and its template in
//! `templates/`; [`text`] holds the terminal tables and CSV of the command line.

pub mod format;
pub mod robust_tune;
pub mod tables;
pub mod text;

use std::path::{Path, PathBuf};

use serde::Serialize;
use tera::Tera;

use crate::figures::{Figure, FigureError};
use crate::kinds::{Kind, Results};
use crate::store::{self, StoreError};

/// A study kind's report: its pages from its results (formatting only). Its template is
/// `templates/<kind>.html`, registered from [`crate::for_each_kind!`] with the kind's name.
pub trait Render: Kind {
    /// Draws the figures of `results` into `dir` and writes the page; the figures as listed
    /// on it.
    fn render(results: &Self::Results, dir: &Path) -> Result<Vec<FigureFile>, ReportError>;
}

/// The dispatch of [`write_report`] and the templates, from [`crate::for_each_kind!`].
macro_rules! define_reports {
    ($($variant:ident $module:ident $tag:literal $spec:ident $results:ident $doc:literal;)*) => {
        /// Draws the report of `results` into `dir` with its kind's [`Render`].
        fn render_kind(results: &Results, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
            match results {
                $(Results::$variant(r) => {
                    <crate::kinds::$module::Kind as Render>::render(r, dir)
                })*
            }
        }

        /// Each kind's template, `templates/<kind>.html`, by name.
        const KIND_TEMPLATES: &[(&str, &str)] = &[
            $((concat!($tag, ".html"), include_str!(concat!("../../templates/", $tag, ".html"))),)*
        ];
    };
}

crate::for_each_kind!(define_reports);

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
    /// A figure's file name is not a plain name inside the report folder, or two figures
    /// (or a figure and `results.json`) would share a file.
    #[error("figure file \"{name}\": {reason}")]
    FileName {
        /// The name, with control characters escaped.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The results cannot be drawn (stored results that no computation produces).
    #[error("{0}")]
    Undrawable(String),
}

/// The files every report folder holds besides its figures.
pub const RESERVED_FILES: [&str; 3] = ["index.html", "results.json", store::MARKER];

/// Whether `name` is a plain file name: it stays inside the folder it is joined to (no
/// separator, not `.` or `..`, no leading dot, no control character) and is not too long.
pub(crate) fn is_plain_file_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 255
        && !name.starts_with('.')
        && !name.contains(['/', '\\', ':'])
        && !name.chars().any(char::is_control)
}

/// A file name inside a report folder, made only by [`place`]: it cannot hold a separator,
/// `.` or `..`, a leading dot or a control character, is none of [`RESERVED_FILES`], and no
/// other figure of the same report has it. Joined to the report folder it stays inside it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileName(String);

impl FileName {
    /// The name.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// A figure whose two files were claimed by [`place`]: the only way a report writes a
/// figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    svg: FileName,
    data: FileName,
    size: (u32, u32),
}

impl Placed {
    /// The path of the figure's SVG in `dir`.
    pub fn svg_path(&self, dir: &Path) -> PathBuf {
        dir.join(self.svg.as_str())
    }

    /// Writes the data beside the figure.
    fn write_data<T: Serialize>(&self, dir: &Path, data: &T) -> Result<(), ReportError> {
        Ok(store::write_data(data, &dir.join(self.data.as_str()))?)
    }
}

/// Claims the files a report is about to write, before the first is written: plain names
/// only, none twice, none that is [`RESERVED_FILES`]; the placed figures, in order.
pub fn place<'a>(
    files: impl IntoIterator<Item = &'a FigureFile>,
) -> Result<Vec<Placed>, ReportError> {
    let mut seen: std::collections::HashSet<&str> = RESERVED_FILES.into_iter().collect();
    let mut placed = Vec::new();
    for f in files {
        let mut claim = |name: &'a str| -> Result<FileName, ReportError> {
            let bad = |reason: &str| ReportError::FileName {
                name: crate::error::printable(&name.chars().take(80).collect::<String>()),
                reason: reason.into(),
            };
            if !is_plain_file_name(name) {
                return Err(bad(
                    "is not a plain file name inside the report folder (no separator, no leading dot)",
                ));
            }
            if !seen.insert(name) {
                return Err(bad(
                    "would be written twice: two figures (or a figure and a file of the report) share a name",
                ));
            }
            Ok(FileName(name.to_string()))
        };
        placed.push(Placed {
            svg: claim(&f.file)?,
            data: claim(&f.data)?,
            size: (f.width, f.height),
        });
    }
    Ok(placed)
}

/// The templates, compiled into the binary from `templates/`.
pub(crate) fn templates() -> Result<Tera, ReportError> {
    let mut tera = Tera::default();
    let base = ("base.html", include_str!("../../templates/base.html"));
    tera.add_raw_templates(std::iter::once(base).chain(KIND_TEMPLATES.iter().copied()))
        .map_err(|e| ReportError::Template(format!("{e:?}")))?;
    Ok(tera)
}

/// Renders `template` with `context` into `dir/index.html`.
pub(crate) fn write_page<C: Serialize>(
    dir: &Path,
    template: &str,
    context: &C,
) -> Result<(), ReportError> {
    let tera = templates()?;
    let html = tera
        .render(
            template,
            &tera::Context::from_serialize(context)
                .map_err(|e| ReportError::Template(e.to_string()))?,
        )
        .map_err(|e| ReportError::Template(format!("{e:?}")))?;
    let path = dir.join("index.html");
    store::write_plain(&path, html).map_err(store::io_error(&path))?;
    Ok(())
}

/// Draws a placed figure and writes the data it draws beside it: the only way a report
/// writes a figure. The size the page lists for it must be its own ([`Figure::size`]).
pub(crate) fn draw(fig: &Figure, file: &Placed, dir: &Path) -> Result<(), ReportError> {
    // The page shows the figure at the size it lists; it must be the size the figure draws.
    if fig.size() != file.size {
        return Err(ReportError::Undrawable(format!(
            "figure {} is listed at {}×{} px but draws at {}×{}",
            file.svg.as_str(),
            file.size.0,
            file.size.1,
            fig.size().0,
            fig.size().1
        )));
    }
    fig.draw(&file.svg_path(dir))?;
    file.write_data(dir, fig)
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
}

/// What a written report holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The report folder.
    pub dir: PathBuf,
    /// The figures, as listed on the page.
    pub figures: Vec<FigureFile>,
}

/// The `format_version` of a report's `results.json` (defined with [`Results`]);
/// [`read_results`] reads this version only.
pub use crate::kinds::RESULTS_FORMAT_VERSION;

/// The stored JSON of results ([`store::round_trip`]'s text) with `format_version` as its
/// first member: the text of `results.json`.
pub fn with_format_version(json: &str) -> String {
    match json.strip_prefix("{\n") {
        Some(rest) => format!("{{\n  \"format_version\": \"{RESULTS_FORMAT_VERSION}\",\n{rest}"),
        None => json.to_string(),
    }
}

/// Writes the report of `results` into `out`, replacing an earlier report there as a whole
/// (never a folder bauv did not write).
pub fn write_report(results: &Results, out: &Path) -> Result<Written, ReportError> {
    let (stored, json) = store::round_trip(results)?;
    let json = with_format_version(&json);
    stored
        .validate()
        .map_err(|e| ReportError::Undrawable(format!("results at {}: {}", e.path, e.message)))?;
    let figures = store::atomic_dir(out, |dir| -> Result<_, ReportError> {
        // A defect in drawing must not take the process down with a temporary folder left
        // behind: a panic is an error like any other, and the folder is removed.
        let drawn =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| render_kind(&stored, dir)));
        let figures = match drawn {
            Ok(figures) => figures?,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                return Err(ReportError::Undrawable(format!(
                    "these results cannot be drawn ({})",
                    crate::error::printable(&what)
                )));
            }
        };
        let path = dir.join("results.json");
        store::write_plain(&path, &json).map_err(store::io_error(&path))?;
        Ok(figures)
    })?;
    Ok(Written {
        dir: out.to_path_buf(),
        figures,
    })
}

/// Reads the results stored in a report folder, as hostile input: at most
/// [`crate::sizing::MAX_RESULTS_BYTES`], of [`RESULTS_FORMAT_VERSION`], parsed with
/// positioned errors that name the field path, then checked as a study file is
/// ([`Results::validate`]).
pub fn read_results(report_dir: &Path) -> Result<Results, ReportError> {
    #[derive(serde::Deserialize)]
    struct Version {
        #[serde(default)]
        format_version: Option<serde_json::Value>,
    }
    let path = report_dir.join("results.json");
    let text = store::read_text(&path, crate::sizing::MAX_RESULTS_BYTES)?;
    let version: Version = store::parse_json(&text, &path)?;
    let refuse = |message: String| {
        ReportError::Store(StoreError::Input {
            path: format!("{}: format_version", path.display()),
            message,
        })
    };
    match version.format_version {
        Some(serde_json::Value::String(v)) if v == RESULTS_FORMAT_VERSION => {}
        Some(other) => {
            return Err(refuse(format!(
                "{} is not a results format this bauv reads (it reads \"{RESULTS_FORMAT_VERSION}\"); run `bauv report` on the study again",
                crate::error::printable(&other.to_string())
            )));
        }
        None => {
            return Err(refuse(format!(
                "missing: these results were written by an earlier bauv (this one reads format \"{RESULTS_FORMAT_VERSION}\"); run `bauv report` on the study again"
            )));
        }
    }
    let results: Results = store::parse_json(&text, &path)?;
    results.validate().map_err(|e| {
        ReportError::Store(StoreError::Input {
            path: format!("{}: {}", path.display(), e.path),
            message: crate::error::printable(&e.message),
        })
    })?;
    Ok(results)
}

/// Re-renders the report in `report_dir` from its `results.json` into `out` (the same folder
/// when `None`), computing nothing: the bytes equal those of the report that stored them.
pub fn redraw(report_dir: &Path, out: Option<&Path>) -> Result<Written, ReportError> {
    let results = read_results(report_dir)?;
    write_report(&results, out.unwrap_or(report_dir))
}
