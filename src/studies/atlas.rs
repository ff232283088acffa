//! The design-space atlas: where the pulse transfer function becomes nonminimum phase as the
//! fin frequency, the fin position d_cg and the sampling multiple n_s vary, and what the
//! choice costs in gains, closed-loop speed, bias, intersample ripple and loop margins (the
//! LQR loop broken at the fin input β, from the sweep records).
//!
//! COMPUTE only: [`run`] turns an [`AtlasStudy`] into [`AtlasResults`], plain numbers that
//! serialize both ways; `report::atlas` presents them.

use serde::{Deserialize, Serialize};

use crate::analysis::{Cx, analyze_model};
use crate::discretize::PeriodMap;
use crate::reachability;
use crate::sim::step::StepSpec;
pub use crate::study::fields::Axis;
use crate::study::fields::{FieldError, ModelSpec, at_least_one, finite, positive};
use crate::sweep::{self, BoundaryPoint, Grid, SweepSettings, SweepSummary};

pub use crate::sizing::MAX_AXIS;
pub use crate::sizing::MAX_BOUNDARY_FREQS;
pub use crate::sizing::MAX_DURATION;

/// The payload of a `"kind": "sweep"` study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AtlasStudy {
    /// Heading set point of the steps \[deg\].
    #[serde(default = "default_setpoint_deg")]
    pub setpoint_deg: f64,
    /// The atlas.
    pub sweep: AtlasSpec,
    /// Output feedback: also map the margins of the LQR loop with a Kalman filter from these
    /// measurements in it (`bauv sweep --measure`; none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackSpec>,
}

fn default_setpoint_deg() -> f64 {
    15.0
}

/// The design-space atlas: where the zeros leave the unit disk and what that costs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct AtlasSpec {
    /// Fin frequencies of the maps \[Hz\].
    pub freq: Axis,
    /// Fin positions of the maps \[m\].
    pub d_cg: Axis,
    /// Sampling multiples, one map each.
    pub n_s: Vec<u32>,
    /// Frequencies at which the minimum-phase boundary is located (finer than the map).
    pub boundary_freq_count: usize,
    /// n_s of the zero trajectories and gain curves.
    pub trajectory_n_s: u32,
    /// Frequencies of the zero trajectories against d_cg \[Hz\].
    pub trajectory_freqs: Vec<f64>,
    /// Fin positions of the zero trajectories against frequency \[m\].
    pub trajectory_dcgs: Vec<f64>,
    /// Design point of the n_s trade-off: frequency \[Hz\].
    pub tradeoff_freq: f64,
    /// Design point of the n_s trade-off: fin position \[m\].
    pub tradeoff_d_cg: f64,
    /// n_s values of the trade-off.
    pub tradeoff_n_s: Vec<u32>,
    /// Simulated time of the set-point steps \[s\].
    pub duration: f64,
    /// Intersample points per fin period of the step figures.
    pub points_per_period: usize,
}

impl Default for AtlasSpec {
    fn default() -> Self {
        AtlasSpec {
            freq: Axis::Range {
                start: 2.0,
                stop: 12.0,
                count: 41,
            },
            d_cg: Axis::Range {
                start: -0.3,
                stop: 0.3,
                count: 41,
            },
            n_s: vec![1, 2, 4, 8],
            boundary_freq_count: 201,
            trajectory_n_s: 4,
            trajectory_freqs: vec![6.0, 8.0],
            trajectory_dcgs: vec![0.0, 0.15],
            tradeoff_freq: 8.0,
            tradeoff_d_cg: 0.0,
            tradeoff_n_s: vec![1, 2, 3, 4, 5, 6, 7, 8],
            duration: 30.0,
            points_per_period: 20,
        }
    }
}

impl AtlasSpec {
    /// The set-point step at every point of the atlas.
    pub fn step(&self, setpoint_deg: f64) -> StepSpec {
        StepSpec {
            setpoint_deg,
            horizon: self.duration,
            points_per_period: self.points_per_period,
            ..StepSpec::default()
        }
    }
}

impl AtlasStudy {
    /// Checks every value the atlas will use, before anything is computed.
    pub fn validate(&self) -> Result<(), FieldError> {
        let a = &self.sweep;
        finite("setpoint_deg", self.setpoint_deg)?;
        if let Some(fb) = &self.feedback {
            fb.validate_for("an atlas")
                .map_err(|e| FieldError::from_lib("feedback", e))?;
            if fb.measurement == crate::control::kalman::Measurement::Full {
                return Err(FieldError::bad(
                    "feedback.measurement",
                    "full",
                    "the full state is the atlas's own margin maps; measure psi or psi,r",
                ));
            }
        }
        for (name, axis) in [("sweep.freq", &a.freq), ("sweep.d_cg", &a.d_cg)] {
            let n = match axis {
                Axis::Range { count, .. } => *count,
                Axis::List(v) => v.len(),
            };
            if n > MAX_AXIS {
                return Err(FieldError::bad(
                    name,
                    format!("{n} values"),
                    &format!("at most {MAX_AXIS} values per axis"),
                ));
            }
            if let Axis::Range { start, stop, .. } = axis {
                finite(&format!("{name}.start"), *start)?;
                finite(&format!("{name}.stop"), *stop)?;
            }
            let v = axis.values();
            if v.len() < 2 {
                return Err(FieldError::bad(name, v.len(), "needs at least two values"));
            }
            for x in v {
                finite(name, x)?;
                if name == "sweep.freq" {
                    positive(name, x)?;
                }
            }
        }
        for (name, list) in [
            ("sweep.n_s", &a.n_s),
            ("sweep.tradeoff_n_s", &a.tradeoff_n_s),
        ] {
            if list.is_empty() {
                return Err(FieldError::bad(name, "[]", "needs at least one value"));
            }
            if list.len() > 64 {
                return Err(FieldError::bad(
                    name,
                    format!("a list of {}", list.len()),
                    "at most 64 values",
                ));
            }
            for (i, &n) in list.iter().enumerate() {
                at_least_one(&format!("{name}[{i}]"), n)?;
                if n > 1000 {
                    return Err(FieldError::bad(&format!("{name}[{i}]"), n, "at most 1000"));
                }
            }
        }
        at_least_one("sweep.trajectory_n_s", a.trajectory_n_s)?;
        if !(2..=MAX_BOUNDARY_FREQS).contains(&a.boundary_freq_count) {
            return Err(FieldError::bad(
                "sweep.boundary_freq_count",
                a.boundary_freq_count,
                &format!("must be 2 to {MAX_BOUNDARY_FREQS}"),
            ));
        }
        for (name, list) in [
            ("sweep.trajectory_freqs", &a.trajectory_freqs),
            ("sweep.trajectory_dcgs", &a.trajectory_dcgs),
        ] {
            if list.len() > 10 {
                return Err(FieldError::bad(
                    name,
                    format!("a list of {}", list.len()),
                    "at most 10 values",
                ));
            }
        }
        for (i, f) in a.trajectory_freqs.iter().enumerate() {
            positive(&format!("sweep.trajectory_freqs[{i}]"), *f)?;
        }
        for (i, d) in a.trajectory_dcgs.iter().enumerate() {
            finite(&format!("sweep.trajectory_dcgs[{i}]"), *d)?;
        }
        positive("sweep.tradeoff_freq", a.tradeoff_freq)?;
        finite("sweep.tradeoff_d_cg", a.tradeoff_d_cg)?;
        positive("sweep.duration", a.duration)?;
        if a.duration > MAX_DURATION {
            return Err(FieldError::bad(
                "sweep.duration",
                a.duration,
                &format!("at most {MAX_DURATION} s"),
            ));
        }
        if a.points_per_period == 0 || a.points_per_period > 1000 {
            return Err(FieldError::bad(
                "sweep.points_per_period",
                a.points_per_period,
                "must be 1 to 1000",
            ));
        }
        Ok(())
    }
}

/// Everything the atlas report shows, as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// The paper's design points.
    pub paper_points: Vec<PaperPoint>,
    /// Loop margins of the LQR loop (broken at β) over the map, one per n_s.
    #[serde(default)]
    pub margin_maps: Vec<MarginMap>,
    /// The output-feedback design the feedback maps are of.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackSpec>,
    /// Margins of the LQR loop with the Kalman filter in it (L_LQG at β), one per n_s.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub feedback_margin_maps: Vec<MarginMap>,
}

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

/// The LQR loop's margins, L(z) = K_a (zI − A_a)⁻¹ B_a broken at the fin input β, over
/// (f, d_cg) at one n_s (`None` where there is no stabilizing LQR design or no gain crossover).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct MarginMap {
    /// n_s.
    pub n_s: u32,
    /// Symmetric disk margin α, one row per frequency, one column per d_cg.
    pub disk_margin: Vec<Vec<Option<f64>>>,
    /// Phase margin \[deg\], one row per frequency, one column per d_cg.
    pub phase_margin_deg: Vec<Vec<Option<f64>>>,
    /// The largest disk margin over the map and where: (α, f \[Hz\], d_cg \[m\]).
    pub best_disk_margin: Option<[f64; 3]>,
    /// Fraction of the map's points with a stabilizing design whose phase margin exceeds 30°.
    pub phase_margin_over_30: f64,
}

/// Largest zero modulus over (f, d_cg) at one n_s, with the located boundary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// Largest ||z| − 1| over the located boundary points.
    pub boundary_error: f64,
    /// Boundary points where the crossing zero is on the z = −1 side.
    pub crossings_negative: usize,
    /// Boundary points where the crossing zero is on the z = +1 side.
    pub crossings_positive: usize,
    /// Where the unstable open-loop mode becomes unreachable from β, per frequency of the
    /// boundary grid ([`crate::reachability`]).
    pub stabilizability: Vec<StabilizabilityPoint>,
    /// Map cells with d_cg ≥ 0 (fins at or forward of the cg).
    pub forward_cells: usize,
    /// Of those, the minimum-phase ones (max |z| < 1).
    pub forward_minimum_phase: usize,
    /// Lowest and highest frequency of a minimum-phase cell with d_cg ≥ 0 \[Hz\].
    pub forward_minimum_phase_freq: Option<[f64; 2]>,
    /// Largest d_cg of a minimum-phase cell \[m\].
    pub forward_minimum_phase_max_d_cg: Option<f64>,
}

/// The stabilizability line at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StabilizabilityPoint {
    /// f \[Hz\].
    pub freq_hz: f64,
    /// The d_cg in the map's range where the unstable mode cannot be reached from β \[m\]
    /// (`None`: nowhere in the range).
    pub unreachable_d_cg_m: Option<f64>,
}

/// One of the paper's design points (n_s = 4), as the atlas sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PaperPoint {
    /// f \[Hz\].
    pub freq_hz: f64,
    /// d_cg \[m\].
    pub d_cg_m: f64,
    /// n_s.
    pub n_s: u32,
    /// Largest zero modulus there.
    pub max_zero_modulus: f64,
    /// Where the unstable mode becomes unreachable at this frequency and n_s \[m\].
    pub unreachable_d_cg_m: Option<f64>,
}

/// The paper's four design points (f \[Hz\], d_cg \[m\]), all at n_s = 4.
pub const PAPER_POINTS: [(f64, f64); 4] = [(8.0, 0.0), (8.0, 0.15), (6.0, 0.0), (6.0, 0.15)];

/// The parameter a trajectory varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// Fin position d_cg, at a fixed frequency.
    DCg,
    /// Fin frequency f, at a fixed d_cg.
    Freq,
}

/// Zeros, gains and closed-loop spectral radius along one parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Trajectory {
    /// What varies.
    pub parameter: Parameter,
    /// The value of the other parameter, held fixed (d_cg \[m\] or f \[Hz\]).
    pub fixed: f64,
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// Phase margin of the LQR loop broken at β \[deg\].
    #[serde(default)]
    pub phase_margin_deg: Vec<Option<f64>>,
    /// Symmetric disk margin α of the LQR loop.
    #[serde(default)]
    pub disk_margin: Vec<Option<f64>>,
    /// Delay margin of the LQR loop \[s\].
    #[serde(default)]
    pub delay_margin_s: Vec<Option<f64>>,
    /// Peak of |S| of the LQR loop.
    #[serde(default)]
    pub sensitivity_peak: Vec<Option<f64>>,
}

/// Runs the atlas study.
pub fn run(
    name: &str,
    title: &str,
    model: &ModelSpec,
    study: &AtlasStudy,
) -> crate::Result<AtlasResults> {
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

    Ok(AtlasResults {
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

impl AtlasResults {
    /// Checks results read from a file anyone may have edited (`bauv redraw`): the name, the
    /// axes within the study limits, every map over (f, d_cg) of the axes' shape, every
    /// trajectory and the trade-off with one entry per swept value, each n_s map once.
    pub fn validate(&self) -> Result<(), FieldError> {
        use crate::study::fields::{check_name, length, shape};
        check_name("name", &self.name)?;
        let (nf, nd) = (self.freq.len(), self.d_cg.len());
        for (path, n) in [("freq", nf), ("d_cg", nd)] {
            if n == 0 || n > MAX_AXIS {
                return Err(FieldError::bad(
                    path,
                    format!("an axis of {n} values"),
                    &format!("must hold 1 to {MAX_AXIS} values"),
                ));
            }
        }
        if self.maps.len() > MAX_AXIS || self.margin_maps.len() > MAX_AXIS {
            return Err(FieldError::bad(
                "maps",
                format!("{} maps", self.maps.len().max(self.margin_maps.len())),
                &format!("at most {MAX_AXIS}"),
            ));
        }
        for (i, m) in self.maps.iter().enumerate() {
            at_least_one(&format!("maps[{i}].n_s"), m.n_s)?;
            if self.maps[..i].iter().any(|o| o.n_s == m.n_s) {
                return Err(FieldError::bad(
                    &format!("maps[{i}].n_s"),
                    m.n_s,
                    "is mapped twice",
                ));
            }
            shape(&format!("maps[{i}].max_modulus"), &m.max_modulus, nf, nd)?;
        }
        if self.feedback_margin_maps.len() > MAX_AXIS {
            return Err(FieldError::bad(
                "feedback_margin_maps",
                format!("{} maps", self.feedback_margin_maps.len()),
                &format!("at most {MAX_AXIS} maps"),
            ));
        }
        for (i, m) in self.feedback_margin_maps.iter().enumerate() {
            at_least_one(&format!("feedback_margin_maps[{i}].n_s"), m.n_s)?;
            if self.feedback_margin_maps[..i]
                .iter()
                .any(|o| o.n_s == m.n_s)
            {
                return Err(FieldError::bad(
                    &format!("feedback_margin_maps[{i}].n_s"),
                    m.n_s,
                    "is mapped twice",
                ));
            }
            shape(
                &format!("feedback_margin_maps[{i}].disk_margin"),
                &m.disk_margin,
                nf,
                nd,
            )?;
            shape(
                &format!("feedback_margin_maps[{i}].phase_margin_deg"),
                &m.phase_margin_deg,
                nf,
                nd,
            )?;
        }
        for (i, m) in self.margin_maps.iter().enumerate() {
            at_least_one(&format!("margin_maps[{i}].n_s"), m.n_s)?;
            if self.margin_maps[..i].iter().any(|o| o.n_s == m.n_s) {
                return Err(FieldError::bad(
                    &format!("margin_maps[{i}].n_s"),
                    m.n_s,
                    "is mapped twice",
                ));
            }
            shape(
                &format!("margin_maps[{i}].disk_margin"),
                &m.disk_margin,
                nf,
                nd,
            )?;
            shape(
                &format!("margin_maps[{i}].phase_margin_deg"),
                &m.phase_margin_deg,
                nf,
                nd,
            )?;
        }
        for (name, list) in [
            ("trajectories_dcg", &self.trajectories_dcg),
            ("trajectories_freq", &self.trajectories_freq),
        ] {
            for (i, t) in list.iter().enumerate() {
                let n = t.values.len();
                if n > MAX_AXIS {
                    return Err(FieldError::bad(
                        &format!("{name}[{i}].values"),
                        format!("{n} values"),
                        &format!("at most {MAX_AXIS}"),
                    ));
                }
                length(&format!("{name}[{i}].zeros"), t.zeros.len(), n)?;
                length(&format!("{name}[{i}].gain"), t.gain.len(), n)?;
                length(
                    &format!("{name}[{i}].spectral_radius"),
                    t.spectral_radius.len(),
                    n,
                )?;
            }
        }
        let t = &self.tradeoff;
        let n = t.n_s.len();
        for (name, len) in [
            ("period", t.period.len()),
            ("settling_time", t.settling_time.len()),
            ("max_abs_bias_deg", t.max_abs_bias_deg.len()),
            ("ripple_deg", t.ripple_deg.len()),
            ("wrong_way_deg", t.wrong_way_deg.len()),
            ("intersample_deg", t.intersample_deg.len()),
        ] {
            length(&format!("tradeoff.{name}"), len, n)?;
        }
        // The margins may be absent (results stored before they were added): empty or whole.
        for (name, len) in [
            ("phase_margin_deg", t.phase_margin_deg.len()),
            ("disk_margin", t.disk_margin.len()),
            ("delay_margin_s", t.delay_margin_s.len()),
            ("sensitivity_peak", t.sensitivity_peak.len()),
        ] {
            if len != 0 {
                length(&format!("tradeoff.{name}"), len, n)?;
            }
        }
        Ok(())
    }
}
