//! The heading rows of one design point (ψ_j = m_j·x\[k\] + γ_j + η_j β_k at the output
//! points of an interval, [`HeadingRows`]) and the periodic steady state at a set point
//! ([`SteadyState`]): what the step meter ([`crate::sim::step`]) and the fast evaluator
//! ([`crate::sim::affine`]) both read.
#![allow(non_snake_case)]

use nalgebra::Matrix3;

use crate::discretize::DiscreteModel;
use crate::sim::{HybridPlant, IntervalMap};

/// The heading rows of one design point: ψ_j = m_j·x\[k\] + γ_j + η_j β_k, stored by
/// component so the evaluation over an interval vectorizes.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingRows {
    pub(crate) m: [Vec<f64>; 3],
    pub(crate) gamma: Vec<f64>,
    pub(crate) eta: Vec<f64>,
    /// j / n: where each output point lies in its interval.
    pub(crate) ramp: Vec<f64>,
    /// max_j |m_j| by component.
    pub(crate) m_max: [f64; 3],
}

impl HeadingRows {
    /// The rows of a plant at its own d_cg.
    pub fn new(plant: &HybridPlant) -> Self {
        let maps = plant.interval_maps();
        let col = |f: &dyn Fn(usize) -> f64| (0..maps.len()).map(f).collect::<Vec<f64>>();
        Self::from_parts(
            [
                col(&|j| maps[j].state[(2, 0)]),
                col(&|j| maps[j].state[(2, 1)]),
                col(&|j| maps[j].state[(2, 2)]),
            ],
            col(&|j| maps[j].drift[2]),
            col(&|j| maps[j].bias[2]),
        )
    }

    pub(crate) fn from_parts(m: [Vec<f64>; 3], gamma: Vec<f64>, eta: Vec<f64>) -> Self {
        let n = gamma.len();
        let m_max = [0, 1, 2].map(|i| m[i].iter().fold(0.0f64, |acc, v| acc.max(v.abs())));
        HeadingRows {
            m,
            gamma,
            eta,
            ramp: (0..n).map(|j| j as f64 / n as f64).collect(),
            m_max,
        }
    }

    /// Output points per sample interval, n_s·points_per_period.
    pub fn len(&self) -> usize {
        self.gamma.len()
    }

    /// True when there are no rows (never for a valid plant).
    pub fn is_empty(&self) -> bool {
        self.gamma.is_empty()
    }

    /// Row j: (m_j, γ_j, η_j).
    pub fn row(&self, j: usize) -> ([f64; 3], f64, f64) {
        (
            [self.m[0][j], self.m[1][j], self.m[2][j]],
            self.gamma[j],
            self.eta[j],
        )
    }

    /// The headings of one interval from sample state `x` and bias `beta` into `psi`,
    /// returning the smallest and largest.
    pub fn interval(&self, psi: &mut [f64], x: [f64; 3], beta: f64) -> (f64, f64) {
        let [x0, x1, x2] = x;
        for ((((p, a), b), c), (g, e)) in psi
            .iter_mut()
            .zip(&self.m[0])
            .zip(&self.m[1])
            .zip(&self.m[2])
            .zip(self.gamma.iter().zip(&self.eta))
        {
            *p = a * x0 + b * x1 + c * x2 + g + e * beta;
        }
        min_max(psi)
    }
}

/// The periodic steady state at the set point with a constant bias: the orbit the heading of
/// any loop with integral action converges to, whatever its gains (T* holds β, so it is the
/// fixed point x̂ = M x̂ + c + b β̂ with ψ̂\[k\] = ψ*, three equations in v̂, r̂, β̂).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyState {
    /// x̂ at the samples (ψ̂ = ψ*).
    pub x: [f64; 3],
    /// β̂ \[rad\].
    pub beta: f64,
    /// max_j |ψ̂_j − ψ*| over the output points of an interval \[rad\].
    pub deviation: f64,
}

impl SteadyState {
    /// The steady state of the sample map `map` (x\[k+1\] = `state` x\[k\] + `drift` +
    /// `bias` β) with heading rows `rows`; `None` when no constant bias holds ψ* (or the
    /// values are not finite). `psi` is scratch of `rows.len()`.
    pub fn new(
        rows: &HeadingRows,
        map: &IntervalMap,
        setpoint: f64,
        psi: &mut [f64],
    ) -> Option<SteadyState> {
        let s = map.state - Matrix3::identity();
        let lhs = Matrix3::new(
            s[(0, 0)],
            s[(0, 1)],
            map.bias[0],
            s[(1, 0)],
            s[(1, 1)],
            map.bias[1],
            s[(2, 0)],
            s[(2, 1)],
            map.bias[2],
        );
        let rhs = -(map.drift + s.column(2) * setpoint);
        let u = lhs.lu().solve(&rhs)?;
        let x = [u[0], u[1], setpoint];
        let (mn, mx) = rows.interval(psi, x, u[2]);
        let deviation = (mx - setpoint).max(setpoint - mn);
        (u.iter().all(|v| v.is_finite()) && deviation.is_finite()).then_some(SteadyState {
            x,
            beta: u[2],
            deviation,
        })
    }

    /// The steady state of a discrete model with heading rows `rows`.
    pub(crate) fn of_model(
        rows: &HeadingRows,
        model: &DiscreteModel,
        setpoint: f64,
        psi: &mut [f64],
    ) -> Option<SteadyState> {
        let map = IntervalMap {
            state: model.A_d,
            drift: model.d,
            bias: model.B_d,
        };
        Self::new(rows, &map, setpoint, psi)
    }
}

/// Smallest and largest value, with four independent lanes so the reduction vectorizes.
pub(crate) fn min_max(v: &[f64]) -> (f64, f64) {
    let mut lo = [f64::INFINITY; 4];
    let mut hi = [f64::NEG_INFINITY; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..4 {
            lo[i] = lo[i].min(c[i]);
            hi[i] = hi[i].max(c[i]);
        }
    }
    for &x in rest {
        lo[0] = lo[0].min(x);
        hi[0] = hi[0].max(x);
    }
    (
        lo.iter().copied().fold(f64::INFINITY, f64::min),
        hi.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}
