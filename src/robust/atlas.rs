//! The robust atlas: over a grid of (f, d_cg) at one n_s, the probability that the LQR gain
//! designed on the nominal model at each point stabilizes the sampled plants, and the
//! probability that a sampled plant is nonminimum phase.
//!
//! Every grid point sees the same samples (sample j is drawn from the stream of (seed, j)),
//! so the maps vary smoothly; each (frequency, sample) pair costs one exact one-period map
//! ([`PeriodMap::new`]), each grid point one nominal DARE, and each (point, sample) pair the
//! affine d_cg evaluation, the zeros and the closed-loop eigenvalues.

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::uncertainty::Uncertainty;
use crate::control::lqr::{self, LqrWeights, augment};
use crate::discretize::PeriodMap;
use crate::error::{Error, Result};
use crate::fin::FinData;
use crate::shard::{Shard, ShardKind};
use crate::transfer::PulseTransfer;
use crate::vehicle::Vehicle;

pub use crate::sizing::MAX_EVALUATIONS;

/// Probabilities over (f, d_cg) at one n_s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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

/// What a robust atlas evaluates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AtlasRequest {
    /// The nominal vehicle.
    pub vehicle: Vehicle,
    /// The nominal fins.
    pub fins: FinData,
    /// LQR weights of the nominal design at each point.
    pub weights: LqrWeights,
    /// The uncertain parameters.
    pub uncertainty: Uncertainty,
    /// Frequencies, one row each \[Hz\].
    pub freq: Vec<f64>,
    /// Nominal fin positions, one column each \[m\].
    pub d_cg: Vec<f64>,
    /// n_s.
    pub n_s: u32,
    /// Samples per grid point.
    pub samples: usize,
    /// Seed of the sample streams.
    pub seed: u64,
}

impl AtlasRequest {
    /// Grid points, in order: frequency, then d_cg (index = i_f · |d_cg| + i_d).
    pub fn points(&self) -> usize {
        self.freq.len() * self.d_cg.len()
    }

    /// Checks every value and sizes the work against [`MAX_EVALUATIONS`] before any is done.
    pub fn validate(&self) -> Result<()> {
        self.vehicle.model()?;
        self.fins.validate()?;
        self.weights.validate()?;
        self.uncertainty.validate()?;
        if self.n_s == 0 || self.n_s > 1000 {
            return Err(Error::invalid("n_s", self.n_s, "must be 1 to 1000"));
        }
        // The axes are checked as a sweep's grid (non-empty, positive f, finite d_cg).
        crate::sweep::Grid {
            freq: self.freq.clone(),
            d_cg: self.d_cg.clone(),
            n_s: vec![self.n_s],
        }
        .validate()?;
        if self.samples == 0 {
            return Err(Error::invalid("samples", 0, "must be at least 1"));
        }
        let work = self.points() as u128 * self.samples as u128;
        if work > MAX_EVALUATIONS as u128 {
            return Err(Error::invalid(
                "atlas",
                format!("{work} evaluations"),
                format!("frequencies × fin positions × samples must be at most {MAX_EVALUATIONS}"),
            ));
        }
        Ok(())
    }
}

/// The counts of one grid point over the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PointCounts {
    /// Samples the nominal gain stabilizes (`None`: no nominal design at the point).
    pub stable: Option<usize>,
    /// Sampled plants with a zero on or outside the unit circle.
    pub nonminimum_phase: usize,
}

/// The counts of the grid points of `range` (by index in grid order), in order.
pub fn point_counts(req: &AtlasRequest, range: Range<usize>) -> Result<Vec<PointCounts>> {
    point_counts_with_progress(req, range, &|_| {})
}

/// As [`point_counts`], calling `progress` with the number of the range's grid points done
/// after each frequency row (from whichever thread finished it; the counts only grow).
pub fn point_counts_with_progress(
    req: &AtlasRequest,
    range: Range<usize>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<PointCounts>> {
    req.validate()?;
    let done = std::sync::atomic::AtomicU64::new(0);
    let (vehicle, fins, uncertainty) = (&req.vehicle, &req.fins, &req.uncertainty);
    let nd = req.d_cg.len();
    let draws = (0..req.samples as u64)
        .map(|j| {
            uncertainty
                .draw(req.seed, j, vehicle, fins, 0.0)
                .map(|d| d.0)
        })
        .collect::<Result<Vec<_>>>()?;
    let perturbed = draws
        .iter()
        .map(|d| uncertainty.apply(d, vehicle, fins, 0.0))
        .collect::<Result<Vec<_>>>()?;
    let nominal = vehicle.model()?;
    // The rows the range touches, each cut to its columns in the range.
    let rows: Vec<(usize, Range<usize>)> = (0..req.freq.len())
        .filter_map(|i| {
            let base = i * nd;
            let from = range.start.saturating_sub(base).min(nd);
            let to = range.end.saturating_sub(base).min(nd);
            (from < to).then_some((i, from..to))
        })
        .collect();
    let counts = rows
        .par_iter()
        .map(|(i, cols)| -> Result<Vec<PointCounts>> {
            let f = req.freq[*i];
            let d_cg = &req.d_cg[cols.clone()];
            let map = PeriodMap::new(&nominal, fins, f)?;
            let mp = map.multi(req.n_s);
            let gains: Vec<Option<_>> = d_cg
                .iter()
                .map(|&d| {
                    lqr::design(&map.discrete_with(&mp, d), &req.weights)
                        .ok()
                        .map(|g| g.gain)
                })
                .collect();
            let mut stable = vec![0usize; d_cg.len()];
            let mut nmp = vec![0usize; d_cg.len()];
            for p in &perturbed {
                let sm = PeriodMap::new(&p.vehicle.model()?, &p.fins, f)?;
                let smp = sm.multi(req.n_s);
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
            progress(
                done.fetch_add(d_cg.len() as u64, std::sync::atomic::Ordering::Relaxed)
                    + d_cg.len() as u64,
            );
            Ok(gains
                .iter()
                .zip(stable.iter().zip(&nmp))
                .map(|(g, (&s, &n))| PointCounts {
                    stable: g.map(|_| s),
                    nonminimum_phase: n,
                })
                .collect())
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(counts.into_iter().flatten().collect())
}

/// The atlas of the counts of every grid point, in grid order.
pub(crate) fn assemble(req: &AtlasRequest, counts: &[PointCounts]) -> RobustAtlas {
    let n = req.samples.max(1) as f64;
    let nd = req.d_cg.len().max(1);
    RobustAtlas {
        freq: req.freq.clone(),
        d_cg: req.d_cg.clone(),
        n_s: req.n_s,
        samples: req.samples,
        no_design: counts.iter().filter(|c| c.stable.is_none()).count(),
        stable: counts
            .chunks(nd)
            .map(|row| row.iter().map(|c| c.stable.map(|s| s as f64 / n)).collect())
            .collect(),
        nonminimum_phase: counts
            .chunks(nd)
            .map(|row| row.iter().map(|c| c.nonminimum_phase as f64 / n).collect())
            .collect(),
    }
}

/// Computes the whole atlas of a request.
pub fn run(req: &AtlasRequest) -> Result<RobustAtlas> {
    run_with_progress(req, &|_| {})
}

/// As [`run`], calling `progress` with the number of grid points done (see
/// [`point_counts_with_progress`]).
pub fn run_with_progress(
    req: &AtlasRequest,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RobustAtlas> {
    Ok(assemble(
        req,
        &point_counts_with_progress(req, 0..req.points(), progress)?,
    ))
}

/// The `format_version` of the `bauv robust-atlas --json` object ([`RobustAtlas`], as
/// [`crate::store::Versioned`]).
pub const ATLAS_FORMAT_VERSION: &str = "1";

/// A robust-atlas shard file (`bauv robust-atlas --shard K/M --out FILE`): the request, the
/// shard, and the counts of its slice of the grid points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AtlasShardFile {
    /// [`crate::shard::SHARD_FORMAT_VERSION`].
    pub format_version: String,
    /// Always [`ShardKind::RobustAtlas`].
    pub kind: ShardKind,
    /// The whole atlas's request.
    pub request: AtlasRequest,
    /// Which shard.
    pub shard: Shard,
    /// The counts of its grid points, in grid order.
    pub points: Vec<PointCounts>,
}

impl AtlasShardFile {
    /// Checks every grid point's counts against the request before they are believed: at
    /// most the request's samples each; the error names the point's path (`points[2].stable`).
    pub fn check_records(&self) -> Result<()> {
        let n = self.request.samples;
        for (j, c) in self.points.iter().enumerate() {
            for (name, v) in [
                ("stable", c.stable),
                ("nonminimum_phase", Some(c.nonminimum_phase)),
            ] {
                if let Some(v) = v.filter(|v| *v > n) {
                    return Err(Error::invalid(
                        format!("points[{j}].{name}"),
                        v,
                        format!("a count of at most the request's {n} samples"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Evaluates one shard of the atlas.
pub fn run_shard(req: &AtlasRequest, shard: Shard) -> Result<AtlasShardFile> {
    run_shard_with_progress(req, shard, &|_| {})
}

/// As [`run_shard`], calling `progress` with the number of the shard's grid points done.
pub fn run_shard_with_progress(
    req: &AtlasRequest,
    shard: Shard,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<AtlasShardFile> {
    shard.validate()?;
    let r = shard.range(req.points());
    Ok(AtlasShardFile {
        format_version: crate::shard::SHARD_FORMAT_VERSION.into(),
        kind: ShardKind::RobustAtlas,
        request: req.clone(),
        shard,
        points: point_counts_with_progress(req, r.start as usize..r.end as usize, progress)?,
    })
}

/// The atlas of shards already in K order, one each of the same request (see
/// [`crate::shard::check_set`]); each must hold exactly its slice.
pub fn merge(shards: &[AtlasShardFile]) -> Result<RobustAtlas> {
    let first = shards
        .first()
        .ok_or_else(|| Error::invalid("shards", "none", "needs at least one shard file"))?;
    // The request is checked before any size it declares is trusted.
    first.request.validate()?;
    let mut counts = Vec::with_capacity(first.request.points());
    for (k, s) in shards.iter().enumerate() {
        let r = s.shard.range(first.request.points());
        if s.request != first.request || s.shard.k != k || s.shard.m != shards.len() {
            return Err(Error::invalid(
                "shards",
                format!("shard {}/{}", s.shard.k, s.shard.m),
                format!("expected shard {k}/{} of the same request", shards.len()),
            ));
        }
        if s.points.len() as u64 != r.end - r.start {
            return Err(Error::invalid(
                "shards",
                format!("shard {}/{}", s.shard.k, s.shard.m),
                format!("does not hold exactly points {}..{}", r.start, r.end),
            ));
        }
        s.check_records()?;
        counts.extend_from_slice(&s.points);
    }
    Ok(assemble(&first.request, &counts))
}
