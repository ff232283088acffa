//! Work is sized before it is done: the documented limits on what one request may ask for,
//! checked before anything is allocated. Each check names the field (or option) and the
//! limit. The limits are far above what the paper's studies use (a 30 s step at 8 Hz with
//! 20 points per period is 4 800 points; a sweep map is 41 × 41).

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
        return Err(Error::invalid(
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
        return Err(Error::invalid(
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
        return Err(Error::invalid(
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
        return Err(Error::invalid(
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
        return Err(Error::invalid(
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
        return Err(Error::invalid(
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
