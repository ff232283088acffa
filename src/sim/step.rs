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

use crate::error::{Error, Result, check_finite, check_positive};
use crate::sim::affine::{HeadingRows, SteadyState};
use crate::sim::{Controller, HybridPlant, TimeResponse};

/// Default settling band, a fraction of |ψ*| (±2 %).
pub const DEFAULT_BAND: f64 = 0.02;
/// Default ripple window at the end of the horizon \[s\].
pub const DEFAULT_RIPPLE_WINDOW: f64 = 5.0;

/// A heading set-point step: set point, settling band, ripple window, horizon and resolution.
///
/// Defaults (`serde(default)`): ψ* = 15°, band 0.02 (±2 % of |ψ*|), ripple window 5 s,
/// horizon 30 s, 20 output points per fin period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepSpec {
    /// Heading set point ψ* \[deg\].
    pub setpoint_deg: f64,
    /// Settling band, a fraction of |ψ*| (0.02 is ±2 %).
    pub band: f64,
    /// Window at the end of the horizon \[s\]: the steady-state ripple and the terminal sample
    /// error are measured over it, and a settled heading stays in the band over all of it.
    pub ripple_window: f64,
    /// Simulated time \[s\], rounded up to whole samples T*.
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
        check_finite(&field("setpoint_deg"), self.setpoint_deg)?;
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
        let rows = HeadingRows::new(plant);
        let mut scratch = vec![0.0; rows.len()];
        let steady = SteadyState::new(&rows, &plant.sample_map(), self.setpoint(), &mut scratch);
        let setpoint = self.setpoint();
        let tol = self.tolerance();
        let sign = if setpoint >= 0.0 { 1.0 } else { -1.0 };
        let wrong_way = resp.psi.iter().fold(0.0f64, |m, &p| m.max(-sign * p));
        let overshoot = resp
            .psi
            .iter()
            .fold(0.0f64, |m, &p| m.max(sign * (p - setpoint)));
        let t_end = resp.t.last().copied().unwrap_or(0.0);
        let t_from = t_end - self.ripple_window;
        let s = &resp.samples;
        let terminal_sample_error =
            s.t.iter()
                .zip(&s.psi)
                .filter(|(t, _)| **t >= t_from)
                .fold(0.0f64, |m, (_, p)| m.max((p - setpoint).abs()));
        let entry = band_entry(&resp.t, &resp.psi, setpoint, tol);
        let settling_time = self.settling_time(entry, t_end, steady.as_ref());
        StepFigures {
            settled: settling_time.is_some(),
            settling_time,
            max_abs_bias_deg: max_abs(resp.beta_command.as_ref().unwrap_or(&resp.beta))
                .to_degrees(),
            wrong_way_deg: wrong_way.to_degrees(),
            overshoot_deg: overshoot.to_degrees(),
            ripple_deg: peak_to_peak(&resp.t, &resp.psi, t_from).to_degrees(),
            intersample_deg: intersample_deviation(resp, 0.0).to_degrees(),
            terminal_sample_error_deg: terminal_sample_error.to_degrees(),
            first_sample_deg: s.psi.get(1).copied().unwrap_or(0.0).to_degrees(),
            steady_state_deviation_deg: steady.map(|s| s.deviation.to_degrees()),
        }
    }
}

/// The figures of one set-point step, judged on the intersample heading (degrees and
/// seconds, as stored and reported).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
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
    let s = &resp.samples;
    let mut worst = 0.0f64;
    for (&t, &psi) in resp.t.iter().zip(&resp.psi) {
        if t < t_from - 1e-12 {
            continue;
        }
        let x = t / resp.period;
        let k = (x.floor() as usize).min(s.psi.len().saturating_sub(1));
        let next = s.psi.get(k + 1).copied().unwrap_or(s.psi[k]);
        let lin = s.psi[k] + (x - k as f64) * (next - s.psi[k]);
        worst = worst.max((psi - lin).abs());
    }
    worst
}

/// `prefix.name`, or `name` without a prefix: the path of a field in messages.
pub(crate) fn field_path(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}
