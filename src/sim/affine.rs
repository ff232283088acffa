//! The fast sampled-loop evaluator: the set-point step of an LQR loop without the hybrid
//! simulation's per-point propagation, with the same figures at the same output points.
//!
//! T* is a whole number of fin periods, so the heading at output point j of every sample
//! interval is one affine map of the sample state and the held bias (see
//! [`HybridPlant::interval_maps`]):
//!
//! ψ(kT* + j h) = m_j·x\[k\] + γ_j + η_j β_k,  j = 0, …, n_s·points_per_period − 1.
//!
//! The sampled closed loop x_a\[k+1\] = A_a x_a\[k\] + B_a β_k + d_a, β_k = −K x_a\[k\]
//! (Eqs. 14–20) is run first ([`SampledLoop`]); an interval's headings are evaluated from
//! [`HeadingRows`] only where they can change a figure ([`StepEvaluator`]). The maps are the
//! same for every d_cg up to an affine term, so [`HeadingMaps`] holds them once per
//! (frequency, n_s) for a sweep.
#![allow(non_snake_case)]

use nalgebra::{Matrix4, RowVector4, Vector4};

use crate::control::lqr::augment;
use crate::discretize::{DiscreteModel, OperatingPoint};
use crate::error::Result;
use crate::fin::FinData;
use crate::sim::HybridPlant;
use crate::sim::heading::min_max;
pub use crate::sim::heading::{HeadingRows, SteadyState};
use crate::sim::step::{StepFigures, StepSpec};
use crate::vehicle::YawModel;

impl HeadingRows {
    /// The heading at every output point of a run of the sampled loop, in time order
    /// (`samples·len() + 1` values; the last is the final sample's).
    pub fn headings(&self, run: &SampledLoop, out: &mut Vec<f64>) {
        let n = self.len();
        let samples = run.samples();
        out.clear();
        out.resize(samples * n + 1, 0.0);
        for k in 0..samples {
            let x = &run.states[k];
            self.interval(
                &mut out[k * n..(k + 1) * n],
                [x[0], x[1], x[2]],
                run.betas[k],
            );
        }
        out[samples * n] = run.states[samples][2];
    }
}

/// The heading rows of one (frequency, n_s), affine in d_cg: γ = γ⁰ + d_cg γ¹,
/// η = η⁰ + d_cg η¹ (B_d, d and the intersample drive are affine in d_cg).
#[derive(Debug, Clone)]
pub struct HeadingMaps {
    rows: HeadingRows,
    gamma: [Vec<f64>; 2],
    eta: [Vec<f64>; 2],
}

impl HeadingMaps {
    /// Builds the maps from the plant at d_cg = 0 and 1.
    pub fn new(
        model: &YawModel,
        fins: &FinData,
        freq: f64,
        n_s: u32,
        points_per_period: usize,
    ) -> Result<Self> {
        let at = |d| {
            HybridPlant::new(
                model,
                fins,
                OperatingPoint { freq, n_s, d_cg: d },
                points_per_period,
            )
            .map(|p| p.interval_maps())
        };
        let (a, b) = (at(0.0)?, at(1.0)?);
        let n = a.len();
        let col = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
        let gamma = [
            col(&|j| a[j].drift[2]),
            col(&|j| b[j].drift[2] - a[j].drift[2]),
        ];
        let eta = [
            col(&|j| a[j].bias[2]),
            col(&|j| b[j].bias[2] - a[j].bias[2]),
        ];
        let rows = HeadingRows::from_parts(
            [
                col(&|j| a[j].state[(2, 0)]),
                col(&|j| a[j].state[(2, 1)]),
                col(&|j| a[j].state[(2, 2)]),
            ],
            gamma[0].clone(),
            eta[0].clone(),
        );
        Ok(HeadingMaps { rows, gamma, eta })
    }

    /// The rows at `d_cg`.
    pub fn at(&mut self, d_cg: f64) -> &HeadingRows {
        let r = &mut self.rows;
        for ((g, g0), g1) in r.gamma.iter_mut().zip(&self.gamma[0]).zip(&self.gamma[1]) {
            *g = g0 + d_cg * g1;
        }
        for ((e, e0), e1) in r.eta.iter_mut().zip(&self.eta[0]).zip(&self.eta[1]) {
            *e = e0 + d_cg * e1;
        }
        &self.rows
    }
}

/// The sampled closed loop of a set-point step from x_a(0) = 0: states x_a\[k\] and biases
/// β_k = −K x_a\[k\] for k = 0, …, samples (the last bias is the controller's choice at the
/// final sample, which acts beyond the horizon).
#[derive(Debug, Clone, Default)]
pub struct SampledLoop {
    /// x_a\[k\] = (v, r, ψ, x_I).
    pub states: Vec<Vector4<f64>>,
    /// β_k \[rad\].
    pub betas: Vec<f64>,
    A_a: Matrix4<f64>,
    B_a: Vector4<f64>,
    d_a: Vector4<f64>,
}

impl SampledLoop {
    /// Runs `samples` sample intervals of the loop with gain K towards `setpoint` \[rad\].
    pub fn run(
        &mut self,
        model: &DiscreteModel,
        gain: &RowVector4<f64>,
        setpoint: f64,
        samples: usize,
    ) {
        let (A_a, B_a) = augment(model);
        let d_a = Vector4::new(model.d[0], model.d[1], model.d[2], setpoint);
        (self.A_a, self.B_a, self.d_a) = (A_a, B_a, d_a);
        self.states.clear();
        self.betas.clear();
        let mut x_a = Vector4::zeros();
        for _ in 0..samples {
            let beta = -(gain * x_a)[0];
            self.states.push(x_a);
            self.betas.push(beta);
            x_a = A_a * x_a + B_a * beta + d_a;
        }
        self.states.push(x_a);
        self.betas.push(-(gain * x_a)[0]);
    }

    /// Sample intervals run.
    pub fn samples(&self) -> usize {
        self.states.len().saturating_sub(1)
    }
}

/// Number of sample intervals for a horizon: the hybrid simulation's rounding up.
pub(crate) fn sample_count(horizon: f64, period: f64) -> usize {
    (horizon / period - 1e-9).ceil().max(1.0) as usize
}

/// Measures set-point steps of LQR loops with the figures of [`StepSpec::measure`] on the
/// hybrid simulation, at the same output points; buffers are reused from call to call.
#[derive(Debug, Clone, Default)]
pub struct StepEvaluator {
    run: SampledLoop,
    psi: Vec<f64>,
    dev: Vec<f64>,
    evaluated: Vec<bool>,
}

impl StepEvaluator {
    /// A new evaluator.
    pub fn new() -> Self {
        Self::default()
    }

    /// The step of the loop with gain `gain` on `model` (whose heading rows are `rows`).
    ///
    /// The sampled loop is run first; an interval's headings are then evaluated only where
    /// they can matter: in the ripple window, where a bound from the fixed point's periodic
    /// orbit does not rule out a larger wrong-way swing, overshoot or line
    /// distance than found so far, and, scanning back from the ripple window, until the last
    /// point outside the settling band is found or the bound shows an interval inside the
    /// band. Every figure equals the one from evaluating every interval.
    pub fn figures(
        &mut self,
        rows: &HeadingRows,
        model: &DiscreteModel,
        gain: &RowVector4<f64>,
        spec: &StepSpec,
    ) -> StepFigures {
        let n = rows.len();
        // The same time grid as the hybrid simulation: t_i = i · T*/(n_s · points per period).
        let h = model.period / n as f64;
        let samples = sample_count(spec.horizon, model.period);
        let points = samples * n + 1;
        let t_end = (points - 1) as f64 * h;
        let ripple_from = first_index_from(t_end - spec.ripple_window, h);
        let sp = spec.setpoint();
        let target = Target {
            sp,
            tol: spec.tolerance(),
            sign: if sp >= 0.0 { 1.0 } else { -1.0 },
        };
        self.run.run(model, gain, sp, samples);
        self.psi.clear();
        self.psi.resize(n, 0.0);
        self.dev.clear();
        self.dev.resize(n, 0.0);
        let orbit = Orbit::new(&self.run, gain, rows, &mut self.psi, &target);
        // The closed loop's fixed point is the steady state at ψ* (samples at ψ*, constant
        // bias); without it, from the model.
        let steady = match &orbit {
            Some(o) => Some(SteadyState {
                x: [o.x[0], o.x[1], o.x[2]],
                beta: o.beta,
                deviation: o.band,
            }),
            None => SteadyState::of_model(rows, model, sp, &mut self.psi),
        };
        let mut scan = self.forward(rows, orbit.as_ref(), &target, ripple_from);
        // The final output point, at the last sample.
        let run = &self.run;
        let last = run.states[samples][2];
        if (last - sp).abs() > target.tol {
            scan.last_out = Some(points - 1);
        } else if scan.last_out.is_none_or(|i| i < ripple_from)
            && steady.is_some_and(|s| s.deviation <= target.tol)
        {
            // A point outside the band in the ripple window, or a steady state outside it,
            // already rules settling out; otherwise find the last point outside before it.
            scan.last_out = self.backward(rows, orbit.as_ref(), &target, scan.last_out);
        }
        let run = &self.run;
        scan.wrong = scan.wrong.max(-target.sign * last);
        scan.over = scan.over.max(target.sign * (last - sp));
        let (lo, hi) = (scan.lo.min(last), scan.hi.max(last));
        let entry = match scan.last_out {
            None => Some(0.0),
            Some(i) if i + 1 < points => Some((i + 1) as f64 * h),
            Some(_) => None,
        };
        let settling_time = spec.settling_time(entry, t_end, steady.as_ref());
        let t_from = t_end - spec.ripple_window;
        let terminal = (0..=samples)
            .filter(|&k| (k * n) as f64 * h >= t_from)
            .fold(0.0f64, |m, k| m.max((run.states[k][2] - sp).abs()));
        let max_beta = run.betas.iter().fold(0.0f64, |m, b| m.max(b.abs()));
        StepFigures {
            settled: settling_time.is_some(),
            settling_time,
            max_abs_bias_deg: max_beta.to_degrees(),
            wrong_way_deg: scan.wrong.to_degrees(),
            overshoot_deg: scan.over.to_degrees(),
            ripple_deg: if hi >= lo {
                (hi - lo).to_degrees()
            } else {
                0.0
            },
            intersample_deg: scan.deviation.to_degrees(),
            terminal_sample_error_deg: terminal.to_degrees(),
            first_sample_deg: run.states.get(1).map_or(0.0, |x| x[2]).to_degrees(),
            steady_state_deviation_deg: steady.map(|s| s.deviation.to_degrees()),
        }
    }

    /// The forward pass over the intervals that can change a figure.
    fn forward(
        &mut self,
        rows: &HeadingRows,
        orbit: Option<&Orbit>,
        target: &Target,
        ripple_from: usize,
    ) -> Scan {
        let n = rows.len();
        let StepEvaluator {
            run,
            psi,
            dev,
            evaluated,
        } = self;
        let samples = run.samples();
        let (states, betas) = (&run.states, &run.betas);
        let bound = |k: usize| orbit.map_or(f64::INFINITY, |o| o.bound(&states[k], betas[k]));
        evaluated.clear();
        evaluated.resize(samples, false);
        let mut s = Scan::default();
        let (o_wrong, o_over, o_line, o_x2) =
            orbit.map_or((0.0, 0.0, 0.0, 0.0), |o| (o.wrong, o.over, o.line, o.x[2]));
        let Target { sp, tol, sign } = *target;
        for k in 0..samples {
            let base = k * n;
            let x = &states[k];
            let b = bound(k);
            let in_window = base + n > ripple_from;
            let wants_wrong = o_wrong + b > s.wrong;
            let wants_over = o_over + b > s.over;
            let e2 = (x[2] - o_x2).abs().max((states[k + 1][2] - o_x2).abs());
            let wants_line = o_line + b + e2 * (1.0 + 1e-9) > s.deviation;
            if !(in_window || wants_wrong || wants_over || wants_line) {
                continue;
            }
            evaluated[k] = true;
            let x2 = x[2];
            let (mn, mx) = rows.interval(psi, [x[0], x[1], x2], betas[k]);
            s.wrong = s.wrong.max(-sign * mn).max(-sign * mx);
            s.over = s.over.max(sign * (mn - sp)).max(sign * (mx - sp));
            if (mx - sp > tol || sp - mn > tol)
                && let Some(j) = psi.iter().rposition(|v| (v - sp).abs() > tol)
            {
                s.last_out = Some(base + j);
            }
            if base >= ripple_from {
                (s.lo, s.hi) = (s.lo.min(mn), s.hi.max(mx));
            } else if in_window {
                for &v in &psi[ripple_from - base..] {
                    (s.lo, s.hi) = (s.lo.min(v), s.hi.max(v));
                }
            }
            if wants_line {
                // Distance from the straight line through this sample and the next.
                let rise = states[k + 1][2] - x2;
                let (dmin, dmax) = line_distance(dev, psi, &rows.ramp, x2, rise);
                s.deviation = s.deviation.max(dmax).max(-dmin);
            }
        }
        s
    }

    /// The last point outside the band: back from the end, past intervals the bound shows
    /// inside, to the first one with a point outside.
    fn backward(
        &mut self,
        rows: &HeadingRows,
        orbit: Option<&Orbit>,
        target: &Target,
        mut last_out: Option<usize>,
    ) -> Option<usize> {
        let n = rows.len();
        let run = &self.run;
        let o_band = orbit.map_or(f64::INFINITY, |o| o.band);
        let Target { sp, tol, .. } = *target;
        for k in (0..run.samples()).rev() {
            let base = k * n;
            if last_out.is_some_and(|i| i >= base) {
                break;
            }
            let (x, beta) = (&run.states[k], run.betas[k]);
            let b = orbit.map_or(f64::INFINITY, |o| o.bound(x, beta));
            if self.evaluated[k] || o_band + b <= tol {
                continue;
            }
            let (mn, mx) = rows.interval(&mut self.psi, [x[0], x[1], x[2]], beta);
            if (mx - sp > tol || sp - mn > tol)
                && let Some(j) = self.psi.iter().rposition(|v| (v - sp).abs() > tol)
            {
                last_out = Some(base + j);
                break;
            }
        }
        last_out
    }
}

/// The set point, the half-width of the band and the sign of the step.
#[derive(Debug, Clone, Copy)]
struct Target {
    sp: f64,
    tol: f64,
    sign: f64,
}

/// What the forward pass found.
#[derive(Debug, Clone, Copy)]
struct Scan {
    lo: f64,
    hi: f64,
    wrong: f64,
    over: f64,
    deviation: f64,
    last_out: Option<usize>,
}

impl Default for Scan {
    fn default() -> Self {
        Scan {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            wrong: 0.0,
            over: 0.0,
            deviation: 0.0,
            last_out: None,
        }
    }
}

/// First output index i with i·h ≥ t, by the simulation's own comparison.
fn first_index_from(t: f64, h: f64) -> usize {
    let mut i = (t / h).floor().max(0.0) as usize;
    while i > 0 && (i - 1) as f64 * h >= t {
        i -= 1;
    }
    while (i as f64) * h < t {
        i += 1;
    }
    i
}

/// Smallest and largest distance ψ_j − x2 − (j/n)·rise of the headings from the straight line
/// through this sample and the next; `dev` is scratch space.
fn line_distance(dev: &mut [f64], psi: &[f64], ramp: &[f64], x2: f64, rise: f64) -> (f64, f64) {
    for ((d, p), r) in dev.iter_mut().zip(psi).zip(ramp) {
        *d = p - x2 - r * rise;
    }
    min_max(dev)
}

/// The closed loop's fixed point x̂ (with β̂ = −K x̂) and what its periodic heading orbit ψ̂
/// gives; with it, |ψ_j(k) − ψ̂_j| ≤ Σ_i max_j |m_ji| |x_i\[k\] − x̂_i| + max_j |η_j| |β_k − β̂|
/// bounds how far an interval can lie from the orbit without evaluating it.
struct Orbit {
    x: Vector4<f64>,
    beta: f64,
    /// max_j |m_j| by component, and max_j |η_j|.
    weights: [f64; 4],
    /// Allowance for the rounding of ψ, the orbit and the bound itself.
    slack: f64,
    /// max_j −sign(ψ*) ψ̂_j.
    wrong: f64,
    /// max_j sign(ψ*) (ψ̂_j − ψ*).
    over: f64,
    /// max_j |ψ̂_j − ψ*|.
    band: f64,
    /// max_j |ψ̂_j − x̂_2|.
    line: f64,
}

impl Orbit {
    /// The fixed point of x_a ← A_a x_a + B_a β + d_a, β = −K x_a, and its heading orbit;
    /// `None` if it cannot be computed (then every interval is evaluated). `psi` is scratch.
    fn new(
        run: &SampledLoop,
        gain: &RowVector4<f64>,
        rows: &HeadingRows,
        psi: &mut [f64],
        target: &Target,
    ) -> Option<Orbit> {
        let x = (Matrix4::identity() - (run.A_a - run.B_a * gain))
            .lu()
            .solve(&run.d_a)
            .filter(|x| x.iter().all(|v| v.is_finite()))?;
        let beta = -(gain * x)[0];
        let (mn, mx) = rows.interval(psi, [x[0], x[1], x[2]], beta);
        let e_max = rows.eta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let g_max = rows.gamma.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let [m0, m1, m2] = rows.m_max;
        let Target { sp, sign, .. } = *target;
        let size = m0 * x[0].abs()
            + m1 * x[1].abs()
            + m2 * x[2].abs()
            + x[2].abs()
            + g_max
            + e_max * beta.abs()
            + sp.abs();
        let o = Orbit {
            x,
            beta,
            weights: [m0, m1, m2, e_max],
            slack: 1e-12 * (1.0 + size),
            wrong: (-sign * mn).max(-sign * mx),
            over: (sign * (mn - sp)).max(sign * (mx - sp)),
            band: (mx - sp).abs().max((mn - sp).abs()),
            line: (mx - x[2]).abs().max((mn - x[2]).abs()),
        };
        [o.slack, o.wrong, o.over, o.band, o.line]
            .iter()
            .all(|v| v.is_finite())
            .then_some(o)
    }

    /// Bound on max_j |ψ_j(k) − ψ̂_j| for the interval starting at `x`, `beta`.
    fn bound(&self, x: &Vector4<f64>, beta: f64) -> f64 {
        let w = &self.weights;
        let e = w[0] * (x[0] - self.x[0]).abs()
            + w[1] * (x[1] - self.x[1]).abs()
            + w[2] * (x[2] - self.x[2]).abs()
            + w[3] * (beta - self.beta).abs();
        e * (1.0 + 1e-9) + self.slack
    }
}
