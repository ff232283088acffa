//! What every study file shares: the model it applies to ([`ModelSpec`]), the axes of its
//! grids ([`Axis`]), the error of a field ([`FieldError`]), and the one set of field
//! validators, used by study files, by stored results read back and by the payloads of every
//! kind.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::control::lqr::LqrWeights;
use crate::fin::FinData;
use crate::vehicle::Vehicle;

/// The model a study applies to: the paper's unless the file overrides a field.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct ModelSpec {
    /// Vehicle parameters.
    pub vehicle: Vehicle,
    /// Fin Fourier vectors.
    pub fins: FinData,
    /// LQR weights.
    pub weights: LqrWeights,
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
    pub(crate) fn from_lib(prefix: &str, e: crate::Error) -> Self {
        let field = e.field();
        let path = if prefix.is_empty() || field.starts_with(prefix) {
            field.to_string()
        } else {
            format!("{prefix}.{field}")
        };
        let message = match &e {
            crate::Error::InvalidParameter { value, reason, .. }
            | crate::Error::TooLarge { value, reason, .. } => {
                format!("invalid value {value}: {reason}")
            }
            other => other.to_string(),
        };
        FieldError { path, message }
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
pub fn at_least_one(path: &str, n: u32) -> Result<(), FieldError> {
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

pub use crate::sizing::MAX_NAME;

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

/// An axis of a sweep: evenly spaced `{"start", "stop", "count"}` (inclusive) or a list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(untagged, deny_unknown_fields)]
pub enum Axis {
    /// Evenly spaced values, both ends included.
    Range {
        /// First value.
        start: f64,
        /// Last value.
        stop: f64,
        /// Number of values (≥ 1).
        count: usize,
    },
    /// Explicit values.
    List(Vec<f64>),
}

impl Axis {
    /// The values.
    pub fn values(&self) -> Vec<f64> {
        match self {
            Axis::List(v) => v.clone(),
            Axis::Range { start, stop, count } => match *count {
                0 => Vec::new(),
                1 => vec![*start],
                n => (0..n)
                    .map(|i| start + (stop - start) * i as f64 / (n - 1) as f64)
                    .collect(),
            },
        }
    }
}

/// Refuses a list of more than [`crate::sizing::MAX_ENTRIES`] entries at `path`.
pub fn too_many(path: &str, n: usize) -> Result<(), FieldError> {
    use crate::sizing::MAX_ENTRIES;
    if n > MAX_ENTRIES {
        Err(FieldError::bad(
            path,
            format!("a list of {n}"),
            &format!("at most {MAX_ENTRIES} entries"),
        ))
    } else {
        Ok(())
    }
}

/// Checks a stored robust tuning read back from a file (`bauv redraw`): the front's size and
/// values, both designs' specs of one length.
pub fn check_robust_outcome(p: &str, r: &crate::tune::RobustTuneOutcome) -> Result<(), FieldError> {
    too_many(&format!("{p}.front"), r.front.len())?;
    for (j, f) in r.front.iter().enumerate() {
        for (name, v) in [
            ("nominal_violation", f.nominal_violation),
            ("holds", f.holds),
            ("stable", f.stable),
        ] {
            finite(&format!("{p}.front[{j}].{name}"), v)?;
        }
    }
    let v = &r.validation;
    if v.robust.specs.len() != v.nominal.specs.len() {
        return Err(FieldError::bad(
            &format!("{p}.validation.robust.specs"),
            format!("{} specs", v.robust.specs.len()),
            &format!("the nominal design has {}", v.nominal.specs.len()),
        ));
    }
    Ok(())
}

/// Checks a stored trace read back from a file: each curve drawable, one sampled heading per
/// sample time.
pub fn check_trace(p: &str, t: &crate::trace::Trace) -> Result<(), FieldError> {
    for (name, c) in [
        ("heading_deg", &t.heading_deg),
        ("bias_deg", &t.bias_deg),
        ("force", &t.force),
        ("moment", &t.moment),
        ("sway", &t.sway),
        ("yaw_rate_degps", &t.yaw_rate_degps),
    ] {
        curve(&format!("{p}.{name}"), c)?;
    }
    length(
        &format!("{p}.sample_heading_deg"),
        t.sample_heading_deg.len(),
        t.sample_t.len(),
    )?;
    if let Some(z) = &t.zoom {
        curve(&format!("{p}.zoom.heading_deg"), &z.heading_deg)?;
    }
    Ok(())
}
