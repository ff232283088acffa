//! The design-space atlas: where the pulse transfer function becomes nonminimum phase as the
//! fin frequency, the fin position d_cg and the sampling multiple n_s vary, and what the
//! choice costs in gains, closed-loop speed, bias and intersample ripple.

use serde::Serialize;

use crate::analysis::{Cx, analyze_model};
use crate::discretize::PeriodMap;
use crate::sim::step::StepSpec;
use crate::study::{AtlasSpec, Study};
use crate::sweep::{self, BoundaryPoint, Grid, SweepSettings, SweepSummary};

/// Everything the atlas report shows, as plain data.
#[derive(Debug, Clone, Serialize)]
pub struct AtlasResults {
    /// Study name.
    pub name: String,
    /// Report title.
    pub title: String,
    /// Frequencies of the maps \[Hz\].
    pub freq: Vec<f64>,
    /// Fin positions of the maps \[m\].
    pub d_cg: Vec<f64>,
    /// One map per n_s.
    pub maps: Vec<ZeroMap>,
    /// Counts over the map points.
    pub summary: SweepSummary,
    /// Zeros as d_cg varies, one trajectory per frequency.
    pub trajectories_dcg: Vec<Trajectory>,
    /// Zeros as the frequency varies, one trajectory per d_cg.
    pub trajectories_freq: Vec<Trajectory>,
    /// n_s of the trajectories and gain curves.
    pub trajectory_n_s: u32,
    /// The n_s trade-off.
    pub tradeoff: Tradeoff,
}

/// Largest zero modulus over (f, d_cg) at one n_s, with the located boundary.
#[derive(Debug, Clone, Serialize)]
pub struct ZeroMap {
    /// n_s.
    pub n_s: u32,
    /// max |z|, one row per frequency, one column per d_cg.
    pub max_modulus: Vec<Vec<f64>>,
    /// Points where the largest zero crosses |z| = 1.
    pub boundary: Vec<BoundaryPoint>,
    /// Fraction of the map that is nonminimum phase.
    pub nonminimum_fraction: f64,
    /// Points of the map without a stabilizing LQR solution.
    pub failed: usize,
}

/// Zeros, gains and closed-loop spectral radius along one parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Trajectory {
    /// Legend label, e.g. "f = 8 Hz".
    pub label: String,
    /// What varies: "d_cg" or "freq".
    pub parameter: String,
    /// Its values.
    pub values: Vec<f64>,
    /// Zeros at each value.
    pub zeros: Vec<Vec<Cx>>,
    /// K at each value (None where the DARE has no stabilizing solution).
    pub gain: Vec<Option<[f64; 4]>>,
    /// Closed-loop spectral radius at each value.
    pub spectral_radius: Vec<Option<f64>>,
}

/// Switching rate against intersample ripple at one design point.
#[derive(Debug, Clone, Serialize)]
pub struct Tradeoff {
    /// f \[Hz\].
    pub freq: f64,
    /// d_cg \[m\].
    pub d_cg: f64,
    /// n_s values.
    pub n_s: Vec<u32>,
    /// Sample period T* \[s\].
    pub period: Vec<f64>,
    /// ±2 % settling time of the intersample heading \[s\].
    pub settling_time: Vec<Option<f64>>,
    /// max |β| \[deg\].
    pub max_abs_bias_deg: Vec<Option<f64>>,
    /// Steady-state heading ripple, peak to peak \[deg\].
    pub ripple_deg: Vec<Option<f64>>,
    /// Wrong-way swing \[deg\].
    pub wrong_way_deg: Vec<Option<f64>>,
    /// Largest intersample deviation from the sampled line \[deg\].
    pub intersample_deg: Vec<Option<f64>>,
}

/// Runs the atlas study.
pub fn run(study: &Study) -> crate::Result<AtlasResults> {
    let default = AtlasSpec::default();
    let a = study.sweep.as_ref().unwrap_or(&default);
    let settings = SweepSettings {
        vehicle: study.vehicle.clone(),
        fins: study.fins.clone(),
        weights: study.weights,
        step: a.step(study.setpoint_deg),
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
    let mut index = 0usize;
    let summary = sweep::run_mapped(
        &grid,
        &SweepSettings {
            // The maps need no step response: one sample is the least the sweep simulates.
            step: StepSpec {
                horizon: 1e-9,
                ..settings.step
            },
            ..settings.clone()
        },
        |r| (r.max_zero_modulus, r.gain.is_none()),
        |(m, fail)| {
            let j = index % d_cg.len();
            let n = (index / d_cg.len()) % a.n_s.len();
            let i = index / (d_cg.len() * a.n_s.len());
            modulus[n][i][j] = m;
            failed[n] += usize::from(fail);
            index += 1;
            Ok(())
        },
        |_| {},
    )?;
    let (fmin, fmax) = (
        freq.iter().cloned().fold(f64::INFINITY, f64::min),
        freq.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    let fine_freq: Vec<f64> = (0..a.boundary_freq_count)
        .map(|i| fmin + (fmax - fmin) * i as f64 / (a.boundary_freq_count - 1) as f64)
        .collect();
    let boundary = sweep::boundary(
        &Grid {
            freq: fine_freq,
            d_cg: d_cg.clone(),
            n_s: a.n_s.clone(),
        },
        &settings,
    )?;
    let maps = a
        .n_s
        .iter()
        .enumerate()
        .map(|(n, &ns)| {
            let cells = (freq.len() * d_cg.len()) as f64;
            ZeroMap {
                n_s: ns,
                nonminimum_fraction: modulus[n].iter().flatten().filter(|m| **m >= 1.0).count()
                    as f64
                    / cells,
                max_modulus: modulus[n].clone(),
                boundary: boundary.iter().filter(|b| b.n_s == ns).copied().collect(),
                failed: failed[n],
            }
        })
        .collect();

    let plant = study.vehicle.model()?;
    let fine = |lo: f64, hi: f64| -> Vec<f64> {
        (0..=160)
            .map(|i| lo + (hi - lo) * i as f64 / 160.0)
            .collect()
    };
    let (dmin, dmax) = (
        d_cg.iter().cloned().fold(f64::INFINITY, f64::min),
        d_cg.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    let trajectory = |label: String,
                      parameter: &str,
                      values: Vec<f64>,
                      at: &dyn Fn(f64) -> crate::Result<crate::DiscreteModel>|
     -> crate::Result<Trajectory> {
        let mut t = Trajectory {
            label,
            parameter: parameter.into(),
            values: values.clone(),
            zeros: Vec::new(),
            gain: Vec::new(),
            spectral_radius: Vec::new(),
        };
        for v in values {
            let p = analyze_model(&at(v)?, &study.weights, &[]);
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
        let map = PeriodMap::new(&plant, &study.fins, f)?;
        let mp = map.multi(ns);
        trajectories_dcg.push(trajectory(
            format!("f = {f} Hz"),
            "d_cg",
            fine(dmin, dmax),
            &|d| Ok(map.discrete_with(&mp, d)),
        )?);
    }
    let mut trajectories_freq = Vec::new();
    for &d in &a.trajectory_dcgs {
        trajectories_freq.push(trajectory(
            format!("d_cg = {d} m"),
            "freq",
            fine(fmin, fmax),
            &|f| PeriodMap::new(&plant, &study.fins, f)?.discrete(ns, d),
        )?);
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
            Ok(())
        },
        |_| {},
    )?;

    Ok(AtlasResults {
        name: study.name.clone(),
        title: if study.title.is_empty() {
            study.name.clone()
        } else {
            study.title.clone()
        },
        freq,
        d_cg,
        maps,
        summary,
        trajectories_dcg,
        trajectories_freq,
        trajectory_n_s: ns,
        tradeoff,
    })
}
