//! Robustness: how a design holds up when the vehicle is not the nominal one, and when the
//! fin actuator and the heading sensor are not ideal.
//!
//! - [`uncertainty`]: which parameters are uncertain, their distributions, and reproducible
//!   samples keyed by (seed, sample index);
//! - [`montecarlo`]: the nominal LQR gain on every sampled plant (each re-discretized
//!   exactly): stability, nonminimum phase, step figures, loop margins, spec probabilities,
//!   the worst sample and a worst-case search, a sensitivity ranking; sharding and merging;
//! - [`realism`]: saturation with anti-windup, rate limit, sensor noise, quantization and a
//!   one-sample delay, as a sampled controller, and the plant effects it builds (a fin servo
//!   lag, wave and current disturbances: [`crate::sim::effects`]);
//! - [`step`]: the step figures of one sampled plant; [`stats`]: intervals and quantiles.

pub mod atlas;
pub mod montecarlo;
pub mod realism;
pub mod stats;
pub mod step;
pub mod uncertainty;

pub use montecarlo::{
    Evaluator, RobustRequest, RobustSummary, SampleRecord, Shard, ShardFile, merge, run, run_shard,
    run_shard_with_progress, run_with_progress,
};
pub use realism::{OnEstimate, Realism, RealisticLqr};
pub use uncertainty::{Distribution, Param, Uncertain, Uncertainty};
