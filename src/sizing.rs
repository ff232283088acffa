//! Work is sized before it is done: the documented limits on what one request may ask for,
//! checked before anything is allocated. Each check names the field (or option) and the
//! limit. The limits are far above what the paper's studies use (a 30 s step at 8 Hz with
//! 20 points per period is 4 800 points; a sweep map is 41 × 41).
//!
//! Every limit on a request lives here, grouped by what it bounds; the module that checks
//! one re-exports it under its own name (e.g. `robust::montecarlo::MAX_SAMPLES`).

use crate::error::{Error, Result};

/// Most intersample points of one judged step in `tune` (duration × f × points per period):
/// the bias-sequence LPs grow with it.
pub const MAX_TUNE_POINTS: f64 = 2e5;

/// Most intersample maps one (f, n_s) pair may precompute (n_s × points per period).
pub const MAX_PERIOD_MAPS: f64 = 1e6;

/// Most intersample points of one simulated step at one design point (horizon × f × points
/// per period).
pub const MAX_STEP_POINTS: f64 = 2e7;

/// Most sinusoid-steps of one Monte Carlo run with a time-varying disturbance (samples ×
/// output points per step × sinusoids): each sample propagates its disturbance point by
/// point (about 10 flops per sinusoid and point).
pub const MAX_DISTURBED_WORK: f64 = 2e11;

/// Checks a Monte Carlo run of `samples` steps of `points` output points each under a
/// disturbance of `sinusoids` sinusoids.
pub fn disturbed_run(samples: usize, points: f64, sinusoids: usize) -> Result<()> {
    let work = samples as f64 * points * sinusoids as f64;
    if work.is_nan() || work > MAX_DISTURBED_WORK {
        return Err(Error::too_large(
            "samples",
            samples,
            format!(
                "samples × output points × disturbance sinusoids is {work:.3e}, over the limit of {MAX_DISTURBED_WORK:.0e} (fewer samples or components, or split with --shard)"
            ),
        ));
    }
    Ok(())
}

/// Most harmonics of the fin's Fourier vectors (length 2N + 1).
pub const MAX_HARMONICS: usize = 64;

/// Checks the size of a `tune` run at fin frequency `freq` \[Hz\].
pub fn tune(freq: f64, n_s: u32, duration: f64, points_per_period: usize) -> Result<()> {
    let points = duration * freq * points_per_period as f64;
    if points.is_nan() || points > MAX_TUNE_POINTS {
        return Err(Error::too_large(
            "duration",
            duration,
            format!(
                "duration × freq × points_per_period is {points:.3e} intersample points; tune judges at most {MAX_TUNE_POINTS:.0e} (shorten the horizon or lower the resolution)"
            ),
        ));
    }
    period_maps(n_s, points_per_period)
}

/// Checks the intersample maps of one sample interval (n_s periods).
pub fn period_maps(n_s: u32, points_per_period: usize) -> Result<()> {
    let maps = n_s as f64 * points_per_period as f64;
    if maps > MAX_PERIOD_MAPS {
        return Err(Error::too_large(
            "n_s",
            n_s,
            format!(
                "n_s × points_per_period is {maps:.3e} intersample maps per sample interval, over the limit of {MAX_PERIOD_MAPS:.0e}"
            ),
        ));
    }
    Ok(())
}

/// Checks one simulated step of `horizon` seconds at `freq`.
pub fn step(freq: f64, n_s: u32, horizon: f64, points_per_period: usize) -> Result<()> {
    let points = horizon * freq * points_per_period as f64;
    if points.is_nan() || points > MAX_STEP_POINTS {
        return Err(Error::too_large(
            "duration",
            horizon,
            format!(
                "duration × freq × points_per_period is {points:.3e} output points, over the limit of {MAX_STEP_POINTS:.0e}"
            ),
        ));
    }
    period_maps(n_s, points_per_period)
}

/// Checks the length of the fin's Fourier vectors.
pub fn harmonics(len: usize) -> Result<()> {
    if len > 2 * MAX_HARMONICS + 1 {
        return Err(Error::too_large(
            "fins.f_c",
            format!("a vector of length {len}"),
            format!(
                "at most {} entries ({MAX_HARMONICS} harmonics)",
                2 * MAX_HARMONICS + 1
            ),
        ));
    }
    Ok(())
}

/// Highest fin frequency the model is evaluated at \[Hz\]. Fish and robotic pectoral fins
/// flap below about 20 Hz; far above this the fin period is so short that every zero of
/// G(z) crowds z = 1 and the CFD forcing has no meaning, while the eigenvalue routines meet
/// matrices that differ from the identity by rounding only.
pub const MAX_FREQ_HZ: f64 = 1e3;

/// Checks a fin frequency: finite, positive, at most [`MAX_FREQ_HZ`].
pub fn freq(field: &str, freq: f64) -> Result<()> {
    if !(freq.is_finite() && freq > 0.0) {
        return Err(Error::invalid(field, freq, "must be a positive number"));
    }
    if freq > MAX_FREQ_HZ {
        return Err(Error::too_large(
            field,
            freq,
            format!("the fin frequency is at most {MAX_FREQ_HZ:.0} Hz"),
        ));
    }
    Ok(())
}

/// Largest study file read \[bytes\]; a committed study is a few kilobytes.
pub const MAX_STUDY_BYTES: u64 = 16 << 20;

/// Largest `results.json` read by `bauv redraw` \[bytes\]; the committed paper report's is
/// about 3 MB.
pub const MAX_RESULTS_BYTES: u64 = 256 << 20;

/// Largest shard file read by `bauv merge` \[bytes\].
pub const MAX_SHARD_BYTES: u64 = 1 << 30;

// ── The design model and the weights ──────────────────────────────────────────────────────

/// Largest |d_cg| accepted \[m\]: far beyond any fin placement on the 1.391 m vehicle, and
/// small enough that B_d and the Riccati equation's B R⁻¹ Bᵀ stay well inside double range.
pub const MAX_DCG: f64 = 1e3;

/// Largest ‖e^{A T}‖_F accepted over one fin period or one sample period. Beyond it the
/// rounding of A_d (about 2e-16 ‖A_d‖ absolute) approaches the unit-circle tolerance of the
/// zeros and swamps the stable pole: the model has lost the accuracy a verdict needs.
pub const MAX_GROWTH: f64 = 1e6;

/// Largest accepted weight q_i or μ: far beyond any design (only q/μ matters), and small
/// enough that P and the products in the Riccati equation stay finite.
pub const MAX_WEIGHT: f64 = 1e100;

/// Largest q of a loop-transfer recovery curve (beyond it the filter Riccati equation is dominated by
/// the fictitious noise to within rounding).
pub const MAX_LTR_Q: f64 = 1e12;

/// Most points of a loop-transfer recovery curve.
pub const MAX_LTR_POINTS: usize = 64;

/// Most samples of actuator delay the sampled-data delay margin searches.
pub const MAX_DELAY_SAMPLES: usize = 16;

/// Longest study or case name accepted: names become file names.
pub const MAX_NAME: usize = 64;

// ── Plant effects and sensing ─────────────────────────────────────────────────────────────

/// Most sinusoids of one disturbance (waves plus every band's components).
pub const MAX_COMPONENTS: usize = 4096;

/// Largest current, wave or noise force \[N\] or moment \[N·m\] (and Pierson–Moskowitz gain
/// per metre): a hundred times the fins' own forcing, far past what the small-motion model
/// describes, and small enough that every simulated value stays finite.
pub const MAX_FORCE: f64 = 1e4;

/// Largest significant wave height of a Pierson–Moskowitz sea \[m\].
pub const MAX_WAVE_HEIGHT_M: f64 = 30.0;

/// Largest gyro noise σ_r \[deg/s\].
pub const MAX_GYRO_NOISE_DEGPS: f64 = 1e4;

/// Largest bias limit, rate limit, sensor noise σ or quantization step \[deg\]: a half turn.
pub const MAX_ANGLE_DEG: f64 = 180.0;

/// Largest heading set point or reference amplitude in magnitude \[deg\]: a half turn. A
/// larger heading change is the same turn the other way, and beyond it the linear model's
/// numbers grow without meaning (1e308° reaches the simulation's tables as overflow).
pub const MAX_HEADING_DEG: f64 = 180.0;

/// Checks a heading set point or reference amplitude \[deg\]: finite, |v| ≤
/// [`MAX_HEADING_DEG`].
pub fn heading_deg(field: &str, v: f64) -> Result<()> {
    crate::error::check_finite(field, v)?;
    if v.abs() > MAX_HEADING_DEG {
        return Err(Error::invalid(
            field,
            crate::error::format_value(v),
            format!("at most {MAX_HEADING_DEG}° in magnitude (a half turn)"),
        ));
    }
    Ok(())
}

/// Largest fin servo time constant \[s\].
pub const MAX_SERVO_TAU_S: f64 = 1e3;

// ── Simulation and sweeps ─────────────────────────────────────────────────────────────────

/// Most output points `simulate` writes.
pub const MAX_SIMULATE_POINTS: f64 = 2e7;

/// Most points one `bauv sweep` evaluates.
pub const MAX_SWEEP_POINTS: usize = 50_000_000;

// ── Monte Carlo and the robust atlas ──────────────────────────────────────────────────────

/// Most samples of one Monte Carlo run (each keeps its record until the summary).
pub const MAX_SAMPLES: usize = 1_000_000;

/// Most starts of the Monte Carlo worst-case search.
pub const MAX_SEARCH_STARTS: usize = 32;

/// Most rounds of the worst-case search from one start.
pub const MAX_SEARCH_ROUNDS: usize = 200;

/// Most specs of one Monte Carlo run.
pub const MAX_SPECS: usize = 32;

/// Most output points of the step each Monte Carlo sample simulates (duration × f × points
/// per period; one simulated step at one design point allows [`MAX_STEP_POINTS`]).
pub const MAX_SAMPLE_STEP_POINTS: f64 = 1e6;

/// Most draws of one Monte Carlo sample before it is declared impossible to make physical.
pub const MAX_DRAWS: u32 = 100;

/// Largest relative σ of a normal uncertain parameter (truncated at 3σ, so the factor stays ≥ 0.1).
pub const MAX_RELATIVE_SIGMA: f64 = 0.3;

/// Largest absolute width of an uncertain fin position \[m\].
pub const MAX_DCG_WIDTH: f64 = 1.0;

/// Most (grid point × sample) evaluations of one robust atlas.
pub const MAX_EVALUATIONS: usize = 50_000_000;

// ── Robust tuning ─────────────────────────────────────────────────────────────────────────

/// Most scenarios of a robust tuning's scenario set (initial and grown).
pub const MAX_SCENARIOS: usize = 10_000;

/// Most analysis samples per robust-tuning round.
pub const MAX_ANALYSIS_SAMPLES: usize = 100_000;

/// Most validation samples of a robust tuning (split larger validations with `bauv robust --shard`).
pub const MAX_VALIDATION_SAMPLES: usize = 1_000_000;

/// Most rounds of a robust tuning's optimize–analyse–enrich loop.
pub const MAX_ROUNDS: usize = 20;

/// Most designs of a robust tuning's reported front (thinned evenly beyond).
pub const MAX_FRONT: usize = 100;

// ── Study files ───────────────────────────────────────────────────────────────────────────

/// Most output points a paper study's case may simulate.
pub const MAX_CASE_POINTS: f64 = 5e6;

/// Most cases, tunings or fin-forcing curves a paper study may ask for.
pub const MAX_ENTRIES: usize = 100;

/// Most values per map axis of an atlas study.
pub const MAX_AXIS: usize = 400;

/// Most frequencies at which an atlas study locates the boundary.
pub const MAX_BOUNDARY_FREQS: usize = 100_000;

/// Longest simulated step of an atlas study's trade-off \[s\].
pub const MAX_DURATION: f64 = 600.0;

/// Most values of an output-feedback study's recovery curve (see [`MAX_LTR_POINTS`]).
pub const MAX_RECOVERY_POINTS: usize = MAX_LTR_POINTS;

/// Most Monte Carlo samples per loop of an output-feedback study.
pub const MAX_OUTPUT_FEEDBACK_STUDY_SAMPLES: usize = 20_000;

/// Most design points of one robustness study.
pub const MAX_ROBUSTNESS_POINTS: usize = 16;

/// Most samples per design point in a robustness study.
pub const MAX_ROBUSTNESS_STUDY_SAMPLES: usize = 200_000;

/// Most fan traces per point of a robustness study.
pub const MAX_FAN: usize = 64;

/// Most robust tunings of one robustness study.
pub const MAX_TUNINGS: usize = 8;

// ── Shards ────────────────────────────────────────────────────────────────────────────────

/// Most shards of one sharded run.
pub const MAX_SHARDS: usize = 100_000;

/// Largest total size of the shard files of one robust, robust-atlas or robust-tuning merge,
/// which are held together \[bytes\] (sweep shards are read one at a time).
pub const MAX_SHARD_SET_BYTES: u64 = MAX_SHARD_BYTES;
