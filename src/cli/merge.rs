//! `bauv merge`: the whole run's output from the shard files of a sharded run.

use std::io::Write;
use std::path::{Path, PathBuf};

use bauv::shard::{ShardHeader, ShardKind};
use bauv::store::{self, StoreError};
use bauv::sweep::{Grid, SweepSettings, SweepSummary};
use clap::Args;

use super::error::{CommandError, CommandResult};
use super::robust::summary_text;
use super::robust_atlas::atlas_text;
use super::sweep::{
    MAX_SWEEP_POINTS, Records, record_text, records_head, records_tail, write_boundary,
};
use super::terminal::{note, out};
use super::tune::robust_tune_output;

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The shard files written by `bauv robust`, `bauv sweep` or `bauv robust-atlas` with
    /// `--shard K/M --out FILE`, every K once, in any order
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print one JSON object instead of a table; for sweep shards, the JSON of
    /// `bauv sweep --json` instead of its CSV
    #[arg(long)]
    json: bool,
    /// For sweep shards: also write the minimum-phase boundary as JSON to FILE (as
    /// `bauv sweep --boundary`; computed here from the request the shards carry)
    #[arg(long, value_name = "FILE")]
    boundary: Option<PathBuf>,
}

/// What `bauv merge` writes.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeRequest {
    /// The shard files, in any order.
    pub files: Vec<PathBuf>,
    /// JSON instead of a table (robust, robust atlas) or of CSV (sweep).
    pub json: bool,
    /// For sweep shards: also write the minimum-phase boundary here.
    pub boundary: Option<PathBuf>,
}

pub fn shard_error(path: &Path, reason: impl std::fmt::Display) -> CommandError {
    CommandError::Shards {
        path: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Reads a shard file as `T`, as hostile input: at most [`bauv::sizing::MAX_SHARD_BYTES`],
/// UTF-8, parsed with the position and field path of the first problem; a file that is not
/// one is named with the reason.
pub fn read_shard<T: serde::de::DeserializeOwned>(path: &Path) -> CommandResult<T> {
    let text = store::read_text(path, bauv::sizing::MAX_SHARD_BYTES)?;
    store::parse_json(&text, path).map_err(|e| match e {
        StoreError::Input { path, message } => CommandError::Shards {
            path,
            reason: format!("not a bauv shard file of this kind ({message})"),
        },
        other => CommandError::Store(other),
    })
}

/// Checks a sweep's request as `bauv sweep` checks its options (the grid, the weights, the
/// step, the work), naming the field.
pub fn check_sweep_run(grid: &Grid, settings: &SweepSettings) -> bauv::Result<()> {
    grid.validate()?;
    settings.weights.validate()?;
    settings.fins.validate()?;
    settings.vehicle.validate()?;
    settings.step.validate("step")?;
    let fmax = grid.freq.iter().copied().fold(0.0, f64::max);
    for &n in &grid.n_s {
        bauv::sizing::step(
            fmax,
            n,
            settings.step.horizon,
            settings.step.points_per_period,
        )?;
    }
    if grid.len() > MAX_SWEEP_POINTS {
        return Err(bauv::Error::invalid(
            "grid",
            format!("a grid of {} points", grid.len()),
            format!("a sweep holds at most {MAX_SWEEP_POINTS} points (freq × dcg × ns)"),
        ));
    }
    Ok(())
}

/// Reads every shard file of a set, in order; the first file's request is checked by
/// `validate` before any size it declares is trusted (the set check has made every request
/// the same).
pub fn read_shard_set<'a, T: serde::de::DeserializeOwned>(
    paths: impl Iterator<Item = &'a Path>,
    validate: impl Fn(&T) -> bauv::Result<()>,
) -> CommandResult<Vec<T>> {
    let mut shards = Vec::new();
    for path in paths {
        let shard: T = read_shard(path)?;
        if shards.is_empty() {
            validate(&shard).map_err(|e| shard_error(path, format!("its request: {e}")))?;
        }
        shards.push(shard);
    }
    Ok(shards)
}

/// Largest total size of the shard files of one robust or robust-atlas merge, which are
/// held together \[bytes\] (sweep shards are read one at a time).
pub const MAX_SHARD_SET_BYTES: u64 = bauv::sizing::MAX_SHARD_BYTES;

/// `bauv merge`: the output of a sharded run (`bauv robust`, `bauv sweep` or
/// `bauv robust-atlas` with `--shard K/M --out FILE`) from its shard files, the same bytes as
/// the whole run's: the robust summary and the atlas as a table or JSON, the sweep's records
/// as CSV or as the JSON of `bauv sweep --json`. The files must be every shard of one run:
/// one kind, one request, one M, each K once.
pub fn merge(req: &MergeRequest, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let files = &req.files;
    if let Some(b) = &req.boundary
        && let Some(f) = files.iter().find(|f| store::same_file(f, b))
    {
        return Err(CommandError::OutputIsInput {
            output: "`--boundary`".into(),
            input: format!("shard file {}", f.display()),
            path: b.display().to_string(),
        });
    }
    let headers = files
        .iter()
        .map(|p| read_shard::<ShardHeader>(p))
        .collect::<CommandResult<Vec<_>>>()?;
    let order = bauv::shard::check_set(&headers).map_err(|e| {
        let name = |i: Option<usize>| i.map(|i| files[i].display().to_string());
        match (name(e.file), name(e.other)) {
            (Some(f), Some(o)) => shard_error(Path::new(&f), format!("{} {o}", e.reason)),
            (Some(f), None) => shard_error(Path::new(&f), e.reason),
            _ => CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.reason,
            },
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
            return Err(CommandError::Shards {
                path: "bauv merge".into(),
                reason: format!(
                    "the shard files hold {} MiB together, over the limit of {} MiB for one merge",
                    total >> 20,
                    MAX_SHARD_SET_BYTES >> 20
                ),
            });
        }
    }
    if req.boundary.is_some() && kind != ShardKind::Sweep {
        return Err(CommandError::Option {
            option: "boundary".into(),
            value: files[0].display().to_string(),
            reason: format!(
                "the boundary is a sweep's; these are shards of `{}`",
                kind.command()
            ),
        });
    }
    let in_order = || order.iter().map(|&i| files[i].as_path());
    match kind {
        ShardKind::Robust => {
            let shards = read_shard_set(in_order(), |s: &bauv::robust::ShardFile| {
                s.request.validate()
            })?;
            let s = bauv::robust::merge(&shards).map_err(|e| CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.to_string(),
            })?;
            out(stdout, &summary_text(&s, req.json)?).map(|_| None)
        }
        ShardKind::RobustAtlas => {
            let shards = read_shard_set(in_order(), |s: &bauv::robust::atlas::AtlasShardFile| {
                s.request.validate()
            })?;
            let a = bauv::robust::atlas::merge(&shards).map_err(|e| CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.to_string(),
            })?;
            out(stdout, &atlas_text(&a, req.json)?).map(|_| None)
        }
        ShardKind::Sweep => merge_sweep(req, in_order().collect(), stdout),
        ShardKind::RobustTune => {
            let shards =
                read_shard_set(in_order(), |s: &bauv::tune::robust::RobustTuneShardFile| {
                    s.request.validate()
                })?;
            let o = bauv::tune::robust::merge(&shards).map_err(|e| CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.to_string(),
            })?;
            robust_tune_output(&o, req.json, stdout).map(|_| None)
        }
    }
}

/// Merges sweep shards: every shard is read and checked (its request, its count of records,
/// each record a sweep record) before the first byte is written; then each is read again and
/// written, so that memory holds one shard at a time.
pub fn merge_sweep(
    req: &MergeRequest,
    files: Vec<&Path>,
    stdout: &mut dyn Write,
) -> CommandResult<Option<String>> {
    let mut run: Option<bauv::sweep::SweepRun> = None;
    let mut summary = SweepSummary::default();
    for &path in &files {
        let shard: bauv::sweep::SweepShardFile = read_shard(path)?;
        if run.is_none() {
            check_sweep_run(&shard.request.grid, &shard.request.settings)
                .map_err(|e| shard_error(path, format!("its request: {e}")))?;
        }
        let r = shard.shard.range(shard.request.grid.len());
        let n = (r.end - r.start) as usize;
        if shard.records.len() != n || shard.summary.points != n {
            return Err(shard_error(
                path,
                format!(
                    "holds {} records, not the {n} points {}..{} of shard {}/{}",
                    shard.records.len(),
                    r.start,
                    r.end,
                    shard.shard.k,
                    shard.shard.m
                ),
            ));
        }
        let mut counts = SweepSummary {
            points: n,
            ..SweepSummary::default()
        };
        for (i, raw) in shard.records.iter().enumerate() {
            let rec: bauv::sweep::SweepRecord = serde_json::from_str(raw.get()).map_err(|e| {
                shard_error(path, format!("records[{i}]: {}", store::json_message(&e)))
            })?;
            counts.ok += usize::from(rec.status == bauv::sweep::Status::Ok);
            counts.failed += usize::from(rec.status != bauv::sweep::Status::Ok);
            counts.nonminimum_phase += usize::from(rec.nonminimum_phase == Some(true));
        }
        if counts != shard.summary {
            return Err(shard_error(
                path,
                "its summary does not count its records (an edited shard file)",
            ));
        }
        summary.points += counts.points;
        summary.ok += counts.ok;
        summary.failed += counts.failed;
        summary.nonminimum_phase += counts.nonminimum_phase;
        run.get_or_insert(shard.request);
    }
    let Some(run) = run else {
        return Err(CommandError::Shards {
            path: "bauv merge".into(),
            reason: "needs at least one shard file".into(),
        });
    };
    let mut w = std::io::BufWriter::new(stdout);
    let format = if req.json {
        Records::Json
    } else {
        Records::Csv
    };
    w.write_all(records_head(&run, format)?.as_bytes())
        .map_err(CommandError::Stdout)?;
    let mut first = true;
    for &path in &files {
        let shard: bauv::sweep::SweepShardFile = read_shard(path)?;
        for raw in &shard.records {
            let text = if req.json {
                raw.get().to_string()
            } else {
                let r: bauv::sweep::SweepRecord = serde_json::from_str(raw.get())
                    .map_err(|e| shard_error(path, format!("a record: {e}")))?;
                bauv::sweep::csv_row(&r)
            };
            record_text(&mut w, &text, !req.json, &mut first).map_err(CommandError::Stdout)?;
        }
    }
    w.write_all(records_tail(&summary, format)?.as_bytes())
        .and_then(|_| w.flush())
        .map_err(CommandError::Stdout)?;
    match &req.boundary {
        Some(path) => {
            let n = write_boundary(&run, path)?;
            Ok(Some(format!(
                "wrote {n} boundary points to {}",
                path.display()
            )))
        }
        None => Ok(None),
    }
}

/// Runs `bauv merge`.
pub fn run(a: MergeArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let req = MergeRequest {
        files: a.files,
        json: a.json,
        boundary: a.boundary,
    };
    if let Some(line) = merge(&req, stdout)? {
        note(&line);
    }
    Ok(())
}
