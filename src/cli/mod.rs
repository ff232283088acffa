//! The `bauv` command line, laid out one module per command: each holds its clap arguments
//! (typed value parsers) and its `run`, which calls the library; [`error`] holds the exit
//! codes, [`terminal`] the progress bar, the descriptor checks, the notes on standard error
//! and the signal handler. Errors stay typed until `main` prints them.

pub mod analyze;
pub mod args;
pub mod completions;
pub mod error;
pub mod export;
pub mod merge;
pub mod redraw;
pub mod report;
pub mod robust;
pub mod robust_atlas;
pub mod schema;
pub mod simulate;
pub mod sweep;
pub mod terminal;
pub mod tune;

use std::io::Write;

use clap::{Parser, Subcommand};

use analyze::AnalyzeArgs;
use completions::CompletionsArgs;
use error::CommandResult;
use export::ExportArgs;
use merge::MergeArgs;
use redraw::RedrawArgs;
use report::ReportArgs;
use robust::RobustArgs;
use robust_atlas::RobustAtlasArgs;
use schema::SchemaArgs;
use simulate::SimulateArgs;
use sweep::SweepArgs;
use tune::TuneArgs;

/// Yaw-plane control design for a biorobotic AUV steered by flapping pectoral fins.
///
/// SI units throughout; angles in degrees where an option says so.
#[derive(Parser, Debug)]
#[command(name = "bauv", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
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
    /// Export the controller of a design point (or a schedule over the fin frequency) as
    /// dependency-free C99 with test vectors from bauv's own closed loop.
    Export(ExportArgs),
    /// Re-render a report folder from its results.json, computing nothing.
    Redraw(RedrawArgs),
    /// Monte Carlo of one design point under parameter uncertainty: the nominal LQR gain on
    /// every sampled plant (stability with its 95 % interval, step figures, margins).
    Robust(RobustArgs),
    /// Robust atlas: over (f, d_cg) at one n_s, the probability that the nominal LQR gain
    /// stabilizes the sampled plants and that a sampled plant is nonminimum phase.
    RobustAtlas(RobustAtlasArgs),
    /// Merge the shard files of a `bauv robust`, `bauv sweep` or `bauv robust-atlas` run
    /// (`--shard K/M --out FILE`) into the whole run's output, byte for byte.
    Merge(MergeArgs),
    /// Print the JSON Schema of a study file or of a report's results.json to standard output
    /// (the files in schemas/: `bauv schema study > schemas/study.schema.json`).
    Schema(SchemaArgs),
    /// Print a completion script for a shell to standard output (e.g. `bauv completions bash
    /// > ~/.local/share/bash-completion/completions/bauv`).
    Completions(CompletionsArgs),
    /// Print the manual page (roff) to standard output (e.g. `bauv man > bauv.1`).
    Man,
}

/// Runs one command with standard output as its writer (a closed standard output: a writer
/// whose every write fails).
pub fn run(command: Command, stdout_closed: bool) -> CommandResult<()> {
    let mut lock = std::io::stdout().lock();
    let mut closed = terminal::ClosedOutput;
    let stdout: &mut dyn Write = if stdout_closed {
        &mut closed
    } else {
        &mut lock
    };
    match command {
        Command::Analyze(a) => analyze::run(a, stdout),
        Command::Simulate(a) => simulate::run(a, stdout),
        Command::Report(a) => report::run(a),
        Command::Redraw(a) => redraw::run(a),
        Command::Export(a) => export::run(a, stdout),
        Command::Sweep(a) => sweep::run(a, stdout),
        Command::Tune(a) => tune::run(a, stdout),
        Command::Robust(a) => robust::run(a, stdout),
        Command::RobustAtlas(a) => robust_atlas::run(a, stdout),
        Command::Completions(a) => completions::completions(a, stdout),
        Command::Man => completions::man(stdout),
        Command::Merge(a) => merge::run(a, stdout),
        Command::Schema(a) => schema::run(a, stdout),
    }
}
