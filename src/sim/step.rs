//! The heading set-point step: what is simulated ([`StepSpec`]) and what is measured
//! ([`StepFigures`]), one definition for every command and study.
//!
//! Every figure is judged on the intersample heading ψ(t) at the output points of the hybrid
//! simulation, t_i = i·h with h = T_f / points_per_period, from x(0) = 0 to the end of the
//! horizon t_end (the horizon rounded up to whole samples).
//!
//! **Settling.** Let t_e be the earliest output time from which |ψ(t) − ψ*| ≤ band·|ψ*| at
//! every output point up to t_end. The step is *settled within the horizon*, with settling
//! time t_e, only if both
//!
//! 1. t_end − t_e ≥ w, where w is the ripple window (clipped to the run): the heading has
//!    stayed in the band over at least the whole window on which the steady-state ripple is
//!    measured, and
//! 2. the periodic steady state at ψ* ([`SteadyState`]: constant bias, samples at ψ*, the
//!    orbit every loop with integral action converges to) lies in the band, so the heading
//!    stays there after the horizon too.
//!
//! Otherwise it is *not settled*: no settling time (`settling_time: null`,
//! `settled: false`), never a time that tracks the end of the horizon. A heading whose
//! steady oscillation between samples leaves the band, or that is in the band at the end of
//! the run only because a slow transient offsets that oscillation, is not settled however
//! long the run.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_positive};
use crate::sim::heading::{HeadingRows, SteadyState};
use crate::sim::{Controller, HybridPlant, Layout, Point, PointSink, Samples, TimeResponse};

/// Default settling band, a fraction of |ψ*| (±2 %).
pub const DEFAULT_BAND: f64 = 0.02;
/// Default ripple window at the end of the horizon \[s\].
pub const DEFAULT_RIPPLE_WINDOW: f64 = 5.0;

/// A heading set-point step: set point, settling band, ripple window, horizon and resolution.
///
/// Defaults (`serde(default)`): ψ* = 15°, band 0.02 (±2 % of |ψ*|), ripple window 5 s,
/// horizon 30 s, 20 output points per fin period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct StepSpec {
    /// Heading set point ψ* \[deg\].
    pub setpoint_deg: f64,
    /// Settling band, a fraction of |ψ*| (0.02 is ±2 %).
    pub band: f64,
    /// Window at the end of the horizon \[s\]: the steady-state ripple and the terminal sample
    /// error are measured over it, and a settled heading stays in the band over all of it.
    pub ripple_window: f64,
    /// Simulated time \[s\], rounded up to whole samples T* (`duration`, its name in Monte
    /// Carlo shard files and robustness study files written before, is read as the same field).
    #[serde(alias = "duration")]
    pub horizon: f64,
    /// Output points per fin period (≥ 1).
    pub points_per_period: usize,
}

impl Default for StepSpec {
    fn default() -> Self {
        StepSpec {
            setpoint_deg: 15.0,
            band: DEFAULT_BAND,
            ripple_window: DEFAULT_RIPPLE_WINDOW,
            horizon: 30.0,
            points_per_period: 20,
        }
    }
}

impl StepSpec {
    /// A validated step with the default band and ripple window.
    pub fn new(setpoint_deg: f64, horizon: f64, points_per_period: usize) -> Result<Self> {
        let spec = StepSpec {
            setpoint_deg,
            horizon,
            points_per_period,
            ..StepSpec::default()
        };
        spec.validate("")?;
        Ok(spec)
    }

    /// Checks the values; `prefix` names the fields in messages (e.g. `sweep`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let field = |name: &str| field_path(prefix, name);
        crate::sizing::heading_deg(&field("setpoint_deg"), self.setpoint_deg)?;
        check_positive(&field("band"), self.band)?;
        if self.band >= 1.0 {
            return Err(Error::invalid(field("band"), self.band, "must be below 1"));
        }
        check_positive(&field("ripple_window"), self.ripple_window)?;
        check_positive(&field("horizon"), self.horizon)?;
        if self.points_per_period == 0 {
            return Err(Error::invalid(
                field("points_per_period"),
                0,
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// [`StepSpec::validate`] for a step run once per sample of a Monte Carlo or per
    /// candidate (`prefix` names the fields): also a non-zero set point (the band is
    /// relative to it), at most 1000 points per fin period, and at most
    /// [`crate::sizing::MAX_SAMPLE_STEP_POINTS`] output points per step at fin frequency
    /// `freq`.
    pub fn validate_per_sample(&self, prefix: &str, freq: f64) -> Result<()> {
        let field = |name: &str| field_path(prefix, name);
        self.validate(prefix)?;
        if self.setpoint_deg == 0.0 {
            return Err(Error::invalid(
                field("setpoint_deg"),
                0,
                "must not be zero (the settling band is relative to it)",
            ));
        }
        if self.points_per_period > 1000 {
            return Err(Error::invalid(
                field("points_per_period"),
                self.points_per_period,
                "must be 1 to 1000",
            ));
        }
        let points = self.output_points(freq);
        let limit = crate::sizing::MAX_SAMPLE_STEP_POINTS;
        if points > limit {
            return Err(Error::invalid(
                field("horizon"),
                self.horizon,
                format!(
                    "duration × freq × points_per_period is {points:.3e} points per step, over the limit of {limit:.0e} (the step runs once per sample)"
                ),
            ));
        }
        Ok(())
    }

    /// Output points of the step at fin frequency `freq`: horizon × f × points per period.
    pub fn output_points(&self, freq: f64) -> f64 {
        self.horizon * freq * self.points_per_period as f64
    }

    /// ψ* \[rad\].
    pub fn setpoint(&self) -> f64 {
        self.setpoint_deg.to_radians()
    }

    /// Half-width of the settling band, band·|ψ*| \[rad\].
    pub fn tolerance(&self) -> f64 {
        self.band * self.setpoint().abs()
    }

    /// The latest entry time into the band that counts as settled for a run ending at
    /// `t_end`: t_end − min(ripple window, t_end).
    pub fn latest_settling(&self, t_end: f64) -> f64 {
        t_end - self.ripple_window.min(t_end)
    }

    /// The settling rule of this module: `entry` is the earliest time from which the heading
    /// stays in the band to `t_end` (`None` when the last point is outside); it is a settling
    /// time only if it leaves at least the ripple window before `t_end` and the periodic
    /// steady state at ψ* lies in the band (`None`: there is none).
    pub fn settling_time(
        &self,
        entry: Option<f64>,
        t_end: f64,
        steady: Option<&SteadyState>,
    ) -> Option<f64> {
        let holds = steady.is_some_and(|s| s.deviation <= self.tolerance());
        entry.filter(|&t| holds && t <= self.latest_settling(t_end))
    }

    /// Simulates the step under `controller` from x(0) = 0 and measures it.
    pub fn run(
        &self,
        plant: &HybridPlant,
        controller: &mut dyn Controller,
    ) -> Result<(StepFigures, TimeResponse)> {
        let resp = plant.simulate(controller, self.horizon)?;
        Ok((self.measure(plant, &resp), resp))
    }

    /// Measures a step response simulated on `plant`.
    pub fn measure(&self, plant: &HybridPlant, resp: &TimeResponse) -> StepFigures {
        let mut meter = self.meter(plant);
        resp.replay(&mut meter);
        meter.finish(&resp.samples)
    }

    /// The streaming form of [`StepSpec::measure`]: feed it the points of a run on `plant`
    /// (as a [`PointSink`]) and [`StepMeter::finish`] it with the run's samples.
    pub fn meter(&self, plant: &HybridPlant) -> StepMeter {
        let rows = HeadingRows::new(plant);
        let mut scratch = vec![0.0; rows.len()];
        let steady = SteadyState::new(&rows, &plant.sample_map(), self.setpoint(), &mut scratch);
        let setpoint = self.setpoint();
        StepMeter {
            spec: *self,
            setpoint,
            sign: if setpoint >= 0.0 { 1.0 } else { -1.0 },
            tolerance: self.tolerance(),
            steady,
            t_from: 0.0,
            wrong_way: 0.0,
            overshoot: 0.0,
            entry: None,
            ripple: (f64::INFINITY, f64::NEG_INFINITY),
            max_bias: 0.0,
            intersample: LineDeviation::new(0.0),
            t_end: 0.0,
        }
    }
}

/// The figures of a step measured point by point ([`StepSpec::meter`]), so that a run of any
/// length is measured without being held: the same numbers as [`StepSpec::measure`].
#[derive(Debug, Clone)]
pub struct StepMeter {
    spec: StepSpec,
    /// ψ* \[rad\], its sign and the band's half-width, fixed for the run.
    setpoint: f64,
    sign: f64,
    tolerance: f64,
    steady: Option<SteadyState>,
    t_end: f64,
    t_from: f64,
    wrong_way: f64,
    overshoot: f64,
    entry: Option<f64>,
    ripple: (f64, f64),
    max_bias: f64,
    intersample: LineDeviation,
}

impl PointSink for StepMeter {
    fn start(&mut self, layout: &Layout) {
        self.t_end = layout.t_end;
        self.t_from = layout.t_end - self.spec.ripple_window;
        self.intersample = LineDeviation::new(layout.period);
    }

    fn point(&mut self, p: &Point, samples: &Samples) {
        let (setpoint, sign) = (self.setpoint, self.sign);
        let psi = p.x[2];
        self.wrong_way = self.wrong_way.max(-sign * psi);
        self.overshoot = self.overshoot.max(sign * (psi - setpoint));
        if (psi - setpoint).abs() > self.tolerance {
            self.entry = None;
        } else if self.entry.is_none() {
            self.entry = Some(p.t);
        }
        if p.t >= self.t_from {
            self.ripple = (self.ripple.0.min(psi), self.ripple.1.max(psi));
        }
        self.max_bias = self.max_bias.max(p.beta_command.unwrap_or(p.beta).abs());
        self.intersample.point(p.t, psi, &samples.psi);
    }
}

impl StepMeter {
    /// The figures of the run whose points were fed, from its `samples`.
    pub fn finish(mut self, samples: &Samples) -> StepFigures {
        let setpoint = self.setpoint;
        let terminal_sample_error = samples
            .t
            .iter()
            .zip(&samples.psi)
            .filter(|(t, _)| **t >= self.t_from)
            .fold(0.0f64, |m, (_, p)| m.max((p - setpoint).abs()));
        let steady = self.steady.take();
        let settling_time = self
            .spec
            .settling_time(self.entry, self.t_end, steady.as_ref());
        let (lo, hi) = self.ripple;
        StepFigures {
            settled: settling_time.is_some(),
            settling_time,
            max_abs_bias_deg: self.max_bias.to_degrees(),
            wrong_way_deg: self.wrong_way.to_degrees(),
            overshoot_deg: self.overshoot.to_degrees(),
            ripple_deg: if hi >= lo { hi - lo } else { 0.0 }.to_degrees(),
            intersample_deg: self.intersample.finish(&samples.psi).to_degrees(),
            terminal_sample_error_deg: terminal_sample_error.to_degrees(),
            first_sample_deg: samples.psi.get(1).copied().unwrap_or(0.0).to_degrees(),
            steady_state_deviation_deg: steady.map(|s| s.deviation.to_degrees()),
        }
    }
}

/// Largest |y(t) − ℓ(t)| over a stream of points (t, y), where ℓ interpolates a sampled
/// series (ℓ(kT*) = series\[k\]) linearly and holds its last value: the intersample
/// oscillation of ψ about its samples, or the heading's distance from a sampled reference.
/// A point waits until the sample after its interval has arrived (at most one interval of
/// points is held).
#[derive(Debug, Clone, Default)]
pub(crate) struct LineDeviation {
    period: f64,
    pending: std::collections::VecDeque<(f64, f64)>,
    worst: f64,
}

impl LineDeviation {
    /// A measure over samples spaced `period` apart.
    pub fn new(period: f64) -> Self {
        LineDeviation {
            period,
            pending: Default::default(),
            worst: 0.0,
        }
    }

    /// Adds the point (t, y); `series` holds the samples so far.
    pub fn point(&mut self, t: f64, y: f64, series: &[f64]) {
        self.pending.push_back((t, y));
        while let Some(&(t, y)) = self.pending.front() {
            let x = t / self.period;
            if (x.floor() as usize) + 1 >= series.len() {
                break;
            }
            self.deviation(x, y, series);
            self.pending.pop_front();
        }
    }

    /// The largest deviation, once `series` is complete.
    pub fn finish(mut self, series: &[f64]) -> f64 {
        while let Some((t, y)) = self.pending.pop_front() {
            self.deviation(t / self.period, y, series);
        }
        self.worst
    }

    fn deviation(&mut self, x: f64, y: f64, series: &[f64]) {
        if series.is_empty() {
            return;
        }
        let k = (x.floor() as usize).min(series.len() - 1);
        let next = series.get(k + 1).copied().unwrap_or(series[k]);
        let line = series[k] + (x - k as f64) * (next - series[k]);
        self.worst = self.worst.max((y - line).abs());
    }
}

/// The figures of one set-point step, judged on the intersample heading (degrees and
/// seconds, as stored and reported).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StepFigures {
    /// Whether the heading settled within the horizon (see the module docs).
    pub settled: bool,
    /// Settling time into the band \[s\]; `None` when not settled within the horizon.
    pub settling_time: Option<f64>,
    /// Largest |β| \[deg\], the controller's choice at the final sample included (the
    /// commanded bias β_c with a servo lag; the lagged fin bias stays within it).
    pub max_abs_bias_deg: f64,
    /// Largest heading excursion opposite to ψ* \[deg\] (0 if none).
    pub wrong_way_deg: f64,
    /// Largest heading beyond ψ* \[deg\] (0 if none).
    pub overshoot_deg: f64,
    /// Peak-to-peak heading over the ripple window \[deg\]: the steady-state ripple.
    pub ripple_deg: f64,
    /// Largest distance of the intersample heading from the straight line through the
    /// samples over the whole run \[deg\]: the oscillation between switches.
    pub intersample_deg: f64,
    /// Largest |ψ\[k\] − ψ*| over the samples in the ripple window \[deg\].
    pub terminal_sample_error_deg: f64,
    /// First-sample heading ψ\[1\] \[deg\], set by the zero-bias fin forcing alone.
    pub first_sample_deg: f64,
    /// Largest |ψ̂ − ψ*| of the periodic steady state at ψ* \[deg\]: how far the heading
    /// swings between samples once the transient is gone; above band·|ψ*| it never settles.
    /// `None` when no constant bias holds ψ*.
    pub steady_state_deviation_deg: Option<f64>,
}

/// Earliest time from which |y − target| ≤ tol holds to the end; `None` if the last value
/// is outside. This is the entry into the band, not yet a settling time (see
/// [`StepSpec::settling_time`]).
pub fn band_entry(t: &[f64], y: &[f64], target: f64, tol: f64) -> Option<f64> {
    let last_out = y.iter().rposition(|v| (v - target).abs() > tol);
    match last_out {
        None => t.first().copied(),
        Some(i) if i + 1 < t.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

/// Peak-to-peak of y over t ≥ t_from.
pub fn peak_to_peak(t: &[f64], y: &[f64], t_from: f64) -> f64 {
    let (lo, hi) = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= t_from)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, &v)| {
            (lo.min(v), hi.max(v))
        });
    if hi >= lo { hi - lo } else { 0.0 }
}

/// Largest |ψ(t) − ψ_lin(t)| for t ≥ `t_from`, where ψ_lin interpolates the sampled headings
/// linearly: the size of the intersample oscillation \[rad\].
pub fn intersample_deviation(resp: &TimeResponse, t_from: f64) -> f64 {
    let psi = &resp.samples.psi;
    let mut d = LineDeviation::new(resp.period);
    for (&t, &y) in resp.t.iter().zip(&resp.psi) {
        if t >= t_from - 1e-12 {
            d.point(t, y, psi);
        }
    }
    d.finish(psi)
}

/// `prefix.name`, or `name` without a prefix: the path of a field in messages.
pub(crate) fn field_path(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}
