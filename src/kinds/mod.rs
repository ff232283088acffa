//! The study kinds. A kind is one folder, `kinds/<kind>/`: `spec.rs` the payload of its study
//! files and their validation, `results.rs` the numbers it stores, `compute.rs` the
//! computation from one to the other, and `report/` (or `report.rs`) its pages; its template
//! is `templates/<kind>.html`. The folder's `mod.rs` implements [`Kind`] (and its report
//! [`crate::report::Render`]) for the kind's marker type.
//!
//! [`for_each_kind!`](crate::for_each_kind) is the one list of kinds: [`StudyKind`],
//! [`Results`], every dispatch on them, the kind names in messages
//! ([`TAGS`], [`expected_tags`]), the schemas' branches and the report's templates are
//! generated from it, so a kind missing a part (its spec, results, computation, report or
//! template) does not compile.
//!
//! COMPUTE only: numbers, no sentences; `Serialize + Deserialize` both ways.

pub mod export;
pub mod paper;
pub mod robustness;
pub mod sweep;

use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::study::fields::{FieldError, ModelSpec};

/// The `format_version` of a report's `results.json`, the stored [`Results`]: it changes when a
/// member is renamed, removed or changes meaning (not when one is added).
pub const RESULTS_FORMAT_VERSION: &str = "1";

/// What the schemas need of a kind's types (nothing without the `schema` feature).
#[cfg(feature = "schema")]
pub trait Schema: schemars::JsonSchema {}
#[cfg(feature = "schema")]
impl<T: schemars::JsonSchema> Schema for T {}
/// What the schemas need of a kind's types (nothing without the `schema` feature).
#[cfg(not(feature = "schema"))]
pub trait Schema {}
#[cfg(not(feature = "schema"))]
impl<T> Schema for T {}

/// A study kind: the payload of its study files, the results it stores and the computation
/// from one to the other. Its name (the file's `"kind"`) is its line in
/// [`for_each_kind!`](crate::for_each_kind); its report is [`crate::report::Render`].
pub trait Kind {
    /// The payload of a study file of this kind (the members beside the shared header),
    /// parsed with unknown members refused.
    type Spec: Debug + Clone + PartialEq + Serialize + DeserializeOwned + Schema;
    /// Everything the kind's report shows, as plain numbers.
    type Results: Debug + Clone + PartialEq + Serialize + DeserializeOwned + Schema;

    /// Checks every value of a payload (and sizes its work against the documented limits);
    /// the error names the field path.
    fn validate(spec: &Self::Spec) -> Result<(), FieldError>;

    /// Computes the results of a validated payload.
    fn compute(
        name: &str,
        title: &str,
        model: &ModelSpec,
        spec: &Self::Spec,
    ) -> crate::Result<Self::Results>;

    /// Checks results read back from a file anyone may have edited (`bauv redraw`): every
    /// name that becomes a file name, array shapes against their grids, sizes within limits.
    fn check(results: &Self::Results) -> Result<(), FieldError>;

    /// The study's name, as stored in its results.
    fn name(results: &Self::Results) -> &str;
}

/// The study kinds, one line each: the variant of [`StudyKind`] and [`Results`], the folder
/// under `kinds/` (whose `Kind` type implements [`Kind`]), the file's `"kind"` value, the
/// payload and results types (the `Kind`'s `Spec` and `Results`: the compiler checks that
/// they agree), and what it is. Calls `$callback!` with the list, so that each dispatch is generated from this
/// one list.
#[macro_export]
#[doc(hidden)]
macro_rules! for_each_kind {
    ($callback:ident) => {
        $callback! {
            Paper paper "paper" PaperStudy PaperResults "Reproduction of the paper's figures, tables and claims.";
            Sweep sweep "sweep" SweepStudy SweepResults "Design-space atlas: zeros, gains, step figures and margins over f, d_cg and n_s.";
            Robustness robustness "robustness" RobustnessStudy RobustnessResults "Monte Carlo of design points under parameter uncertainty, with the robust atlas.";
            Export export "export" ExportStudy ExportResults "A design's controller taken to the vehicle as dependency-free C99, verified against bauv's own loop.";
        }
    };
}

/// The enums and dispatches of the kinds, from [`for_each_kind!`](crate::for_each_kind).
macro_rules! define_kinds {
    ($($variant:ident $module:ident $tag:literal $spec:ident $results:ident $doc:literal;)*) => {
        /// The kinds of study, each with its payload (tagged by the file's `"kind"`).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind")]
        pub enum StudyKind {
            $(
                #[doc = $doc]
                #[serde(rename = $tag)]
                $variant($module::$spec),
            )*
        }

        /// The results of a study, one variant per kind.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
        #[serde(tag = "kind")]
        pub enum Results {
            $(
                #[doc = $doc]
                #[serde(rename = $tag)]
                $variant(Box<$module::$results>),
            )*
        }

        /// The `"kind"` value of every kind, in the registry's order.
        pub const TAGS: &[&str] = &[$($tag),*];

        impl StudyKind {
            /// The file's `"kind"` value.
            pub fn tag(&self) -> &'static str {
                match self {
                    $(StudyKind::$variant(_) => $tag,)*
                }
            }

            /// Checks every value of the payload.
            pub fn validate(&self) -> Result<(), FieldError> {
                match self {
                    $(StudyKind::$variant(s) => <$module::Kind as Kind>::validate(s),)*
                }
            }

            /// Computes the results of the (validated) payload.
            pub fn compute(
                &self,
                name: &str,
                title: &str,
                model: &ModelSpec,
            ) -> crate::Result<Results> {
                Ok(match self {
                    $(StudyKind::$variant(s) => Results::$variant(Box::new(
                        <$module::Kind as Kind>::compute(name, title, model, s)?,
                    )),)*
                })
            }

            /// Parses the payload of kind `tag` with `parse`, or `None` for a tag no kind has.
            pub(crate) fn parse_with<E>(
                tag: &str,
                parse: impl PayloadParser<Error = E>,
            ) -> Option<Result<StudyKind, E>> {
                match tag {
                    $($tag => Some(parse.parse().map(StudyKind::$variant)),)*
                    _ => None,
                }
            }
        }

        impl Results {
            /// Checks results read from a file anyone may have edited (a `results.json` handed
            /// to `bauv redraw`) as a study file is checked: every name that becomes a file
            /// name, array shapes against the grids they claim, sizes within the study limits.
            /// The error names the field path (`cases[0].spec.name`).
            pub fn validate(&self) -> Result<(), FieldError> {
                match self {
                    $(Results::$variant(r) => <$module::Kind as Kind>::check(r),)*
                }
            }

            /// The study's name.
            pub fn name(&self) -> &str {
                match self {
                    $(Results::$variant(r) => <$module::Kind as Kind>::name(r),)*
                }
            }

            /// The `"kind"` value of the study that computed these results.
            pub fn tag(&self) -> &'static str {
                match self {
                    $(Results::$variant(_) => $tag,)*
                }
            }
        }
    };
}

/// Parses one kind's payload, whatever its type: how [`StudyKind::parse_with`] reads the
/// payload of the kind a file names.
pub(crate) trait PayloadParser {
    /// Why parsing failed.
    type Error;
    /// Parses the payload as `T`.
    fn parse<T: DeserializeOwned>(self) -> Result<T, Self::Error>;
}

crate::for_each_kind!(define_kinds);

/// The kinds for a message: `` `paper`, `sweep` or `robustness` ``.
pub fn expected_tags() -> String {
    let quoted: Vec<String> = TAGS.iter().map(|t| format!("`{t}`")).collect();
    or_list(&quoted)
}

/// `a`, `a or b`, `a, b or c`.
pub(crate) fn or_list(items: &[String]) -> String {
    match items.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}
