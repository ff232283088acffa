//! What `check.c` computes, in Rust and in either precision ([`Real`]): the replay of the
//! test runs through the exported controller and the step run's loop closed on the exact
//! discrete model, with the largest deviations from bauv's biases. Run in `f32` it is the
//! C's float build operation for operation, so the report states the float build's figures
//! without a C compiler.

use serde::{Deserialize, Serialize};

use super::vectors::Row;
use super::{ControllerData, Real, Runner};
use crate::control::kalman::Measurement;

/// The deviations of one build from bauv's biases \[rad\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Deviation {
    /// Samples replayed (every run).
    pub samples: usize,
    /// Largest |β| of bauv's runs.
    pub largest_beta: f64,
    /// Largest |β − β_bauv| of the replay, over the samples where β is finite.
    pub replay: f64,
    /// Whether a replayed β left double range (the controller's own dynamics, fed bauv's
    /// inputs whatever it answers, can diverge).
    pub replay_diverged: bool,
    /// Samples of the step run's closed loop.
    pub loop_samples: usize,
    /// Largest |β| of bauv's step run.
    pub loop_largest_beta: f64,
    /// Largest |β − β_bauv| of the step run's loop closed on the exact discrete model, over
    /// the samples where β is finite.
    pub closed_loop: f64,
    /// Whether a β of the closed loop left double range.
    pub closed_loop_diverged: bool,
}

impl Deviation {
    /// The replay's deviation relative to the largest |β|.
    pub fn replay_relative(&self) -> f64 {
        relative(self.replay, self.largest_beta)
    }

    /// The closed loop's deviation relative to the step run's largest |β|.
    pub fn closed_loop_relative(&self) -> f64 {
        relative(self.closed_loop, self.loop_largest_beta)
    }
}

fn relative(dev: f64, scale: f64) -> f64 {
    if scale > 0.0 { dev / scale } else { dev }
}

/// `check.c` in arithmetic `T` on the rows of `vectors.csv`.
pub fn deviation<T: Real>(data: &ControllerData, rows: &[Row]) -> Deviation {
    let mut out = Deviation {
        samples: 0,
        largest_beta: 0.0,
        replay: 0.0,
        replay_diverged: false,
        loop_samples: 0,
        loop_largest_beta: 0.0,
        closed_loop: 0.0,
        closed_loop_diverged: false,
    };
    let worse = |dev: &mut f64, diverged: &mut bool, d: f64| {
        if !d.is_finite() {
            *diverged = true;
        } else if d > *dev {
            *dev = d;
        }
    };
    let mut run = "";
    let mut c = Runner::<T>::new(data);
    for r in rows {
        if r.run != run {
            run = &r.run;
            c = Runner::<T>::new(data);
        }
        let beta = c.step_at(r.freq_hz, &r.y, r.psi_ref);
        out.largest_beta = out.largest_beta.max(r.beta.abs());
        worse(
            &mut out.replay,
            &mut out.replay_diverged,
            (beta - r.beta).abs(),
        );
        out.samples += 1;
    }
    let p = &data.design_model;
    let mut x = [0.0f64; 3];
    let mut c = Runner::<T>::new(data);
    for r in rows.iter().filter(|r| r.run == "step") {
        let y = match data.measurement {
            Measurement::Full => vec![x[0], x[1], x[2]],
            Measurement::PsiR => vec![x[2], x[1]],
            Measurement::Psi => vec![x[2]],
        };
        let beta = c.step_at(r.freq_hz, &y, r.psi_ref);
        out.loop_largest_beta = out.loop_largest_beta.max(r.beta.abs());
        worse(
            &mut out.closed_loop,
            &mut out.closed_loop_diverged,
            (beta - r.beta).abs(),
        );
        if !beta.is_finite() {
            break;
        }
        x = std::array::from_fn(|i| {
            p.a[i][0] * x[0] + p.a[i][1] * x[1] + p.a[i][2] * x[2] + p.b[i] * beta + p.d[i]
        });
        out.loop_samples += 1;
    }
    out
}
