//! The brute-force baseline the tuner is measured against: log-uniform random diagonal
//! weights (μ = 1) over the bounds of the search, each judged on the exact intersample step
//! by the fast evaluator with the merit of the tuner.

use rayon::prelude::*;

use super::global::Judge;
use super::grid::Grid;
use super::refine::{LOG_Q_MAX, LOG_Q_MIN};
use super::{TuneSettings, TuneSpecs};
use crate::analysis::DesignSpec;
use crate::discretize::discretize;
use crate::error::Result;
use crate::sim::HybridPlant;

/// The best of a random search.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomSearch {
    /// Weights evaluated.
    pub evaluations: usize,
    /// The best weights' diagonal Q (μ = 1).
    pub q: [f64; 4],
    /// Whether they meet every spec (with the tuner's tolerance).
    pub met: bool,
    /// Their largest normalized spec violation (the tuner's `worst_violation`).
    pub worst_violation: f64,
}

/// `n` log-uniform random diagonal weights from `seed` (SplitMix64, one stream per point, so
/// the result does not depend on the thread count), the best by the tuner's merit.
pub fn random_search(
    point: &DesignSpec,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    n: usize,
    seed: u64,
) -> Result<RandomSearch> {
    specs.validate("")?;
    settings.validate("")?;
    let step = specs.step(settings);
    let model = point.plant()?;
    let discrete = discretize(&model, &point.fins, point.operating_point())?;
    let plant = HybridPlant::new(
        &model,
        &point.fins,
        point.operating_point(),
        step.points_per_period,
    )?;
    let grid = Grid::new(discrete, &plant, &step);
    let judge = Judge {
        grid: &grid,
        step: &step,
        specs,
        duration: settings.duration,
    };
    let thetas: Vec<Vec<f64>> = (0..n as u64)
        .into_par_iter()
        .map(|i| {
            let mut state = seed ^ i.wrapping_mul(0xD1B5_4A32_D192_ED03);
            (0..4)
                .map(|_| LOG_Q_MIN + uniform(&mut state) * (LOG_Q_MAX - LOG_Q_MIN))
                .collect()
        })
        .collect();
    let merits = judge.merits(&thetas);
    let best = (0..n)
        .min_by(|&a, &b| merits[a].cmp(&merits[b]).then(a.cmp(&b)))
        .expect("at least one point");
    Ok(RandomSearch {
        evaluations: n,
        q: [0, 1, 2, 3].map(|i| thetas[best][i].exp()),
        met: merits[best].met,
        worst_violation: merits[best].worst,
    })
}

/// A uniform number in \[0, 1) from SplitMix64.
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}
