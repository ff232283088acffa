//! `bauv robust`: the Monte Carlo of one design point under parameter uncertainty.

use std::io::Write;
use std::path::PathBuf;

use bauv::report::text;
use bauv::shard::Shard;
use bauv::store;
use clap::Args;

use super::args::{
    DesignArgs, EstimatorArgs, RealismArgs, finite, positive, shard, uncertainty, whole_usize,
};
use super::error::bad;
use super::error::{CommandError, CommandResult, robust_error};
use super::terminal::{Progress, note, out};

#[derive(Args, Debug)]
pub struct RobustArgs {
    #[command(flatten)]
    design: DesignArgs,
    /// Uniform uncertainties NAME=H,...: relative half-width H (below 1), in metres for d_cg.
    /// Names: u, mass, iz, xg, y_vdot, y_rdot, y_v, y_r, n_vdot, n_rdot, n_v, n_r, f_c, f_b,
    /// m_c, m_b (a Fourier vector scaled as a whole), d_cg
    #[arg(long, value_name = "NAME=H,..")]
    uniform: Option<String>,
    /// Normal uncertainties NAME=S,...: relative σ (at most 0.3), in metres for d_cg;
    /// truncated at 3σ
    #[arg(long, value_name = "NAME=S,..")]
    normal: Option<String>,
    /// Number of samples [whole number, at most 1000000 per run]
    #[arg(long, value_name = "N", default_value = "1000")]
    samples: usize,
    /// Seed of the sample streams (each sample's stream depends on the seed and its index)
    #[arg(
        long,
        value_name = "S",
        default_value = "1",
        allow_hyphen_values = true
    )]
    seed: u64,
    /// Specs whose probability is estimated, FIGURE=BOUND,...: upper bounds on
    /// spectral_radius, settling_s, max_bias_deg, wrong_way_deg, ripple_deg,
    /// gain_margin_lower; lower bounds on gain_margin_upper, phase_margin_deg,
    /// delay_margin_s, disk_margin
    #[arg(long, value_name = "FIGURE=BOUND,..")]
    spec: Option<String>,
    /// Set point of the step [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_negative_numbers = true)]
    setpoint_deg: f64,
    /// Simulated time of the step [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_negative_numbers = true)]
    duration: f64,
    /// Intersample points per fin period for the step figures [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "20", value_parser = whole_usize, allow_hyphen_values = true)]
    points_per_period: usize,
    #[command(flatten)]
    realism: RealismArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
    /// No progress bar (it shows on standard error when that is a terminal, once a second
    /// has passed)
    #[arg(long)]
    quiet: bool,
    /// Evaluate only shard K of M (0 ≤ K < M: samples ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋) and write
    /// them to --out for `bauv merge`
    #[arg(long, value_name = "K/M", requires = "out")]
    shard: Option<String>,
    /// The shard file to write
    #[arg(long, value_name = "FILE", requires = "shard")]
    out: Option<PathBuf>,
}

impl RobustArgs {
    pub fn request(&self) -> Result<RobustCommand, CommandError> {
        use bauv::robust::RobustRequest;
        use bauv::robust::montecarlo::{Figure, Spec};
        let uncertainty = uncertainty(&self.uniform, &self.normal)?;
        let mut specs = Vec::new();
        for item in self.spec.iter().flat_map(|s| s.split(',')) {
            let (name, bound) = item.split_once('=').ok_or_else(|| {
                bad(
                    "spec",
                    item,
                    "expected FIGURE=BOUND, e.g. settling_s=6".into(),
                )
            })?;
            let figure = Figure::parse(name.trim()).ok_or_else(|| {
                bad(
                    "spec",
                    item,
                    format!(
                        "unknown figure; one of {}",
                        Figure::ALL.map(Figure::name).join(", ")
                    ),
                )
            })?;
            let bound = finite(bound).map_err(|e| bad("spec", item, e))?;
            specs.push(Spec { figure, bound });
        }
        let shard = shard(&self.shard, &self.out)?;
        let realism = self.realism.realism()?;
        Ok(RobustCommand {
            request: RobustRequest {
                design: self.design.spec(),
                uncertainty,
                samples: self.samples,
                seed: self.seed,
                step: bauv::sim::step::StepSpec {
                    setpoint_deg: self.setpoint_deg,
                    horizon: self.duration,
                    points_per_period: self.points_per_period,
                    ..Default::default()
                },
                feedback: self
                    .estimator
                    .spec_on(bauv::control::kalman::NoiseModel::from_realism(&realism))?,
                realism,
                specs,
                ..RobustRequest::default()
            },
            json: self.json,
            shard,
            progress: !self.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()),
        })
    }
}

/// What `bauv robust` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustCommand {
    /// The Monte Carlo request.
    pub request: bauv::robust::RobustRequest,
    /// Print the summary as one JSON object instead of a table.
    pub json: bool,
    /// Evaluate only this shard and write its samples to the file.
    pub shard: Option<(Shard, PathBuf)>,
    /// Show a progress bar of the samples on standard error (after a second), as `sweep`.
    pub progress: bool,
}

pub fn summary_text(s: &bauv::robust::RobustSummary, json: bool) -> CommandResult<String> {
    Ok(if json {
        let object =
            bauv::store::Versioned::new(bauv::robust::montecarlo::ROBUST_FORMAT_VERSION, s);
        serde_json::to_string_pretty(&object).map_err(|e| CommandError::Failed(e.to_string()))?
            + "\n"
    } else {
        text::robust_table(s)
    })
}

/// `bauv robust`: the Monte Carlo summary (table or JSON); with a shard, its samples are
/// written to the file instead and a one-line note is returned for standard error.
pub fn robust(req: &RobustCommand, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let robust_error = robust_error(&req.request.realism);
    req.request.validate().map_err(&robust_error)?;
    match &req.shard {
        Some((shard, path)) => {
            shard.validate().map_err(&robust_error)?;
            store::check_output_file(path)?;
            let bar = Progress::new(
                req.progress,
                {
                    let r = shard.range(req.request.samples);
                    r.end - r.start
                },
                "samples",
            );
            let file = bauv::robust::run_shard_with_progress(&req.request, *shard, &|n| bar.set(n))
                .map_err(&robust_error)?;
            let bytes =
                serde_json::to_vec(&file).map_err(|e| CommandError::Failed(e.to_string()))?;
            store::write_file_atomic(path, &bytes)?;
            let r = shard.range(req.request.samples);
            Ok(Some(format!(
                "wrote samples {}..{} (shard {}/{}) to {}",
                r.start,
                r.end,
                shard.k,
                shard.m,
                path.display()
            )))
        }
        None => {
            let bar = Progress::new(req.progress, req.request.samples as u64, "samples");
            let s = bauv::robust::run_with_progress(&req.request, &|n| bar.set(n))
                .map_err(&robust_error)?;
            out(stdout, &summary_text(&s, req.json)?).map(|_| None)
        }
    }
}

/// Runs `bauv robust`.
pub fn run(a: RobustArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    if let Some(line) = robust(&a.request()?, stdout)? {
        note(&line);
    }
    Ok(())
}
