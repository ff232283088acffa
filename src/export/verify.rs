//! A schedule verified between its nodes: at every node and at `verify_points` frequencies
//! strictly between two nodes, the exported controller with its interpolated numbers runs
//! on the exact plant at that frequency, frozen there: its closed-loop poles (the loop of
//! `bauv_controller_step_at` at that f on the exact discrete model), its margins at β and its
//! step from rest on the hybrid plant (run by [`super::Runner`], the arithmetic of the C).
//! A schedule whose controller is unstable at any of them is refused, naming the frequency.

use nalgebra::RowVector4;
use serde::{Deserialize, Serialize};

use super::vectors::{kalman_of, model_of};
use super::{Export, Law, Runner};
use crate::error::{Error, Result};
use crate::margins::{LoopTransfer, Margins};
use crate::sim::step::StepSpec;

/// The frozen-point loop at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Point {
    /// Fin frequency \[Hz\].
    pub freq_hz: f64,
    /// Whether it is a node (the numbers as designed there) or between nodes.
    pub node: bool,
    /// Largest closed-loop pole modulus.
    pub spectral_radius: f64,
    /// Symmetric disk margin α of the loop broken at β (0 where withheld).
    pub disk_margin: f64,
    /// Phase margin \[deg\].
    pub phase_margin_deg: Option<f64>,
    /// Lower gain margin.
    pub gain_margin_lower: Option<f64>,
    /// Upper gain margin.
    pub gain_margin_upper: Option<f64>,
    /// ±band settling time of the step \[s\] (`None`: not settled within the horizon).
    pub settling_s: Option<f64>,
    /// Largest |β| of the step \[deg\].
    pub max_bias_deg: f64,
}

/// The verification of a schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Verification {
    /// Every frequency checked, increasing.
    pub points: Vec<Point>,
    /// Index in `points` of the worst point between nodes: the largest spectral radius.
    pub worst_between: usize,
    /// The step the points ran.
    pub step: StepSpec,
}

impl Verification {
    /// The worst point between nodes.
    pub fn worst(&self) -> &Point {
        &self.points[self.worst_between]
    }
}

/// The frequencies checked: each node, and `per_interval` evenly spaced strictly between
/// each pair of neighbours.
pub fn frequencies(nodes: &[f64], per_interval: usize) -> Vec<(f64, bool)> {
    let mut out = Vec::new();
    for (i, &f) in nodes.iter().enumerate() {
        out.push((f, true));
        if let Some(&g) = nodes.get(i + 1) {
            for j in 1..=per_interval {
                out.push((f + (g - f) * j as f64 / (per_interval + 1) as f64, false));
            }
        }
    }
    out
}

/// Verifies a scheduled export (`None` without a schedule); refuses a frequency where the
/// interpolated controller's loop is not stable.
pub fn verify(export: &Export) -> Result<Option<Verification>> {
    let spec = &export.spec;
    if spec.schedule.is_none() {
        return Ok(None);
    }
    let Law::Optimal { setpoint_deg } = spec.law else {
        return Ok(None);
    };
    let data = &export.data;
    let plant = spec.design.plant()?;
    let step = StepSpec {
        setpoint_deg,
        horizon: spec.runs.duration_s,
        points_per_period: 4,
        ..StepSpec::default()
    };
    let nodes: Vec<f64> = data.nodes.iter().map(|n| n.freq_hz).collect();
    let mut points = Vec::new();
    for (f, is_node) in frequencies(&nodes, spec.verify_points) {
        let truth = spec.model_at(f)?;
        let node = data.at(f);
        let gain = RowVector4::from_iterator(node.gain.iter().copied());
        let (i, _) = data.interval(f);
        let (poles, margins): (Vec<nalgebra::Complex<f64>>, Margins) = match &export.designs[i]
            .kalman
        {
            None => {
                let (a, b) = crate::control::lqr::augment(&truth);
                let cl = a - b * gain;
                let poles = crate::eig::eigenvalues(&nalgebra::DMatrix::from_column_slice(
                    4,
                    4,
                    cl.as_slice(),
                ))
                .unwrap_or_default();
                let m = LoopTransfer::state_feedback(&a, &b, &gain, truth.period)
                    .map(|l| crate::margins::margins(&l));
                (poles, m?)
            }
            Some(k) => {
                let kal = kalman_of(k, &node);
                let model = model_of(&truth, &node);
                let poles =
                    crate::control::lqg::closed_loop_eigenvalues_on(&truth, &model, &gain, &kal);
                let l = crate::control::lqg::loop_transfer_on(&truth, &model, &gain, &kal)?;
                (poles, crate::margins::margins(&l))
            }
        };
        let rho = poles.iter().map(|z| z.norm()).fold(f64::NAN, f64::max);
        if poles.is_empty() || rho.is_nan() || rho >= 1.0 {
            return Err(Error::no_solution(
                format!(
                    "f = {f} Hz, d_cg = {} m, n_s = {}",
                    spec.design.d_cg, spec.design.n_s
                ),
                format!(
                    "the scheduled controller, its numbers interpolated between the nodes, does not stabilize the vehicle there (spectral radius {}): add nodes around {f} Hz",
                    crate::error::format_value(rho)
                ),
            ));
        }
        let mut runner = Runner::<f64>::new(data).on_plant(f, step.setpoint(), None);
        let figures = crate::robust::step::step_figures(
            &plant,
            &spec.design.fins,
            &truth,
            &mut runner,
            &step,
            None,
        )?;
        points.push(Point {
            freq_hz: f,
            node: is_node,
            spectral_radius: rho,
            disk_margin: margins.disk_margin,
            phase_margin_deg: margins.phase_margin_deg,
            gain_margin_lower: margins.gain_margin_lower,
            gain_margin_upper: margins.gain_margin_upper,
            settling_s: figures.settling_s,
            max_bias_deg: figures.max_bias_deg,
        });
    }
    let worst_between = points
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.node)
        .max_by(|a, b| a.1.spectral_radius.total_cmp(&b.1.spectral_radius))
        .map_or(0, |(i, _)| i);
    Ok(Some(Verification {
        points,
        worst_between,
        step,
    }))
}
