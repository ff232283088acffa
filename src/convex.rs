//! Small dense LPs and QPs, solved with Clarabel's interior-point method.
//!
//! ```text
//! minimize ½ xᵀ H x + cᵀ x   subject to   G x ≤ h,  E x = e
//! ```
//!
//! Rows are kept sparse, as (column, value) terms, and handed to Clarabel as a compressed
//! sparse column matrix.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
};
use serde::Serialize;
use thiserror::Error;

/// A QP (an LP when H = 0) in `n` variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Qp {
    n: usize,
    hessian: Vec<(usize, usize, f64)>,
    linear: Vec<f64>,
    ineq: Vec<(Vec<(usize, f64)>, f64)>,
    eq: Vec<(Vec<(usize, f64)>, f64)>,
}

/// Why a QP has no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum QpFailure {
    /// The constraints admit no point (Clarabel returned a certificate).
    #[error("the constraints are infeasible")]
    Infeasible,
    /// The objective is unbounded below.
    #[error("the objective is unbounded")]
    Unbounded,
    /// The solver stopped without an answer (iteration limit, numerical trouble).
    #[error("the solver did not converge")]
    NotConverged,
}

/// A solved QP.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The minimizer.
    pub x: Vec<f64>,
    /// The objective value.
    pub objective: f64,
}

impl Qp {
    /// An empty problem in `n` variables (objective 0, no constraints).
    pub fn new(n: usize) -> Self {
        Qp {
            n,
            hessian: Vec::new(),
            linear: vec![0.0; n],
            ineq: Vec::new(),
            eq: Vec::new(),
        }
    }

    /// Number of variables.
    pub fn variables(&self) -> usize {
        self.n
    }

    /// Number of inequality rows.
    pub fn inequalities(&self) -> usize {
        self.ineq.len()
    }

    /// Adds `value` to the linear objective coefficient of variable `i`.
    pub fn add_linear(&mut self, i: usize, value: f64) {
        self.linear[i] += value;
    }

    /// Adds `value` to H\[i\]\[j\] and H\[j\]\[i\] (once if i = j): the objective gains
    /// ½·value·xᵢ² on the diagonal, value·xᵢxⱼ off it.
    pub fn add_quadratic(&mut self, i: usize, j: usize, value: f64) {
        let (r, c) = if i <= j { (i, j) } else { (j, i) };
        self.hessian.push((r, c, value));
    }

    fn sparse(&self, a: &[f64]) -> Vec<(usize, f64)> {
        debug_assert_eq!(a.len(), self.n);
        a.iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(i, v)| (i, *v))
            .collect()
    }

    /// Adds the row `a·x ≤ b` (`a` dense, of length n).
    pub(crate) fn leq(&mut self, a: Vec<f64>, b: f64) {
        let terms = self.sparse(&a);
        self.ineq.push((terms, b));
    }

    /// Adds the row `Σ aⱼ x_{iⱼ} ≤ b` from (i, a) terms.
    pub(crate) fn leq_terms(&mut self, terms: Vec<(usize, f64)>, b: f64) {
        debug_assert!(terms.iter().all(|(i, _)| *i < self.n));
        self.ineq.push((terms, b));
    }

    /// Adds the row `a·x = b` (`a` dense, of length n).
    pub fn equal(&mut self, a: Vec<f64>, b: f64) {
        let terms = self.sparse(&a);
        self.eq.push((terms, b));
    }

    /// Adds the row `Σ aⱼ x_{iⱼ} = b` from (i, a) terms.
    pub(crate) fn equal_terms(&mut self, terms: Vec<(usize, f64)>, b: f64) {
        debug_assert!(terms.iter().all(|(i, _)| *i < self.n));
        self.eq.push((terms, b));
    }

    /// Adds `lo ≤ xᵢ ≤ hi` (either side may be infinite).
    pub fn bound(&mut self, i: usize, lo: f64, hi: f64) {
        if hi.is_finite() {
            self.leq_terms(vec![(i, 1.0)], hi);
        }
        if lo.is_finite() {
            self.leq_terms(vec![(i, -1.0)], -lo);
        }
    }

    /// Solves the problem. Deterministic: the same problem gives the same bits.
    pub fn solve(&self) -> Result<QpSolution, QpFailure> {
        let n = self.n;
        // Hessian: upper triangle, duplicates summed, by columns.
        let mut h = vec![vec![0.0; n]; n];
        for &(r, c, v) in &self.hessian {
            h[c][r] += v;
        }
        let mut colptr = vec![0];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for (c, col) in h.iter().enumerate() {
            for (r, &v) in col.iter().enumerate().take(c + 1) {
                if v != 0.0 {
                    rowval.push(r);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        let hess = CscMatrix::new(n, n, colptr, rowval, nzval);

        let rows: Vec<&(Vec<(usize, f64)>, f64)> = self.eq.iter().chain(&self.ineq).collect();
        let m = rows.len();
        // Bucket the terms by column, rows ascending; repeated (row, column) terms summed.
        let mut columns: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for (r, (terms, _)) in rows.iter().enumerate() {
            for &(c, v) in terms {
                match columns[c].last_mut() {
                    Some((last, acc)) if *last == r => *acc += v,
                    _ => columns[c].push((r, v)),
                }
            }
        }
        let mut colptr = vec![0];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for col in &columns {
            for &(r, v) in col {
                if v != 0.0 {
                    rowval.push(r);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, n, colptr, rowval, nzval);
        let b: Vec<f64> = rows.iter().map(|(_, b)| *b).collect();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        if !self.eq.is_empty() {
            cones.push(ZeroConeT(self.eq.len()));
        }
        if !self.ineq.is_empty() {
            cones.push(NonnegativeConeT(self.ineq.len()));
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .build()
            .map_err(|_| QpFailure::NotConverged)?;
        let mut solver = DefaultSolver::new(&hess, &self.linear, &a, &b, &cones, settings)
            .map_err(|_| QpFailure::NotConverged)?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(QpSolution {
                x: sol.x.clone(),
                objective: sol.obj_val,
            }),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Err(QpFailure::Infeasible)
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                Err(QpFailure::Unbounded)
            }
            _ => Err(QpFailure::NotConverged),
        }
    }
}
