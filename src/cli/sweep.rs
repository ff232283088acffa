//! `bauv sweep`: the design-space sweep, its records as CSV or JSON, its boundary, its shards.

use std::io::Write;
use std::path::PathBuf;

use bauv::control::lqr::LqrWeights;
use bauv::shard::Shard;
use bauv::store::{self, RunError};
use bauv::sweep::records::{MAX_SWEEP_POINTS, Records, write_boundary, write_records};
use bauv::sweep::{Grid, SweepRun, SweepSettings, SweepSummary};
use clap::Args;

use super::args::{
    EstimatorArgs, Weights4, axis, finite, positive, shard, weights4, whole, whole_usize,
};
use super::error::bad;
use super::error::{CommandError, CommandResult, feedback_error};
use super::terminal::{Progress, note};

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Fin frequencies [Hz]: start:stop:count (inclusive) or a comma-separated list
    #[arg(
        long,
        value_name = "HZ",
        default_value = "2:12:200",
        allow_hyphen_values = true
    )]
    freq: String,
    /// Fin positions d_cg [m]: start:stop:count or a list
    #[arg(
        long,
        value_name = "M",
        default_value = "-0.3:0.3:200",
        allow_hyphen_values = true
    )]
    dcg: String,
    /// Fin periods per sample n_s: a comma-separated list of whole numbers ≥ 1
    #[arg(
        long,
        value_name = "N,..",
        default_value = "1,2,4,8",
        allow_hyphen_values = true
    )]
    ns: String,
    /// Diagonal of the LQR state weight Q [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4, allow_hyphen_values = true)]
    q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_hyphen_values = true)]
    mu: f64,
    /// Set point of the step [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_hyphen_values = true)]
    setpoint_deg: f64,
    /// Simulated time of the step [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_hyphen_values = true)]
    duration: f64,
    /// Intersample points per fin period for the step figures [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "20", value_parser = whole_usize, allow_hyphen_values = true)]
    points_per_period: usize,
    /// Write the records as JSON to FILE
    #[arg(long, value_name = "FILE", conflicts_with = "csv")]
    json: Option<PathBuf>,
    /// Write the records as CSV to FILE (default: CSV on standard output)
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Also write the minimum-phase boundary (d_cg where the largest zero crosses |z| = 1,
    /// located by bisection to 1e-10 in |z|) as JSON to FILE
    #[arg(long, value_name = "FILE")]
    boundary: Option<PathBuf>,
    /// No progress bar and no summary line
    #[arg(long)]
    quiet: bool,
    /// Evaluate only shard K of M (0 ≤ K < M: grid points ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋ in the
    /// order frequency, n_s, d_cg) and write its records to --out for `bauv merge`, which
    /// writes the CSV, the JSON and the boundary
    #[arg(long, value_name = "K/M", requires = "out", conflicts_with_all = ["json", "csv", "boundary"])]
    shard: Option<String>,
    /// The shard file to write
    #[arg(long, value_name = "FILE", requires = "shard")]
    out: Option<PathBuf>,
}

impl SweepArgs {
    pub fn request(&self) -> Result<SweepRequest, CommandError> {
        use bauv::sweep::{Grid, SweepSettings};
        use std::io::IsTerminal;
        let ns = self
            .ns
            .split(',')
            .map(whole)
            .collect::<Result<Vec<u32>, String>>()
            .map_err(|e| bad("ns", &self.ns, e))?;
        let grid = Grid {
            freq: axis("freq", &self.freq)?,
            d_cg: axis("dcg", &self.dcg)?,
            n_s: ns,
        };
        Ok(SweepRequest {
            grid,
            settings: SweepSettings {
                weights: LqrWeights {
                    q: self.q.0,
                    mu: self.mu,
                },
                step: bauv::sim::step::StepSpec {
                    setpoint_deg: self.setpoint_deg,
                    horizon: self.duration,
                    points_per_period: self.points_per_period,
                    ..Default::default()
                },
                feedback: self.estimator.spec()?,
                ..SweepSettings::default()
            },
            json: self.json.clone(),
            csv: self.csv.clone(),
            boundary: self.boundary.clone(),
            progress: !self.quiet
                && std::io::stdout().is_terminal()
                && std::io::stderr().is_terminal(),
            shard: shard(&self.shard, &self.out)?,
        })
    }
}

/// What `bauv sweep` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRequest {
    /// The grid.
    pub grid: Grid,
    /// What every point is evaluated with.
    pub settings: SweepSettings,
    /// Write the records as JSON here.
    pub json: Option<PathBuf>,
    /// Write the records as CSV here (default: CSV on standard output).
    pub csv: Option<PathBuf>,
    /// Also write the minimum-phase boundary here.
    pub boundary: Option<PathBuf>,
    /// Show a progress bar (on a terminal, after a second).
    pub progress: bool,
    /// Evaluate only this shard of the grid points and write it to the file (for
    /// `bauv merge`); `json`, `csv` and `boundary` must then be `None`.
    pub shard: Option<(Shard, PathBuf)>,
}

/// `bauv sweep`: records streamed in grid order; the summary, and the number of boundary
/// points when asked for.
pub fn sweep(
    req: &SweepRequest,
    stdout: &mut dyn Write,
) -> CommandResult<(SweepSummary, Option<usize>)> {
    // Everything is checked, and the work sized, before the first byte is written.
    req.grid.validate()?;
    req.settings
        .weights
        .validate()
        .map_err(|e| CommandError::option("q", e))?;
    req.settings.step.validate("").map_err(|e| {
        let field = e.field();
        let o = match field {
            "horizon" => "duration",
            "setpoint_deg" => "setpoint-deg",
            other => other,
        }
        .replace('_', "-");
        CommandError::option(&o, e)
    })?;
    req.settings.validate_feedback().map_err(feedback_error)?;
    let step = &req.settings.step;
    let fmax = req.grid.freq.iter().copied().fold(0.0, f64::max);
    for &n in &req.grid.n_s {
        bauv::sizing::step(fmax, n, step.horizon, step.points_per_period).map_err(|e| {
            let field = e.field();
            let o = if field == "n_s" { "ns" } else { "duration" };
            CommandError::option(o, e)
        })?;
    }
    if req.grid.len() > MAX_SWEEP_POINTS {
        return Err(CommandError::Option {
            option: "dcg".into(),
            value: format!("a grid of {} points", req.grid.len()),
            reason: format!("a sweep holds at most {MAX_SWEEP_POINTS} points (freq × dcg × ns)"),
        });
    }
    if let Some((shard, path)) = &req.shard {
        shard
            .validate()
            .map_err(|e| CommandError::option("shard", e))?;
        if req.json.is_some() || req.csv.is_some() || req.boundary.is_some() {
            return Err(CommandError::Option {
                option: "shard".into(),
                value: format!("{}/{}", shard.k, shard.m),
                reason: "a shard writes its records to --out only; --json, --csv and --boundary are for `bauv merge`".into(),
            });
        }
        let run = SweepRun {
            grid: req.grid.clone(),
            settings: req.settings.clone(),
        };
        let summary = store::atomic_file(path, |w| -> Result<_, RunError> {
            write_records(
                &run,
                Records::Shard(*shard),
                w,
                |_| {},
                &path.display().to_string(),
            )
        })?;
        return Ok((summary, None));
    }
    let target = req.json.as_ref().or(req.csv.as_ref());
    if let (Some(a), Some(b)) = (target, &req.boundary)
        && store::same_file(a, b)
    {
        return Err(CommandError::SameOutput {
            first: if req.json.is_some() { "json" } else { "csv" },
            second: "boundary",
            path: b.display().to_string(),
        });
    }
    let bar = Progress::new(req.progress, req.grid.len() as u64, "points");
    let progress = |done: usize| bar.set(done as u64);
    let run = SweepRun {
        grid: req.grid.clone(),
        settings: req.settings.clone(),
    };
    let summary = match target {
        Some(path) => {
            let format = if req.json.is_some() {
                Records::Json
            } else {
                Records::Csv
            };
            store::atomic_file(path, |w| -> Result<_, RunError> {
                write_records(&run, format, w, progress, &path.display().to_string())
            })?
        }
        None => {
            let mut w = std::io::BufWriter::new(stdout);
            let s = write_records(&run, Records::Csv, &mut w, progress, "standard output")?;
            w.flush().map_err(CommandError::Stdout)?;
            s
        }
    };
    let boundary = match &req.boundary {
        Some(path) => Some(write_boundary(&run, path)?),
        None => None,
    };
    Ok((summary, boundary))
}

/// Runs `bauv sweep`.
pub fn run(a: SweepArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let started = std::time::Instant::now();
    let req = a.request()?;
    let (summary, boundary) = sweep(&req, stdout)?;
    if !a.quiet {
        if let (Some(n), Some(path)) = (boundary, &a.boundary) {
            note(&format!("wrote {n} boundary points to {}", path.display()));
        }
        note(&format!(
            "{} points in {:.2} s: {} ok, {} failed (reason recorded), {} nonminimum phase",
            summary.points,
            started.elapsed().as_secs_f64(),
            summary.ok,
            summary.failed,
            summary.nonminimum_phase
        ));
    }
    Ok(())
}
