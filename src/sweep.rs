//! Design-space sweeps over fin frequency, d_cg and n_s.
//!
//! The structure is used: one [`PeriodMap`] (the exponentials) per frequency, powers of the
//! one-period map per n_s, and B_d, d affine in d_cg; likewise the intersample maps of the
//! hybrid plant are computed once per (frequency, n_s) and are affine in d_cg. Each point then
//! costs one analysis (zeros, DARE, K, poles, C_a) and a sampled closed-loop recursion with the
//! intersample heading evaluated from those maps.

use nalgebra::{Matrix4, RowVector4, Vector4};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::{Cx, analyze_model};
use crate::control::lqr::{LqrWeights, augment};
use crate::discretize::{DiscreteModel, PeriodMap};
use crate::error::{Error, Result};
use crate::fin::FinData;
use crate::sim::HybridPlant;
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
            crate::error::check_positive("freq", f)?;
        }
        for &d in &self.d_cg {
            crate::error::check_finite("d_cg", d)?;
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

/// What every point is evaluated with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSettings {
    /// Vehicle.
    pub vehicle: Vehicle,
    /// Fins.
    pub fins: FinData,
    /// LQR weights.
    pub weights: LqrWeights,
    /// Set point of the step \[rad\].
    pub setpoint: f64,
    /// Simulated time of the step \[s\].
    pub duration: f64,
    /// Output points per fin period for the intersample heading.
    pub points_per_period: usize,
    /// Window at the end of the run for the steady-state ripple \[s\].
    pub ripple_window: f64,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            vehicle: Vehicle::default(),
            fins: FinData::default(),
            weights: LqrWeights::default(),
            setpoint: 15f64.to_radians(),
            duration: 30.0,
            points_per_period: 20,
            ripple_window: 5.0,
        }
    }
}

/// A zero of G(z) in a record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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

/// The 15° step under the LQR, judged on the intersample heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepRecord {
    /// ±2 % settling time \[s\]; `None` if not settled within the run.
    pub settling_time: Option<f64>,
    /// max |β| \[deg\].
    pub max_abs_bias_deg: f64,
    /// Largest heading opposite to the set point \[deg\].
    pub wrong_way_deg: f64,
    /// Peak-to-peak heading over the ripple window \[deg\].
    pub ripple_deg: f64,
    /// Largest distance of the intersample heading from the straight line through the
    /// samples, over the whole run \[deg\]: the oscillation between switches.
    pub intersample_deg: f64,
}

/// One design point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRecord {
    /// f \[Hz\].
    pub freq: f64,
    /// d_cg \[m\].
    pub d_cg: f64,
    /// n_s.
    pub n_s: u32,
    /// `ok`, or `failed` with a reason.
    pub status: &'static str,
    /// Why the point failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Zeros of G(z), largest modulus first.
    pub zeros: Vec<RecordZero>,
    /// Largest zero modulus.
    pub max_zero_modulus: f64,
    /// Some zero on or outside the unit circle.
    pub nonminimum_phase: bool,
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
    /// Step response.
    pub step: Option<StepRecord>,
}

/// Counts over a sweep.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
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

/// The heading at every output point of a sample interval, affine in x\[k\], β_k and d_cg:
/// ψ_j = m_j·x\[k\] + (γ0_j + d_cg γ1_j) + (η0_j + d_cg η1_j) β_k, stored by component so the
/// evaluation over an interval vectorizes.
struct HeadingMaps {
    m: [Vec<f64>; 3],
    gamma: [Vec<f64>; 2],
    eta: [Vec<f64>; 2],
    /// j / n: where each output point lies in its interval.
    ramp: Vec<f64>,
    /// max_j |m_j| by component.
    m_max: [f64; 3],
}

impl HeadingMaps {
    fn new(
        s: &SweepSettings,
        plant: &crate::vehicle::YawModel,
        freq: f64,
        n_s: u32,
    ) -> Result<Self> {
        let at = |d| {
            HybridPlant::new(plant, &s.fins, freq, n_s, d, s.points_per_period)
                .map(|p| p.interval_maps())
        };
        let (a, b) = (at(0.0)?, at(1.0)?);
        let n = a.len();
        let col = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
        let m = [
            col(&|j| a[j].0[(2, 0)]),
            col(&|j| a[j].0[(2, 1)]),
            col(&|j| a[j].0[(2, 2)]),
        ];
        let m_max = [0, 1, 2].map(|i| m[i].iter().fold(0.0f64, |acc, v| acc.max(v.abs())));
        Ok(HeadingMaps {
            m,
            gamma: [col(&|j| a[j].1[2]), col(&|j| b[j].1[2] - a[j].1[2])],
            eta: [col(&|j| a[j].2[2]), col(&|j| b[j].2[2] - a[j].2[2])],
            ramp: col(&|j| j as f64 / n as f64),
            m_max,
        })
    }
}

/// Buffers of the step evaluation, reused from point to point.
#[derive(Default)]
struct StepScratch {
    gam: Vec<f64>,
    eta: Vec<f64>,
    psi: Vec<f64>,
    dev: Vec<f64>,
    states: Vec<Vector4<f64>>,
    betas: Vec<f64>,
    evaluated: Vec<bool>,
}

/// The headings of one sample interval: ψ_j = m_j·x + γ_j + η_j β into `psi`, returning the
/// smallest and largest.
fn heading(
    psi: &mut [f64],
    m: &[Vec<f64>; 3],
    gam: &[f64],
    eta: &[f64],
    x: [f64; 3],
    beta: f64,
) -> (f64, f64) {
    let [x0, x1, x2] = x;
    for ((((p, a), b), c), (g, e)) in psi
        .iter_mut()
        .zip(&m[0])
        .zip(&m[1])
        .zip(&m[2])
        .zip(gam.iter().zip(eta))
    {
        *p = a * x0 + b * x1 + c * x2 + g + e * beta;
    }
    min_max(psi)
}

/// Smallest and largest distance ψ_j − x2 − (j/n)·rise of the headings from the straight line
/// through this sample and the next; `dev` is scratch space.
fn line_distance(dev: &mut [f64], psi: &[f64], ramp: &[f64], x2: f64, rise: f64) -> (f64, f64) {
    for ((d, p), r) in dev.iter_mut().zip(psi).zip(ramp) {
        *d = p - x2 - r * rise;
    }
    min_max(dev)
}

/// Smallest and largest value, with four independent lanes so the reduction vectorizes.
fn min_max(v: &[f64]) -> (f64, f64) {
    let mut lo = [f64::INFINITY; 4];
    let mut hi = [f64::NEG_INFINITY; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..4 {
            lo[i] = lo[i].min(c[i]);
            hi[i] = hi[i].max(c[i]);
        }
    }
    for &x in rest {
        lo[0] = lo[0].min(x);
        hi[0] = hi[0].max(x);
    }
    fold_lanes(lo, hi)
}

fn fold_lanes(lo: [f64; 4], hi: [f64; 4]) -> (f64, f64) {
    (
        lo.iter().copied().fold(f64::INFINITY, f64::min),
        hi.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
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
    /// max_j |ψ̂_j − ψ*|.
    band: f64,
    /// max_j |ψ̂_j − x̂_2|.
    line: f64,
}

impl Orbit {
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

/// The set-point step of the LQR loop from x(0) = 0, with the same definitions as
/// [`crate::metrics::StepMetrics`] on the hybrid simulation, judged at the same points.
///
/// The sampled loop is run first; an interval's headings are then evaluated only where they
/// can matter: in the ripple window, where a bound from the fixed point's periodic orbit
/// ([`Orbit`]) does not rule out a larger wrong-way swing or line distance than found so far,
/// and, scanning back from the end, until the last point outside the settling band is found
/// or the bound shows an interval inside the band. Every figure equals the one from
/// evaluating every interval.
fn step(
    model: &DiscreteModel,
    gain: &RowVector4<f64>,
    maps: &HeadingMaps,
    s: &SweepSettings,
    w: &mut StepScratch,
) -> StepRecord {
    let (a_a, b_a) = augment(model);
    let d_a = Vector4::new(model.d[0], model.d[1], model.d[2], s.setpoint);
    let n = maps.m[0].len();
    // The same time grid as the hybrid simulation: t_i = i · T*/(n_s · points per period).
    let h = model.period / n as f64;
    let samples = (s.duration / model.period - 1e-9).ceil().max(1.0) as usize;
    let points = samples * n + 1;
    let t_ripple = (points - 1) as f64 * h - s.ripple_window;
    // First index in the ripple window, by the simulation's own comparison t_i ≥ t_end − window.
    let mut ripple_from = (t_ripple / h).floor().max(0.0) as usize;
    while ripple_from > 0 && (ripple_from - 1) as f64 * h >= t_ripple {
        ripple_from -= 1;
    }
    while (ripple_from as f64) * h < t_ripple {
        ripple_from += 1;
    }
    let (sp, tol) = (s.setpoint, 0.02 * s.setpoint.abs());
    let sign = if sp >= 0.0 { 1.0 } else { -1.0 };
    let dcg = model.d_cg;
    w.gam.clear();
    w.gam.extend(
        maps.gamma[0]
            .iter()
            .zip(&maps.gamma[1])
            .map(|(g0, g1)| g0 + dcg * g1),
    );
    w.eta.clear();
    w.eta.extend(
        maps.eta[0]
            .iter()
            .zip(&maps.eta[1])
            .map(|(e0, e1)| e0 + dcg * e1),
    );
    w.psi.clear();
    w.psi.resize(n, 0.0);
    w.dev.clear();
    w.dev.resize(n, 0.0);

    // The sampled closed loop.
    w.states.clear();
    w.betas.clear();
    let mut max_beta = 0.0f64;
    let mut x_a = Vector4::zeros();
    for _ in 0..samples {
        let beta = -(gain * x_a)[0];
        max_beta = max_beta.max(beta.abs());
        w.states.push(x_a);
        w.betas.push(beta);
        x_a = a_a * x_a + b_a * beta + d_a;
    }
    w.states.push(x_a);
    // The controller's choice at the final sample counts for max |β|, as in the simulation.
    max_beta = max_beta.max((gain * x_a)[0].abs());

    let orbit = orbit(&a_a, &b_a, &d_a, gain, maps, w, sp, sign);
    let StepScratch {
        gam,
        eta,
        psi,
        dev,
        states,
        betas,
        evaluated,
    } = w;
    let (states, betas) = (&*states, &*betas);
    let bound = |k: usize| {
        orbit
            .as_ref()
            .map_or(f64::INFINITY, |o| o.bound(&states[k], betas[k]))
    };
    evaluated.clear();
    evaluated.resize(samples, false);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut wrong = 0.0f64;
    let mut last_out: Option<usize> = None;
    let mut deviation = 0.0f64;
    let (o_wrong, o_line, o_x2) = orbit
        .as_ref()
        .map_or((0.0, 0.0, 0.0), |o| (o.wrong, o.line, o.x[2]));
    for k in 0..samples {
        let base = k * n;
        let x = &states[k];
        let b = bound(k);
        let in_window = base + n > ripple_from;
        let wants_wrong = o_wrong + b > wrong;
        let e2 = (x[2] - o_x2).abs().max((states[k + 1][2] - o_x2).abs());
        let wants_line = o_line + b + e2 * (1.0 + 1e-9) > deviation;
        if !(in_window || wants_wrong || wants_line) {
            continue;
        }
        evaluated[k] = true;
        let x2 = x[2];
        let (mn, mx) = heading(psi, &maps.m, gam, eta, [x[0], x[1], x2], betas[k]);
        wrong = wrong.max(-sign * mn).max(-sign * mx);
        if (mx - sp > tol || sp - mn > tol)
            && let Some(j) = psi.iter().rposition(|v| (v - sp).abs() > tol)
        {
            last_out = Some(base + j);
        }
        if base >= ripple_from {
            (lo, hi) = (lo.min(mn), hi.max(mx));
        } else if in_window {
            for &v in &psi[ripple_from - base..] {
                (lo, hi) = (lo.min(v), hi.max(v));
            }
        }
        if wants_line {
            // Distance from the straight line through this sample and the next.
            let rise = states[k + 1][2] - x2;
            let (dmin, dmax) = line_distance(dev, psi, &maps.ramp, x2, rise);
            deviation = deviation.max(dmax).max(-dmin);
        }
    }
    // The final output point, at the last sample.
    let last = x_a[2];
    if (last - sp).abs() > tol {
        last_out = Some(points - 1);
    } else {
        // The last point outside the band: back from the end, past intervals the bound
        // shows inside, to the first one with a point outside.
        let o_band = orbit.as_ref().map_or(f64::INFINITY, |o| o.band);
        for k in (0..samples).rev() {
            let base = k * n;
            if last_out.is_some_and(|i| i >= base) {
                break;
            }
            if evaluated[k] || o_band + bound(k) <= tol {
                continue;
            }
            let x = &states[k];
            let (mn, mx) = heading(psi, &maps.m, gam, eta, [x[0], x[1], x[2]], betas[k]);
            if (mx - sp > tol || sp - mn > tol)
                && let Some(j) = psi.iter().rposition(|v| (v - sp).abs() > tol)
            {
                last_out = Some(base + j);
                break;
            }
        }
    }
    wrong = wrong.max(-sign * last);
    (lo, hi) = (lo.min(last), hi.max(last));
    let settling_time = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < points => Some((i + 1) as f64 * h),
        Some(_) => None,
    };
    StepRecord {
        settling_time,
        max_abs_bias_deg: max_beta.to_degrees(),
        wrong_way_deg: wrong.to_degrees(),
        ripple_deg: if hi >= lo {
            (hi - lo).to_degrees()
        } else {
            0.0
        },
        intersample_deg: deviation.to_degrees(),
    }
}

/// The fixed point of x_a ← A_a x_a + B_a β + d_a, β = −K x_a, and its heading orbit; `None`
/// if it cannot be computed (then every interval is evaluated).
#[allow(clippy::too_many_arguments)]
fn orbit(
    a_a: &Matrix4<f64>,
    b_a: &Vector4<f64>,
    d_a: &Vector4<f64>,
    gain: &RowVector4<f64>,
    maps: &HeadingMaps,
    w: &mut StepScratch,
    sp: f64,
    sign: f64,
) -> Option<Orbit> {
    let x = (Matrix4::identity() - (a_a - b_a * gain))
        .lu()
        .solve(d_a)
        .filter(|x| x.iter().all(|v| v.is_finite()))?;
    let beta = -(gain * x)[0];
    let (mn, mx) = heading(
        &mut w.psi,
        &maps.m,
        &w.gam,
        &w.eta,
        [x[0], x[1], x[2]],
        beta,
    );
    let e_max = w.eta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let g_max = w.gam.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let [m0, m1, m2] = maps.m_max;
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
        band: (mx - sp).abs().max((mn - sp).abs()),
        line: (mx - x[2]).abs().max((mn - x[2]).abs()),
    };
    [o.slack, o.wrong, o.band, o.line]
        .iter()
        .all(|v| v.is_finite())
        .then_some(o)
}

fn cxs(v: &[nalgebra::Complex<f64>]) -> Vec<Cx> {
    v.iter().map(|&z| z.into()).collect()
}

/// Evaluates one point from its model (and the heading maps of its (f, n_s)).
fn record(
    model: &DiscreteModel,
    maps: &HeadingMaps,
    s: &SweepSettings,
    scratch: &mut StepScratch,
) -> SweepRecord {
    let p = analyze_model(model, &s.weights, &[]);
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
            Some(step(model, &d.gain, maps, s, scratch)),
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
    SweepRecord {
        freq: model.freq,
        d_cg: model.d_cg,
        n_s: model.n_s,
        status: if reasons.is_empty() { "ok" } else { "failed" },
        reason: (!reasons.is_empty()).then(|| reasons.join("; ")),
        max_zero_modulus: p.transfer.max_zero_modulus(),
        nonminimum_phase: !p.transfer.is_minimum_phase(),
        offending_zero,
        zeros,
        open_loop_poles: cxs(&p.transfer.poles),
        closed_loop_poles,
        gain,
        spectral_radius,
        c_a,
        step: step_rec,
    }
}

/// Runs the sweep on all cores, handing records to `sink` in grid order (frequency, then
/// n_s, then d_cg) one block of frequencies at a time, so memory stays bounded by a block.
/// `progress` is called with the number of points done after each block.
pub fn run(
    grid: &Grid,
    s: &SweepSettings,
    mut sink: impl FnMut(&SweepRecord) -> std::io::Result<()>,
    progress: impl FnMut(usize),
) -> Result<SweepSummary> {
    run_mapped(grid, s, |r| r, |r| sink(&r), progress)
}

/// As [`run`], with each record turned into `T` by `map` on the worker threads (formatting
/// output in parallel), and `sink` receiving the `T`s in grid order.
pub fn run_mapped<T: Send>(
    grid: &Grid,
    s: &SweepSettings,
    map: impl Fn(SweepRecord) -> T + Sync,
    mut sink: impl FnMut(T) -> std::io::Result<()>,
    mut progress: impl FnMut(usize),
) -> Result<SweepSummary> {
    grid.validate()?;
    s.weights.validate()?;
    let plant = s.vehicle.model()?;
    s.fins.validate()?;
    let mut summary = SweepSummary::default();
    // Work items are (frequency, n_s) pairs. A block holds at least a few per thread and,
    // for short d_cg axes, up to about 2^16 points, so that threads seldom wait for the
    // slowest item of a block and the serial hand-over to `sink` happens rarely.
    let items: Vec<(f64, u32)> = grid
        .freq
        .iter()
        .flat_map(|&f| grid.n_s.iter().map(move |&n| (f, n)))
        .collect();
    let threads = rayon::current_num_threads().max(1);
    let block = ((1 << 16) / grid.d_cg.len().max(1)).clamp(threads * 4, threads * 64);
    for chunk in items.chunks(block) {
        let blocks: Vec<Result<Vec<(T, bool, bool)>>> = chunk
            .par_iter()
            .map(|&(f, ns)| {
                let period_map = PeriodMap::new(&plant, &s.fins, f)?;
                let mp = period_map.multi(ns);
                let maps = HeadingMaps::new(s, &plant, f, ns)?;
                let mut scratch = StepScratch::default();
                Ok(grid
                    .d_cg
                    .iter()
                    .map(|&d| {
                        let r = record(&period_map.discrete_with(&mp, d), &maps, s, &mut scratch);
                        let (ok, nmp) = (r.status == "ok", r.nonminimum_phase);
                        (map(r), ok, nmp)
                    })
                    .collect())
            })
            .collect();
        for b in blocks {
            for (t, ok, nmp) in b? {
                summary.points += 1;
                if ok {
                    summary.ok += 1;
                } else {
                    summary.failed += 1;
                }
                summary.nonminimum_phase += usize::from(nmp);
                sink(t).map_err(|e| Error::invalid("output", "stream", e.to_string()))?;
            }
        }
        progress(summary.points);
    }
    Ok(summary)
}

/// Column names of [`csv_row`].
pub const CSV_HEADER: &str = "freq_hz,d_cg_m,n_s,status,max_zero_modulus,nonminimum_phase,offending_zero,\
zero1_re,zero1_im,zero2_re,zero2_im,ol_pole1_re,ol_pole1_im,ol_pole2_re,ol_pole2_im,ol_pole3_re,ol_pole3_im,\
k1,k2,k3,k4,spectral_radius,cl_pole1_re,cl_pole1_im,cl_pole2_re,cl_pole2_im,cl_pole3_re,cl_pole3_im,\
cl_pole4_re,cl_pole4_im,c_a1,c_a2,c_a3,settling_time_s,max_abs_bias_deg,wrong_way_deg,ripple_deg,\
intersample_deg,reason";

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
    cell(&mut o, Some(r.max_zero_modulus));
    let _ = write!(o, "{},", r.nonminimum_phase);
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
    if let Some(reason) = &r.reason {
        let _ = write!(o, "\"{}\"", reason.replace('"', "'"));
    }
    o
}

/// A point of the minimum-phase boundary: at this (f, n_s, d_cg) the largest zero of G(z)
/// lies on the unit circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
