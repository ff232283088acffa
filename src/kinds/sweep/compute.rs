//! COMPUTE: [`run`] turns a [`super::SweepStudy`] into [`super::SweepResults`].

use super::*;

use crate::analysis::analyze_model;
use crate::discretize::PeriodMap;
use crate::reachability;
use crate::sim::step::StepSpec;
pub use crate::study::fields::Axis;
use crate::study::fields::ModelSpec;
use crate::sweep::{self, BoundaryPoint, Grid, SweepSettings};

/// A margin map from its cells: the largest disk margin and where, the share of designs with
/// a phase margin over 30°.
fn margin_map(
    ns: u32,
    disk: &[Vec<Option<f64>>],
    phase: &[Vec<Option<f64>>],
    freq: &[f64],
    d_cg: &[f64],
) -> MarginMap {
    let mut best: Option<[f64; 3]> = None;
    let (mut designs, mut over) = (0usize, 0usize);
    for (i, row) in disk.iter().enumerate() {
        for (j, alpha) in row.iter().enumerate() {
            if let Some(alpha) = *alpha {
                designs += 1;
                over += usize::from(phase[i][j].is_some_and(|p| p > 30.0));
                if best.is_none_or(|b| alpha > b[0]) {
                    best = Some([alpha, freq[i], d_cg[j]]);
                }
            }
        }
    }
    MarginMap {
        n_s: ns,
        disk_margin: disk.to_vec(),
        phase_margin_deg: phase.to_vec(),
        best_disk_margin: best,
        phase_margin_over_30: if designs > 0 {
            over as f64 / designs as f64
        } else {
            0.0
        },
    }
}

/// Runs the atlas study.
pub fn run(
    name: &str,
    title: &str,
    model: &ModelSpec,
    study: &SweepStudy,
) -> crate::Result<SweepResults> {
    let a = &study.sweep;
    let settings = SweepSettings {
        vehicle: model.vehicle.clone(),
        fins: model.fins.clone(),
        weights: model.weights,
        step: a.step(study.setpoint_deg),
        feedback: None,
    };
    let freq = a.freq.values();
    let d_cg = a.d_cg.values();
    let grid = Grid {
        freq: freq.clone(),
        d_cg: d_cg.clone(),
        n_s: a.n_s.clone(),
    };
    // Records arrive in grid order: frequency, then n_s, then d_cg.
    let mut modulus = vec![vec![vec![0.0; d_cg.len()]; freq.len()]; a.n_s.len()];
    let mut failed = vec![0usize; a.n_s.len()];
    type Cells = Vec<Vec<Vec<Option<f64>>>>;
    let mut disk: Cells = vec![vec![vec![None; d_cg.len()]; freq.len()]; a.n_s.len()];
    let mut phase: Cells = disk.clone();
    let mut of_disk: Cells = disk.clone();
    let mut of_phase: Cells = disk.clone();
    let mut index = 0usize;
    let mut refused: Option<crate::Error> = None;
    let summary = sweep::run_mapped(
        &grid,
        &SweepSettings {
            // The maps need no step response: one sample is the least the sweep simulates.
            step: StepSpec {
                horizon: 1e-9,
                ..settings.step
            },
            feedback: study.feedback.clone(),
            ..settings.clone()
        },
        |r| {
            (
                r.max_zero_modulus.ok_or(r.reason),
                r.gain.is_none(),
                r.margins.map(|m| (m.disk_margin, m.phase_margin_deg)),
                r.output_feedback
                    .and_then(|f| f.margins)
                    .filter(|m| m.unavailable.is_none())
                    .map(|m| (m.disk_margin, m.phase_margin_deg)),
            )
        },
        |(m, fail, margins, of)| {
            let j = index % d_cg.len();
            let n = (index / d_cg.len()) % a.n_s.len();
            let i = index / (d_cg.len() * a.n_s.len());
            match m {
                Ok(m) => modulus[n][i][j] = m,
                Err(reason) => {
                    refused.get_or_insert_with(|| {
                        crate::Error::invalid(
                            "sweep.n_s",
                            a.n_s[n],
                            format!("at f = {} Hz: {}", freq[i], reason.unwrap_or_default()),
                        )
                    });
                }
            }
            failed[n] += usize::from(fail);
            if let Some((alpha, pm)) = margins {
                disk[n][i][j] = Some(alpha);
                phase[n][i][j] = pm;
            }
            if let Some((alpha, pm)) = of {
                of_disk[n][i][j] = Some(alpha);
                of_phase[n][i][j] = pm;
            }
            index += 1;
            Ok(())
        },
        |_| {},
    )?;
    if let Some(e) = refused {
        return Err(e);
    }
    let (fmin, fmax) = (
        freq.iter().cloned().fold(f64::INFINITY, f64::min),
        freq.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    let fine_freq: Vec<f64> = (0..a.boundary_freq_count)
        .map(|i| fmin + (fmax - fmin) * i as f64 / (a.boundary_freq_count - 1) as f64)
        .collect();
    let boundary = sweep::boundary(
        &Grid {
            freq: fine_freq.clone(),
            d_cg: d_cg.clone(),
            n_s: a.n_s.clone(),
        },
        &settings,
    )?;
    let plant = model.vehicle.model()?;
    let (dmin, dmax) = (
        d_cg.iter().cloned().fold(f64::INFINITY, f64::min),
        d_cg.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    let mut sorted_dcg = d_cg.clone();
    sorted_dcg.sort_by(f64::total_cmp);
    let line_maps = fine_freq
        .iter()
        .map(|&f| PeriodMap::new(&plant, &model.fins, f))
        .collect::<crate::Result<Vec<_>>>()?;
    let line_of = |map: &PeriodMap, ns: u32| -> Option<f64> {
        reachability::lines(map, ns, &sorted_dcg)
            .into_iter()
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
    };
    let maps = a
        .n_s
        .iter()
        .enumerate()
        .map(|(n, &ns)| {
            let stabilizability = fine_freq
                .iter()
                .zip(&line_maps)
                .map(|(&f, map)| StabilizabilityPoint {
                    freq_hz: f,
                    unreachable_d_cg_m: line_of(map, ns),
                })
                .collect();
            let grid = &modulus[n];
            let mut forward: Vec<(f64, f64, f64)> = Vec::new();
            for (i, &f) in freq.iter().enumerate() {
                for (j, &d) in d_cg.iter().enumerate() {
                    if d >= 0.0 {
                        forward.push((f, d, grid[i][j]));
                    }
                }
            }
            let mp: Vec<&(f64, f64, f64)> = forward.iter().filter(|c| c.2 < 1.0).collect();
            let fold = |v: &mut Option<[f64; 2]>, f: f64| {
                *v = Some(v.map_or([f, f], |[lo, hi]| [lo.min(f), hi.max(f)]));
            };
            let mut range = None;
            for c in &mp {
                fold(&mut range, c.0);
            }
            let cells = (freq.len() * d_cg.len()) as f64;
            let bnd: Vec<BoundaryPoint> =
                boundary.iter().filter(|b| b.n_s == ns).copied().collect();
            ZeroMap {
                n_s: ns,
                nonminimum_fraction: modulus[n].iter().flatten().filter(|m| **m >= 1.0).count()
                    as f64
                    / cells,
                max_modulus: modulus[n].clone(),
                boundary_error: bnd
                    .iter()
                    .map(|b| (b.modulus - 1.0).abs())
                    .fold(0.0, f64::max),
                crossings_negative: bnd.iter().filter(|b| b.zero.re < 0.0).count(),
                crossings_positive: bnd.iter().filter(|b| b.zero.re >= 0.0).count(),
                boundary: bnd,
                failed: failed[n],
                stabilizability,
                forward_cells: forward.len(),
                forward_minimum_phase: mp.len(),
                forward_minimum_phase_freq: range,
                forward_minimum_phase_max_d_cg: mp.iter().map(|c| c.1).reduce(f64::max),
            }
        })
        .collect();
    let margin_maps: Vec<MarginMap> = a
        .n_s
        .iter()
        .enumerate()
        .map(|(n, &ns)| margin_map(ns, &disk[n], &phase[n], &freq, &d_cg))
        .collect();
    let feedback_margin_maps: Vec<MarginMap> = if study.feedback.is_some() {
        a.n_s
            .iter()
            .enumerate()
            .map(|(n, &ns)| margin_map(ns, &of_disk[n], &of_phase[n], &freq, &d_cg))
            .collect()
    } else {
        Vec::new()
    };

    let paper_points = PAPER_POINTS
        .iter()
        .map(|&(f, d)| -> crate::Result<PaperPoint> {
            let map = PeriodMap::new(&plant, &model.fins, f)?;
            let p = analyze_model(&map.discrete(4, d)?, &model.weights, &[]);
            Ok(PaperPoint {
                freq_hz: f,
                d_cg_m: d,
                n_s: 4,
                max_zero_modulus: p
                    .transfer
                    .zeros
                    .iter()
                    .map(|z| z.norm())
                    .fold(0.0, f64::max),
                unreachable_d_cg_m: line_of(&map, 4),
            })
        })
        .collect::<crate::Result<Vec<_>>>()?;
    let fine = |lo: f64, hi: f64| -> Vec<f64> {
        (0..=160)
            .map(|i| lo + (hi - lo) * i as f64 / 160.0)
            .collect()
    };
    let trajectory = |parameter: Parameter,
                      fixed: f64,
                      values: Vec<f64>,
                      at: &dyn Fn(f64) -> crate::Result<crate::DiscreteModel>|
     -> crate::Result<Trajectory> {
        let mut t = Trajectory {
            parameter,
            fixed,
            values: values.clone(),
            zeros: Vec::new(),
            gain: Vec::new(),
            spectral_radius: Vec::new(),
        };
        for v in values {
            let p = analyze_model(&at(v)?, &model.weights, &[]);
            t.zeros
                .push(p.transfer.zeros.iter().map(|&z| z.into()).collect());
            t.gain.push(
                p.lqr
                    .as_ref()
                    .ok()
                    .map(|d| [d.gain[0], d.gain[1], d.gain[2], d.gain[3]]),
            );
            t.spectral_radius
                .push(p.lqr.as_ref().ok().map(|d| d.spectral_radius()));
        }
        Ok(t)
    };
    let ns = a.trajectory_n_s;
    let mut trajectories_dcg = Vec::new();
    for &f in &a.trajectory_freqs {
        let map = PeriodMap::new(&plant, &model.fins, f)?;
        let mp = map.multi(ns);
        trajectories_dcg.push(trajectory(Parameter::DCg, f, fine(dmin, dmax), &|d| {
            Ok(map.discrete_with(&mp, d))
        })?);
    }
    let mut trajectories_freq = Vec::new();
    for &d in &a.trajectory_dcgs {
        trajectories_freq.push(trajectory(Parameter::Freq, d, fine(fmin, fmax), &|f| {
            PeriodMap::new(&plant, &model.fins, f)?.discrete(ns, d)
        })?);
    }

    let mut tradeoff = Tradeoff {
        freq: a.tradeoff_freq,
        d_cg: a.tradeoff_d_cg,
        n_s: a.tradeoff_n_s.clone(),
        period: a
            .tradeoff_n_s
            .iter()
            .map(|&n| n as f64 / a.tradeoff_freq)
            .collect(),
        settling_time: Vec::new(),
        max_abs_bias_deg: Vec::new(),
        ripple_deg: Vec::new(),
        wrong_way_deg: Vec::new(),
        intersample_deg: Vec::new(),
        phase_margin_deg: Vec::new(),
        disk_margin: Vec::new(),
        delay_margin_s: Vec::new(),
        sensitivity_peak: Vec::new(),
    };
    let grid = Grid {
        freq: vec![a.tradeoff_freq],
        d_cg: vec![a.tradeoff_d_cg],
        n_s: a.tradeoff_n_s.clone(),
    };
    sweep::run(
        &grid,
        &settings,
        |r| {
            tradeoff
                .settling_time
                .push(r.step.and_then(|s| s.settling_time));
            tradeoff
                .max_abs_bias_deg
                .push(r.step.map(|s| s.max_abs_bias_deg));
            tradeoff.ripple_deg.push(r.step.map(|s| s.ripple_deg));
            tradeoff.wrong_way_deg.push(r.step.map(|s| s.wrong_way_deg));
            tradeoff
                .intersample_deg
                .push(r.step.map(|s| s.intersample_deg));
            let m = r.margins.as_ref();
            tradeoff
                .phase_margin_deg
                .push(m.and_then(|m| m.phase_margin_deg));
            tradeoff.disk_margin.push(m.map(|m| m.disk_margin));
            tradeoff
                .delay_margin_s
                .push(m.and_then(|m| m.delay_margin_s));
            tradeoff
                .sensitivity_peak
                .push(m.map(|m| m.sensitivity_peak));
            Ok(())
        },
        |_| {},
    )?;

    Ok(SweepResults {
        name: name.to_string(),
        title: title.to_string(),
        freq,
        d_cg,
        maps,
        summary,
        trajectories_dcg,
        trajectories_freq,
        trajectory_n_s: ns,
        tradeoff,
        paper_points,
        margin_maps,
        feedback: study.feedback.clone(),
        feedback_margin_maps,
    })
}
