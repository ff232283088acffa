//! COMPUTE: [`run`] turns a [`super::RobustnessStudy`] into [`super::RobustnessResults`].

use super::*;

use crate::robust::Evaluator;
use crate::robust::atlas::AtlasRequest;
use crate::robust::montecarlo::Figure;
use crate::robust::step::StepRecord;
use crate::study::fields::ModelSpec;
use crate::trace::Trace;

/// Runs the study.
pub fn run(
    name: &str,
    title: &str,
    model: &ModelSpec,
    study: &RobustnessStudy,
) -> crate::Result<RobustnessResults> {
    let mut points = Vec::new();
    for p in &study.points {
        let req = study.request(model, p);
        let ev = Evaluator::new(&req)?;
        let records = ev.samples(0..req.samples as u64)?;
        let summary = ev.summarize(&records)?;
        let cdfs = CDF_FIGURES
            .iter()
            .map(|&f| {
                let mut v: Vec<f64> = records
                    .iter()
                    .filter(|r| r.figures.stable || f == Figure::SpectralRadius)
                    .filter_map(|r| r.figures.value(f))
                    .collect();
                v.sort_by(f64::total_cmp);
                Cdf {
                    figure: f,
                    values: if v.is_empty() {
                        Vec::new()
                    } else {
                        (0..CDF_POINTS)
                            .filter_map(|i| {
                                crate::robust::stats::quantile_sorted(
                                    &v,
                                    i as f64 / (CDF_POINTS - 1) as f64,
                                )
                            })
                            .collect()
                    },
                }
            })
            .collect();
        let mut fan = Vec::new();
        for index in 0..study.fan.min(req.samples) as u64 {
            let mut rec = StepRecord::default();
            let s = ev.sample_with(index, Some(&mut rec))?;
            if !s.figures.stable {
                // Its figures have no step: run it anyway, for the fan's unstable traces.
                ev.record_step(index, &mut rec)?;
            }
            let (t, psi) = crate::trace::decimate(
                &rec.t,
                &rec.psi.iter().map(|x| x.to_degrees()).collect::<Vec<_>>(),
                200,
            );
            fan.push(FanTrace {
                index,
                stable: s.figures.stable,
                t,
                psi_deg: psi,
                beta_deg: rec.beta.iter().map(|b| b.to_degrees()).collect(),
            });
        }
        points.push(PointResults {
            name: p.name.clone(),
            period: p.n_s as f64 / p.freq,
            summary,
            cdfs,
            fan,
        });
    }
    let atlas = match &study.atlas {
        Some(a) => Some(crate::robust::atlas::run(&AtlasRequest {
            vehicle: model.vehicle.clone(),
            fins: model.fins.clone(),
            weights: model.weights,
            uncertainty: study.uncertainty.clone(),
            freq: a.freq.values(),
            d_cg: a.d_cg.values(),
            n_s: a.n_s,
            samples: a.samples,
            seed: study.seed,
        })?),
        None => None,
    };
    let mut tuning = Vec::new();
    for t in &study.tune {
        let point = t.point(model);
        let outcome = crate::tune::tune_robust(&point, &t.specs, &t.settings, &t.tuning(study))?;
        let trace = |w: &crate::control::lqr::LqrWeights| -> crate::Result<Option<Trace>> {
            crate::tune::step_trace(&point, &t.specs, &t.settings, w)
        };
        tuning.push(RobustTuneResult {
            robust_trace: trace(&outcome.robust.weights())?,
            nominal_trace: trace(&outcome.nominal.weights())?,
            spec: t.clone(),
            outcome,
        });
    }
    Ok(RobustnessResults {
        name: name.to_string(),
        title: title.to_string(),
        uncertainty: study.uncertainty.clone(),
        samples: study.samples,
        seed: study.seed,
        setpoint_deg: study.step.setpoint_deg,
        points,
        atlas,
        tuning,
    })
}
