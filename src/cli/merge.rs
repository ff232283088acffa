//! `bauv merge`: the whole run's output from the shard files of a sharded run.

use std::io::Write;
use std::path::PathBuf;

use bauv::shard::{self, ShardKind};
use bauv::store;
use bauv::sweep::records::write_boundary;
use clap::Args;

use super::error::{CommandError, CommandResult};
use super::robust::summary_text;
use super::robust_atlas::atlas_text;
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

/// `bauv merge`: the output of a sharded run (`bauv robust`, `bauv sweep`, `bauv
/// robust-atlas` or `bauv tune --robust` with `--shard K/M --out FILE`) from its shard
/// files, the same bytes as the whole run's: the robust summary, the atlas and the robust
/// tuning as a table or JSON, the sweep's records as CSV or as the JSON of `bauv sweep
/// --json`. The files must be every shard of one run: one kind, one request, one M, each K
/// once ([`shard::check_files`]).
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
    let (kind, order) = shard::check_files(files)?;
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
            let shards = shard::read_set(
                in_order(),
                |s: &bauv::robust::ShardFile| s.request.validate(),
                bauv::robust::ShardFile::check_records,
            )?;
            let s = bauv::robust::merge(&shards).map_err(shard::merge_error)?;
            out(stdout, &summary_text(&s, req.json)?).map(|_| None)
        }
        ShardKind::RobustAtlas => {
            let shards = shard::read_set(
                in_order(),
                |s: &bauv::robust::atlas::AtlasShardFile| s.request.validate(),
                bauv::robust::atlas::AtlasShardFile::check_records,
            )?;
            let a = bauv::robust::atlas::merge(&shards).map_err(shard::merge_error)?;
            out(stdout, &atlas_text(&a, req.json)?).map(|_| None)
        }
        ShardKind::Sweep => {
            let files: Vec<_> = in_order().collect();
            let run = bauv::sweep::records::merge(&files, req.json, stdout)?;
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
        ShardKind::RobustTune => {
            let shards = shard::read_set(
                in_order(),
                |s: &bauv::tune::robust::RobustTuneShardFile| s.request.validate(),
                |_| Ok(()),
            )?;
            let o = bauv::tune::robust::merge(&shards).map_err(shard::merge_error)?;
            robust_tune_output(&o, req.json, stdout).map(|_| None)
        }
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
