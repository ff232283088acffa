//! `bauv robust-atlas`: the probabilities of stability and of a nonminimum-phase plant over
//! (f, d_cg).

use std::io::Write;
use std::path::PathBuf;

use bauv::control::lqr::LqrWeights;
use bauv::report::text;
use bauv::shard::Shard;
use bauv::store;
use clap::Args;

use super::args::{Weights4, axis, positive, shard, uncertainty, weights4, whole, whole_usize};
use super::error::{CommandError, CommandResult, robust_option};
use super::terminal::{Progress, note, out};

#[derive(Args, Debug)]
pub struct RobustAtlasArgs {
    /// Fin frequencies, one row each [Hz]: start:stop:count (inclusive) or a comma-separated
    /// list
    #[arg(
        long,
        value_name = "HZ",
        default_value = "2:12:41",
        allow_hyphen_values = true
    )]
    freq: String,
    /// Nominal fin positions d_cg, one column each [m]: start:stop:count or a list
    #[arg(
        long,
        value_name = "M",
        default_value = "-0.3:0.3:41",
        allow_hyphen_values = true
    )]
    dcg: String,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole, allow_hyphen_values = true)]
    ns: u32,
    /// Diagonal of the LQR state weight Q on (v, r, ψ, x_I) [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4, allow_hyphen_values = true)]
    q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_hyphen_values = true)]
    mu: f64,
    /// Uniform uncertainties NAME=H,... (as for `bauv robust`)
    #[arg(long, value_name = "NAME=H,..")]
    uniform: Option<String>,
    /// Normal uncertainties NAME=S,... (as for `bauv robust`)
    #[arg(long, value_name = "NAME=S,..")]
    normal: Option<String>,
    /// Samples per grid point (every point sees the same samples) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "500", value_parser = whole_usize, allow_hyphen_values = true)]
    samples: usize,
    /// Seed of the sample streams
    #[arg(
        long,
        value_name = "S",
        default_value = "1",
        allow_hyphen_values = true
    )]
    seed: u64,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
    /// No progress bar (it shows on standard error when that is a terminal, once a second
    /// has passed)
    #[arg(long)]
    quiet: bool,
    /// Evaluate only shard K of M (0 ≤ K < M: grid points ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋ in the
    /// order frequency, then d_cg) and write them to --out for `bauv merge`
    #[arg(long, value_name = "K/M", requires = "out")]
    shard: Option<String>,
    /// The shard file to write
    #[arg(long, value_name = "FILE", requires = "shard")]
    out: Option<PathBuf>,
}

impl RobustAtlasArgs {
    pub fn request(&self) -> Result<AtlasCommand, CommandError> {
        Ok(AtlasCommand {
            request: bauv::robust::atlas::AtlasRequest {
                vehicle: Default::default(),
                fins: Default::default(),
                weights: LqrWeights {
                    q: self.q.0,
                    mu: self.mu,
                },
                uncertainty: uncertainty(&self.uniform, &self.normal)?,
                freq: axis("freq", &self.freq)?,
                d_cg: axis("dcg", &self.dcg)?,
                n_s: self.ns,
                samples: self.samples,
                seed: self.seed,
            },
            json: self.json,
            shard: shard(&self.shard, &self.out)?,
            progress: !self.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()),
        })
    }
}

/// What `bauv robust-atlas` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasCommand {
    /// The atlas request.
    pub request: bauv::robust::atlas::AtlasRequest,
    /// Print the atlas as one JSON object instead of a table.
    pub json: bool,
    /// Evaluate only this shard of the grid points and write it to the file.
    pub shard: Option<(Shard, PathBuf)>,
    /// Show a progress bar of the grid points on standard error (after a second), as
    /// `sweep`.
    pub progress: bool,
}

pub fn atlas_text(a: &bauv::robust::atlas::RobustAtlas, json: bool) -> CommandResult<String> {
    Ok(if json {
        let object = bauv::store::Versioned::new(bauv::robust::atlas::ATLAS_FORMAT_VERSION, a);
        serde_json::to_string_pretty(&object).map_err(|e| CommandError::Failed(e.to_string()))?
            + "\n"
    } else {
        text::robust_atlas_table(a)
    })
}

/// `bauv robust-atlas`: P(stable) and P(nonminimum phase) over (f, d_cg) at one n_s (table
/// or JSON); with a shard, its points are written to the file instead and a one-line note is
/// returned for standard error.
pub fn robust_atlas(req: &AtlasCommand, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let atlas_error = |e: bauv::Error| {
        let field = e.field();
        match field {
            "atlas" => CommandError::option("samples", e),
            other => match robust_option(other) {
                Some(option) => CommandError::option(option, e),
                None => CommandError::Invalid(e),
            },
        }
    };
    req.request.validate().map_err(atlas_error)?;
    match &req.shard {
        Some((shard, path)) => {
            shard.validate().map_err(atlas_error)?;
            store::check_output_file(path)?;
            let bar = Progress::new(
                req.progress,
                {
                    let r = shard.range(req.request.points());
                    r.end - r.start
                },
                "points",
            );
            let file =
                bauv::robust::atlas::run_shard_with_progress(&req.request, *shard, &|n| bar.set(n))
                    .map_err(atlas_error)?;
            let bytes =
                serde_json::to_vec(&file).map_err(|e| CommandError::Failed(e.to_string()))?;
            store::write_file_atomic(path, &bytes)?;
            let r = shard.range(req.request.points());
            Ok(Some(format!(
                "wrote grid points {}..{} (shard {}/{}) to {}",
                r.start,
                r.end,
                shard.k,
                shard.m,
                path.display()
            )))
        }
        None => {
            let bar = Progress::new(req.progress, req.request.points() as u64, "points");
            let a = bauv::robust::atlas::run_with_progress(&req.request, &|n| bar.set(n))
                .map_err(atlas_error)?;
            out(stdout, &atlas_text(&a, req.json)?).map(|_| None)
        }
    }
}

/// Runs `bauv robust-atlas`.
pub fn run(a: RobustAtlasArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    if let Some(line) = robust_atlas(&a.request()?, stdout)? {
        note(&line);
    }
    Ok(())
}
