//! Splitting one run across machines: shard K of M evaluates the contiguous slice
//! ⌊K·N/M⌋ ≤ i < ⌊(K+1)·N/M⌋ of the run's N work items (Monte Carlo samples, sweep points in
//! grid order, robust-atlas points in grid order, a robust tuning's validation samples), and
//! writes them with its request to a
//! shard file; `bauv merge` checks that a set of shard files is one whole run and combines
//! them into the output of the unsharded run, byte for byte.
//!
//! Every shard file is one JSON object whose first fields are `format_version`
//! ([`SHARD_FORMAT_VERSION`]), `kind`, `request` and `shard` ([`ShardHeader`]); what follows
//! depends on the kind. A file of another format version, or of none, is refused before
//! anything else is read from it. A set is whole when every file has
//! the kind, the request and the M of the first, and every K from 0 to M − 1 appears once
//! ([`check_set`]).

use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;

use crate::error::{Error, Result};
use crate::store::{self, RunError, StoreError};

/// The `format_version` of every shard file: it changes when a member is renamed, removed
/// or changes meaning (not when one is added); `bauv merge` reads this version only.
pub const SHARD_FORMAT_VERSION: &str = "1";

pub use crate::sizing::MAX_SHARDS;

/// Shard `k` of `m` (0 ≤ k < m): the contiguous slice ⌊kN/m⌋ ≤ i < ⌊(k+1)N/m⌋ of a run's
/// N work items.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Shard {
    /// Which shard, from 0.
    pub k: usize,
    /// How many.
    pub m: usize,
}

impl Shard {
    /// Checks 0 ≤ k < m ≤ [`MAX_SHARDS`].
    pub fn validate(&self) -> Result<()> {
        if self.m == 0 || self.m > MAX_SHARDS || self.k >= self.m {
            return Err(Error::invalid(
                "shard",
                format!("{}/{}", self.k, self.m),
                format!("must be K/M with 0 ≤ K < M ≤ {MAX_SHARDS}"),
            ));
        }
        Ok(())
    }

    /// Its slice of `n` work items (empty when m > n for some k).
    pub fn range(&self, n: usize) -> Range<u64> {
        let at = |k: usize| (k as u128 * n as u128 / self.m as u128) as u64;
        at(self.k)..at(self.k + 1)
    }

    /// Parses `K/M` (not yet validated).
    pub fn parse(text: &str) -> Option<Shard> {
        let (k, m) = text.split_once('/')?;
        Some(Shard {
            k: k.trim().parse().ok()?,
            m: m.trim().parse().ok()?,
        })
    }
}

/// What a shard file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ShardKind {
    /// Monte Carlo samples of one design point (`bauv robust --shard`).
    Robust,
    /// Sweep records (`bauv sweep --shard`).
    Sweep,
    /// Robust-atlas points (`bauv robust-atlas --shard`).
    RobustAtlas,
    /// A robust tuning's validation slice (`bauv tune --robust --shard`).
    RobustTune,
}

impl ShardKind {
    /// The command that writes it.
    pub fn command(self) -> &'static str {
        match self {
            ShardKind::Robust => "bauv robust",
            ShardKind::Sweep => "bauv sweep",
            ShardKind::RobustAtlas => "bauv robust-atlas",
            ShardKind::RobustTune => "bauv tune --robust",
        }
    }
}

/// The fields every shard file starts with (after `format_version`, checked first by
/// [`read_header`]); the rest is read by its kind.
#[derive(Debug, Deserialize)]
pub struct ShardHeader {
    /// What the file holds.
    pub kind: ShardKind,
    /// The whole run's request, as written (compared as text).
    pub request: Box<RawValue>,
    /// Which shard.
    pub shard: Shard,
}

/// Why a set of shard files is not one whole run: the offending file (its position in the
/// set, `None` for a missing shard) and the reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetError {
    /// The offending file, by position.
    pub file: Option<usize>,
    /// Another file it was compared with, by position.
    pub other: Option<usize>,
    /// What is wrong.
    pub reason: String,
}

/// Checks that `headers` are the shards of one run (the kind, request and M of the first;
/// each K once); the positions of the files in K order.
pub fn check_set(headers: &[ShardHeader]) -> std::result::Result<Vec<usize>, SetError> {
    let Some(first) = headers.first() else {
        return Err(SetError {
            file: None,
            other: None,
            reason: "needs at least one shard file".into(),
        });
    };
    let m = first.shard.m;
    let mut by_k: Vec<Option<usize>> = vec![None; m.min(MAX_SHARDS)];
    for (i, h) in headers.iter().enumerate() {
        let fail = |reason: String| SetError {
            file: Some(i),
            other: Some(0),
            reason,
        };
        if let Err(e) = h.shard.validate() {
            return Err(SetError {
                other: None,
                ..fail(e.to_string())
            });
        }
        if h.kind != first.kind {
            return Err(fail(format!(
                "is a shard of `{}`, not of `{}` like",
                h.kind.command(),
                first.kind.command()
            )));
        }
        if h.request.get() != first.request.get() {
            return Err(fail(
                "is a shard of a different request (options or seed) than".into(),
            ));
        }
        if h.shard.m != m {
            return Err(fail(format!(
                "is shard {}/{}, not one of the {m} shards of",
                h.shard.k, h.shard.m
            )));
        }
        if let Some(j) = by_k[h.shard.k].replace(i) {
            return Err(SetError {
                file: Some(i),
                other: Some(j),
                reason: format!("is shard {}/{m} again, given already as", h.shard.k),
            });
        }
    }
    if let Some(k) = by_k.iter().position(Option::is_none) {
        return Err(SetError {
            file: None,
            other: None,
            reason: format!("shard {k}/{m} is missing"),
        });
    }
    Ok(by_k.into_iter().flatten().collect())
}

/// A shard file's error: `path` and what is wrong with it.
pub(crate) fn file_error(path: &Path, reason: impl std::fmt::Display) -> RunError {
    RunError::Shards {
        path: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// An error about the set of shard files as a whole.
fn set_error(reason: String) -> RunError {
    RunError::Shards {
        path: "bauv merge".into(),
        reason,
    }
}

/// Reads a shard file as `T`, as hostile input: at most [`crate::sizing::MAX_SHARD_BYTES`],
/// UTF-8, parsed with the position and field path of the first problem; a file that is not
/// one is named with the reason.
pub fn read_file<T: serde::de::DeserializeOwned>(path: &Path) -> std::result::Result<T, RunError> {
    let text = store::read_text(path, crate::sizing::MAX_SHARD_BYTES)?;
    store::parse_json(&text, path).map_err(|e| match e {
        StoreError::Input { path, message } => RunError::Shards {
            path,
            reason: format!("not a bauv shard file of this kind ({message})"),
        },
        other => RunError::Store(other),
    })
}

/// Reads the header of a shard file ([`read_file`]): first its `format_version`, refused
/// unless [`SHARD_FORMAT_VERSION`] with the file, the field and the value, then the kind,
/// the request and the shard.
pub fn read_header(path: &Path) -> std::result::Result<ShardHeader, RunError> {
    #[derive(Deserialize)]
    struct Version {
        #[serde(default)]
        format_version: Option<serde_json::Value>,
    }
    let version: Version = read_file(path)?;
    let refuse = |reason: String| RunError::Shards {
        path: format!("{}: format_version", path.display()),
        reason,
    };
    match version.format_version {
        Some(serde_json::Value::String(v)) if v == SHARD_FORMAT_VERSION => read_file(path),
        Some(other) => {
            let shown = other.to_string();
            let shown = match shown.char_indices().nth(40) {
                Some((cut, _)) => format!("{}…", &shown[..cut]),
                None => shown,
            };
            Err(refuse(format!(
                "{} is not a shard format this bauv reads (it reads \"{SHARD_FORMAT_VERSION}\"); run the shards again with this bauv",
                crate::error::printable(&shown)
            )))
        }
        // Without a version, a file that is no shard file at all is named as such.
        None => Err(read_file::<ShardHeader>(path).err().unwrap_or_else(|| refuse(format!(
            "missing: this shard file was written by an earlier bauv (this one reads format \"{SHARD_FORMAT_VERSION}\"); run the shards again with this bauv"
        )))),
    }
}

/// Reads every shard file of a set, in order; the first file's request is checked by
/// `validate` before any size it declares is trusted (the set check has made every request
/// the same), and every file's records by `records` against that request before they are
/// believed (the error names the file and the record's path).
pub fn read_set<'a, T: serde::de::DeserializeOwned>(
    paths: impl Iterator<Item = &'a Path>,
    validate: impl Fn(&T) -> Result<()>,
    records: impl Fn(&T) -> Result<()>,
) -> std::result::Result<Vec<T>, RunError> {
    let mut shards = Vec::new();
    for path in paths {
        let shard: T = read_file(path)?;
        if shards.is_empty() {
            validate(&shard).map_err(|e| file_error(path, format!("its request: {e}")))?;
        }
        records(&shard).map_err(|e| file_error(path, e))?;
        shards.push(shard);
    }
    Ok(shards)
}

pub use crate::sizing::MAX_SHARD_SET_BYTES;

/// Reads the headers of `files` and checks that they are one whole run ([`check_set`]), and
/// that the files of a kind that is merged in memory fit in [`MAX_SHARD_SET_BYTES`]: the
/// run's kind and the order of the files by K.
pub fn check_files(
    files: &[impl AsRef<Path>],
) -> std::result::Result<(ShardKind, Vec<usize>), RunError> {
    let headers = files
        .iter()
        .map(|p| read_header(p.as_ref()))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let order = check_set(&headers).map_err(|e| {
        let name = |i: Option<usize>| i.map(|i| files[i].as_ref().display().to_string());
        match (name(e.file), name(e.other)) {
            (Some(f), Some(o)) => file_error(Path::new(&f), format!("{} {o}", e.reason)),
            (Some(f), None) => file_error(Path::new(&f), e.reason),
            _ => set_error(e.reason),
        }
    })?;
    let kind = headers[0].kind;
    drop(headers);
    if kind != ShardKind::Sweep {
        let total: u64 = files
            .iter()
            .filter_map(|f| std::fs::metadata(f).ok())
            .map(|m| m.len())
            .sum();
        if total > MAX_SHARD_SET_BYTES {
            return Err(set_error(format!(
                "the shard files hold {} MiB together, over the limit of {} MiB for one merge",
                total >> 20,
                MAX_SHARD_SET_BYTES >> 20
            )));
        }
    }
    Ok((kind, order))
}

/// A merge's error about the set as a whole (its samples or points do not combine).
pub fn merge_error(e: impl std::fmt::Display) -> RunError {
    set_error(e.to_string())
}
