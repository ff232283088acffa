//! Study files: JSON descriptions of what to compute and what to draw.
//!
//! A study is a [`Study`]: a name, a title, the model it applies to ([`ModelSpec`]) and one
//! payload per kind ([`StudyKind`], tagged by the file's `"kind"`). The format is documented
//! in `studies/README.md`. [`Study::parse`] validates while parsing, so a `Study` read from a
//! file is valid: unknown fields are rejected with their path, malformed JSON is reported with
//! its line and column, and values the model cannot use with their path and value.
//!
//! Each kind's payload (and its validation) lives with its computation in
//! `kinds/<kind>/spec.rs`.

use std::fmt;
use std::path::{Path, PathBuf};

pub mod fields;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::control::lqr::LqrWeights;
use crate::fin::FinData;
pub use crate::kinds::StudyKind;
use crate::kinds::{PayloadParser, Results, expected_tags, or_list};
use crate::vehicle::Vehicle;
use fields::check_name;
pub use fields::{FieldError, MAX_NAME, ModelSpec};

/// A validated study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// Short name; the default output folder is `reports/<name>/`.
    pub name: String,
    /// Title of the report (the name when the file gives none).
    pub title: String,
    /// The vehicle, fins and LQR weights every point of the study uses.
    pub model: ModelSpec,
    /// What kind of study this is, with its payload.
    pub kind: StudyKind,
}

/// A study file that cannot be used: where, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    /// The file.
    pub file: PathBuf,
    /// Line and column (1-based) where known.
    pub position: Option<(usize, usize)>,
    /// Path of the offending field, e.g. `cases[3].n_s`, where known.
    pub path: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.position {
            write!(f, ":{line}:{col}")?;
        }
        if let Some(path) = &self.path {
            write!(f, ": {path}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for StudyError {}

/// The fields every study file has, beside its kind's payload.
#[derive(Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub(crate) struct Header {
    /// Short name: letters, digits, `-`, `_`; the default output folder (`reports/<name>/`).
    pub(crate) name: String,
    /// Report title (the name when empty or absent).
    #[serde(default)]
    pub(crate) title: String,
    /// The study's kind, one of [`crate::kinds::TAGS`] (the registry, `for_each_kind!`).
    pub(crate) kind: Option<String>,
    /// Vehicle parameters, any subset (the paper's for the others).
    #[serde(default)]
    pub(crate) vehicle: Vehicle,
    /// Fin Fourier vectors `f_c`, `f_b`, `m_c`, `m_b`, each of length 2N + 1.
    #[serde(default)]
    pub(crate) fins: FinData,
    /// LQR weights: diag(Q) on (v, r, ψ, x_I), μ on β².
    #[serde(default)]
    pub(crate) weights: LqrWeights,
    /// The JSON Schema an editor checks the file against (`schemas/study.schema.json`);
    /// bauv reads nothing from it.
    #[serde(default, rename = "$schema")]
    _schema: Option<String>,
}

/// The top-level keys of [`Header`]: a payload skips them.
pub(crate) const HEADER_KEYS: [&str; 7] = [
    "name", "title", "kind", "vehicle", "fins", "weights", "$schema",
];

impl Study {
    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        // At most MAX_STUDY_BYTES (so /dev/zero is refused), a byte-order mark skipped.
        let text = crate::store::read_text(path, crate::sizing::MAX_STUDY_BYTES).map_err(|e| {
            let (position, message) = match &e {
                crate::store::StoreError::Input { path: at, message } => {
                    // "file:line:col" when the bytes are not UTF-8.
                    let mut parts = at.rsplitn(3, ':');
                    let col = parts.next().and_then(|c| c.parse().ok());
                    let line = parts.next().and_then(|l| l.parse().ok());
                    (line.zip(col), message.clone())
                }
                other => (None, other.to_string()),
            };
            StudyError {
                file: path.to_path_buf(),
                position,
                path: None,
                message,
            }
        })?;
        Study::parse(&text, path)
    }

    /// Parses and validates study text; `file` names it in errors.
    pub fn parse(text: &str, file: &Path) -> Result<Study, StudyError> {
        let header: Header = deserialize(text, file, &[])?;
        let at = |path: &str, message: String| StudyError {
            file: file.to_path_buf(),
            position: None,
            path: Some(path.into()),
            message,
        };
        let kind = match header.kind.as_deref() {
            Some(tag) => match StudyKind::parse_with(tag, Payload { text, file }) {
                Some(kind) => kind?,
                None => {
                    return Err(at(
                        "kind",
                        format!(
                            "unknown variant `{}`, expected {}",
                            shorten(tag),
                            expected_tags()
                        ),
                    ));
                }
            },
            None => {
                let tags: Vec<String> = crate::kinds::TAGS
                    .iter()
                    .map(|t| format!("\"{t}\""))
                    .collect();
                return Err(at(
                    "kind",
                    format!("missing field `kind` ({})", or_list(&tags)),
                ));
            }
        };
        let study = Study {
            title: if header.title.is_empty() {
                header.name.clone()
            } else {
                header.title
            },
            name: header.name,
            model: ModelSpec {
                vehicle: header.vehicle,
                fins: header.fins,
                weights: header.weights,
            },
            kind,
        };
        study.validate().map_err(|e| at(&e.path, e.message))?;
        Ok(study)
    }

    /// Checks every value the study will use.
    pub fn validate(&self) -> Result<(), FieldError> {
        check_name("name", &self.name)?;
        self.model.validate()?;
        self.kind.validate()
    }
}

/// Runs a study: validates it (a `Study` built by hand may not be) and computes its results.
pub fn run_study(study: &Study) -> crate::Result<Results> {
    study
        .validate()
        .map_err(|e| crate::Error::invalid(e.path, "", e.message))?;
    study.kind.compute(&study.name, &study.title, &study.model)
}

/// The payload of a study file's text: the members beside the header, parsed as the kind
/// the file names ([`StudyKind::parse_with`]).
struct Payload<'a> {
    text: &'a str,
    file: &'a Path,
}

impl PayloadParser for Payload<'_> {
    type Error = StudyError;

    fn parse<T: DeserializeOwned>(self) -> Result<T, StudyError> {
        deserialize(self.text, self.file, &HEADER_KEYS)
    }
}

/// A value shown in a message, cut short when long.
fn shorten(s: &str) -> String {
    if s.chars().count() <= 40 {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(40).collect::<String>())
    }
}

/// Deserializes `text` as `T`, skipping the top-level keys in `skip`, with the error's
/// position and field path.
fn deserialize<T: DeserializeOwned>(
    text: &str,
    file: &Path,
    skip: &'static [&'static str],
) -> Result<T, StudyError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(skip::SkipKeys {
        inner: &mut *de,
        skip,
    })
    .map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let message = inner.to_string();
        // serde_json appends " at line L column C"; the position is printed up front.
        let message = match message.rfind(" at line ") {
            Some(i) => message[..i].to_string(),
            None => message,
        };
        let message = crate::store::readable(&message);
        StudyError {
            file: file.to_path_buf(),
            position: (inner.line() > 0).then(|| (inner.line(), inner.column())),
            path: (path != "." && !path.is_empty() && path != "?").then_some(path),
            message,
        }
    })?;
    // One JSON object and nothing after it but white space: text after the object (a
    // second object, a stray word) is refused with its position, as results.json is.
    de.end().map_err(|inner| StudyError {
        file: file.to_path_buf(),
        position: (inner.line() > 0).then(|| (inner.line(), inner.column())),
        path: None,
        message: "text after the study's JSON object (a study file holds one object)".into(),
    })?;
    Ok(value)
}

/// A deserializer adapter that hides some keys of the top-level object, so one file can
/// hold the common fields and a kind's payload side by side, each parsed with unknown
/// fields rejected and errors positioned by the underlying JSON deserializer.
mod skip {
    use serde::de::{self, DeserializeSeed, IgnoredAny, IntoDeserializer, MapAccess, Visitor};

    pub(crate) struct SkipKeys<D> {
        pub inner: D,
        pub skip: &'static [&'static str],
    }

    impl<'de, D: de::Deserializer<'de>> de::Deserializer<'de> for SkipKeys<D> {
        type Error = D::Error;

        fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            self.inner.deserialize_any(SkipVisitor {
                inner: visitor,
                skip: self.skip,
            })
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            _fields: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.inner.deserialize_map(SkipVisitor {
                inner: visitor,
                skip: self.skip,
            })
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }

    struct SkipVisitor<V> {
        inner: V,
        skip: &'static [&'static str],
    }

    impl<'de, V: Visitor<'de>> Visitor<'de> for SkipVisitor<V> {
        type Value = V::Value;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            self.inner.expecting(f)
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
            self.inner.visit_map(SkipMap {
                inner: map,
                skip: self.skip,
            })
        }
    }

    struct SkipMap<A> {
        inner: A,
        skip: &'static [&'static str],
    }

    impl<'de, A: MapAccess<'de>> MapAccess<'de> for SkipMap<A> {
        type Error = A::Error;

        fn next_key_seed<K: DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, A::Error> {
            loop {
                let Some(key) = self.inner.next_key::<String>()? else {
                    return Ok(None);
                };
                if self.skip.contains(&key.as_str()) {
                    self.inner.next_value::<IgnoredAny>()?;
                    continue;
                }
                return seed.deserialize(key.into_deserializer()).map(Some);
            }
        }

        fn next_value_seed<S: DeserializeSeed<'de>>(
            &mut self,
            seed: S,
        ) -> Result<S::Value, A::Error> {
            self.inner.next_value_seed(seed)
        }
    }
}
