//! The set-point step of one sampled plant under a sampled controller, judged on the
//! intersample heading — the one place the robustness code measures a step. The step is
//! the crate's one step definition, [`StepSpec`] (validated per sample by
//! [`StepSpec::validate_per_sample`]).
//!
//! The definitions are those of [`crate::sim::step::StepSpec::measure`] on the hybrid
//! simulation ([`crate::sim::HybridPlant::simulate`]), at the same output points: ±2 %
//! settling time by the crate's settling rule (after the last output point outside the band,
//! leaving the ripple window before the end, with the periodic steady state at ψ* inside
//! the band; `None` otherwise), max |β| (including the choice at the final sample), the largest heading opposite
//! to the set point, and the peak-to-peak heading over the last `ripple_window` seconds. The
//! intersample heading is evaluated from the exact affine maps of each sample interval
//! ([`heading_maps`], equal to those of [`crate::sim::HybridPlant::interval_maps`]), the
//! samples from the exact discrete model, without allocating a time response.

use std::f64::consts::PI;

use nalgebra::{Complex, Matrix3, RowVector3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::discretize::DiscreteModel;
use crate::error::{Error, Result};
use crate::fin::FinData;
use crate::sim::step::StepSpec;
use crate::sim::{Controller, HybridPlant};
use crate::vehicle::YawModel;

/// What the robustness code measures on a step \[s, deg\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StepFigures {
    /// ±band settling time \[s\]; `None` if not settled within the run.
    pub settling_s: Option<f64>,
    /// Largest |β| \[deg\].
    pub max_bias_deg: f64,
    /// Largest heading opposite to the set point \[deg\] (0 if none).
    pub wrong_way_deg: f64,
    /// Peak-to-peak heading over the ripple window \[deg\].
    pub ripple_deg: f64,
}

/// Optional record of the step: headings and biases at the output points and samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepRecord {
    /// Output times \[s\].
    pub t: Vec<f64>,
    /// Heading at the output points \[rad\].
    pub psi: Vec<f64>,
    /// Bias chosen at each sample, including the final one \[rad\].
    pub beta: Vec<f64>,
}

/// The step of the plant `(plant, fins)` at the design point of `model` (its frequency, n_s,
/// d_cg and exact discrete matrices) under `controller`, from x(0) = 0; with `record`, the
/// headings and biases too.
pub fn step_figures(
    plant: &YawModel,
    fins: &FinData,
    model: &DiscreteModel,
    controller: &mut dyn Controller,
    s: &StepSpec,
    record: Option<&mut StepRecord>,
) -> Result<StepFigures> {
    let maps = match heading_maps(plant, fins, model, s.points_per_period) {
        Some(maps) => maps,
        None => HybridPlant::new(plant, fins, model.operating_point(), s.points_per_period)?
            .interval_maps()
            .iter()
            .map(|m| (m.state.row(2).transpose(), m.drift[2], m.bias[2]))
            .collect(),
    };
    // The maps by component (one array each), so the headings of an interval are computed
    // in one pass the compiler can vectorize; each heading's arithmetic is unchanged.
    let col = |f: fn(&(Vector3<f64>, f64, f64)) -> f64| maps.iter().map(f).collect::<Vec<f64>>();
    let (m0, m1, m2) = (col(|m| m.0[0]), col(|m| m.0[1]), col(|m| m.0[2]));
    let (cs, bs) = (col(|m| m.1), col(|m| m.2));
    let interval = |_: usize, x: &Vector3<f64>, beta: f64, psi: &mut [f64]| {
        let (x0, x1, x2) = (x[0], x[1], x[2]);
        for (((p, (a0, a1)), (a2, c)), b) in psi
            .iter_mut()
            .zip(m0.iter().zip(&m1))
            .zip(m2.iter().zip(&cs))
            .zip(&bs)
        {
            *p = a0 * x0 + a1 * x1 + a2 * x2 + c + b * beta;
        }
        model.A_d * x + model.B_d * beta + model.d
    };
    measure(model, &maps, controller, s, record, interval)
}

/// [`step_figures`] on a hybrid plant with a servo lag or disturbances
/// ([`crate::sim::HybridPlant::with_effects`]), propagated output point by output point
/// (every interval differs); `model` is the plant's nominal design point (frequency, n_s,
/// d_cg). The settling rule's periodic steady state is that of the plant with its constant
/// current and without the time-varying disturbance (the lag does not move it: the bias is
/// constant there); the band condition over the run judges the rest.
pub(crate) fn step_figures_on(
    hybrid: &HybridPlant,
    model: &DiscreteModel,
    controller: &mut dyn Controller,
    s: &StepSpec,
    record: Option<&mut StepRecord>,
) -> Result<StepFigures> {
    let maps: Vec<(Vector3<f64>, f64, f64)> = hybrid
        .interval_maps()
        .iter()
        .map(|m| (m.state.row(2).transpose(), m.drift[2], m.bias[2]))
        .collect();
    let end = hybrid.sample_map();
    let steady_model = DiscreteModel {
        A_d: end.state,
        B_d: end.bias,
        d: end.drift,
        ..*model
    };
    let mut beta_actual = 0.0;
    let mut osc = Vec::new();
    let interval = |k: usize, x: &Vector3<f64>, command: f64, psi: &mut [f64]| {
        let mut next = *x;
        hybrid.advance_interval(
            k,
            &mut next,
            &mut beta_actual,
            command,
            &mut osc,
            |j, x, _, _| psi[j] = x[2],
        );
        next
    };
    measure(&steady_model, &maps, controller, s, record, interval)
}

/// The step's bookkeeping around `interval(k, x[k], β_k, ψ at the interval's output
/// points) -> x[k+1]`.
fn measure(
    model: &DiscreteModel,
    maps: &[(Vector3<f64>, f64, f64)],
    controller: &mut dyn Controller,
    s: &StepSpec,
    mut record: Option<&mut StepRecord>,
    mut interval: impl FnMut(usize, &Vector3<f64>, f64, &mut [f64]) -> Vector3<f64>,
) -> Result<StepFigures> {
    let per_sample = maps.len();
    let period = model.period;
    let samples = (s.horizon / period - 1e-9).ceil().max(1.0) as usize;
    let points = samples * per_sample + 1;
    let h = period / per_sample as f64;
    let sp = s.setpoint_deg.to_radians();
    let tol = s.band * sp.abs();
    let sign = if sp >= 0.0 { 1.0 } else { -1.0 };
    let t_end = (points - 1) as f64 * h;
    let t_from = t_end - s.ripple_window;

    // The ripple window starts at the first output point with t ≥ t_from.
    let ripple_from = (0..points)
        .find(|&i| i as f64 * h >= t_from)
        .unwrap_or(points);
    let mut last_out: Option<usize> = None;
    let mut wrong = 0.0f64;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut max_beta = 0.0f64;
    let mut psi = vec![0.0; per_sample];
    let mut x = Vector3::zeros();
    for k in 0..samples {
        let beta = controller.bias(k, &x);
        if !beta.is_finite() {
            return Err(Error::invalid(
                "controller",
                beta,
                format!("produced a non-finite bias at sample {k}"),
            ));
        }
        max_beta = max_beta.max(beta.abs());
        let base = k * per_sample;
        let next = interval(k, &x, beta, &mut psi);
        let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &psi {
            mn = mn.min(*p);
            mx = mx.max(*p);
        }
        wrong = wrong.max(-sign * mn).max(-sign * mx);
        if (mx - sp > tol || sp - mn > tol)
            && let Some(j) = psi.iter().rposition(|v| (v - sp).abs() > tol)
        {
            last_out = Some(base + j);
        }
        if base + per_sample > ripple_from {
            for &v in &psi[ripple_from.saturating_sub(base)..] {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if let Some(r) = record.as_deref_mut() {
            r.beta.push(beta);
            r.t.extend((0..per_sample).map(|j| (base + j) as f64 * h));
            r.psi.extend_from_slice(&psi);
        }
        x = next;
    }
    // The final output point is a sample: the controller chooses once more.
    let beta = controller.bias(samples, &x);
    max_beta = max_beta.max(beta.abs());
    let last = x[2];
    if (last - sp).abs() > tol {
        last_out = Some(points - 1);
    }
    wrong = wrong.max(-sign * last);
    lo = lo.min(last);
    hi = hi.max(last);
    if let Some(r) = record {
        r.beta.push(beta);
        r.t.push((points - 1) as f64 * h);
        r.psi.push(last);
    }
    let entry = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < points => Some((i + 1) as f64 * h),
        Some(_) => None,
    };
    // The settling rule of `sim::step` (the crate's one definition): an entry counts only if
    // it leaves the ripple window before the end and the periodic steady state at ψ* stays
    // in the band between samples.
    let steady = steady_deviation(model, maps, sp);
    let latest = t_end - s.ripple_window.min(t_end);
    let settling_s = entry.filter(|&t| t <= latest && steady.is_some_and(|d| d <= tol));
    Ok(StepFigures {
        settling_s,
        max_bias_deg: max_beta.to_degrees(),
        wrong_way_deg: wrong.to_degrees(),
        ripple_deg: if hi >= lo {
            (hi - lo).to_degrees()
        } else {
            0.0
        },
    })
}

/// The largest |ψ − ψ*| between samples of the periodic steady state at ψ* (samples at ψ*,
/// constant bias β*: x* = A_d x* + B_d β* + d with ψ(x*) = ψ*), the orbit every loop with
/// integral action converges to; `None` when no constant bias holds ψ*.
fn steady_deviation(
    model: &DiscreteModel,
    maps: &[(Vector3<f64>, f64, f64)],
    setpoint: f64,
) -> Option<f64> {
    let mut m = nalgebra::Matrix4::zeros();
    let mut rhs = nalgebra::Vector4::zeros();
    for i in 0..3 {
        for j in 0..3 {
            m[(i, j)] = model.A_d[(i, j)] - if i == j { 1.0 } else { 0.0 };
        }
        m[(i, 3)] = model.B_d[i];
        rhs[i] = -model.d[i];
    }
    m[(3, 2)] = 1.0;
    rhs[3] = setpoint;
    let sol = m.lu().solve(&rhs)?;
    if !sol.iter().all(|v| v.is_finite()) {
        return None;
    }
    let (x, beta) = (Vector3::new(sol[0], sol[1], sol[2]), sol[3]);
    Some(maps.iter().fold(0.0f64, |acc, (r, c, b)| {
        acc.max((r.dot(&x) + c + b * beta - setpoint).abs())
    }))
}

/// The heading at every output point of a sample interval as an affine map of the state and
/// the bias at its start, ψ(kT* + jh) = m_j·x\[k\] + c_j + b_j β_k, j = 0, …, n_s·P − 1,
/// h = T_f/P (the same for every k, since T* is a whole number of fin periods).
///
/// With E = e^{Ah} and Γ = ∫₀^h e^{A(h−s)} ds B0 from one 5×5 block exponential, the
/// constant term's response obeys G₀(t + h) = E G₀(t) + Γ; harmonic w of φ gives exactly
/// ∫₀^t e^{A(t−s)} e^{iws} ds B0 = (iwI − A)⁻¹ (e^{iwt} I − e^{At}) B0, of which only the heading
/// row is formed. `None` near a resonance (iw close to an eigenvalue of A), where the
/// caller falls back to the hybrid plant's maps.
pub fn heading_maps(
    plant: &YawModel,
    fins: &FinData,
    model: &DiscreteModel,
    points_per_period: usize,
) -> Option<Vec<(Vector3<f64>, f64, f64)>> {
    let (a, b0) = (plant.A, plant.B0);
    let h = 1.0 / (model.freq * points_per_period as f64);
    let mut m0 = SMatrix::<f64, 5, 5>::zeros();
    m0.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    m0.fixed_view_mut::<3, 2>(0, 3).copy_from(&b0);
    let e0 = crate::expm::expm(&(m0 * h))?;
    let e: Matrix3<f64> = e0.fixed_view::<3, 3>(0, 0).into_owned();
    let gamma = e0.fixed_view::<3, 2>(0, 3).into_owned();
    let n_h = fins.harmonics();
    let omega = 2.0 * PI * model.freq;
    // Heading rows r_w = e₃ᵀ (iwI − A)⁻¹ of the resolvents.
    let mut rows = Vec::with_capacity(n_h);
    for k in 1..=n_h {
        let w = k as f64 * omega;
        let shifted: Matrix3<Complex<f64>> =
            Matrix3::from_fn(|i, j| Complex::new(-a[(j, i)], if i == j { w } else { 0.0 }));
        let r = shifted
            .lu()
            .solve(&Vector3::new(
                Complex::new(0.0, 0.0),
                Complex::new(0.0, 0.0),
                Complex::new(1.0, 0.0),
            ))?
            .transpose();
        let growth = r.norm();
        if !(r.iter().all(|v| v.re.is_finite() && v.im.is_finite()) && growth * w < 1e6) {
            return None;
        }
        rows.push((w, r));
    }
    // e^{iw·phase} at the output phases of one fin period, per harmonic.
    let turns: Vec<Complex<f64>> = (0..points_per_period)
        .flat_map(|j| {
            rows.iter().map(move |(w, _)| {
                let (sn, cs) = (w * j as f64 * h).sin_cos();
                Complex::new(cs, sn)
            })
        })
        .collect();
    let pair = fins.pair(model.d_cg);
    let n = model.n_s as usize * points_per_period;
    let mut out = Vec::with_capacity(n);
    let mut resp_v = vec![[0.0f64; 2]; 2 * n_h + 1];
    let mut ej = Matrix3::<f64>::identity();
    let mut g0 = nalgebra::Matrix3x2::<f64>::zeros();
    let b0c = b0.map(|x| Complex::new(x, 0.0));
    for j in 0..n {
        let turn = &turns[(j % points_per_period) * n_h..][..n_h];
        // Heading responses (to F_y, to M_z) of each basis function of φ.
        resp_v[0] = [g0[(2, 0)], g0[(2, 1)]];
        let ejb = (ej * b0).map(|x| Complex::new(x, 0.0));
        for (k, (_, r)) in rows.iter().enumerate() {
            let v: RowVector3<Complex<f64>> = *r;
            let rhs = b0c * turn[k] - ejb;
            let val = v * rhs;
            resp_v[2 * k + 1] = [val[0].im, val[1].im];
            resp_v[2 * k + 2] = [val[0].re, val[1].re];
        }
        let (mut c, mut bb) = (0.0, 0.0);
        for (i, rv) in resp_v.iter().enumerate() {
            c += rv[0] * pair.force_c[i] + rv[1] * pair.moment_c[i];
            bb += rv[0] * pair.force_b[i] + rv[1] * pair.moment_b[i];
        }
        out.push((ej.row(2).transpose(), c, bb));
        g0 = e * g0 + gamma;
        ej = e * ej;
    }
    Some(out)
}
