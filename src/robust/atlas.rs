//! The robust atlas: over a grid of (f, d_cg) at one n_s, the probability that the LQR gain
//! designed on the nominal model at each point stabilizes the sampled plants, and the
//! probability that a sampled plant is nonminimum phase.
//!
//! Every grid point sees the same samples (sample j is drawn from the stream of (seed, j)),
//! so the maps vary smoothly; each (frequency, sample) pair costs one exact one-period map
//! ([`PeriodMap::new`]), each grid point one nominal DARE, and each (point, sample) pair the
//! affine d_cg evaluation, the zeros and the closed-loop eigenvalues.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::uncertainty::Uncertainty;
use crate::control::lqr::{self, LqrWeights, augment};
use crate::discretize::PeriodMap;
use crate::error::{Error, Result};
use crate::fin::FinData;
use crate::transfer::PulseTransfer;
use crate::vehicle::Vehicle;

/// Most (grid point × sample) evaluations of one atlas.
pub const MAX_EVALUATIONS: usize = 50_000_000;

/// Probabilities over (f, d_cg) at one n_s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustAtlas {
    /// Frequencies, one row each \[Hz\].
    pub freq: Vec<f64>,
    /// Nominal fin positions, one column each \[m\].
    pub d_cg: Vec<f64>,
    /// n_s.
    pub n_s: u32,
    /// Samples per grid point.
    pub samples: usize,
    /// P(stable) per (f, d_cg); `None` where the nominal model has no stabilizing design.
    pub stable: Vec<Vec<Option<f64>>>,
    /// P(nonminimum phase) per (f, d_cg).
    pub nonminimum_phase: Vec<Vec<f64>>,
    /// Grid points without a nominal design.
    pub no_design: usize,
}

/// Computes the atlas; work is sized first against [`MAX_EVALUATIONS`].
#[allow(clippy::too_many_arguments)]
pub fn robust_atlas(
    vehicle: &Vehicle,
    fins: &FinData,
    weights: &LqrWeights,
    uncertainty: &Uncertainty,
    freq: &[f64],
    d_cg: &[f64],
    n_s: u32,
    samples: usize,
    seed: u64,
) -> Result<RobustAtlas> {
    uncertainty.validate()?;
    weights.validate()?;
    let work = freq.len() * d_cg.len() * samples;
    if work > MAX_EVALUATIONS {
        return Err(Error::invalid(
            "atlas",
            format!("{work} evaluations"),
            format!("frequencies × fin positions × samples must be at most {MAX_EVALUATIONS}"),
        ));
    }
    let draws = (0..samples as u64)
        .map(|j| uncertainty.draw(seed, j, vehicle, fins, 0.0).map(|d| d.0))
        .collect::<Result<Vec<_>>>()?;
    let perturbed = draws
        .iter()
        .map(|d| uncertainty.apply(d, vehicle, fins, 0.0))
        .collect::<Result<Vec<_>>>()?;
    let nominal = vehicle.model()?;
    let rows = freq
        .par_iter()
        .map(|&f| -> Result<(Vec<Option<f64>>, Vec<f64>, usize)> {
            let map = PeriodMap::new(&nominal, fins, f)?;
            let mp = map.multi(n_s);
            let gains: Vec<Option<_>> = d_cg
                .iter()
                .map(|&d| {
                    lqr::design(&map.discrete_with(&mp, d), weights)
                        .ok()
                        .map(|g| g.gain)
                })
                .collect();
            let mut stable = vec![0usize; d_cg.len()];
            let mut nmp = vec![0usize; d_cg.len()];
            for p in &perturbed {
                let sm = PeriodMap::new(&p.vehicle.model()?, &p.fins, f)?;
                let smp = sm.multi(n_s);
                for (j, &d) in d_cg.iter().enumerate() {
                    // p.d_cg is the sample's offset from the nominal position (drawn at 0).
                    let model = sm.discrete_with(&smp, d + p.d_cg);
                    nmp[j] += usize::from(!PulseTransfer::new(&model).is_minimum_phase());
                    if let Some(k) = gains[j] {
                        let (a, b) = augment(&model);
                        stable[j] +=
                            usize::from(crate::riccati::spectral_radius(&(a - b * k)) < 1.0);
                    }
                }
            }
            let n = samples.max(1) as f64;
            Ok((
                gains
                    .iter()
                    .zip(&stable)
                    .map(|(g, &s)| g.map(|_| s as f64 / n))
                    .collect(),
                nmp.iter().map(|&c| c as f64 / n).collect(),
                gains.iter().filter(|g| g.is_none()).count(),
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(RobustAtlas {
        freq: freq.to_vec(),
        d_cg: d_cg.to_vec(),
        n_s,
        samples,
        no_design: rows.iter().map(|r| r.2).sum(),
        stable: rows.iter().map(|r| r.0.clone()).collect(),
        nonminimum_phase: rows.into_iter().map(|r| r.1).collect(),
    })
}
