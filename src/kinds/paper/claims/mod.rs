//! The paper's Sec. 6 and 7 statements (MODEL.md §7) as data: each claim is a row naming the
//! case(s), the paper's words, the quantity measured, the exact window it is measured over and
//! the test it must pass; one function ([`evaluate`]) judges every row on the full-resolution
//! simulations. A statement with several parts (a force *and* a moment bound) is several rows
//! with the same words.
//!
//! One tolerance policy, applied to every row ([`Test`]):
//! - a number the paper prints agrees when it is what the measured value rounds to: within half a
//!   unit of the printed value's last digit ([`Test::Printed`]);
//! - a bound the paper states is taken as printed, without slack ([`Test::Below`],
//!   [`Test::Above`]);
//! - "larger", "smaller", "better" between two cases are judged on the ratio of the two values,
//!   which must differ from 1 by more than [`COMPARE`] ([`Test::Larger`], [`Test::Smaller`]);
//! - "almost the same" means a ratio within 1 ± [`SIMILAR`] ([`Test::Similar`]);
//! - qualitative words ("tiny", "equal", "sinusoidal", "sufficiently close") get the threshold
//!   written in their row, as a [`Test::Below`] or [`Test::Above`].
//!
//! The margin of a row is how far the measured value is inside its test (negative: by how much
//! it fails). Rows of kind [`Kind::Reason`] test the reason the paper gives for an effect;
//! when such a row fails, the model shows a different cause and its note says which.
//! Rows of kind [`Kind::Decomposition`] separate what the first, uncontrolled sample interval
//! (β₀ = 0, the fin forcing from rest) does from what the controller and the zeros do.

use serde::{Deserialize, Serialize};

use super::{CaseResult, ControllerKind};
use crate::metrics;
use crate::sim::TimeResponse;

/// Relative difference below which two cases count as equal in a comparison.
pub const COMPARE: f64 = 0.01;
/// Relative difference within which two cases are "almost the same".
pub const SIMILAR: f64 = 0.10;
/// A holding row whose margin is within this fraction of its bound is flagged as close to it.
pub const CLOSE: f64 = 0.05;

/// A case of the paper's grid, by controller and design point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CaseKey {
    /// Controller.
    pub controller: ControllerKind,
    /// Fin frequency \[Hz\].
    pub freq: f64,
    /// Fin position \[m\] (positive: fins forward of the cg).
    pub d_cg: f64,
    /// Fin periods per sample.
    pub n_s: u32,
}

/// A signal of the fin-period statistics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// Net sway force of the fin pair F_y.
    Force,
    /// Net yaw moment of the fin pair M_z.
    Moment,
}

/// A figure of one case, measured over a [`Window`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "metric", rename_all = "snake_case")]
pub enum Metric {
    /// ±2 % settling time of the intersample heading \[s\] (the whole run; not settled: +∞).
    SettlingTime,
    /// Largest |β| \[deg\].
    MaxBias,
    /// Peak-to-peak intersample heading \[deg\].
    Ripple,
    /// Largest |ψ\[k\] − ψ*| over the samples \[deg\].
    SampleSetpointError,
    /// Largest heading opposite to the set point, intersample \[deg\] (0 if none).
    WrongWay,
    /// ψ\[1\] signed towards ψ* \[deg\]: set by the fin forcing from rest (β₀ = 0) alone.
    FirstSampleHeading,
    /// C B_d β₁ signed towards ψ* \[deg\]: the first move of the heading the controller's bias
    /// causes; negative when the bias first turns the vehicle the wrong way (the zero's effect).
    FirstBiasEffect,
    /// Largest distance of ψ(t) from the line through the samples \[deg\].
    Intersample,
    /// |mean of ψ(t) − ψ*| over whole fin periods \[deg\].
    IntersampleMeanOffset,
    /// Largest |f_y| of one fin \[N\].
    FinForce,
    /// Largest |m_y| of one fin \[N·m\].
    FinMoment,
    /// Largest |y_a\[k\] − y_r\[k\]| over the samples \[deg\].
    SampleTrackingError,
    /// Largest |ψ(t) − y_r(t)|, y_r interpolated linearly between samples \[deg\].
    HeadingTrackingError,
    /// Largest |ψ(t) − y_a(t)|: the actual against the modified output \[deg\].
    ModifiedOutputGap,
    /// Largest |ψ − y_r| over the window divided by its largest over the whole run.
    TrackingErrorShare,
    /// R² of a sinusoid at ω_r fitted to the fin-period means of v(t) (the means remove the
    /// fin oscillation without aliasing it, as sampling at T* would).
    SwaySinusoidR2,
    /// R² of a sinusoid at ω_r fitted to the fin-period means of r(t).
    YawRateSinusoidR2,
    /// Share of β's departure from a smooth trend over the window that the kept zero's mode
    /// z_kept^k explains: 1 − SS(trend + mode)/SS(trend), the trend a quadratic in k fitted to
    /// the samples β\[1\], β\[2\], … with it (1: the roughness is that mode alone).
    KeptZeroModeShare,
    /// Largest change, from fin period to fin period, of the period's mean, minimum or
    /// maximum of a signal, relative to its mean peak-to-peak: 0 for a periodic signal.
    PeriodVariation {
        /// The signal.
        signal: Signal,
    },
    /// The zero of G(z) nearest to `target` (its real part).
    NearestZero {
        /// The zero the paper prints.
        target: f64,
    },
    /// Largest zero modulus of G(z).
    MaxZeroModulus,
    /// Smallest zero modulus of G(z).
    MinZeroModulus,
    /// Largest modulus of the zeros the inverse design keeps (its zero dynamics).
    KeptZeroModulus,
    /// Phase margin of the case's loop broken at β \[deg\] (the LQR loop for an optimal case,
    /// the inverse controller's feedback loop for an inverse one; see
    /// [`CaseResult::loop_margins`]).
    PhaseMargin,
    /// Symmetric disk margin α of the case's loop broken at β.
    DiskMargin,
    /// Peak of |S| = |1/(1 + L)| of the case's loop broken at β.
    SensitivityPeak,
}

/// The part of a run a figure is measured over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "window", content = "value", rename_all = "snake_case")]
pub enum Window {
    /// A property of the design model, not of a run.
    Design,
    /// The whole run, t ∈ \[0, t_end\].
    Run,
    /// The first sample interval t ∈ \[0, T*\], where β₀ = 0.
    FirstInterval,
    /// The second sample interval t ∈ \[T*, 2T*\], under the first bias β₁ the state asks for.
    SecondInterval,
    /// From sample k on, t ∈ \[kT*, t_end\].
    FromSample(u32),
    /// The last seconds of the run, t ∈ \[t_end − s, t_end\].
    Last(f64),
    /// The first seconds of the run, t ∈ \[0, s\].
    First(f64),
    /// The second half of the run, t ∈ \[t_end/2, t_end\].
    SecondHalf,
    /// The last period of the reference, t ∈ \[t_end − 2π/ω_r, t_end\].
    LastReferencePeriod,
}

/// What a claim measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "of", rename_all = "snake_case")]
pub enum Quantity {
    /// A figure of one case.
    Value {
        /// The figure.
        metric: Metric,
        /// Over what.
        window: Window,
        /// The case.
        case: CaseKey,
    },
    /// A figure of one case divided by the same figure of another.
    Ratio {
        /// The figure.
        metric: Metric,
        /// Over what (in each case).
        window: Window,
        /// The case measured.
        case: CaseKey,
        /// The case it is compared with.
        against: CaseKey,
    },
}

/// The test a quantity must pass (see the module docs for the policy).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "test", rename_all = "snake_case")]
pub enum Test {
    /// The paper prints `value` with `decimals` decimals: |measured − value| ≤ ½·10^−decimals.
    Printed {
        /// The printed value.
        value: f64,
        /// Its decimals.
        decimals: u32,
    },
    /// measured < bound.
    Below {
        /// The bound.
        bound: f64,
    },
    /// measured > bound.
    Above {
        /// The bound.
        bound: f64,
    },
    /// A ratio above 1 + [`COMPARE`].
    Larger,
    /// A ratio below 1 − [`COMPARE`].
    Smaller,
    /// A ratio within 1 ± [`SIMILAR`].
    Similar,
}

/// What a row tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// An effect the paper states.
    Statement,
    /// The reason the paper gives for an effect.
    Reason,
    /// What the first, uncontrolled interval does, apart from the controller and the zeros.
    Decomposition,
    /// What the paper's text implies without stating it (a robust design), judged against a
    /// conventional bound given in the row's note.
    Implied,
}

/// One claim: the paper's case, its words and how they are judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Claim {
    /// Short identifier, e.g. "C1.3".
    pub id: &'static str,
    /// The paper's case, e.g. "Case 1 (optimal, 8 Hz, d_cg = 0)".
    pub case: &'static str,
    /// The paper's statement.
    pub statement: &'static str,
    /// The part of the statement this row measures, where the statement has several
    /// (empty: the row measures the statement as a whole).
    pub aspect: &'static str,
    /// What the row tests.
    pub kind: Kind,
    /// What is measured.
    pub quantity: Quantity,
    /// The test.
    pub test: Test,
    /// What the model shows, where the words alone would mislead (empty: nothing to add).
    pub note: &'static str,
    /// A note written from the case's own results instead of `note`.
    pub derived_note: Option<DerivedNote>,
    /// Why the row fails when it does, where rows share a root cause (`None`: its own).
    pub cause: Option<Cause>,
}

/// A root cause that several rows fail for; the report lists the failing rows by cause.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// The 8 Hz zeros the paper prints are not those of its published Fourier vectors.
    PrintedZeros,
    /// The fin data alone, with β = 0, already exceeds the bound: no controller can meet it
    /// (assigned by [`evaluate`] to force and moment rows where that is so).
    FinData,
    /// The design point lies next to the d_cg where the unstable yaw mode becomes
    /// unreachable from β (the case is flagged so): the gains, and with them the bias, grow.
    NearUnreachable,
    /// The inverse law tracks the modified output y_a; the heading differs from it by
    /// (C − C_a)x, which follows the reference itself and does not decay.
    ModifiedOutputGap,
}

/// A note whose figures come from the case it is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DerivedNote {
    /// An inverse case's kept zero (its decay), the removed zero and its distance from the
    /// unstable pole, and the distance from where the unstable mode becomes unreachable.
    KeptZeroDynamics,
    /// What switching faster changes besides the transient and the intersample oscillation:
    /// the largest bias, against the paper's n_s = 4 (from the two cases of the row).
    SwitchingTradeOff,
}

/// A claim with what was measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ClaimResult {
    /// Short identifier.
    pub id: String,
    /// The paper's case.
    pub case: String,
    /// The paper's statement.
    pub statement: String,
    /// The part of the statement the row measures (empty: the whole statement).
    #[serde(default)]
    pub aspect: String,
    /// What the row tests.
    pub kind: Kind,
    /// What is measured.
    pub quantity: Quantity,
    /// The test.
    pub test: Test,
    /// The window in seconds \[from, to\] of each operand (empty for design quantities).
    pub window_s: Vec<[f64; 2]>,
    /// The measured value (`null` when not evaluated or not finite, e.g. never settled).
    pub measured: Option<f64>,
    /// The operands of a ratio: the case's value, then the other's.
    pub operands: Vec<Option<f64>>,
    /// The limit the value is held against: the bound, the ratio limit, or for a printed
    /// value the tolerance ½·10^−decimals.
    pub bound: f64,
    /// The printed value of a [`Test::Printed`] row.
    pub target: Option<f64>,
    /// How far inside its test the value is (negative: by how much it fails).
    pub margin: Option<f64>,
    /// Whether the claim holds in this model (false when not evaluated).
    pub holds: bool,
    /// Whether the cases it needs were simulated.
    pub evaluated: bool,
    /// A row, holding or failing, within [`CLOSE`] of its test's scale of the bound
    /// ([`close_scale`]): its verdict would change with a small change of the bound.
    pub close: bool,
    /// What the model shows.
    pub note: String,
    /// The root cause a failing row shares with others (`None`: holds, or its own cause).
    #[serde(default)]
    pub cause: Option<Cause>,
}

mod table;
pub use table::{CLAIMS, O80_FAST, O80_SLOW, PROBES};

use Metric::*;

/// A simulated case as the claims see it: its stored result and its full-resolution response.
#[derive(Debug, Clone, Copy)]
pub struct Evidence<'a> {
    /// The case.
    pub case: &'a CaseResult,
    /// Its response at full resolution (`None` when the controller failed).
    pub response: Option<&'a TimeResponse>,
    /// Heading set point \[rad\] (optimal cases).
    pub setpoint: Option<f64>,
    /// Reference frequency ω_r \[rad/s\] (inverse cases).
    pub omega_r: f64,
    /// Largest |f_y| \[N\] and |m_y| \[N·m\] of one fin over a fin period with β = 0: what the
    /// fin data give before any controller acts.
    pub zero_bias_fin: [f64; 2],
}

fn find<'a>(cases: &'a [Evidence<'a>], k: CaseKey) -> Option<&'a Evidence<'a>> {
    cases.iter().find(|e| {
        let c = &e.case.spec;
        c.controller == k.controller
            && (c.freq - k.freq).abs() < 1e-9
            && (c.d_cg - k.d_cg).abs() < 1e-9
            && c.n_s == k.n_s
    })
}

/// The window \[from, to\] in seconds for a response of `t_end` seconds.
pub(crate) fn window_span(w: Window, t_end: f64, period: f64, omega_r: f64) -> Option<[f64; 2]> {
    let span = match w {
        Window::Design => return None,
        Window::Run => [0.0, t_end],
        Window::FirstInterval => [0.0, period],
        Window::SecondInterval => [period, 2.0 * period],
        Window::FromSample(k) => [k as f64 * period, t_end],
        Window::Last(s) => [(t_end - s).max(0.0), t_end],
        Window::First(s) => [0.0, s.min(t_end)],
        Window::SecondHalf => [t_end / 2.0, t_end],
        Window::LastReferencePeriod => {
            let p = if omega_r > 0.0 {
                2.0 * std::f64::consts::PI / omega_r
            } else {
                t_end
            };
            [(t_end - p).max(0.0), t_end]
        }
    };
    Some(span)
}

fn inside(t: f64, w: [f64; 2]) -> bool {
    t >= w[0] - 1e-9 && t <= w[1] + 1e-9
}

fn max_over(t: &[f64], y: impl Iterator<Item = f64>, w: [f64; 2]) -> f64 {
    t.iter()
        .zip(y)
        .filter(|(t, _)| inside(**t, w))
        .fold(0.0f64, |m, (_, v)| m.max(v))
}

/// The reference y_r(t) interpolated linearly between the samples.
fn reference_at(t: f64, period: f64, yr: &[f64]) -> f64 {
    let x = t / period;
    let k = (x.floor().max(0.0) as usize).min(yr.len().saturating_sub(1));
    let next = yr.get(k + 1).copied().unwrap_or(yr[k]);
    yr[k] + (x - k as f64) * (next - yr[k])
}

fn period_stats(t: &[f64], y: &[f64], fin_period: f64, w: [f64; 2]) -> Vec<[f64; 3]> {
    crate::trace::period_stats(t, y, fin_period, w[0], w[1])
}

/// The figure `metric` of a case over `w`; +∞ for a heading that never settles.
fn measure(e: &Evidence, metric: Metric, w: Option<[f64; 2]>) -> Option<f64> {
    let c = e.case;
    let zeros = &c.design.zeros;
    match metric {
        NearestZero { target } => {
            return zeros
                .iter()
                .min_by(|a, b| {
                    let da = (a.re - target).hypot(a.im);
                    let db = (b.re - target).hypot(b.im);
                    da.total_cmp(&db)
                })
                .map(|z| z.re);
        }
        MaxZeroModulus => return zeros.iter().map(|z| z.modulus).reduce(f64::max),
        MinZeroModulus => return zeros.iter().map(|z| z.modulus).reduce(f64::min),
        KeptZeroModulus => {
            return c
                .design
                .inverse
                .kept_zeros
                .iter()
                .map(|z| z.re.hypot(z.im))
                .reduce(f64::max);
        }
        PhaseMargin => return c.loop_margins().and_then(|m| m.phase_margin_deg),
        DiskMargin => return c.loop_margins().map(|m| m.disk_margin),
        SensitivityPeak => return c.loop_margins().map(|m| m.sensitivity_peak),
        _ => {}
    }
    let r = e.response?;
    let w = w?;
    let deg = f64::to_degrees;
    let s = &r.samples;
    let sign = e.setpoint.map(|sp| if sp >= 0.0 { 1.0 } else { -1.0 });
    let fin_period = r.period / c.spec.n_s as f64;
    let value = match metric {
        SettlingTime => c
            .metrics
            .as_ref()?
            .step
            .as_ref()
            .map(|s| s.settling_time.unwrap_or(f64::INFINITY))?,
        MaxBias => deg(max_over(&r.t, r.beta.iter().map(|b| b.abs()), w)),
        Ripple => deg(crate::sim::step::peak_to_peak(
            &r.t[..r.t.iter().rposition(|t| *t <= w[1] + 1e-9)? + 1],
            &r.psi,
            w[0],
        )),
        SampleSetpointError => {
            let sp = e.setpoint?;
            deg(max_over(&s.t, s.psi.iter().map(|p| (p - sp).abs()), w))
        }
        WrongWay => {
            let sign = sign?;
            deg(max_over(&r.t, r.psi.iter().map(|p| -sign * p), w).max(0.0))
        }
        FirstSampleHeading => deg(sign? * s.psi.get(1)?),
        FirstBiasEffect => deg(sign? * c.design.discrete.b[2] * s.beta.get(1)?),
        Intersample => {
            let mut worst = 0.0f64;
            for (&t, &psi) in r.t.iter().zip(&r.psi) {
                if !inside(t, w) {
                    continue;
                }
                let x = t / r.period;
                let k = (x.floor() as usize).min(s.psi.len().saturating_sub(1));
                let next = s.psi.get(k + 1).copied().unwrap_or(s.psi[k]);
                worst = worst.max((psi - (s.psi[k] + (x - k as f64) * (next - s.psi[k]))).abs());
            }
            deg(worst)
        }
        IntersampleMeanOffset => {
            let sp = e.setpoint?;
            let stats = period_stats(&r.t, &r.psi, fin_period, w);
            if stats.is_empty() {
                return None;
            }
            let mean = stats.iter().map(|p| p[0]).sum::<f64>() / stats.len() as f64;
            deg((mean - sp).abs())
        }
        FinForce => max_over(&r.t, r.f_y.iter().map(|f| f.abs() / 2.0), w),
        FinMoment => max_over(
            &r.t,
            r.m_z
                .iter()
                .zip(&r.f_y)
                .map(|(m, f)| (m / 2.0 - c.spec.d_cg * f / 2.0).abs()),
            w,
        ),
        SampleTrackingError => {
            let (ya, yr) = (s.y_a.as_ref()?, s.y_r.as_ref()?);
            deg(max_over(
                &s.t,
                ya.iter().zip(yr).map(|(a, r)| (a - r).abs()),
                w,
            ))
        }
        HeadingTrackingError => {
            let yr = s.y_r.as_ref()?;
            deg(max_over(
                &r.t,
                r.t.iter()
                    .zip(&r.psi)
                    .map(|(t, p)| (p - reference_at(*t, r.period, yr)).abs()),
                w,
            ))
        }
        ModifiedOutputGap => {
            let ya = r.y_a.as_ref()?;
            deg(max_over(
                &r.t,
                r.psi.iter().zip(ya).map(|(p, a)| (p - a).abs()),
                w,
            ))
        }
        TrackingErrorShare => {
            let run = window_span(Window::Run, *r.t.last()?, r.period, e.omega_r)?;
            let part = measure(e, HeadingTrackingError, Some(w))?;
            let all = measure(e, HeadingTrackingError, Some(run))?;
            if all > 0.0 { part / all } else { 0.0 }
        }
        SwaySinusoidR2 | YawRateSinusoidR2 => {
            let y = if metric == SwaySinusoidR2 { &r.v } else { &r.r };
            let (t, m): (Vec<f64>, Vec<f64>) =
                period_means(&r.t, y, fin_period, w).into_iter().unzip();
            metrics::sinusoid_fit_r2(&t, &m, e.omega_r, w[0])
        }
        KeptZeroModeShare => {
            let kept = c
                .design
                .inverse
                .kept_zeros
                .iter()
                .filter(|z| z.im == 0.0)
                .map(|z| z.re)
                .max_by(|a, b| a.abs().total_cmp(&b.abs()))?;
            let beta: Vec<(f64, f64)> =
                s.t.iter()
                    .zip(&s.beta)
                    .enumerate()
                    .filter(|(k, (t, _))| *k >= 1 && inside(**t, w))
                    .map(|(k, (_, b))| (k as f64, *b))
                    .collect();
            mode_share(&beta, kept)?
        }
        PeriodVariation { signal } => {
            let y = match signal {
                Signal::Force => &r.f_y,
                Signal::Moment => &r.m_z,
            };
            let stats = period_stats(&r.t, y, fin_period, w);
            let first = stats.first()?;
            let ptp = stats.iter().map(|p| p[2] - p[1]).sum::<f64>() / stats.len() as f64;
            let change = stats.iter().fold(0.0f64, |m, p| {
                m.max((p[0] - first[0]).abs())
                    .max((p[1] - first[1]).abs())
                    .max((p[2] - first[2]).abs())
            });
            if ptp > 0.0 { change / ptp } else { 0.0 }
        }
        NearestZero { .. }
        | MaxZeroModulus
        | MinZeroModulus
        | KeptZeroModulus
        | PhaseMargin
        | DiskMargin
        | SensitivityPeak => {
            unreachable!("design metrics return above")
        }
    };
    Some(value)
}

/// The mean of `y` over each whole fin period inside `w`, at the period's middle.
fn period_means(t: &[f64], y: &[f64], fin_period: f64, w: [f64; 2]) -> Vec<(f64, f64)> {
    let periods = ((w[1] - w[0]) / fin_period + 1e-9).floor() as usize;
    let mut sums = vec![(0.0f64, 0usize); periods];
    for (&t, &v) in t.iter().zip(y) {
        let x = (t - w[0]) / fin_period;
        if x < -1e-9 {
            continue;
        }
        let j = (x + 1e-9).floor() as usize;
        // A period's last point is the next one's first: each point counts once.
        if let Some(s) = sums.get_mut(j) {
            s.0 += v;
            s.1 += 1;
        }
    }
    sums.iter()
        .enumerate()
        .filter(|(_, s)| s.1 > 1)
        .map(|(j, s)| (w[0] + (j as f64 + 0.5) * fin_period, s.0 / s.1 as f64))
        .collect()
}

/// 1 − SS(trend + mode)/SS(trend) for `points` (k, β\[k\]), the trend a quadratic in k and the
/// mode z^k; `None` with fewer than five points or a trend that fits exactly.
fn mode_share(points: &[(f64, f64)], z: f64) -> Option<f64> {
    use nalgebra::{DMatrix, DVector};
    if points.len() < 5 {
        return None;
    }
    let k0 = points[0].0;
    let residual = |with_mode: bool| -> Option<f64> {
        let cols = if with_mode { 4 } else { 3 };
        let a = DMatrix::from_fn(points.len(), cols, |i, j| {
            let k = points[i].0 - k0;
            match j {
                0 => 1.0,
                1 => k,
                2 => k * k,
                _ => z.powi(k as i32),
            }
        });
        let y = DVector::from_iterator(points.len(), points.iter().map(|p| p.1));
        let x = a.clone().svd(true, true).solve(&y, 1e-12).ok()?;
        Some((&a * x - y).norm_squared())
    };
    let trend = residual(false)?;
    let full = residual(true)?;
    (trend > 0.0).then(|| (1.0 - full / trend).clamp(0.0, 1.0))
}

/// Judges the claims of [`CLAIMS`] whose cases were all simulated; the rows left out are
/// those needing a case the study does not have (their number is [`left_out`]).
pub fn evaluate(cases: &[Evidence]) -> Vec<ClaimResult> {
    CLAIMS
        .iter()
        .map(|c| judge(c, cases))
        .filter(|r| r.evaluated)
        .collect()
}

/// How many rows of [`CLAIMS`] need a case missing from `cases`.
pub fn left_out(cases: &[Evidence]) -> usize {
    CLAIMS.iter().filter(|c| !judge(c, cases).evaluated).count()
}

fn span_of(e: &Evidence, w: Window) -> Option<[f64; 2]> {
    let r = e.response?;
    window_span(w, *r.t.last()?, r.period, e.omega_r)
}

fn judge(c: &Claim, cases: &[Evidence]) -> ClaimResult {
    let (value, operands, spans, evaluated) = match c.quantity {
        Quantity::Value {
            metric,
            window,
            case,
        } => {
            let e = find(cases, case);
            let span = e.and_then(|e| span_of(e, window));
            let v = e.and_then(|e| measure(e, metric, span));
            (v, Vec::new(), span.into_iter().collect(), e.is_some())
        }
        Quantity::Ratio {
            metric,
            window,
            case,
            against,
        } => {
            let (ea, eb) = (find(cases, case), find(cases, against));
            let (sa, sb) = (
                ea.and_then(|e| span_of(e, window)),
                eb.and_then(|e| span_of(e, window)),
            );
            let a = ea.and_then(|e| measure(e, metric, sa));
            let b = eb.and_then(|e| measure(e, metric, sb));
            let v = a.zip(b).map(|(a, b)| {
                if a == b {
                    // Equal values, ∞/∞ (neither settles) included.
                    1.0
                } else {
                    a / b
                }
            });
            let finite = |x: Option<f64>| x.filter(|v| v.is_finite());
            (
                v,
                vec![finite(a), finite(b)],
                sa.into_iter().chain(sb).collect(),
                ea.is_some() && eb.is_some(),
            )
        }
    };
    let (bound, target, margin) = match c.test {
        Test::Printed { value: p, decimals } => {
            let tol = 0.5 * 10f64.powi(-(decimals as i32));
            (tol, Some(p), value.map(|v| tol - (v - p).abs()))
        }
        Test::Below { bound } => (bound, None, value.map(|v| bound - v)),
        Test::Above { bound } => (bound, None, value.map(|v| v - bound)),
        Test::Larger => (1.0 + COMPARE, None, value.map(|v| v - (1.0 + COMPARE))),
        Test::Smaller => (1.0 - COMPARE, None, value.map(|v| (1.0 - COMPARE) - v)),
        Test::Similar => (SIMILAR, None, value.map(|v| SIMILAR - (v - 1.0).abs())),
    };
    // A margin of +∞ (a value of ∞ against a finite bound) holds only for tests it passes.
    let margin = margin.filter(|m| !m.is_nan());
    let holds = evaluated && margin.is_some_and(|m| m >= 0.0 && !(m == 0.0 && is_strict(c.test)));
    let scale = close_scale(c);
    let close = evaluated
        && scale.is_finite()
        && margin.is_some_and(|m| m.is_finite() && m.abs() <= CLOSE * scale);
    let primary = match c.quantity {
        Quantity::Value { case, .. } | Quantity::Ratio { case, .. } => case,
    };
    let evidence = find(cases, primary);
    let fin_data = fin_data_excess(c, evidence);
    let cause = if !evaluated || holds {
        None
    } else if fin_data.is_some() {
        Some(Cause::FinData)
    } else {
        match c.cause {
            Some(Cause::NearUnreachable)
                if !evidence.is_some_and(|e| {
                    e.case
                        .flags
                        .iter()
                        .any(|f| matches!(f, super::Flag::NearUnreachable { .. }))
                }) =>
            {
                None
            }
            other => other,
        }
    };
    let mut note = match c.derived_note {
        Some(DerivedNote::KeptZeroDynamics) => evidence
            .and_then(|e| kept_zero_note(e, holds))
            .unwrap_or_default(),
        Some(DerivedNote::SwitchingTradeOff) => {
            let base = c.note.to_string();
            match switching_note(c, cases) {
                Some(extra) => format!("{base} {extra}"),
                None => base,
            }
        }
        None => c.note.to_string(),
    };
    if let Some(text) = fin_data {
        note = if note.is_empty() {
            text
        } else {
            format!("{note} {text}")
        };
    }
    ClaimResult {
        id: c.id.to_string(),
        case: c.case.to_string(),
        statement: c.statement.to_string(),
        aspect: c.aspect.to_string(),
        kind: c.kind,
        quantity: c.quantity,
        test: c.test,
        window_s: spans,
        measured: value.filter(|v| v.is_finite()),
        operands,
        bound,
        target,
        margin: margin.filter(|m| m.is_finite()),
        holds,
        evaluated,
        close,
        note,
        cause,
    }
}

/// The scale a row's margin is measured against to call it close: |bound| for a bound on an
/// unbounded quantity; the distance from the bound to the quantity's cap for one that cannot
/// pass it (an R² or a share, at most 1); 1 for a ratio; for a printed value, a quarter of a
/// unit of its last digit divided by [`CLOSE`] (close: within a quarter of a unit of the
/// rounding edge, on either side of it).
pub fn close_scale(c: &Claim) -> f64 {
    let metric = match c.quantity {
        Quantity::Value { metric, .. } | Quantity::Ratio { metric, .. } => metric,
    };
    let cap = match metric {
        SwaySinusoidR2 | YawRateSinusoidR2 | KeptZeroModeShare | TrackingErrorShare => Some(1.0),
        _ => None,
    };
    match c.test {
        Test::Printed { decimals, .. } => 0.25 * 10f64.powi(-(decimals as i32)) / CLOSE,
        Test::Above { bound } | Test::Below { bound } => match cap {
            Some(cap) if matches!(c.test, Test::Above { .. }) => (cap - bound).abs(),
            _ if bound != 0.0 => bound.abs(),
            // A sign test has no scale: nothing is close to zero but zero.
            _ => f64::INFINITY,
        },
        Test::Larger | Test::Smaller | Test::Similar => 1.0,
    }
}

/// For a failing force or moment bound whose β = 0 fin data alone exceed it, the note that
/// says so.
fn fin_data_excess(c: &Claim, e: Option<&Evidence>) -> Option<String> {
    let (metric, bound) = match (c.quantity, c.test) {
        (Quantity::Value { metric, .. }, Test::Below { bound }) => (metric, bound),
        _ => return None,
    };
    let e = e?;
    let (value, unit, what) = match metric {
        FinForce => (e.zero_bias_fin[0], "N", "force"),
        FinMoment => (e.zero_bias_fin[1], "N·m", "moment"),
        _ => return None,
    };
    (value >= bound).then(|| {
        format!(
            "Fails on the fin data alone: with β = 0 one fin's {what} already peaks at {value:.prec$} {unit} at {} Hz, which no controller can change.",
            e.case.spec.freq,
            prec = if unit == "N" { 1 } else { 3 },
        )
    })
}

/// What the faster switching of a [`DerivedNote::SwitchingTradeOff`] row costs in bias, from
/// its two cases.
fn switching_note(c: &Claim, cases: &[Evidence]) -> Option<String> {
    let (case, against) = match c.quantity {
        Quantity::Ratio { case, against, .. } => (case, against),
        Quantity::Value { .. } => return None,
    };
    let bias = |k: CaseKey| {
        let e = find(cases, k)?;
        let w = span_of(e, Window::Run)?;
        measure(e, MaxBias, Some(w))
    };
    let (fast, paper) = (bias(case)?, bias(against)?);
    (fast > paper * (1.0 + COMPARE)).then(|| {
        format!(
            "What switching every {} fin periods costs is bias: max |β| {fast:.2}° against {paper:.2}° at n_s = {}.",
            case.n_s, against.n_s
        )
    })
}

/// The note of [`DerivedNote::KeptZeroDynamics`] for an inverse case, from its design: `None`
/// when the case has no inverse design with a kept and a removed zero.
fn kept_zero_note(e: &Evidence, holds: bool) -> Option<String> {
    let d = &e.case.design;
    let kept = d.inverse.kept_zeros.iter().find(|z| z.im == 0.0)?.re;
    let removed = d.inverse.removed_zeros.iter().find(|z| z.im == 0.0)?.re;
    let t = e.case.sample_period_s;
    let decay = if kept.abs() > 0.0 && kept.abs() < 1.0 {
        format!(
            " would decay as {:.2}^k, to 1 % in {:.1} s",
            kept.abs(),
            t * 0.01f64.ln() / kept.abs().ln()
        )
    } else {
        " would not decay".to_string()
    };
    let persists = if holds {
        ""
    } else {
        "; the error persists to the end of the run"
    };
    let pole = d
        .poles
        .iter()
        .filter(|p| p.im == 0.0 && p.re.abs() > 1.0)
        .map(|p| p.re)
        .min_by(|a, b| (a - removed).abs().total_cmp(&(b - removed).abs()));
    let near_pole = pole.map_or(String::new(), |p| {
        format!(
            ", which lies {:.2} from the unstable open-loop pole at {p:.4}",
            (removed - p).abs()
        )
    });
    let unreachable = d.stabilizability.map_or(String::new(), |s| {
        format!(
            " (the design point is {:.1} cm from where the unstable mode becomes unreachable)",
            100.0 * s.distance_m.abs()
        )
    });
    let note = format!(
        "A transient of the kept zero at {kept:.4}{decay}{persists}. It is the gap between the \
         heading and the modified output, (C − C_a)x, that follows the reference itself: the \
         price of removing the zero at {removed:.4}{near_pole}{unreachable}."
    );
    // The only hyphens are the numbers' signs.
    Some(note.replace('-', "−"))
}

fn is_strict(t: Test) -> bool {
    !matches!(t, Test::Printed { .. } | Test::Similar)
}
