//! COMPUTE: [`run`] turns a [`super::PaperStudy`] into [`super::PaperResults`]: the cases
//! simulated with the intersample motion, the claims judged on them, the tunings.

use super::*;

use std::f64::consts::PI;

use super::claims::{self, CaseKey, Evidence};
use crate::analysis::{Cx, DesignSpec, DesignSummary};
use crate::control::inverse::InverseController;
use crate::control::lqr::{self, LqrController, LqrWeights};
use crate::margins::{self, FrequencyResponse, LoopTransfer, Margins};
use crate::metrics::{self, TrackingMetrics};
use crate::sim::step::{self, StepFigures};
use crate::sim::{HybridPlant, TimeResponse};
use crate::study::fields::ModelSpec;
use crate::trace::Trace;
use crate::tune::{self};

/// L(e^{jωT*}) on a log grid up to π/T* with every finite margin frequency in (0, π/T*]
/// added, so that the crossovers and peaks lie on the drawn curve; points where L is not
/// finite are left out (stored results hold no NaN or ∞).
fn loop_response(l: &LoopTransfer, m: &Margins) -> FrequencyResponse {
    let nyquist = l.nyquist_rad_s();
    let mut omega = margins::log_grid(
        nyquist * 10f64.powf(-LOOP_RESPONSE_DECADES),
        nyquist,
        LOOP_RESPONSE_POINTS,
    );
    let lowest = omega[0];
    omega.extend(
        [
            m.gain_crossover_rad_s,
            m.phase_crossover_lower_rad_s,
            m.phase_crossover_upper_rad_s,
            m.pm_over_crossover_rad_s,
            Some(m.disk_margin_rad_s),
            Some(m.sensitivity_peak_rad_s),
            Some(m.complementary_sensitivity_peak_rad_s),
        ]
        .into_iter()
        .flatten()
        .filter(|w| *w > lowest && *w <= nyquist),
    );
    omega.sort_by(f64::total_cmp);
    omega.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * *b);
    let r = margins::frequency_response(l, &omega);
    let keep: Vec<bool> = (0..r.omega_rad_s.len())
        .map(|i| {
            [
                r.re[i],
                r.im[i],
                r.magnitude[i],
                r.phase_deg[i],
                r.sensitivity[i],
                r.complementary_sensitivity[i],
            ]
            .iter()
            .all(|v| v.is_finite())
        })
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&keep)
            .filter_map(|(x, k)| k.then_some(*x))
            .collect()
    };
    FrequencyResponse {
        omega_rad_s: pick(&r.omega_rad_s),
        re: pick(&r.re),
        im: pick(&r.im),
        magnitude: pick(&r.magnitude),
        phase_deg: pick(&r.phase_deg),
        sensitivity: pick(&r.sensitivity),
        complementary_sensitivity: pick(&r.complementary_sensitivity),
    }
}

/// Runs a paper study.
pub fn run(
    name: &str,
    title: &str,
    model: &ModelSpec,
    study: &PaperStudy,
) -> crate::Result<PaperResults> {
    let plant = model.vehicle.model()?;
    let eig = crate::eig::eigenvalues(&nalgebra::DMatrix::from_column_slice(
        3,
        3,
        plant.A.as_slice(),
    ))
    .unwrap_or_default();
    let mut poles: Vec<Cx> = eig.iter().map(|&z| z.into()).collect();
    poles.sort_by(|a, b| b.re.total_cmp(&a.re));
    let model_data = ModelData {
        vehicle: model.vehicle.clone(),
        a: std::array::from_fn(|i| std::array::from_fn(|j| plant.A[(i, j)])),
        b0: std::array::from_fn(|i| std::array::from_fn(|j| plant.B0[(i, j)])),
        directionally_unstable: poles.iter().any(|p| p.re > 1e-12),
        unstable_poles: poles.iter().filter(|p| p.re > 1e-12).copied().collect(),
        open_loop_poles: poles,
    };
    let simulated = study
        .cases
        .iter()
        .map(|c| run_case(model, study, c, true))
        .collect::<crate::Result<Vec<_>>>()?;
    let probe_specs: Vec<CaseSpec> = if study.sections.contains(&Section::Claims) {
        claims::PROBES
            .iter()
            .filter(|(k, _)| !study.cases.iter().any(|c| same_case(c, k)))
            .map(|(k, duration)| CaseSpec {
                name: format!(
                    "probe-{}-{}hz-dcg{}-ns{}",
                    k.controller.label(),
                    k.freq,
                    k.d_cg,
                    k.n_s
                ),
                figure: String::new(),
                controller: k.controller,
                freq: k.freq,
                d_cg: k.d_cg,
                n_s: k.n_s,
                duration: *duration,
                weights: None,
                tracking: Vec::new(),
                paper_zeros: Vec::new(),
            })
            .collect()
    } else {
        Vec::new()
    };
    let probed = probe_specs
        .iter()
        .map(|c| run_case(model, study, c, false))
        .collect::<crate::Result<Vec<_>>>()?;
    let evidence: Vec<Evidence> = simulated
        .iter()
        .chain(&probed)
        .map(|(case, resp, setpoint)| Evidence {
            case,
            response: resp.as_ref(),
            setpoint: *setpoint,
            omega_r: study.reference.omega_r,
            zero_bias_fin: zero_bias_peaks(&model.fins, case.spec.freq),
        })
        .collect();
    let claims = claims::evaluate(&evidence);
    let claims_left_out = claims::left_out(&evidence);
    drop(evidence);
    let cases: Vec<CaseResult> = simulated.into_iter().map(|(c, _, _)| c).collect();
    let probes: Vec<CaseResult> = probed.into_iter().map(|(c, _, _)| c).collect();
    let tuning = if study.sections.contains(&Section::Tuning) {
        study
            .tune
            .iter()
            .map(|t| run_tuning(model, t))
            .collect::<crate::Result<Vec<_>>>()?
    } else {
        Vec::new()
    };
    let output_feedback = if study.sections.contains(&Section::OutputFeedback) {
        Some(super::output_feedback::run(
            model,
            &study.output_feedback.clone().unwrap_or_default(),
            &study.cases,
            study.setpoint_deg,
            &study.reference,
            study.simulation.points_per_period,
        )?)
    } else {
        None
    };
    Ok(PaperResults {
        output_feedback,
        name: name.to_string(),
        title: title.to_string(),
        sections: study.sections.clone(),
        points_per_period: study.simulation.points_per_period,
        model: model_data,
        fin_forcing: fin_forcing(model, &study.fin_forcing),
        cfd_tables: CfdTables::default(),
        cases,
        probes,
        claims,
        claims_left_out,
        tuning,
    })
}

/// Largest |f_y| and |m_y| of one fin over a fin period at `freq` with β = 0 (1024 points).
fn zero_bias_peaks(fins: &crate::fin::FinData, freq: f64) -> [f64; 2] {
    const POINTS: usize = 1024;
    (0..POINTS).fold([0.0f64; 2], |m, i| {
        let t = i as f64 / (POINTS as f64 * freq);
        [
            m[0].max(fins.force(freq, t, 0.0).abs()),
            m[1].max(fins.moment(freq, t, 0.0).abs()),
        ]
    })
}

fn same_case(c: &CaseSpec, k: &CaseKey) -> bool {
    c.controller == k.controller
        && (c.freq - k.freq).abs() < 1e-9
        && (c.d_cg - k.d_cg).abs() < 1e-9
        && c.n_s == k.n_s
}

fn run_tuning(model: &ModelSpec, t: &TuneSpec) -> crate::Result<TuningResult> {
    let plant = model.vehicle.model()?;
    let fins = &model.fins;
    let point = DesignSpec {
        vehicle: model.vehicle.clone(),
        fins: fins.clone(),
        freq: t.freq,
        d_cg: t.d_cg,
        n_s: t.n_s,
        weights: model.weights,
        tracking: Vec::new(),
    };
    let outcome = tune::tune(&point, &t.specs, &t.settings)?;
    let hybrid = HybridPlant::new(
        &plant,
        fins,
        t.operating_point(),
        t.settings.points_per_period,
    )?;
    let discrete = crate::discretize::discretize(&plant, fins, t.operating_point())?;
    type Step = Option<(lqr::LqrDesign, StepFigures, TimeResponse)>;
    let step_spec = t.specs.step(&t.settings);
    let step = |w: &LqrWeights| -> crate::Result<Step> {
        match lqr::design(&discrete, w) {
            Ok(d) => {
                let (f, r) = tune::step_response(&hybrid, &d, &step_spec)?;
                Ok(Some((d, f, r)))
            }
            Err(_) => Ok(None),
        }
    };
    let reference = step(&model.weights)?;
    // Infeasible specs: nothing was tuned, so there is no tuned step to draw.
    let tuned = if outcome.status == tune::TuneStatus::Infeasible {
        None
    } else {
        step(&outcome.weights())?
    };
    let drawn = tuned.is_some() && reference.is_some();
    let robust = match &t.robust {
        Some(r) => Some(tune::tune_robust(&point, &t.specs, &t.settings, r)?),
        None => None,
    };
    let robust_trace = match &robust {
        Some(r) if tuned.is_some() => {
            step(&r.robust.weights())?.map(|(_, _, resp)| Trace::of(&resp))
        }
        _ => None,
    };
    Ok(TuningResult {
        spec: t.clone(),
        outcome,
        reference_weights: model.weights,
        reference_gain: reference
            .as_ref()
            .map(|(d, _, _)| std::array::from_fn(|i| d.gain[i])),
        reference_poles: reference.as_ref().map_or(Vec::new(), |(d, _, _)| {
            d.closed_loop_poles.iter().map(|&z| z.into()).collect()
        }),
        reference: reference.as_ref().map(|(_, f, _)| *f),
        reference_spectral_radius: reference.as_ref().map(|(d, _, _)| d.spectral_radius()),
        reference_margins: reference
            .as_ref()
            .map(|(d, _, _)| margins::of_lqr(d, &discrete)),
        tuned_trace: tuned.filter(|_| drawn).map(|(_, _, r)| Trace::of(&r)),
        reference_trace: reference.filter(|_| drawn).map(|(_, _, r)| Trace::of(&r)),
        robust,
        robust_trace,
    })
}

fn fin_forcing(model: &ModelSpec, spec: &FinForcingSpec) -> FinForcingData {
    let fins = &model.fins;
    let n = 200;
    let phase: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let tf = 1.0 / spec.freq;
    let mut out = FinForcingData {
        freq: spec.freq,
        d_cg: spec.d_cg,
        bias_deg: spec.bias_deg.clone(),
        phase: phase.clone(),
        fin_force: Vec::new(),
        fin_moment: Vec::new(),
        pair_force: Vec::new(),
        pair_moment: Vec::new(),
        mean_fin_force: Vec::new(),
        mean_fin_moment: Vec::new(),
    };
    for &b in &spec.bias_deg {
        let beta = b.to_radians();
        let f: Vec<f64> = phase
            .iter()
            .map(|p| fins.force(spec.freq, p * tf, beta))
            .collect();
        let m: Vec<f64> = phase
            .iter()
            .map(|p| fins.moment(spec.freq, p * tf, beta))
            .collect();
        out.pair_force.push(f.iter().map(|x| 2.0 * x).collect());
        out.pair_moment.push(
            f.iter()
                .zip(&m)
                .map(|(f, m)| 2.0 * (spec.d_cg * f + m))
                .collect(),
        );
        // The constant Fourier term is the period mean.
        out.mean_fin_force.push(fins.f_c[0] + beta * fins.f_b[0]);
        out.mean_fin_moment.push(fins.m_c[0] + beta * fins.m_b[0]);
        out.fin_force.push(f);
        out.fin_moment.push(m);
    }
    out
}

/// A case, its full-resolution response and its set point \[rad\]; `draw` keeps its trace.
fn run_case(
    model: &ModelSpec,
    study: &PaperStudy,
    c: &CaseSpec,
    draw: bool,
) -> crate::Result<(CaseResult, Option<TimeResponse>, Option<f64>)> {
    let weights = c.weights.unwrap_or(model.weights);
    let spec = DesignSpec {
        vehicle: model.vehicle.clone(),
        fins: model.fins.clone(),
        freq: c.freq,
        d_cg: c.d_cg,
        n_s: c.n_s,
        weights,
        tracking: c.tracking.clone(),
    };
    let point = spec.analyze()?;
    let mut design = point.summary(&weights);
    if study.sections.contains(&Section::Margins) {
        point.add_sampled_delay_margins(&mut design, &spec.plant()?, &spec.fins);
    }
    let map = crate::discretize::PeriodMap::new(&spec.plant()?, &spec.fins, c.freq)?;
    design.stabilizability = crate::reachability::near(&map, c.n_s, c.d_cg, STABILIZABILITY_NEAR_M);
    let plant = HybridPlant::new(
        &spec.plant()?,
        &spec.fins,
        c.operating_point(),
        study.simulation.points_per_period,
    )?;
    let zeros = &design.zeros;
    let paper_zero_error = (!c.paper_zeros.is_empty()).then(|| {
        c.paper_zeros
            .iter()
            .map(|p| {
                zeros
                    .iter()
                    .map(|z| ((z.re - p).powi(2) + z.im.powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0f64, f64::max)
    });
    let mut result = CaseResult {
        spec: c.clone(),
        sample_period_s: point.model.period,
        max_zero_modulus: zeros.iter().map(|z| z.modulus).fold(0.0, f64::max),
        paper_zero_error,
        design,
        closed_loop_poles: Vec::new(),
        failure: None,
        metrics: None,
        flags: Vec::new(),
        trace: None,
        loop_response: None,
    };
    if study.sections.contains(&Section::Margins) {
        let l = match c.controller {
            ControllerKind::Optimal => point
                .lqr
                .as_ref()
                .ok()
                .map(|d| margins::lqr_loop(d, &point.model)),
            ControllerKind::Inverse => point
                .inverse
                .as_ref()
                .ok()
                .map(|d| margins::inverse_loop(d, &point.model)),
        };
        if let (Some(l), Some(m)) = (l, result.loop_margins()) {
            result.loop_response = Some(loop_response(&l, m));
        }
    }
    let mut setpoint = None;
    let response = match c.controller {
        ControllerKind::Optimal => match &point.lqr {
            Ok(lqr) => {
                let step = study.case_step(c);
                setpoint = Some(step.setpoint());
                result.closed_loop_poles =
                    lqr.closed_loop_poles.iter().map(|&z| z.into()).collect();
                let mut ctrl = LqrController::new(lqr, step.setpoint());
                Some(plant.simulate(&mut ctrl, step.horizon)?)
            }
            Err(e) => {
                result.failure = Some(e.to_string());
                None
            }
        },
        ControllerKind::Inverse => match &point.inverse {
            Ok(inv) => {
                result.closed_loop_poles = inv
                    .closed_loop_poles(&point.model)
                    .iter()
                    .map(|&z| z.into())
                    .collect();
                let samples = (c.duration / point.model.period).ceil() as usize + 1;
                let mut ctrl = InverseController::with_generator(
                    &point.model,
                    inv,
                    &study.reference.generator(),
                    samples,
                );
                Some(plant.simulate(&mut ctrl, c.duration)?)
            }
            Err(e) => {
                result.failure = Some(e.to_string());
                None
            }
        },
    };
    if let Some(resp) = &response {
        let from = result.design.inverse.relative_degree.unwrap_or(1);
        let m = case_metrics(study, c, &plant, model.vehicle.u, resp, setpoint, from);
        result.flags = flags(&m, &result.design);
        result.metrics = Some(m);
        if draw {
            result.trace = Some(Trace::with_cycles(resp, 1.0 / c.freq));
        }
    }
    Ok((result, response, setpoint))
}

fn flags(m: &CaseMetrics, design: &DesignSummary) -> Vec<Flag> {
    let mut out = Vec::new();
    if m.max_mean_sideslip_deg > SIDESLIP_LIMIT_DEG {
        out.push(Flag::Sideslip {
            max_mean_deg: m.max_mean_sideslip_deg,
            max_instantaneous_deg: m.max_instantaneous_sideslip_deg,
            max_mean_yaw_rate_degps: m.max_mean_yaw_rate_degps,
            limit_deg: SIDESLIP_LIMIT_DEG,
        });
    }
    if m.max_abs_bias_deg > CFD_NEAR * CFD_BIAS_LIMIT_DEG {
        out.push(Flag::BiasOutsideData {
            max_deg: m.max_abs_bias_deg,
            limit_deg: CFD_BIAS_LIMIT_DEG,
        });
    }
    if let Some(s) = &m.step
        && (s.intersample_mean_deg - s.setpoint_deg).abs() > MEAN_OFFSET_DEG
    {
        out.push(Flag::MeanOffset {
            mean_deg: s.intersample_mean_deg,
            setpoint_deg: s.setpoint_deg,
        });
    }
    if let Some(st) = &design.stabilizability {
        out.push(Flag::NearUnreachable {
            line_m: st.unreachable_d_cg_m,
            distance_m: st.distance_m,
        });
    }
    out
}

/// Figures of merit; tracking errors count from sample `tracking_from` (the relative degree).
fn case_metrics(
    study: &PaperStudy,
    c: &CaseSpec,
    plant: &HybridPlant,
    u: f64,
    resp: &TimeResponse,
    setpoint: Option<f64>,
    tracking_from: usize,
) -> CaseMetrics {
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // The vehicle's mean motion: the fin-period means the envelope panels draw.
    let t_end = resp.t.last().copied().unwrap_or(0.0);
    let max_abs_mean = |y: &[f64]| {
        crate::trace::period_stats(&resp.t, y, 1.0 / c.freq, 0.0, t_end)
            .iter()
            .fold(0.0f64, |m, s| m.max(s[0].abs()))
    };
    // One fin: f_y = F_y / 2, m_y = M_z / 2 − d_cg f_y.
    let fin_moment = resp.m_z.iter().zip(&resp.f_y).fold(0.0f64, |m, (mz, fy)| {
        m.max((mz / 2.0 - c.d_cg * fy / 2.0).abs())
    });
    let mut out = CaseMetrics {
        max_abs_bias_deg: max_abs(&resp.beta).to_degrees(),
        max_abs_force_pair: max_abs(&resp.f_y),
        max_abs_moment_pair: max_abs(&resp.m_z),
        max_abs_force_fin: max_abs(&resp.f_y) / 2.0,
        max_abs_moment_fin: fin_moment,
        intersample_deg: step::intersample_deviation(resp, 2.0 * resp.period).to_degrees(),
        max_mean_sideslip_deg: (max_abs_mean(&resp.v) / u).atan().to_degrees(),
        max_instantaneous_sideslip_deg: (max_abs(&resp.v) / u).atan().to_degrees(),
        max_mean_yaw_rate_degps: max_abs_mean(&resp.r).to_degrees(),
        max_abs_yaw_rate_degps: max_abs(&resp.r).to_degrees(),
        step: None,
        tracking: None,
    };
    if let Some(sp) = setpoint {
        let m = study.case_step(c).measure(plant, resp);
        let t_end = resp.t.last().copied().unwrap_or(0.0);
        let stats =
            crate::trace::period_stats(&resp.t, &resp.psi, 1.0 / c.freq, t_end - 5.0, t_end);
        let mean = stats.iter().map(|s| s[0]).sum::<f64>() / stats.len().max(1) as f64;
        out.step = Some(CaseStep {
            setpoint_deg: sp.to_degrees(),
            settling_time: m.settling_time,
            wrong_way_deg: m.wrong_way_deg,
            first_sample_deg: m.first_sample_deg,
            overshoot_deg: m.overshoot_deg,
            ripple_deg: m.ripple_deg,
            terminal_sample_error_deg: m.terminal_sample_error_deg,
            intersample_mean_deg: mean.to_degrees(),
        });
    } else if let Some(m) = TrackingMetrics::measure(resp, tracking_from) {
        let omega = study.reference.omega_r;
        let t_end = resp.t.last().copied().unwrap_or(0.0);
        let window = if omega > 0.0 { 2.0 * PI / omega } else { t_end };
        let t_from = (t_end - window).max(0.0);
        // At the samples the fin-period oscillation is aliased to a constant: the fit judges
        // the slow motion the paper describes.
        let (st, sv, sr) = (&resp.samples.t, &resp.samples.v, &resp.samples.r);
        let whole = TrackingMetrics::measure(resp, 0).map_or(0.0, |w| w.heading_error);
        let gap = resp.y_a.as_ref().map_or(0.0, |ya| {
            resp.psi
                .iter()
                .zip(ya)
                .fold(0.0f64, |m, (p, a)| m.max((p - a).abs()))
        });
        out.tracking = Some(TrackingFigures {
            from_sample: m.from_sample,
            sample_error_deg: m.sample_error.to_degrees(),
            heading_error_deg: m.heading_error.to_degrees(),
            heading_error_run_deg: whole.to_degrees(),
            modified_output_gap_deg: gap.to_degrees(),
            v_sinusoid_r2: metrics::sinusoid_fit_r2(st, sv, omega, t_from),
            r_sinusoid_r2: metrics::sinusoid_fit_r2(st, sr, omega, t_from),
        });
    }
    out
}
