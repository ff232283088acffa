//! Design-space sweeps over fin frequency, d_cg and n_s.
//!
//! The structure is used: one [`PeriodMap`] (the exponentials) per frequency, powers of the
//! one-period map per n_s, and B_d, d affine in d_cg; likewise the intersample maps of the
//! hybrid plant are computed once per (frequency, n_s) and are affine in d_cg. Each point then
//! costs one analysis (zeros, DARE, K, poles, C_a) and a sampled closed-loop recursion with the
//! intersample heading evaluated from those maps ([`crate::sim::affine`]), and the loop
//! margins of both controllers ([`crate::margins`], each loop broken at the fin input β).

pub mod records;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::{Cx, analyze_model};
use crate::control::lqr::LqrWeights;
use crate::discretize::{DiscreteModel, OperatingPoint, PeriodMap};
use crate::error::{Error, Result};
use crate::fin::FinData;
use crate::margins::{self, Margins};
use crate::sim::affine::{HeadingMaps, StepEvaluator};
use crate::sim::step::{StepFigures, StepSpec};
use crate::transfer::{ZeroKind, ZeroLocation};
use crate::vehicle::Vehicle;

/// Parses `start:stop:count` (inclusive, evenly spaced) or a comma-separated list.
pub fn parse_values(field: &str, text: &str) -> Result<Vec<f64>> {
    let bad = |why: &str| Error::invalid(field, format!("'{text}'"), why);
    let number = |s: &str| -> Result<f64> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| bad(&format!("'{s}' is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad(&format!("'{s}' is not finite")))
        }
    };
    let parts: Vec<&str> = text.split(':').collect();
    match parts.len() {
        1 => text.split(',').map(number).collect(),
        3 => {
            let (a, b) = (number(parts[0])?, number(parts[1])?);
            let n: usize = parts[2]
                .trim()
                .parse()
                .map_err(|_| bad("the count after the second ':' must be a whole number"))?;
            match n {
                0 => Err(bad("the count must be at least 1")),
                1 => Ok(vec![a]),
                _ if n > 1_000_000 => Err(bad("the count must be at most 1000000")),
                _ => Ok((0..n)
                    .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                    .collect()),
            }
        }
        _ => Err(bad("expected start:stop:count or a comma-separated list")),
    }
}

/// The grid of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Grid {
    /// Fin frequencies \[Hz\].
    pub freq: Vec<f64>,
    /// Fin positions \[m\].
    pub d_cg: Vec<f64>,
    /// Fin periods per sample.
    pub n_s: Vec<u32>,
}

impl Grid {
    /// Checks positive frequencies, finite d_cg, n_s ≥ 1, non-empty axes.
    pub fn validate(&self) -> Result<()> {
        for (name, len) in [
            ("freq", self.freq.len()),
            ("d_cg", self.d_cg.len()),
            ("n_s", self.n_s.len()),
        ] {
            if len == 0 {
                return Err(Error::invalid(
                    name,
                    "an empty list",
                    "needs at least one value",
                ));
            }
        }
        for &f in &self.freq {
            crate::sizing::freq("freq", f)?;
        }
        for &d in &self.d_cg {
            OperatingPoint::new(1.0, 1, d)?;
        }
        if let Some(&n) = self.n_s.iter().find(|&&n| n == 0) {
            return Err(Error::invalid("n_s", n, "must be a whole number ≥ 1"));
        }
        Ok(())
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.freq.len() * self.d_cg.len() * self.n_s.len()
    }

    /// True for an empty grid.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What every point is evaluated with (defaults: the paper's vehicle, fins and weights, and
/// [`StepSpec::default`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SweepSettings {
    /// Vehicle.
    pub vehicle: Vehicle,
    /// Fins.
    pub fins: FinData,
    /// LQR weights.
    pub weights: LqrWeights,
    /// The set-point step under the LQR at every point (set point, band, ripple window,
    /// horizon, intersample points per fin period).
    pub step: StepSpec,
    /// Output feedback: also design the Kalman filter for these measurements at every point
    /// and record the LQG loop ([`FeedbackRecord`]); `None` (or `full`) records the
    /// full-state design only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackSpec>,
}

impl SweepSettings {
    /// The estimator to design at every point (`None` for full measurement).
    fn estimator(&self) -> Option<&crate::feedback::FeedbackSpec> {
        self.feedback
            .as_ref()
            .filter(|f| f.measurement != crate::control::kalman::Measurement::Full)
    }

    /// Checks the output-feedback spec (no recovery curve: that is a one-point output).
    pub fn validate_feedback(&self) -> Result<()> {
        if let Some(fb) = &self.feedback {
            fb.validate_for("a sweep")
                .map_err(|e| e.within("feedback"))?;
        }
        Ok(())
    }
}

/// The output-feedback design of one point: the LQR gain on the Kalman estimate (the
/// `estimator` block of `bauv analyze --measure`, in brief). Its margins are of the loop
/// broken at β with the filter in it ([`crate::control::lqg`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct FeedbackRecord {
    /// `ok`, or `failed` (no LQR design, or no stabilizing filter).
    pub status: Status,
    /// Why there is no design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Estimator poles eig(A_d − L C_m), largest modulus first.
    pub estimator_poles: Vec<Cx>,
    /// Largest estimator pole modulus.
    pub estimator_spectral_radius: Option<f64>,
    /// Largest closed-loop pole modulus of the LQG loop (LQR and estimator poles).
    pub spectral_radius: Option<f64>,
    /// Margins of L_LQG(z) at β.
    pub margins: Option<Margins>,
}

impl FeedbackRecord {
    fn failed(reason: String) -> Self {
        FeedbackRecord {
            status: Status::Failed,
            reason: Some(reason),
            estimator_poles: Vec::new(),
            estimator_spectral_radius: None,
            spectral_radius: None,
            margins: None,
        }
    }

    fn of(
        plant: &crate::vehicle::YawModel,
        fins: &crate::fin::FinData,
        model: &DiscreteModel,
        lqr: &std::result::Result<crate::control::lqr::LqrDesign, crate::riccati::DareFailure>,
        fb: &crate::feedback::FeedbackSpec,
        cov: &crate::control::kalman::Covariances,
    ) -> Result<Self> {
        let Ok(lqr) = lqr else {
            return Ok(Self::failed("no LQR design".into()));
        };
        Ok(
            match crate::control::kalman::design(model, fb.measurement, fb.form, cov, 0.0)? {
                Err(e) => Self::failed(e.reason),
                Ok(k) => {
                    let d = crate::control::lqg::design(model, lqr, k);
                    FeedbackRecord {
                        status: Status::Ok,
                        reason: None,
                        estimator_poles: cxs(&d.kalman.poles),
                        estimator_spectral_radius: Some(d.kalman.spectral_radius()),
                        spectral_radius: Some(d.spectral_radius()),
                        margins: Some(d.margins_sampled(model, plant, fins)),
                    }
                }
            },
        )
    }
}

/// A zero of G(z) in a record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RecordZero {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// Kind.
    pub kind: ZeroKind,
    /// Location.
    pub location: ZeroLocation,
}

/// One design point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SweepRecord {
    /// f \[Hz\].
    pub freq: f64,
    /// d_cg \[m\].
    pub d_cg: f64,
    /// n_s.
    pub n_s: u32,
    /// `ok`, or `failed` with a reason.
    pub status: Status,
    /// Why the point failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Zeros of G(z), largest modulus first.
    pub zeros: Vec<RecordZero>,
    /// Largest zero modulus (`None` where the model itself is refused, as `bauv analyze`
    /// refuses it: e^{AT*} grows past [`crate::discretize::MAX_GROWTH`]).
    pub max_zero_modulus: Option<f64>,
    /// Some zero on or outside the unit circle (`None` where the model is refused).
    pub nonminimum_phase: Option<bool>,
    /// Kind of the largest zero outside the disk.
    pub offending_zero: Option<ZeroKind>,
    /// Open-loop poles.
    pub open_loop_poles: Vec<Cx>,
    /// LQR closed-loop poles.
    pub closed_loop_poles: Vec<Cx>,
    /// K.
    pub gain: Option<[f64; 4]>,
    /// Closed-loop spectral radius.
    pub spectral_radius: Option<f64>,
    /// C_a of the inverse design.
    pub c_a: Option<[f64; 3]>,
    /// The set-point step under the LQR (`None` without a stabilizing solution).
    pub step: Option<StepFigures>,
    /// Margins of the LQR loop L(z) = K_a (zI − A_a)⁻¹ B_a, broken at β (the `analyze --json`
    /// `margins`; `None` without a stabilizing solution).
    pub margins: Option<Margins>,
    /// Margins of the inverse controller's feedback loop L(z) = K (zI − A_d)⁻¹ B_d, broken at
    /// β (the `analyze --json` `inverse.margins`; `None` without an inverse design).
    pub inverse_margins: Option<Margins>,
    /// The output-feedback design, in a sweep with [`SweepSettings::feedback`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_feedback: Option<FeedbackRecord>,
}

impl SweepRecord {
    /// A point whose model is refused: status `failed`, the reason, and no number.
    pub fn refused(point: OperatingPoint, reason: String) -> Self {
        let OperatingPoint { freq, n_s, d_cg } = point;
        SweepRecord {
            freq,
            d_cg,
            n_s,
            status: Status::Failed,
            reason: Some(reason),
            zeros: Vec::new(),
            max_zero_modulus: None,
            nonminimum_phase: None,
            offending_zero: None,
            open_loop_poles: Vec::new(),
            closed_loop_poles: Vec::new(),
            gain: None,
            spectral_radius: None,
            c_a: None,
            step: None,
            margins: None,
            inverse_margins: None,
            output_feedback: None,
        }
    }

    /// [`SweepRecord::refused`] in a sweep that designs an estimator: its output-feedback
    /// block says the same.
    fn refused_in(point: OperatingPoint, reason: String, s: &SweepSettings) -> Self {
        let mut r = Self::refused(point, reason.clone());
        if s.estimator().is_some() {
            r.output_feedback = Some(FeedbackRecord::failed(reason));
        }
        r
    }
}

/// Counts over a sweep.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SweepSummary {
    /// Points evaluated.
    pub points: usize,
    /// Points with every field.
    pub ok: usize,
    /// Points that failed (no stabilizing solution, zero on the unit circle).
    pub failed: usize,
    /// Nonminimum-phase points.
    pub nonminimum_phase: usize,
}

/// Whether a sweep point has every field (`"ok"`) or not (`"failed"`, with a reason).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Every field.
    Ok,
    /// Some controller design failed; the record says why.
    Failed,
}

impl Status {
    /// `ok` or `failed`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
        }
    }
}

impl PartialEq<&str> for Status {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

fn cxs(v: &[nalgebra::Complex<f64>]) -> Vec<Cx> {
    v.iter().map(|&z| z.into()).collect()
}

/// Evaluates one point from its model (and the heading maps of its (f, n_s)).
fn record(
    plant: &crate::vehicle::YawModel,
    model: &DiscreteModel,
    maps: &mut HeadingMaps,
    s: &SweepSettings,
    eval: &mut StepEvaluator,
    cov: Option<&crate::control::kalman::Covariances>,
) -> Result<SweepRecord> {
    let p = analyze_model(model, &s.weights, &[]);
    let output_feedback = match (s.estimator(), cov) {
        (Some(fb), Some(cov)) => Some(FeedbackRecord::of(plant, &s.fins, model, &p.lqr, fb, cov)?),
        _ => None,
    };
    let zeros: Vec<RecordZero> = p
        .transfer
        .zeros
        .iter()
        .map(|&z| RecordZero {
            re: z.re,
            im: z.im,
            kind: ZeroKind::of(z),
            location: ZeroLocation::of(z),
        })
        .collect();
    let offending_zero = zeros
        .iter()
        .find(|z| z.location != ZeroLocation::Inside)
        .map(|z| z.kind);
    let mut reasons = Vec::new();
    let (gain, spectral_radius, closed_loop_poles, step_rec) = match &p.lqr {
        Ok(d) => (
            Some([d.gain[0], d.gain[1], d.gain[2], d.gain[3]]),
            Some(d.spectral_radius()),
            cxs(&d.closed_loop_poles),
            Some(eval.figures(maps.at(model.d_cg), model, &d.gain, &s.step)),
        ),
        Err(e) => {
            reasons.push(format!("LQR: {e}"));
            (None, None, Vec::new(), None)
        }
    };
    let c_a = match &p.inverse {
        Ok(d) => Some([d.c_a[0], d.c_a[1], d.c_a[2]]),
        Err(e) => {
            reasons.push(format!("inverse: {e}"));
            None
        }
    };
    let lqr_margins = p
        .lqr
        .as_ref()
        .ok()
        .map(|d| margins::of_lqr_sampled(d, model, plant, &s.fins));
    let inverse_margins = p
        .inverse
        .as_ref()
        .ok()
        .map(|d| margins::of_inverse_sampled(d, model, plant, &s.fins));
    Ok(SweepRecord {
        freq: model.freq,
        d_cg: model.d_cg,
        n_s: model.n_s,
        status: if reasons.is_empty() {
            Status::Ok
        } else {
            Status::Failed
        },
        reason: (!reasons.is_empty()).then(|| reasons.join("; ")),
        max_zero_modulus: Some(p.transfer.max_zero_modulus()),
        nonminimum_phase: Some(!p.transfer.is_minimum_phase()),
        offending_zero,
        zeros,
        open_loop_poles: cxs(&p.transfer.poles),
        closed_loop_poles,
        gain,
        spectral_radius,
        c_a,
        step: step_rec,
        margins: lqr_margins,
        inverse_margins,
        output_feedback,
    })
}

/// Runs the sweep on all cores, handing records to `sink` in grid order (frequency, then
/// n_s, then d_cg) as each window of work completes, so memory stays bounded by a window
/// whatever the grid size. `progress` is called with the number of points done after each
/// window.
pub fn run(
    grid: &Grid,
    s: &SweepSettings,
    mut sink: impl FnMut(&SweepRecord) -> std::io::Result<()>,
    progress: impl FnMut(usize),
) -> Result<SweepSummary> {
    run_mapped(grid, s, |r| r, |r| sink(&r), progress)
}

/// Most d_cg values one worker evaluates together: a longer d_cg axis is split into chunks
/// of at most this many points, so a window of chunks is bounded whatever the grid.
pub const CHUNK_POINTS: usize = 512;

/// As [`run`], with each record turned into `T` by `map` on the worker threads (formatting
/// output in parallel), and `sink` receiving the `T`s in grid order.
pub fn run_mapped<T: Send>(
    grid: &Grid,
    s: &SweepSettings,
    map: impl Fn(SweepRecord) -> T + Sync,
    sink: impl FnMut(T) -> std::io::Result<()>,
    progress: impl FnMut(usize),
) -> Result<SweepSummary> {
    run_slice(grid, s, 0..grid.len(), map, sink, progress)
}

/// As [`run_mapped`], for the points of `range` only, by their index in grid order
/// (frequency, then n_s, then d_cg: index = (i_f · |n_s| + i_n) · |d_cg| + i_d); a shard's
/// slice ([`crate::shard::Shard::range`]). The records of a range are those of the whole
/// sweep, value for value.
pub fn run_slice<T: Send>(
    grid: &Grid,
    s: &SweepSettings,
    range: std::ops::Range<usize>,
    map: impl Fn(SweepRecord) -> T + Sync,
    mut sink: impl FnMut(T) -> std::io::Result<()>,
    mut progress: impl FnMut(usize),
) -> Result<SweepSummary> {
    grid.validate()?;
    s.weights.validate()?;
    s.step.validate("")?;
    s.validate_feedback()?;
    let plant = s.vehicle.model()?;
    s.fins.validate()?;
    let mut summary = SweepSummary::default();
    // Work is (frequency, n_s) pairs, each with its d_cg axis in even chunks of at most
    // CHUNK_POINTS. A window holds at least a few chunks per thread and, for short chunks, up
    // to about 2^15 points (some 70 MB of JSON records), so that threads seldom wait for the
    // slowest chunk of a window and the serial hand-over to `sink` happens rarely; at most one
    // window of records is held at a time.
    let items: Vec<(f64, u32)> = grid
        .freq
        .iter()
        .flat_map(|&f| grid.n_s.iter().map(move |&n| (f, n)))
        .collect();
    let threads = rayon::current_num_threads().max(1);
    let nd = grid.d_cg.len();
    let Plan {
        per_item,
        chunk_len,
        window,
    } = Plan::new(nd, threads);
    // The chunks, cut to the range: (item, first d_cg, end d_cg), none empty.
    let chunks: Vec<(usize, usize, usize)> = (0..items.len() * per_item)
        .filter_map(|c| {
            let item = c / per_item;
            let from = (c % per_item) * chunk_len;
            let to = (from + chunk_len).min(nd);
            let base = item * nd;
            let from = from.max(range.start.saturating_sub(base));
            let to = to.min(range.end.saturating_sub(base));
            (from < to).then_some((item, from, to))
        })
        .collect();
    for start in (0..chunks.len()).step_by(window) {
        let done: Vec<Result<Vec<(T, bool, bool)>>> = chunks
            [start..(start + window).min(chunks.len())]
            .par_iter()
            .map(|&(item, from, to)| {
                let (f, ns) = items[item];
                chunk(&plant, s, f, ns, &grid.d_cg[from..to], &map)
            })
            .collect();
        for records in done {
            for (t, ok, nmp) in records? {
                summary.points += 1;
                if ok {
                    summary.ok += 1;
                } else {
                    summary.failed += 1;
                }
                summary.nonminimum_phase += usize::from(nmp);
                sink(t).map_err(|e| Error::Output {
                    reason: e.to_string(),
                })?;
            }
        }
        progress(summary.points);
    }
    Ok(summary)
}

/// How a sweep's work is cut: each d_cg axis into `per_item` even chunks of at most
/// `chunk_len` ≤ [`CHUNK_POINTS`] points, evaluated `window` chunks at a time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Plan {
    per_item: usize,
    chunk_len: usize,
    window: usize,
}

impl Plan {
    fn new(d_len: usize, threads: usize) -> Self {
        let per_item = d_len.max(1).div_ceil(CHUNK_POINTS);
        let chunk_len = d_len.max(1).div_ceil(per_item);
        let window = ((1 << 15) / chunk_len).clamp(threads * 4, threads * 64);
        Plan {
            per_item,
            chunk_len,
            window,
        }
    }
}

/// The records of one (f, n_s) at the fin positions `d_cg`, mapped, with (ok, nonminimum
/// phase) for the summary.
fn chunk<T>(
    plant: &crate::vehicle::YawModel,
    s: &SweepSettings,
    freq: f64,
    n_s: u32,
    d_cg: &[f64],
    map: &impl Fn(SweepRecord) -> T,
) -> Result<Vec<(T, bool, bool)>> {
    let period_map = PeriodMap::new(plant, &s.fins, freq)?;
    // The model of this (f, n_s) is refused as `bauv analyze` refuses it (e^{AT*} past
    // MAX_GROWTH or overflowing): every point says so and carries no number.
    if let Err(e) = period_map.discrete(n_s, d_cg.first().copied().unwrap_or(0.0)) {
        let reason = format!("model refused: {e}");
        return Ok(d_cg
            .iter()
            .map(|&d| {
                (
                    map(SweepRecord::refused_in(
                        OperatingPoint { freq, n_s, d_cg: d },
                        reason.clone(),
                        s,
                    )),
                    false,
                    false,
                )
            })
            .collect());
    }
    let mp = period_map.multi(n_s);
    let mut maps = HeadingMaps::new(plant, &s.fins, freq, n_s, s.step.points_per_period)?;
    let mut eval = StepEvaluator::new();
    let cov = match s.estimator() {
        Some(fb) => Some(fb.noise.covariances(plant, n_s as f64 / freq)?),
        None => None,
    };
    d_cg.iter()
        .map(|&d| {
            let r = record(
                plant,
                &period_map.discrete_with(&mp, d),
                &mut maps,
                s,
                &mut eval,
                cov.as_ref(),
            )?;
            let (ok, nmp) = (r.status == Status::Ok, r.nonminimum_phase == Some(true));
            Ok((map(r), ok, nmp))
        })
        .collect()
}

/// The request of a sharded sweep, as its shard files record it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SweepRun {
    /// The grid.
    pub grid: Grid,
    /// What every point is evaluated with.
    pub settings: SweepSettings,
}

/// A sweep shard file (`bauv sweep --shard K/M --out FILE`): the request, the shard, its
/// records as the JSON text the whole sweep writes for them, and their counts.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepShardFile {
    /// [`crate::shard::SHARD_FORMAT_VERSION`].
    pub format_version: String,
    /// Always [`crate::shard::ShardKind::Sweep`].
    pub kind: crate::shard::ShardKind,
    /// The whole sweep's request.
    pub request: SweepRun,
    /// Which shard.
    pub shard: crate::shard::Shard,
    /// The records of its slice of the grid, in grid order, as written.
    pub records: Vec<Box<serde_json::value::RawValue>>,
    /// Their counts.
    pub summary: SweepSummary,
}

/// Column names of [`csv_row`].
pub const CSV_HEADER: &str = "freq_hz,d_cg_m,n_s,status,max_zero_modulus,nonminimum_phase,offending_zero,\
zero1_re,zero1_im,zero2_re,zero2_im,ol_pole1_re,ol_pole1_im,ol_pole2_re,ol_pole2_im,ol_pole3_re,ol_pole3_im,\
k1,k2,k3,k4,spectral_radius,cl_pole1_re,cl_pole1_im,cl_pole2_re,cl_pole2_im,cl_pole3_re,cl_pole3_im,\
cl_pole4_re,cl_pole4_im,c_a1,c_a2,c_a3,settling_time_s,max_abs_bias_deg,wrong_way_deg,ripple_deg,\
intersample_deg,\
phase_margin_deg,gain_crossover_rad_s,gain_margin_lower,gain_margin_upper,delay_margin_s,pm_over_crossover_s,disk_margin,\
disk_gain_low,disk_gain_high,disk_phase_margin_deg,sensitivity_peak,complementary_sensitivity_peak,\
inv_phase_margin_deg,inv_gain_crossover_rad_s,inv_gain_margin_lower,inv_gain_margin_upper,inv_delay_margin_s,inv_pm_over_crossover_s,\
inv_disk_margin,inv_disk_gain_low,inv_disk_gain_high,inv_disk_phase_margin_deg,inv_sensitivity_peak,\
inv_complementary_sensitivity_peak,reason";

/// Columns [`csv_row`] adds before `reason` for a record with an output-feedback design.
pub const CSV_FEEDBACK_COLUMNS: &str = "of_status,of_estimator_spectral_radius,of_spectral_radius,\
of_phase_margin_deg,of_gain_crossover_rad_s,of_gain_margin_lower,of_gain_margin_upper,of_delay_margin_s,of_pm_over_crossover_s,\
of_disk_margin,of_disk_gain_low,of_disk_gain_high,of_disk_phase_margin_deg,of_sensitivity_peak,\
of_complementary_sensitivity_peak";

/// The CSV header of a sweep with these settings: [`CSV_HEADER`], with
/// [`CSV_FEEDBACK_COLUMNS`] before `reason` when the sweep designs an estimator.
pub fn csv_header(s: &SweepSettings) -> String {
    match s.estimator() {
        None => CSV_HEADER.to_string(),
        Some(_) => {
            let head = CSV_HEADER.strip_suffix("reason").unwrap_or(CSV_HEADER);
            format!("{head}{CSV_FEEDBACK_COLUMNS},reason")
        }
    }
}

/// The margins columns of one loop, in [`CSV_HEADER`] order (empty where absent or withheld;
/// an unbounded disk gain range has an empty `disk_gain_high`).
fn margin_cells(m: Option<&Margins>) -> [Option<f64>; 12] {
    let Some(m) = m.filter(|m| m.unavailable.is_none()) else {
        return [None; 12];
    };
    [
        m.phase_margin_deg,
        m.gain_crossover_rad_s,
        m.gain_margin_lower,
        m.gain_margin_upper,
        m.delay_margin_s,
        m.pm_over_crossover_s,
        Some(m.disk_margin),
        Some(m.disk_gain_range.0),
        m.disk_gain_range.1,
        Some(m.disk_phase_margin_deg),
        Some(m.sensitivity_peak),
        Some(m.complementary_sensitivity_peak),
    ]
}

/// One CSV row (empty cells where a value does not exist).
pub fn csv_row(r: &SweepRecord) -> String {
    use std::fmt::Write as _;
    let mut o = String::with_capacity(640);
    fn cell(o: &mut String, v: Option<f64>) {
        if let Some(v) = v {
            let _ = write!(o, "{v}");
        }
        o.push(',');
    }
    cell(&mut o, Some(r.freq));
    cell(&mut o, Some(r.d_cg));
    cell(&mut o, Some(r.n_s as f64));
    let _ = write!(o, "{},", r.status);
    cell(&mut o, r.max_zero_modulus);
    if let Some(nmp) = r.nonminimum_phase {
        let _ = write!(o, "{nmp}");
    }
    o.push(',');
    if let Some(k) = r.offending_zero {
        o.push_str(&k.describe().replace(' ', "_"));
    }
    o.push(',');
    for i in 0..2 {
        let z = r.zeros.get(i);
        cell(&mut o, z.map(|z| z.re));
        cell(&mut o, z.map(|z| z.im));
    }
    for i in 0..3 {
        let p = r.open_loop_poles.get(i);
        cell(&mut o, p.map(|p| p.re));
        cell(&mut o, p.map(|p| p.im));
    }
    for i in 0..4 {
        cell(&mut o, r.gain.map(|k| k[i]));
    }
    cell(&mut o, r.spectral_radius);
    for i in 0..4 {
        let p = r.closed_loop_poles.get(i);
        cell(&mut o, p.map(|p| p.re));
        cell(&mut o, p.map(|p| p.im));
    }
    for i in 0..3 {
        cell(&mut o, r.c_a.map(|c| c[i]));
    }
    cell(&mut o, r.step.and_then(|s| s.settling_time));
    cell(&mut o, r.step.map(|s| s.max_abs_bias_deg));
    cell(&mut o, r.step.map(|s| s.wrong_way_deg));
    cell(&mut o, r.step.map(|s| s.ripple_deg));
    cell(&mut o, r.step.map(|s| s.intersample_deg));
    for m in [r.margins.as_ref(), r.inverse_margins.as_ref()] {
        for v in margin_cells(m) {
            cell(&mut o, v);
        }
    }
    if let Some(f) = &r.output_feedback {
        let _ = write!(o, "{},", f.status);
        cell(&mut o, f.estimator_spectral_radius);
        cell(&mut o, f.spectral_radius);
        for v in margin_cells(f.margins.as_ref()) {
            cell(&mut o, v);
        }
    }
    if let Some(reason) = &r.reason {
        let _ = write!(o, "\"{}\"", reason.replace('"', "'"));
    }
    o
}

/// A point of the minimum-phase boundary: at this (f, n_s, d_cg) the largest zero of G(z)
/// lies on the unit circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BoundaryPoint {
    /// f \[Hz\].
    pub freq: f64,
    /// n_s.
    pub n_s: u32,
    /// d_cg \[m\] where the largest zero modulus crosses 1.
    pub d_cg: f64,
    /// The zero on the circle.
    pub zero: Cx,
    /// Its modulus (1 within 1e-9).
    pub modulus: f64,
    /// Whether the plant is minimum phase just above this d_cg.
    pub minimum_phase_above: bool,
}

/// Largest zero modulus of G(z) at one d_cg, from precomputed one-period data.
fn max_zero_modulus(map: &PeriodMap, mp: &crate::discretize::MultiPeriod, d_cg: f64) -> (f64, Cx) {
    let tf = crate::transfer::PulseTransfer::new(&map.discrete_with(mp, d_cg));
    let z = tf
        .zeros
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or_default();
    (z.norm(), z.into())
}

/// Locates, for each (f, n_s) of the grid, every d_cg between grid neighbours where the
/// largest zero modulus crosses 1, by bisection to |max |z| − 1| ≤ 1e-10 (or the interval to
/// 1e-14 m). The boundary is where the design model changes between minimum and
/// nonminimum phase.
pub fn boundary(grid: &Grid, s: &SweepSettings) -> Result<Vec<BoundaryPoint>> {
    grid.validate()?;
    let plant = s.vehicle.model()?;
    s.fins.validate()?;
    let items: Vec<(f64, u32)> = grid
        .freq
        .iter()
        .flat_map(|&f| grid.n_s.iter().map(move |&n| (f, n)))
        .collect();
    let mut d_sorted = grid.d_cg.clone();
    d_sorted.sort_by(f64::total_cmp);
    d_sorted.dedup();
    let blocks: Vec<Result<Vec<BoundaryPoint>>> = items
        .par_iter()
        .map(|&(f, ns)| {
            let map = PeriodMap::new(&plant, &s.fins, f)?;
            let mp = map.multi(ns);
            let g = |d: f64| max_zero_modulus(&map, &mp, d).0 - 1.0;
            let mut out = Vec::new();
            for w in d_sorted.windows(2) {
                let (mut a, mut b) = (w[0], w[1]);
                let (mut ga, gb) = (g(a), g(b));
                if !(ga.is_finite() && gb.is_finite()) || (ga < 0.0) == (gb < 0.0) {
                    continue;
                }
                let below_inside = ga < 0.0;
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    let gm = g(m);
                    if gm.abs() <= 1e-10 || (b - a).abs() <= 1e-14 {
                        (a, b) = (m, m);
                        break;
                    }
                    if (gm < 0.0) == (ga < 0.0) {
                        (a, ga) = (m, gm);
                    } else {
                        b = m;
                    }
                }
                let d = 0.5 * (a + b);
                let (modulus, zero) = max_zero_modulus(&map, &mp, d);
                out.push(BoundaryPoint {
                    freq: f,
                    n_s: ns,
                    d_cg: d,
                    zero,
                    modulus,
                    minimum_phase_above: !below_inside,
                });
            }
            Ok(out)
        })
        .collect();
    let mut all = Vec::new();
    for b in blocks {
        all.extend(b?);
    }
    Ok(all)
}
