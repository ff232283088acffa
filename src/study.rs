//! Study files: JSON descriptions of what to compute and what to draw.
//!
//! A study is a [`Study`]: a name, a title, the model it applies to ([`ModelSpec`]) and one
//! payload per kind ([`StudyKind`], tagged by the file's `"kind"`). The format is documented
//! in `studies/README.md`. [`Study::parse`] validates while parsing, so a `Study` read from a
//! file is valid: unknown fields are rejected with their path, malformed JSON is reported with
//! its line and column, and values the model cannot use with their path and value.
//!
//! Each kind's payload (and its validation) lives with its computation in
//! `studies/<kind>.rs`.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::control::lqr::LqrWeights;
use crate::fin::FinData;
use crate::studies::atlas::AtlasStudy;
use crate::studies::paper::PaperStudy;
use crate::studies::robustness::RobustnessStudy;
use crate::vehicle::Vehicle;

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

/// The model a study applies to: the paper's unless the file overrides a field.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSpec {
    /// Vehicle parameters.
    pub vehicle: Vehicle,
    /// Fin Fourier vectors.
    pub fins: FinData,
    /// LQR weights.
    pub weights: LqrWeights,
}

/// The kinds of study, each with its payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StudyKind {
    /// Reproduction of the paper's figures, tables and claims.
    Paper(PaperStudy),
    /// Design-space atlas: zeros, gains and step figures over f, d_cg and n_s.
    Sweep(AtlasStudy),
    /// Monte Carlo of design points under parameter uncertainty, with the robust atlas.
    Robustness(RobustnessStudy),
}

impl StudyKind {
    /// The file's `"kind"` value.
    pub fn tag(&self) -> &'static str {
        match self {
            StudyKind::Paper(_) => "paper",
            StudyKind::Sweep(_) => "sweep",
            StudyKind::Robustness(_) => "robustness",
        }
    }
}

/// A value a study cannot use: the field's path and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct FieldError {
    /// Path of the field, e.g. `cases[3].n_s`.
    pub path: String,
    /// What is wrong, with the value.
    pub message: String,
}

impl FieldError {
    /// `path` has `value`, which is wrong because of `reason`.
    pub fn bad(path: &str, value: impl fmt::Display, reason: &str) -> Self {
        FieldError {
            path: path.to_string(),
            message: crate::error::printable(&format!("invalid value {value}: {reason}")),
        }
    }

    /// A library [`crate::Error`] about a field under `prefix`.
    pub fn from_lib(prefix: &str, e: crate::Error) -> Self {
        let crate::Error::InvalidParameter {
            field,
            value,
            reason,
        } = e;
        let path = if prefix.is_empty() || field.starts_with(prefix) {
            field
        } else {
            format!("{prefix}.{field}")
        };
        FieldError {
            path,
            message: format!("invalid value {value}: {reason}"),
        }
    }
}

/// Checks a finite number.
pub(crate) fn finite(path: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FieldError::bad(path, v, "must be a finite number"))
    }
}

/// Checks a finite, strictly positive number.
pub(crate) fn positive(path: &str, v: f64) -> Result<(), FieldError> {
    finite(path, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(FieldError::bad(path, v, "must be positive"))
    }
}

/// Checks a whole number ≥ 1.
pub(crate) fn at_least_one(path: &str, n: u32) -> Result<(), FieldError> {
    if n == 0 {
        Err(FieldError::bad(path, 0, "must be a whole number ≥ 1"))
    } else {
        Ok(())
    }
}

/// Checks that a stored array has the length its grid claims.
pub(crate) fn length(path: &str, len: usize, expected: usize) -> Result<(), FieldError> {
    if len == expected {
        Ok(())
    } else {
        Err(FieldError::bad(
            path,
            format!("an array of {len}"),
            &format!("must hold {expected} entries, one per point of its axis"),
        ))
    }
}

/// Checks that a stored map holds `rows` rows of `cols` entries (its two axes).
pub(crate) fn shape<T>(
    path: &str,
    map: &[Vec<T>],
    rows: usize,
    cols: usize,
) -> Result<(), FieldError> {
    length(path, map.len(), rows)?;
    for (i, row) in map.iter().enumerate() {
        length(&format!("{path}[{i}]"), row.len(), cols)?;
    }
    Ok(())
}

/// Checks the curve `(x, y)` of a figure: as many ordinates as abscissae.
pub(crate) fn curve(path: &str, c: &crate::trace::Curve) -> Result<(), FieldError> {
    length(&format!("{path}.y"), c.y.len(), c.x.len())
}

/// Checks the file stems a report derives from names: each is a valid name and none is used
/// twice or by a file every report has (`results.json`). `owners` are (field path, stem).
pub(crate) fn distinct_stems(
    owners: impl IntoIterator<Item = (String, String)>,
    fixed: &[&str],
) -> Result<(), FieldError> {
    let mut seen: Vec<(String, String)> = fixed
        .iter()
        .chain(&["results"])
        .map(|s| (s.to_string(), format!("the report's {s} file")))
        .collect();
    for (path, stem) in owners {
        if let Some((_, owner)) = seen.iter().find(|(s, _)| *s == stem) {
            return Err(FieldError {
                path,
                message: format!(
                    "its figure file \"{stem}\" would also be written for {owner}; rename one of them"
                ),
            });
        }
        seen.push((stem, path));
    }
    Ok(())
}

/// Longest name accepted: names become file names.
pub const MAX_NAME: usize = 64;

/// Checks a name that becomes part of a file name.
pub(crate) fn check_name(path: &str, name: &str) -> Result<(), FieldError> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        let shown: String = name.chars().take(40).collect();
        let shown = if shown.len() < name.len() {
            format!("\"{shown}…\" ({} characters)", name.chars().count())
        } else {
            format!("\"{shown}\"")
        };
        Err(FieldError::bad(
            path,
            shown,
            &format!("must be 1 to {MAX_NAME} letters, digits, '-' or '_'"),
        ))
    }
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
struct Header {
    name: String,
    #[serde(default)]
    title: String,
    kind: Option<String>,
    #[serde(default)]
    vehicle: Vehicle,
    #[serde(default)]
    fins: FinData,
    #[serde(default)]
    weights: LqrWeights,
}

/// The top-level keys of [`Header`]: a payload skips them.
const HEADER_KEYS: [&str; 6] = ["name", "title", "kind", "vehicle", "fins", "weights"];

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
            Some("paper") => StudyKind::Paper(deserialize(text, file, &HEADER_KEYS)?),
            Some("sweep") => StudyKind::Sweep(deserialize(text, file, &HEADER_KEYS)?),
            Some("robustness") => StudyKind::Robustness(deserialize(text, file, &HEADER_KEYS)?),
            Some(other) => {
                return Err(at(
                    "kind",
                    format!(
                        "unknown variant `{}`, expected `paper`, `sweep` or `robustness`",
                        shorten(other)
                    ),
                ));
            }
            None => {
                return Err(at(
                    "kind",
                    "missing field `kind` (\"paper\", \"sweep\" or \"robustness\")".into(),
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
        match &self.kind {
            StudyKind::Paper(p) => p.validate(),
            StudyKind::Sweep(a) => a.validate(),
            StudyKind::Robustness(r) => r.validate(),
        }
    }
}

impl ModelSpec {
    /// Checks the vehicle, the fins and the weights.
    pub fn validate(&self) -> Result<(), FieldError> {
        let lib = FieldError::from_lib;
        self.vehicle.validate().map_err(|e| lib("vehicle", e))?;
        for (name, v) in [
            ("fins.f_c", &self.fins.f_c),
            ("fins.f_b", &self.fins.f_b),
            ("fins.m_c", &self.fins.m_c),
            ("fins.m_b", &self.fins.m_b),
        ] {
            crate::sizing::harmonics(v.len()).map_err(|e| {
                let mut e = lib("", e);
                e.path = name.to_string();
                e
            })?;
        }
        self.vehicle.model().map_err(|e| lib("vehicle", e))?;
        self.fins.validate().map_err(|e| lib("fins", e))?;
        self.weights.validate().map_err(|e| lib("weights", e))
    }
}

/// serde's wording made readable: what an untagged axis accepts, what trailing text is;
/// control characters escaped.
pub(crate) fn readable(message: &str) -> String {
    let message = if message.starts_with("data did not match any variant of untagged enum Axis") {
        "expected an axis: {\"start\": a, \"stop\": b, \"count\": n} or a list of numbers"
            .to_string()
    } else if message.starts_with("trailing characters") {
        "unexpected text after the JSON value (a file holds one JSON object)".to_string()
    } else {
        message.to_string()
    };
    crate::error::printable(&message)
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
    serde_path_to_error::deserialize(skip::SkipKeys { inner: de, skip }).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let message = inner.to_string();
        // serde_json appends " at line L column C"; the position is printed up front.
        let message = match message.rfind(" at line ") {
            Some(i) => message[..i].to_string(),
            None => message,
        };
        let message = readable(&message);
        StudyError {
            file: file.to_path_buf(),
            position: (inner.line() > 0).then(|| (inner.line(), inner.column())),
            path: (path != "." && !path.is_empty() && path != "?").then_some(path),
            message,
        }
    })
}

/// A deserializer adapter that hides some keys of the top-level object, so one file can
/// hold the common fields and a kind's payload side by side, each parsed with unknown
/// fields rejected and errors positioned by the underlying JSON deserializer.
mod skip {
    use serde::de::{self, DeserializeSeed, IgnoredAny, IntoDeserializer, MapAccess, Visitor};

    pub struct SkipKeys<D> {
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
