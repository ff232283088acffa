//! The paper's Sec. 6 and 7 statements (MODEL.md §7) as data: each claim is a row naming the
//! case(s), the paper's words, the quantity measured and the comparison it must pass, and one
//! function ([`evaluate`]) judges every row against the simulated cases. A statement with
//! several parts (a force *and* a moment bound) is several rows with the same words.

use serde::{Deserialize, Serialize};

use super::paper::{CaseResult, ControllerKind};

/// A case of the paper's grid, by controller and design point (n_s = 4 throughout).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CaseKey {
    /// Controller.
    pub controller: ControllerKind,
    /// Fin frequency \[Hz\].
    pub freq: f64,
    /// Fin position \[m\].
    pub d_cg: f64,
}

/// A figure of one case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "metric", rename_all = "snake_case")]
pub enum Metric {
    /// ±2 % settling time of the intersample heading \[s\] (not settled: +∞).
    SettlingTime,
    /// Largest |β| \[deg\].
    MaxBias,
    /// Peak-to-peak heading over the last 5 s \[deg\].
    Ripple,
    /// Largest |ψ\[k\] − ψ*| over the samples of the last 5 s \[deg\].
    TerminalSampleError,
    /// Largest heading opposite to the set point \[deg\].
    WrongWay,
    /// Largest distance of ψ(t) from the line through the samples \[deg\].
    Intersample,
    /// Largest |f_y| of one fin \[N\].
    FinForce,
    /// Largest |m_y| of one fin \[N·m\].
    FinMoment,
    /// max |y_a\[k\] − y_r\[k\]| from the relative degree on \[deg\].
    SampleTrackingError,
    /// max |ψ(t) − y_r(t)| from the relative degree on \[deg\].
    HeadingTrackingError,
    /// R² of a sinusoid at ω_r fitted to the sampled v.
    SwaySinusoidR2,
    /// R² of a sinusoid at ω_r fitted to the sampled r.
    YawRateSinusoidR2,
    /// Phase margin of the case's loop broken at β \[deg\] (the LQR loop for an optimal case,
    /// the inverse controller's feedback loop for an inverse one; see
    /// [`CaseResult::loop_margins`]).
    PhaseMargin,
    /// Symmetric disk margin α of the case's loop broken at β.
    DiskMargin,
    /// Peak of |S| = |1/(1 + L)| of the case's loop broken at β.
    SensitivityPeak,
    /// Distance from `target` to the nearest zero of G(z).
    ZeroDistance {
        /// The zero the paper prints.
        target: f64,
    },
}

/// What a claim measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "of", rename_all = "snake_case")]
pub enum Quantity {
    /// A figure of one case.
    Value {
        /// The figure.
        metric: Metric,
        /// The case.
        case: CaseKey,
    },
    /// A figure of one case divided by the same figure of another.
    Ratio {
        /// The figure.
        metric: Metric,
        /// The case measured.
        case: CaseKey,
        /// The case it is compared with.
        against: CaseKey,
    },
    /// A figure of one case minus the same figure of another.
    Difference {
        /// The figure.
        metric: Metric,
        /// The case measured.
        case: CaseKey,
        /// The case it is compared with.
        against: CaseKey,
    },
}

/// The test a quantity must pass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "test", content = "bound", rename_all = "snake_case")]
pub enum Comparison {
    /// quantity < bound.
    Below(f64),
    /// quantity > bound.
    Above(f64),
    /// |quantity| ≤ bound.
    AbsAtMost(f64),
    /// |quantity − target| ≤ tolerance: (target, tolerance).
    Within(f64, f64),
}

/// One claim: the paper's case, its words and how they are judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Claim {
    /// The paper's case, e.g. "Case 1 (optimal, 8 Hz, d_cg = 0)".
    pub case: &'static str,
    /// The paper's statement.
    pub statement: &'static str,
    /// What is measured.
    pub quantity: Quantity,
    /// The test.
    pub comparison: Comparison,
}

/// A claim with what was measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClaimResult {
    /// The paper's case.
    pub case: String,
    /// The paper's statement.
    pub statement: String,
    /// What is measured.
    pub quantity: Quantity,
    /// The test.
    pub comparison: Comparison,
    /// The measured value (`null` when not evaluated or not finite, e.g. never settled).
    pub measured: Option<f64>,
    /// The operands of a difference or ratio: the case's value, then the other's.
    pub operands: Vec<Option<f64>>,
    /// The bound of the test (the tolerance of [`Comparison::Within`]).
    pub bound: f64,
    /// Whether the claim holds (`null`: a case it needs is missing or failed).
    pub holds: Option<bool>,
}

use ControllerKind::{Inverse, Optimal};

const fn key(controller: ControllerKind, freq: f64, d_cg: f64) -> CaseKey {
    CaseKey {
        controller,
        freq,
        d_cg,
    }
}

const O80: CaseKey = key(Optimal, 8.0, 0.0);
const O815: CaseKey = key(Optimal, 8.0, 0.15);
const O60: CaseKey = key(Optimal, 6.0, 0.0);
const O615: CaseKey = key(Optimal, 6.0, 0.15);
const I80: CaseKey = key(Inverse, 8.0, 0.0);
const I815: CaseKey = key(Inverse, 8.0, 0.15);
const I60: CaseKey = key(Inverse, 6.0, 0.0);
const I615: CaseKey = key(Inverse, 6.0, 0.15);

const fn value(metric: Metric, case: CaseKey) -> Quantity {
    Quantity::Value { metric, case }
}

const fn diff(metric: Metric, case: CaseKey, against: CaseKey) -> Quantity {
    Quantity::Difference {
        metric,
        case,
        against,
    }
}

const fn ratio(metric: Metric, case: CaseKey, against: CaseKey) -> Quantity {
    Quantity::Ratio {
        metric,
        case,
        against,
    }
}

const fn claim(
    case: &'static str,
    statement: &'static str,
    quantity: Quantity,
    comparison: Comparison,
) -> Claim {
    Claim {
        case,
        statement,
        quantity,
        comparison,
    }
}

const C1: &str = "Case 1 (optimal, 8 Hz, d_cg = 0)";
const C1B: &str = "Case 1 (optimal, 8 Hz, d_cg = 0.15 m)";
const C2: &str = "Case 2 (optimal, 6 Hz, d_cg = 0)";
const C2B: &str = "Case 2 (optimal, 6 Hz, d_cg = 0.15 m)";
const C3: &str = "Case 3 (inverse, 8 Hz, d_cg = 0)";
const C3B: &str = "Case 3 (inverse, 8 Hz, d_cg = 0.15 m)";
const C4: &str = "Case 4 (inverse, 6 Hz, d_cg = 0)";
const C4B: &str = "Case 4 (inverse, 6 Hz, d_cg = 0.15 m)";
const CC: &str = "Conclusions";

/// The paper offers its weights as a working design without a robustness check; the rows
/// with these words judge that against conventional bounds at the fin input.
const ROBUST: &str = "the paper's weights give a usable, robust regulator (implied; judged against the \
    conventional bounds phase margin > 30° and |S| peak < 2, i.e. 6 dB, at the fin input β)";

use Comparison::{Above, AbsAtMost, Below, Within};
use Metric::*;

/// The claims checked, in the paper's order.
pub const CLAIMS: &[Claim] = &[
    claim(
        C1,
        "set point reached in about 5 s",
        value(SettlingTime, O80),
        Within(5.0, 1.0),
    ),
    claim(C1, "bias angle below 3°", value(MaxBias, O80), Below(3.0)),
    claim(
        C1,
        "intersample oscillation of tiny amplitude",
        value(Ripple, O80),
        Below(0.5),
    ),
    claim(
        C1,
        "in the terminal phase the samples equal ψ*",
        value(TerminalSampleError, O80),
        Below(1e-3),
    ),
    claim(C1, ROBUST, value(PhaseMargin, O80), Above(30.0)),
    claim(C1, ROBUST, value(SensitivityPeak, O80), Below(2.0)),
    claim(
        C1B,
        "zeros at 1.48 and −0.75",
        value(ZeroDistance { target: 1.48 }, O815),
        Below(0.02),
    ),
    claim(
        C1B,
        "zeros at 1.48 and −0.75",
        value(ZeroDistance { target: -0.75 }, O815),
        Below(0.01),
    ),
    claim(
        C1B,
        "heading first swings the wrong way",
        value(WrongWay, O815),
        Above(0.1),
    ),
    claim(
        C1B,
        "settling takes longer than with d_cg = 0",
        diff(SettlingTime, O815, O80),
        Above(0.0),
    ),
    claim(
        C2,
        "zeros at −1.6813 and 0.0331",
        value(ZeroDistance { target: -1.6813 }, O60),
        Below(1e-4),
    ),
    claim(
        C2,
        "zeros at −1.6813 and 0.0331",
        value(ZeroDistance { target: 0.0331 }, O60),
        Below(1e-4),
    ),
    claim(
        C2,
        "larger intersample oscillation than at 8 Hz",
        diff(Ripple, O60, O80),
        Above(0.0),
    ),
    claim(
        C2,
        "convergence time almost the same as at 8 Hz",
        diff(SettlingTime, O60, O80),
        AbsAtMost(1.5),
    ),
    claim(
        C2,
        "larger bias angle than at 8 Hz",
        diff(MaxBias, O60, O80),
        Above(0.0),
    ),
    claim(
        C2,
        "|F_y| < 60 N and |M_z| < 1 N·m",
        value(FinForce, O60),
        Below(60.0),
    ),
    claim(
        C2,
        "|F_y| < 60 N and |M_z| < 1 N·m",
        value(FinMoment, O60),
        Below(1.0),
    ),
    claim(C2, ROBUST, value(PhaseMargin, O60), Above(30.0)),
    claim(C2, ROBUST, value(SensitivityPeak, O60), Below(2.0)),
    claim(
        C2B,
        "zeros at 1.7138 and −0.7058",
        value(ZeroDistance { target: 1.7138 }, O615),
        Below(1e-4),
    ),
    claim(
        C2B,
        "zeros at 1.7138 and −0.7058",
        value(ZeroDistance { target: -0.7058 }, O615),
        Below(1e-4),
    ),
    claim(
        C2B,
        "larger intersample oscillation than with d_cg = 0",
        diff(Intersample, O615, O60),
        Above(0.0),
    ),
    claim(
        C3,
        "modified output equals the reference at the samples",
        value(SampleTrackingError, I80),
        Below(1e-6),
    ),
    claim(
        C3,
        "maximum bias angle about 3°",
        value(MaxBias, I80),
        Within(3.0, 0.5),
    ),
    claim(
        C3,
        "force below 40 N and moment below 0.4 N·m",
        value(FinForce, I80),
        Below(40.0),
    ),
    claim(
        C3,
        "force below 40 N and moment below 0.4 N·m",
        value(FinMoment, I80),
        Below(0.4),
    ),
    claim(
        C3,
        "yaw rate and lateral velocity are sinusoidal",
        value(SwaySinusoidR2, I80),
        Above(0.9),
    ),
    claim(
        C3,
        "yaw rate and lateral velocity are sinusoidal",
        value(YawRateSinusoidR2, I80),
        Above(0.9),
    ),
    claim(
        C3B,
        "larger tracking error than with d_cg = 0",
        diff(HeadingTrackingError, I815, I80),
        Above(0.0),
    ),
    claim(
        C4,
        "larger intersample oscillation than at 8 Hz",
        diff(Intersample, I60, I80),
        Above(0.0),
    ),
    claim(C4, "bias angle below 3°", value(MaxBias, I60), Below(3.0)),
    claim(
        C4B,
        "approximate tracking with larger intersample oscillation",
        diff(Intersample, I615, I60),
        Above(0.0),
    ),
    claim(
        CC,
        "higher fin frequency performs better",
        diff(Intersample, O60, O80),
        Above(0.0),
    ),
    claim(
        CC,
        "higher fin frequency performs better",
        diff(Intersample, I60, I80),
        Above(0.0),
    ),
    claim(
        CC,
        "higher fin frequency performs better",
        ratio(MaxBias, O80, O60),
        Below(1.05),
    ),
    claim(
        CC,
        "higher fin frequency performs better",
        ratio(MaxBias, I80, I60),
        Below(1.05),
    ),
    claim(
        CC,
        "higher fin frequency performs better",
        diff(DiskMargin, O80, O60),
        Above(0.0),
    ),
    claim(
        CC,
        "higher fin frequency performs better",
        diff(DiskMargin, I80, I60),
        Above(0.0),
    ),
    claim(
        CC,
        "fins near the cg give better manoeuvrability",
        diff(MaxBias, O815, O80),
        Above(0.0),
    ),
    claim(
        CC,
        "fins near the cg give better manoeuvrability",
        diff(MaxBias, O615, O60),
        Above(0.0),
    ),
    claim(
        CC,
        "fins near the cg give better manoeuvrability",
        diff(MaxBias, I815, I80),
        Above(0.0),
    ),
    claim(
        CC,
        "fins near the cg give better manoeuvrability",
        diff(MaxBias, I615, I60),
        Above(0.0),
    ),
];

fn find(cases: &[CaseResult], k: CaseKey) -> Option<&CaseResult> {
    cases.iter().find(|c| {
        c.spec.controller == k.controller
            && (c.spec.freq - k.freq).abs() < 1e-9
            && (c.spec.d_cg - k.d_cg).abs() < 1e-9
            && c.metrics.is_some()
    })
}

/// The figure `metric` of a case; +∞ for a heading that never settles.
fn measure(c: &CaseResult, metric: Metric) -> Option<f64> {
    let m = c.metrics.as_ref()?;
    let step = m.step.as_ref();
    let track = m.tracking.as_ref();
    match metric {
        SettlingTime => step.map(|s| s.settling_time.unwrap_or(f64::INFINITY)),
        MaxBias => Some(m.max_abs_bias_deg),
        Ripple => step.map(|s| s.ripple_deg),
        TerminalSampleError => step.map(|s| s.terminal_sample_error_deg),
        WrongWay => step.map(|s| s.wrong_way_deg),
        Intersample => Some(m.intersample_deg),
        FinForce => Some(m.max_abs_force_fin),
        FinMoment => Some(m.max_abs_moment_fin),
        SampleTrackingError => track.map(|t| t.sample_error_deg),
        HeadingTrackingError => track.map(|t| t.heading_error_deg),
        SwaySinusoidR2 => track.map(|t| t.v_sinusoid_r2),
        YawRateSinusoidR2 => track.map(|t| t.r_sinusoid_r2),
        PhaseMargin => c.loop_margins().and_then(|m| m.phase_margin_deg),
        DiskMargin => c.loop_margins().map(|m| m.disk_margin),
        SensitivityPeak => c.loop_margins().map(|m| m.sensitivity_peak),
        ZeroDistance { target } => c
            .design
            .zeros
            .iter()
            .map(|z| ((z.re - target).powi(2) + z.im.powi(2)).sqrt())
            .reduce(f64::min),
    }
}

/// Judges every claim of [`CLAIMS`] against the cases.
pub fn evaluate(cases: &[CaseResult]) -> Vec<ClaimResult> {
    CLAIMS
        .iter()
        .map(|c| {
            let (value, operands) = match c.quantity {
                Quantity::Value { metric, case } => {
                    let v = find(cases, case).and_then(|x| measure(x, metric));
                    (v, Vec::new())
                }
                Quantity::Difference {
                    metric,
                    case,
                    against,
                }
                | Quantity::Ratio {
                    metric,
                    case,
                    against,
                } => {
                    let a = find(cases, case).and_then(|x| measure(x, metric));
                    let b = find(cases, against).and_then(|x| measure(x, metric));
                    let ratio = matches!(c.quantity, Quantity::Ratio { .. });
                    let v = a.zip(b).map(|(a, b)| match (ratio, a == b) {
                        // ∞ − ∞ (neither settles) compares as equal.
                        (false, true) => 0.0,
                        (false, false) => a - b,
                        (true, _) => a / b,
                    });
                    let finite = |x: Option<f64>| x.filter(|v| v.is_finite());
                    (v, vec![finite(a), finite(b)])
                }
            };
            let (bound, holds) = match c.comparison {
                Below(b) => (b, value.map(|v| v < b)),
                Above(b) => (b, value.map(|v| v > b)),
                AbsAtMost(b) => (b, value.map(|v| v.abs() <= b)),
                Within(t, tol) => (tol, value.map(|v| (v - t).abs() <= tol)),
            };
            ClaimResult {
                case: c.case.to_string(),
                statement: c.statement.to_string(),
                quantity: c.quantity,
                comparison: c.comparison,
                measured: value.filter(|v| v.is_finite()),
                operands,
                bound,
                holds,
            }
        })
        .collect()
}
