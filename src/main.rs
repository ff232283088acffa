//! The `bauv` command line: a thin layer over the library.
#![allow(rustdoc::broken_intra_doc_links)] // doc comments double as --help text, units in brackets

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use bauv::analysis::{DesignSpec, DesignSummary};
use bauv::control::inverse::InverseController;
use bauv::control::lqr::{LqrController, LqrWeights};
use bauv::control::reference::CommandGenerator;
use bauv::metrics::TrackingMetrics;
use bauv::sim::step::StepSpec;
use bauv::sim::{HybridPlant, TimeResponse};
use clap::{Args, Parser, Subcommand, ValueEnum};

/// Yaw-plane control design for a biorobotic AUV steered by flapping pectoral fins.
///
/// SI units throughout; angles in degrees where an option says so.
#[derive(Parser, Debug)]
#[command(name = "bauv", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Analyse one design point: discrete model, zeros, poles, LQR gain, inverse design.
    Analyze(AnalyzeArgs),
    /// Simulate a closed loop on the continuous plant, intersample motion included (CSV).
    Simulate(SimulateArgs),
    /// Run a study file and write its HTML report with SVG figures.
    Report(ReportArgs),
    /// Sweep the design space (fin frequency × d_cg × n_s): zeros, poles, gains, step figures.
    Sweep(SweepArgs),
    /// Tune the LQR weights (diagonal Q, μ) to meet step-response specs, or say why none can.
    Tune(TuneArgs),
}

#[derive(Args, Debug)]
struct TuneArgs {
    /// Fin flapping frequency f [Hz]
    #[arg(long, value_name = "HZ", default_value = "8", value_parser = positive, allow_negative_numbers = true)]
    freq: f64,
    /// Fin position d_cg from the centre of gravity, positive forward [m]
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    dcg: f64,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole)]
    ns: u32,
    /// Largest |β| allowed [deg]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_negative_numbers = true)]
    max_bias_deg: Option<f64>,
    /// Settle within ±2 % of the step by this time, judged on the intersample heading [s]
    #[arg(long, value_name = "S", value_parser = finite, allow_negative_numbers = true)]
    settle_s: Option<f64>,
    /// Largest heading swing opposite to the step [deg]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_negative_numbers = true)]
    max_undershoot_deg: Option<f64>,
    /// Largest closed-loop pole modulus [below 1]
    #[arg(long, value_name = "R", value_parser = finite, allow_negative_numbers = true)]
    pole_radius: Option<f64>,
    /// Heading step [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_negative_numbers = true)]
    step_deg: f64,
    /// Simulated time over which the specs are judged [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = finite, allow_negative_numbers = true)]
    duration: f64,
    /// Intersample points per fin period [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "20", value_parser = whole_usize)]
    points_per_period: usize,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct SweepArgs {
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
    #[arg(long, value_name = "N,..", default_value = "1,2,4,8")]
    ns: String,
    /// Diagonal of the LQR state weight Q [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4)]
    q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_negative_numbers = true)]
    mu: f64,
    /// Set point of the step [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_negative_numbers = true)]
    setpoint_deg: f64,
    /// Simulated time of the step [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_negative_numbers = true)]
    duration: f64,
    /// Intersample points per fin period for the step figures [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "20", value_parser = whole_usize)]
    points_per_period: usize,
    /// Write the records as JSON to FILE
    #[arg(long, value_name = "FILE", conflicts_with = "csv")]
    json: Option<PathBuf>,
    /// Write the records as CSV to FILE (default: CSV on standard output)
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Also write the minimum-phase boundary (d_cg where the largest zero crosses |z| = 1,
    /// located by bisection to 1e-10 in |z|) as JSON to FILE
    #[arg(long, value_name = "FILE")]
    boundary: Option<PathBuf>,
    /// No progress bar and no summary line
    #[arg(long)]
    quiet: bool,
}

#[derive(Args, Debug)]
struct ReportArgs {
    /// The study file (JSON; see studies/README.md)
    study: PathBuf,
    /// Output folder [default: reports/<study name>/]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct DesignArgs {
    /// Fin flapping frequency f [Hz]
    #[arg(long, value_name = "HZ", default_value = "8", value_parser = positive, allow_negative_numbers = true)]
    freq: f64,
    /// Fin position d_cg from the centre of gravity, positive forward [m]
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    dcg: f64,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole)]
    ns: u32,
    /// Diagonal of the LQR state weight Q on (v, r, ψ, x_I) [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4)]
    q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_negative_numbers = true)]
    mu: f64,
    /// Tracking-error polynomial coefficients p_{r−1},…,p₀ of the inverse controller
    /// [comma-separated; default deadbeat]
    #[arg(long, value_name = "P1,P0", value_parser = number_list, allow_hyphen_values = true)]
    tracking: Option<NumberList>,
}

#[derive(Args, Debug)]
struct AnalyzeArgs {
    #[command(flatten)]
    design: DesignArgs,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ControllerKind {
    /// LQR with integral action, heading set point
    Optimal,
    /// Inverse controller tracking a sinusoidal heading reference
    Inverse,
}

#[derive(Args, Debug)]
struct SimulateArgs {
    /// Controller to close the loop with
    #[arg(long, value_enum, default_value = "optimal")]
    controller: ControllerKind,
    #[command(flatten)]
    design: DesignArgs,
    /// Simulated time [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_negative_numbers = true)]
    duration: f64,
    /// Heading set point ψ* of the optimal controller [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_negative_numbers = true)]
    setpoint_deg: f64,
    /// Amplitude d* of the inverse controller's sinusoidal reference [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_negative_numbers = true)]
    amplitude_deg: f64,
    /// Frequency ω_r of the sinusoidal reference [rad/s]
    #[arg(long, value_name = "RAD_PER_S", default_value = "0.2", value_parser = finite, allow_negative_numbers = true)]
    omega_r: f64,
    /// Output points per fin period [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "50", value_parser = whole_usize)]
    points_per_period: usize,
    /// Write the CSV to FILE instead of standard output
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug)]
struct Weights4([f64; 4]);

#[derive(Clone, Debug)]
struct NumberList(Vec<f64>);

fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{s}' is not a finite number"))
    }
}

fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("'{s}' must be positive"))
    }
}

fn whole(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!("'{s}' must be a whole number ≥ 1")),
    }
}

fn whole_usize(s: &str) -> Result<usize, String> {
    whole(s).map(|v| v as usize)
}

fn number_list(s: &str) -> Result<NumberList, String> {
    s.split(',')
        .map(finite)
        .collect::<Result<Vec<_>, _>>()
        .map(NumberList)
}

fn weights4(s: &str) -> Result<Weights4, String> {
    let v = number_list(s)?.0;
    let q: [f64; 4] = v
        .try_into()
        .map_err(|v: Vec<f64>| format!("'{s}' has {} numbers, Q needs 4", v.len()))?;
    if let Some(x) = q.iter().find(|x| **x < 0.0) {
        return Err(format!("'{s}' has a negative weight {x}"));
    }
    Ok(Weights4(q))
}

impl DesignArgs {
    fn spec(&self) -> DesignSpec {
        DesignSpec {
            freq: self.freq,
            d_cg: self.dcg,
            n_s: self.ns,
            weights: LqrWeights {
                q: self.q.0,
                mu: self.mu,
            },
            tracking: self.tracking.clone().map(|t| t.0).unwrap_or_default(),
            ..DesignSpec::default()
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // One line: clap's first line names the option and the bad value.
            let text = e.render().to_string();
            eprintln!("{}", text.lines().next().unwrap_or("error: bad arguments"));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Analyze(args) => analyze(&args),
        Command::Simulate(args) => simulate(&args),
        Command::Report(args) => report(&args),
        Command::Sweep(args) => sweep(&args),
        Command::Tune(args) => tune(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn analyze(args: &AnalyzeArgs) -> Result<(), String> {
    let spec = args.design.spec();
    let point = spec.analyze().map_err(|e| e.to_string())?;
    let summary = point.summary(&spec.weights);
    let text = if args.json {
        serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())? + "\n"
    } else {
        table(&summary)
    };
    std::io::stdout()
        .write_all(text.as_bytes())
        .map_err(|e| format!("writing to standard output: {e}"))
}

fn cx(re: f64, im: f64) -> String {
    if im == 0.0 {
        format!("{re:.6}")
    } else {
        format!(
            "{re:.6} {} {:.6}i",
            if im < 0.0 { "−" } else { "+" },
            im.abs()
        )
    }
}

fn table(s: &DesignSummary) -> String {
    let mut o = String::new();
    let mut line = |l: String| {
        o.push_str(&l);
        o.push('\n');
    };
    line(format!(
        "design point   f = {} Hz, d_cg = {} m, n_s = {}, T* = {:.6} s",
        s.freq, s.d_cg, s.n_s, s.sample_period_s
    ));
    line(String::new());
    line(
        "discrete model x[k+1] = A_d x[k] + B_d β_k + d   (x = v [m/s], r [rad/s], ψ [rad])".into(),
    );
    for i in 0..3 {
        let a = s.discrete.a[i];
        line(format!(
            "  A_d │ {:>11.6} {:>11.6} {:>11.6} │   B_d {:>11.6}   d {:>11.6}",
            a[0], a[1], a[2], s.discrete.b[i], s.discrete.d[i]
        ));
    }
    line(String::new());
    line("pulse transfer function G(z) = C (zI − A_d)⁻¹ B_d".into());
    for z in &s.zeros {
        line(format!(
            "  zero  {:<28} |z| = {:.6}  {}, {}",
            cx(z.re, z.im),
            z.modulus,
            z.location.describe(),
            z.kind.describe()
        ));
    }
    for p in &s.poles {
        line(format!(
            "  pole  {:<28} |z| = {:.6}",
            cx(p.re, p.im),
            p.re.hypot(p.im)
        ));
    }
    line(format!(
        "  {}",
        if s.nonminimum_phase {
            "nonminimum phase: a zero lies on or outside the unit circle"
        } else {
            "minimum phase: every zero lies inside the unit circle"
        }
    ));
    line(String::new());
    let l = &s.lqr;
    line(format!(
        "LQR with integral action   Q = diag({}, {}, {}, {}), μ = {}",
        l.q[0], l.q[1], l.q[2], l.q[3], l.mu
    ));
    match (&l.gain, &l.reason) {
        (Some(k), _) => {
            line(format!(
                "  K = [{:.6}, {:.6}, {:.6}, {:.6}]   (β = −K x_a, β in rad)",
                k[0], k[1], k[2], k[3]
            ));
            for p in &l.closed_loop_poles {
                line(format!(
                    "  closed-loop pole  {:<28} |z| = {:.6}",
                    cx(p.re, p.im),
                    p.re.hypot(p.im)
                ));
            }
            line(format!(
                "  Riccati residual (relative) {:.2e}",
                l.riccati_residual.unwrap_or(f64::NAN)
            ));
        }
        (None, reason) => line(format!("  {}", reason.as_deref().unwrap_or(l.status))),
    }
    line(String::new());
    let inv = &s.inverse;
    line("inverse controller".into());
    match (&inv.c_a, &inv.reason) {
        (Some(c), _) => {
            let removed: Vec<_> = inv.removed_zeros.iter().map(|z| cx(z.re, z.im)).collect();
            line(format!(
                "  removed zeros: {}",
                if removed.is_empty() {
                    "none (C_a = C)".to_string()
                } else {
                    removed.join(", ")
                }
            ));
            line(format!("  C_a = [{:.6}, {:.6}, {:.6}]", c[0], c[1], c[2]));
            line(format!(
                "  relative degree {}, tracking polynomial {:?}",
                inv.relative_degree.unwrap_or(0),
                inv.tracking
            ));
        }
        (None, reason) => line(format!("  {}", reason.as_deref().unwrap_or(inv.status))),
    }
    o
}

fn simulate(args: &SimulateArgs) -> Result<(), String> {
    let spec = args.design.spec();
    let point = spec.analyze().map_err(|e| e.to_string())?;
    let plant_model = spec.plant().map_err(|e| e.to_string())?;
    let plant = HybridPlant::new(
        &plant_model,
        &spec.fins,
        spec.freq,
        spec.n_s,
        spec.d_cg,
        args.points_per_period,
    )
    .map_err(|e| e.to_string())?;
    let (response, summary) = match args.controller {
        ControllerKind::Optimal => {
            let design = point
                .lqr
                .as_ref()
                .map_err(|e| format!("optimal controller: {e}"))?;
            let step = StepSpec {
                setpoint_deg: args.setpoint_deg,
                horizon: args.duration,
                points_per_period: args.points_per_period,
                ..StepSpec::default()
            };
            let mut ctrl = LqrController::new(design, step.setpoint());
            let (m, resp) = step.run(&plant, &mut ctrl).map_err(|e| e.to_string())?;
            let settle = m
                .settling_time
                .map_or("not within the run".to_string(), |t| format!("{t:.3} s"));
            let summary = format!(
                "optimal: settling (±2%, intersample) {settle}, max |β| {:.3}°, wrong-way swing {:.3}°, overshoot {:.3}°, ripple {:.4}° p-p",
                m.max_abs_bias_deg, m.wrong_way_deg, m.overshoot_deg, m.ripple_deg
            );
            (resp, summary)
        }
        ControllerKind::Inverse => {
            let design = point
                .inverse
                .as_ref()
                .map_err(|e| format!("inverse controller: {e}"))?;
            let generator = CommandGenerator {
                amplitude: args.amplitude_deg.to_radians(),
                omega_r: args.omega_r,
                ..CommandGenerator::default()
            };
            let samples = (args.duration / point.model.period).ceil() as usize + 1;
            let mut ctrl =
                InverseController::with_generator(&point.model, design, &generator, samples);
            let resp = plant
                .simulate(&mut ctrl, args.duration)
                .map_err(|e| e.to_string())?;
            let m = TrackingMetrics::measure(&resp, design.relative_degree)
                .ok_or("the inverse simulation recorded no tracking output")?;
            let summary = format!(
                "inverse: max |y_a − y_r| at samples k ≥ {} {:.2e}°, max |ψ − y_r| {:.3}°, max |β| {:.3}°",
                m.from_sample,
                m.sample_error.to_degrees(),
                m.heading_error.to_degrees(),
                m.max_abs_bias.to_degrees()
            );
            (resp, summary)
        }
    };
    let csv = to_csv(&response);
    match &args.csv {
        Some(path) => {
            write_atomic(path, csv.as_bytes())?;
            eprintln!("{summary}");
            eprintln!("wrote {} ({} rows)", path.display(), response.t.len());
            Ok(())
        }
        None => std::io::stdout()
            .write_all(csv.as_bytes())
            .map_err(|e| format!("writing to standard output: {e}")),
    }
}

fn report(args: &ReportArgs) -> Result<(), String> {
    let study = bauv::study::Study::load(&args.study).map_err(|e| e.to_string())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&study.name));
    let written = match study.kind {
        bauv::study::StudyKind::Paper => bauv::studies::paper::run(&study)
            .map_err(|e| format!("{}: {e}", args.study.display()))
            .and_then(|r| bauv::report::write_paper_report(&r, &out).map_err(|e| e.to_string())),
        bauv::study::StudyKind::Sweep => bauv::studies::atlas::run(&study)
            .map_err(|e| format!("{}: {e}", args.study.display()))
            .and_then(|r| bauv::report::write_atlas_report(&r, &out).map_err(|e| e.to_string())),
    }?;
    eprintln!(
        "wrote {} ({} figures)",
        written.dir.join("index.html").display(),
        written.figures
    );
    Ok(())
}

fn sweep(args: &SweepArgs) -> Result<(), String> {
    use bauv::sweep::{Grid, SweepSettings, parse_values};
    use std::io::IsTerminal;
    let ns = args
        .ns
        .split(',')
        .map(whole)
        .collect::<Result<Vec<u32>, String>>()
        .map_err(|e| format!("invalid value '{}' for '--ns': {e}", args.ns))?;
    let opt = |flag: &str, text: &str| {
        parse_values(flag, text).map_err(|e| {
            let bauv::Error::InvalidParameter { reason, .. } = e;
            format!("invalid value '{text}' for '--{flag}': {reason}")
        })
    };
    let grid = Grid {
        freq: opt("freq", &args.freq)?,
        d_cg: opt("dcg", &args.dcg)?,
        n_s: ns,
    };
    if let Some(f) = grid.freq.iter().find(|f| **f <= 0.0) {
        return Err(format!(
            "invalid value '{}' for '--freq': {f} is not positive",
            args.freq
        ));
    }
    let settings = SweepSettings {
        weights: LqrWeights {
            q: args.q.0,
            mu: args.mu,
        },
        step: StepSpec {
            setpoint_deg: args.setpoint_deg,
            horizon: args.duration,
            points_per_period: args.points_per_period,
            ..StepSpec::default()
        },
        ..SweepSettings::default()
    };
    let total = grid.len();
    let show = !args.quiet && std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let progress = |done: usize| {
        // Only for work that lasts: the bar appears once a second has passed.
        if show && bar.is_none() && started.elapsed().as_secs_f64() > 1.0 && done < total {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points, {eta} left")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    };
    let target = args.json.as_ref().or(args.csv.as_ref());
    let summary = match target {
        Some(path) => {
            let json = args.json.is_some();
            write_stream(path, |w| run_sweep(&grid, &settings, json, w, progress))?
        }
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::new(stdout.lock());
            let s = run_sweep(&grid, &settings, false, &mut w, progress)?;
            w.flush()
                .map_err(|e| format!("writing to standard output: {e}"))?;
            s
        }
    };
    if let Some(path) = &args.boundary {
        let points = bauv::sweep::boundary(&grid, &settings).map_err(|e| e.to_string())?;
        write_stream(path, |w| {
            serde_json::to_writer_pretty(&mut *w, &points).map_err(|e| e.to_string())?;
            writeln!(w).map_err(|e| e.to_string())
        })?;
        if !args.quiet {
            eprintln!(
                "wrote {} boundary points to {}",
                points.len(),
                path.display()
            );
        }
    }
    if !args.quiet {
        eprintln!(
            "{} points in {:.2} s: {} ok, {} failed (reason recorded), {} nonminimum phase",
            summary.points,
            started.elapsed().as_secs_f64(),
            summary.ok,
            summary.failed,
            summary.nonminimum_phase
        );
    }
    Ok(())
}

fn run_sweep(
    grid: &bauv::sweep::Grid,
    settings: &bauv::sweep::SweepSettings,
    json: bool,
    w: &mut dyn std::io::Write,
    progress: impl FnMut(usize),
) -> Result<bauv::sweep::SweepSummary, String> {
    let io = |e: std::io::Error| e.to_string();
    if json {
        write!(
            w,
            "{{\"grid\":{},\"records\":[",
            serde_json::to_string(grid).map_err(|e| e.to_string())?
        )
        .map_err(io)?;
    } else {
        writeln!(w, "{}", bauv::sweep::CSV_HEADER).map_err(io)?;
    }
    let mut first = true;
    let summary = bauv::sweep::run_mapped(
        grid,
        settings,
        |r| {
            if json {
                serde_json::to_string(&r).unwrap_or_default()
            } else {
                bauv::sweep::csv_row(&r)
            }
        },
        |text| {
            if json && !first {
                w.write_all(b",\n")?;
            }
            first = false;
            w.write_all(text.as_bytes())?;
            if !json {
                w.write_all(b"\n")?;
            }
            Ok(())
        },
        progress,
    )
    .map_err(|e| e.to_string())?;
    if json {
        writeln!(
            w,
            "],\"summary\":{}}}",
            serde_json::to_string(&summary).map_err(|e| e.to_string())?
        )
        .map_err(io)?;
    }
    Ok(summary)
}

/// Streams into a temporary file beside `path`, then renames it into place, so a failed run
/// leaves no half-written file. A path that exists and is not a regular file (a device such
/// as /dev/null or /dev/stdout, a pipe) is written directly: renaming over it would replace it.
fn write_stream<T>(
    path: &Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> Result<T, String>,
) -> Result<T, String> {
    let fail = |e: std::io::Error| format!("{}: {e}", path.display());
    if std::fs::metadata(path).is_ok_and(|m| !m.file_type().is_file()) {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(fail)?;
        let mut w = std::io::BufWriter::new(file);
        let v = fill(&mut w)?;
        w.flush().map_err(fail)?;
        return Ok(v);
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let file = std::fs::File::create(&tmp).map_err(fail)?;
    let mut w = std::io::BufWriter::new(file);
    let result = fill(&mut w).and_then(|v| {
        w.flush().map_err(fail)?;
        std::fs::rename(&tmp, path).map_err(fail)?;
        Ok(v)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn to_csv(r: &TimeResponse) -> String {
    use std::fmt::Write as _;
    let tracking = r.y_a.is_some();
    let mut s = String::from("t_s,psi_deg,beta_deg,f_y_n,m_z_nm,v_mps,r_degps");
    if tracking {
        s.push_str(",y_a_deg,y_r_deg");
    }
    s.push('\n');
    for i in 0..r.t.len() {
        let _ = write!(
            s,
            "{:.6},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}",
            r.t[i],
            r.psi[i].to_degrees(),
            r.beta[i].to_degrees(),
            r.f_y[i],
            r.m_z[i],
            r.v[i],
            r.r[i].to_degrees()
        );
        if let (Some(ya), Some(yr)) = (&r.y_a, &r.y_r) {
            let _ = write!(s, ",{:.9},{:.9}", ya[i].to_degrees(), yr[i].to_degrees());
        }
        s.push('\n');
    }
    s
}

/// Writes `bytes` as [`write_stream`] does.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    write_stream(path, |w| {
        w.write_all(bytes)
            .map_err(|e| format!("{}: {e}", path.display()))
    })
}

fn tune(args: &TuneArgs) -> Result<(), String> {
    use bauv::tune::{TuneSettings, TuneSpecs, TuneStatus};
    let specs = TuneSpecs {
        step_deg: args.step_deg,
        settle_s: args.settle_s,
        max_bias_deg: args.max_bias_deg,
        max_undershoot_deg: args.max_undershoot_deg,
        pole_radius: args.pole_radius,
        ..TuneSpecs::default()
    };
    let settings = TuneSettings {
        duration: args.duration,
        points_per_period: args.points_per_period,
        ..TuneSettings::default()
    };
    let arg_name = |e: bauv::Error| {
        let bauv::Error::InvalidParameter {
            field,
            value,
            reason,
        } = e;
        format!(
            "invalid value {value} for `--{}`: {reason}",
            field.replace('_', "-")
        )
    };
    specs.validate("").map_err(arg_name)?;
    settings.validate("").map_err(arg_name)?;
    let point = bauv::DesignSpec {
        freq: args.freq,
        d_cg: args.dcg,
        n_s: args.ns,
        ..bauv::DesignSpec::default()
    };
    let outcome = bauv::tune::tune(&point, &specs, &settings).map_err(|e| e.to_string())?;
    let text = if args.json {
        serde_json::to_string_pretty(&outcome).map_err(|e| e.to_string())? + "\n"
    } else {
        tune_table(&outcome)
    };
    std::io::stdout()
        .write_all(text.as_bytes())
        .map_err(|e| format!("writing to standard output: {e}"))?;
    match outcome.status {
        TuneStatus::Met => Ok(()),
        _ => Err(outcome.diagnosis()),
    }
}

fn tune_table(o: &bauv::tune::TuneOutcome) -> String {
    let mut s = String::new();
    let status = match o.status {
        bauv::tune::TuneStatus::Met => "all specs met",
        bauv::tune::TuneStatus::NotMet => "specs not met",
        bauv::tune::TuneStatus::Infeasible => "infeasible",
        bauv::tune::TuneStatus::NoStabilizingDesign => "no stabilizing design",
    };
    s.push_str(&format!("status         {status}\n"));
    s.push_str(&format!(
        "weights        q = ({:.6e}, {:.6e}, {:.6e}, {:.6e}), μ = {}\n",
        o.q[0], o.q[1], o.q[2], o.q[3], o.mu
    ));
    if let Some(k) = o.gain {
        s.push_str(&format!(
            "gain           K = ({:.6}, {:.6}, {:.6}, {:.6})\n",
            k[0], k[1], k[2], k[3]
        ));
    }
    let poles: Vec<String> = o.closed_loop_poles.iter().map(|z| cx(z.re, z.im)).collect();
    s.push_str(&format!("poles          {}\n", poles.join(", ")));
    s.push_str("spec                 required     achieved  met\n");
    for (name, c) in o.specs.entries() {
        s.push_str(&format!(
            "{name:<20} {:>8.4} {:>12} {}\n",
            c.required,
            c.achieved
                .map_or("never".to_string(), |a| format!("{a:.4}")),
            if c.met { "yes" } else { "no" }
        ));
    }
    s
}
