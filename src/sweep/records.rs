//! A sweep's records written as they are computed: CSV, the JSON object of `bauv sweep
//! --json`, or a shard file ([`Records`], [`write_records`]); the minimum-phase boundary
//! ([`write_boundary`]); and the merge of a set of sweep shard files into the records of the
//! whole run ([`merge`]), byte for byte.

use std::io::Write;
use std::path::Path;

use super::{
    Grid, Status, SweepRecord, SweepRun, SweepSettings, SweepShardFile, SweepSummary, boundary,
    csv_header, csv_row, run_slice,
};
use crate::shard::{self, Shard, ShardKind};
use crate::store::{self, RunError};

/// Result of a run that writes its output.
type Result<T> = std::result::Result<T, RunError>;

pub use crate::sizing::MAX_SWEEP_POINTS;

/// Checks a sweep's request as `bauv sweep` checks its options (the grid, the weights, the
/// step, the work), naming the field.
pub(crate) fn check_run(grid: &Grid, settings: &SweepSettings) -> crate::Result<()> {
    grid.validate()?;
    settings.weights.validate()?;
    settings.fins.validate()?;
    settings.vehicle.validate()?;
    settings.step.validate("step")?;
    let fmax = grid.freq.iter().copied().fold(0.0, f64::max);
    for &n in &grid.n_s {
        crate::sizing::step(
            fmax,
            n,
            settings.step.horizon,
            settings.step.points_per_period,
        )?;
    }
    if grid.len() > MAX_SWEEP_POINTS {
        return Err(crate::Error::invalid(
            "grid",
            format!("a grid of {} points", grid.len()),
            format!("a sweep holds at most {MAX_SWEEP_POINTS} points (freq × dcg × ns)"),
        ));
    }
    Ok(())
}

/// The `format_version` of the `bauv sweep --json` object (and of `bauv merge --json` of
/// sweep shards).
pub const SWEEP_FORMAT_VERSION: &str = "1";

/// The `format_version` of the boundary file (`bauv sweep --boundary FILE`):
/// `{"format_version", "points"}`.
pub const BOUNDARY_FORMAT_VERSION: &str = "1";

/// How a sweep's records are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Records {
    /// CSV: the header line, then one row per record.
    Csv,
    /// One JSON object `{"format_version", "grid", "records", "summary"}`.
    Json,
    /// A shard file: `{"format_version", "kind", "request", "shard", "records", "summary"}`
    /// with the records of
    /// the shard's slice, each the same text as in [`Records::Json`].
    Shard(Shard),
}

fn to_json<T: serde::Serialize + ?Sized>(v: &T) -> Result<String> {
    serde_json::to_string(v).map_err(|e| RunError::Failed(e.to_string()))
}

/// What goes before the first record.
fn records_head(run: &SweepRun, format: Records) -> Result<String> {
    Ok(match format {
        Records::Csv => format!("{}\n", csv_header(&run.settings)),
        Records::Json => format!(
            "{{\"format_version\":{},\"grid\":{},\"records\":[",
            to_json(SWEEP_FORMAT_VERSION)?,
            to_json(&run.grid)?
        ),
        Records::Shard(shard) => format!(
            "{{\"format_version\":{},\"kind\":{},\"request\":{},\"shard\":{},\"records\":[",
            to_json(shard::SHARD_FORMAT_VERSION)?,
            to_json(&ShardKind::Sweep)?,
            to_json(run)?,
            to_json(&shard)?
        ),
    })
}

/// What goes after the last record.
fn records_tail(summary: &SweepSummary, format: Records) -> Result<String> {
    Ok(match format {
        Records::Csv => String::new(),
        Records::Json | Records::Shard(_) => format!("],\"summary\":{}}}\n", to_json(summary)?),
    })
}

/// Writes one record's text after `first` or the ones before it.
fn record_text(w: &mut dyn Write, text: &str, csv: bool, first: &mut bool) -> std::io::Result<()> {
    if !csv && !*first {
        w.write_all(b",\n")?;
    }
    *first = false;
    w.write_all(text.as_bytes())?;
    if csv {
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// The sweep's records (of the whole grid, or of a shard's slice) in `format`, written to
/// `w` as each window of points is done (`progress` is told how many are); `target` names
/// `w` in messages. The summary.
pub fn write_records(
    run: &SweepRun,
    format: Records,
    w: &mut dyn Write,
    progress: impl FnMut(usize),
    target: &str,
) -> Result<SweepSummary> {
    let io = |e: std::io::Error| RunError::Failed(format!("{target}: writing the records: {e}"));
    let (grid, settings) = (&run.grid, &run.settings);
    let range = match format {
        Records::Shard(shard) => {
            let r = shard.range(grid.len());
            r.start as usize..r.end as usize
        }
        _ => 0..grid.len(),
    };
    let csv = format == Records::Csv;
    w.write_all(records_head(run, format)?.as_bytes())
        .map_err(io)?;
    let mut first = true;
    let summary = run_slice(
        grid,
        settings,
        range,
        |r| {
            if csv {
                csv_row(&r)
            } else {
                serde_json::to_string(&r).unwrap_or_default()
            }
        },
        |text| record_text(w, &text, csv, &mut first),
        progress,
    )
    .map_err(|e| match e {
        crate::Error::Output { reason } => {
            RunError::Failed(format!("{target}: writing the records: {reason}"))
        }
        e => RunError::Invalid(e),
    })?;
    w.write_all(records_tail(&summary, format)?.as_bytes())
        .map_err(io)?;
    Ok(summary)
}

/// Writes the minimum-phase boundary of a sweep as JSON; the number of points.
pub fn write_boundary(run: &SweepRun, path: &Path) -> Result<usize> {
    let points = boundary(&run.grid, &run.settings)?;
    store::atomic_file(path, |w| -> Result<()> {
        let io = |e: std::io::Error| RunError::Store(store::io_error(path)(e));
        #[derive(serde::Serialize)]
        struct Boundary<'a> {
            points: &'a [crate::sweep::BoundaryPoint],
        }
        let boundary = Boundary { points: &points };
        let file = store::Versioned::new(BOUNDARY_FORMAT_VERSION, &boundary);
        serde_json::to_writer_pretty(&mut *w, &file)
            .map_err(|e| RunError::Failed(e.to_string()))?;
        writeln!(w).map_err(io)
    })?;
    Ok(points.len())
}

/// Merges sweep shards (`files` in the order of their K) into `w`: the records as CSV, or
/// with `json` as the JSON of `bauv sweep --json`. Every shard is read and checked (its
/// request, its count of records, each record a sweep record) before the first byte is
/// written; then each is read again and written, so that memory holds one shard at a time.
/// The run the shards are of (for its boundary).
pub fn merge(files: &[&Path], json: bool, w: &mut dyn Write) -> Result<SweepRun> {
    let mut run: Option<SweepRun> = None;
    let mut summary = SweepSummary::default();
    for &path in files {
        let shard: SweepShardFile = shard::read_file(path)?;
        if run.is_none() {
            check_run(&shard.request.grid, &shard.request.settings)
                .map_err(|e| shard::file_error(path, format!("its request: {e}")))?;
        }
        let r = shard.shard.range(shard.request.grid.len());
        let n = (r.end - r.start) as usize;
        if shard.records.len() != n || shard.summary.points != n {
            return Err(shard::file_error(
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
            let rec: SweepRecord = serde_json::from_str(raw.get()).map_err(|e| {
                shard::file_error(path, format!("records[{i}]: {}", store::json_message(&e)))
            })?;
            counts.ok += usize::from(rec.status == Status::Ok);
            counts.failed += usize::from(rec.status != Status::Ok);
            counts.nonminimum_phase += usize::from(rec.nonminimum_phase == Some(true));
        }
        if counts != shard.summary {
            return Err(shard::file_error(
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
        return Err(RunError::Shards {
            path: "bauv merge".into(),
            reason: "needs at least one shard file".into(),
        });
    };
    let mut w = std::io::BufWriter::new(w);
    let format = if json { Records::Json } else { Records::Csv };
    w.write_all(records_head(&run, format)?.as_bytes())
        .map_err(RunError::Stdout)?;
    let mut first = true;
    for &path in files {
        let shard: SweepShardFile = shard::read_file(path)?;
        for raw in &shard.records {
            let text = if json {
                raw.get().to_string()
            } else {
                let r: SweepRecord = serde_json::from_str(raw.get())
                    .map_err(|e| shard::file_error(path, format!("a record: {e}")))?;
                csv_row(&r)
            };
            record_text(&mut w, &text, !json, &mut first).map_err(RunError::Stdout)?;
        }
    }
    w.write_all(records_tail(&summary, format)?.as_bytes())
        .and_then(|_| w.flush())
        .map_err(RunError::Stdout)?;
    Ok(run)
}
