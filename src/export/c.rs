//! The exported controller as C99: `bauv_controller.h` (the numbers as named constants, the
//! state struct and the API), `bauv_controller.c` (one source for every controller: the law,
//! the measurement and the schedule are chosen by the header's constants) and `check.c` (a
//! `main` that replays `vectors.csv`). No allocation, nothing beyond `<stddef.h>` in the
//! controller; `check.c` uses `<stdio.h>`, `<stdlib.h>`, `<string.h>` and `<math.h>`.
//!
//! Every number is printed as Rust's shortest representation that reads back to the same
//! double, so the C compiler's constants are bauv's to the bit. The source does its sums in
//! the order [`super::Runner`] does; compiled without contraction into fused multiply-adds
//! (`-std=c99` implies `-ffp-contract=off` in GCC and clang) the double build reproduces
//! bauv's biases to rounding.

use std::fmt::Write as _;

use super::{ControllerData, Node, PlantNumbers};
use crate::control::kalman::{EstimatorForm, Measurement};
use crate::error::{Error, Result};

/// The files of an exported controller, by name.
pub struct CFiles {
    /// `bauv_controller.h`.
    pub header: String,
    /// `bauv_controller.c`.
    pub source: String,
    /// `check.c`.
    pub check: String,
}

/// A double as a C literal that reads back to the same double.
fn lit(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn list(values: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = values.into_iter().map(lit).collect();
    let mut out = String::from("{ \\\n");
    for chunk in items.chunks(4) {
        let _ = writeln!(out, "    {}, \\", chunk.join(", "));
    }
    out.push('}');
    out
}

fn all_finite(d: &ControllerData) -> bool {
    let node_ok = |n: &Node| {
        let mut v: Vec<f64> = vec![n.freq_hz, n.sample_period_s];
        v.extend(&n.gain);
        if let Some(i) = &n.inverse {
            v.extend(i.rows.iter().flatten());
            v.extend(&i.drift);
            v.extend(&i.p);
            v.push(i.markov);
        }
        if let Some(e) = &n.estimator {
            v.extend(e.a.iter().flatten());
            v.extend(&e.b);
            v.extend(&e.d);
            v.extend(e.gain.iter().flatten());
        }
        v.iter().all(|x| x.is_finite())
    };
    d.nodes.iter().all(node_ok) && d.design_freq_hz.is_finite()
}

fn measured_text(m: Measurement) -> &'static str {
    match m {
        Measurement::Full => "y = { v [m/s], r [rad/s], psi [rad] }: the whole state",
        Measurement::Psi => "y = { psi [rad] }: heading only",
        Measurement::PsiR => "y = { psi [rad], r [rad/s] }: heading and yaw rate",
    }
}

/// Text for a C comment: printable ASCII only, and never the end of a comment (a string
/// from a file, such as the generator's name, must not become code).
fn comment(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || " .,:;_+-()=[]<>'".contains(c) {
                c
            } else {
                '?'
            }
        })
        .collect()
}

/// The three C files of `data`; `loop_deviation` is the largest |β − β_bauv| of the step
/// run's loop closed on the exact discrete model as bauv computes it for the double build
/// ([`super::check::deviation`]), which `check.c` expects to reproduce. Refuses numbers that
/// are not finite.
pub fn files(data: &ControllerData, loop_deviation: f64) -> Result<CFiles> {
    let plant = &data.design_model;
    let plant_numbers: Vec<f64> = plant
        .a
        .iter()
        .flatten()
        .chain(&plant.b)
        .chain(&plant.d)
        .copied()
        .collect();
    if !all_finite(data)
        || data.nodes.is_empty()
        || plant_numbers.iter().any(|x| !x.is_finite())
        || !(loop_deviation.is_finite() && loop_deviation >= 0.0)
    {
        return Err(Error::invalid(
            "controller",
            "a non-finite number",
            "every number of an exported controller must be finite",
        ));
    }
    Ok(CFiles {
        header: header(data),
        source: SOURCE.to_string(),
        check: check(plant, loop_deviation),
    })
}

fn header(d: &ControllerData) -> String {
    let inverse = d.law == "inverse";
    let estimator = d.estimator_form.is_some();
    let p = d.measurement.outputs();
    let n = d.nodes.len();
    let first = &d.nodes[0];
    let last = &d.nodes[n - 1];
    let mut h = String::new();
    let law = if inverse {
        format!(
            "inverse (trajectory tracking of y_a = C_a x, relative degree {}); psi_ref is the\n * reference {} sample(s) ahead, y_r[k + {}]",
            d.preview, d.preview, d.preview
        )
    } else {
        format!(
            "optimal (LQR with integral action), Q = diag({}, {}, {}, {}), mu = {}",
            lit(d.q[0]),
            lit(d.q[1]),
            lit(d.q[2]),
            lit(d.q[3]),
            lit(d.mu)
        )
    };
    let schedule = if n > 1 {
        format!(
            "Schedule: {n} nodes from {} to {} Hz; between nodes every number is interpolated\n * linearly in f, outside them the nearest end node's numbers are used.",
            lit(first.freq_hz),
            lit(last.freq_hz)
        )
    } else {
        "No schedule: one design point (bauv_controller_step_at uses it at any f).".to_string()
    };
    let est = match d.estimator_form {
        None => "none: y is the state, taken as it is".to_string(),
        Some(EstimatorForm::Current) => {
            "steady-state Kalman filter, current form (the law uses x[k|k], which already\n * uses the sample just taken)".to_string()
        }
        Some(EstimatorForm::Predictor) => {
            "steady-state Kalman filter, predictor form (the law uses x[k|k-1])".to_string()
        }
    };
    let _ = write!(
        h,
        "/* bauv_controller.h: a heading controller for the biorobotic AUV, written by {gen}.
 *
 * Design point: fin frequency f = {f} Hz, fin position d_cg = {dcg} m, n_s = {ns} fin periods
 * per sample, sample period T* = n_s / f = {period} s.
 * Law: {law}.
 * Measured: {measured}.
 * Estimator: {est}.
 * {schedule}
 *
 * Call bauv_controller_step (or bauv_controller_step_at with the fin frequency flown) once per
 * sample, every T* = n_s / f seconds, right after the sample is taken; hold the bias angle
 * it returns, beta [rad], over the next T*. Call bauv_controller_init before the first
 * sample, with the vehicle at rest, and again before closing the loop after a sensor loss.
 *
 * Units and signs: SI, angles in radians. The state is the paper's yaw-plane state
 * (v the sway velocity [m/s], r the yaw rate [rad/s], psi the heading [rad], r = dpsi/dt);
 * beta is the fins' bias angle of the CFD parametrization (positive as in its data). At the
 * design point a bias beta held over one sample from rest changes the heading, beyond the
 * drift of the zero-bias fin forcing (d's heading entry, {dpsi0} rad), by
 * {dpsi} * beta [rad] (B_d's heading entry; its sign is the sign of the response).
 * psi and psi_ref are continuous angles: unwrap psi across +-pi and give psi_ref on the
 * same branch (psi_ref - psi is the heading error; nothing here wraps it).
 *
 * What the controller does not do: it does not limit beta (the CFD data end at 20 degrees
 * of bias; saturate at the actuator, and see the report for the design's largest |beta|),
 * has no anti-windup, and does not check its inputs: a NaN or infinite y or psi_ref makes
 * its state non-finite until bauv_controller_init. Outside [BAUV_FREQ_MIN_HZ,
 * BAUV_FREQ_MAX_HZ] (and for a NaN frequency) the nearest end node's numbers are used, which
 * nothing verified there.
 *
 * C99, no allocation, reentrant (all state in the caller's struct); the controller needs
 * <stddef.h> only. Compile with -DBAUV_REAL=float for single-precision arithmetic (the API
 * stays double); the struct's layout follows BAUV_REAL, so compile the controller and every
 * file that includes this header with the same definition.
 */
#ifndef BAUV_CONTROLLER_H
#define BAUV_CONTROLLER_H

#include <stddef.h>

#ifndef BAUV_REAL
#define BAUV_REAL double
#endif
typedef BAUV_REAL bauv_real;

/* The controller's shape. */
#define BAUV_LAW_INVERSE {inv}        /* 0: optimal (LQR with integral action), 1: inverse */
#define BAUV_ESTIMATOR {est_on}          /* 1: a Kalman filter estimates the state from y */
#define BAUV_ESTIMATOR_CURRENT {cur}  /* 1: current form, 0: predictor form */
#define BAUV_OUTPUTS {p}             /* entries of y: {names} */
#define BAUV_PREVIEW {preview}             /* inverse law: psi_ref is y_r[k + BAUV_PREVIEW] */
#define BAUV_NODES {n}               /* node frequencies of the schedule */

/* The design point. */
#define BAUV_DESIGN_FREQ_HZ {f}  /* [Hz], what bauv_controller_step runs at */
#define BAUV_N_S {ns}                /* fin periods per sample */
#define BAUV_D_CG_M {dcg}         /* fin position ahead of the centre of gravity [m] */
#define BAUV_SAMPLE_PERIOD_S {period} /* T* at the design frequency [s] */

/* The frequencies the numbers were designed and verified for [Hz]. */
#define BAUV_FREQ_MIN_HZ {fmin}
#define BAUV_FREQ_MAX_HZ {fmax}

/* Node frequencies [Hz], increasing. */
#define BAUV_NODE_FREQ_HZ {freqs}

/* Sample period T* = n_s / f at each node [s]. */
#define BAUV_NODE_PERIOD_S {periods}
",
        gen = comment(&d.generator),
        f = lit(d.design_freq_hz),
        dcg = lit(d.d_cg_m),
        ns = d.n_s,
        period = lit(f64::from(d.n_s) / d.design_freq_hz),
        dpsi = lit(d.design_model.b[2]),
        dpsi0 = lit(d.design_model.d[2]),
        fmin = lit(first.freq_hz),
        fmax = lit(last.freq_hz),
        measured = measured_text(d.measurement),
        inv = u8::from(inverse),
        est_on = u8::from(estimator),
        cur = u8::from(d.estimator_form == Some(EstimatorForm::Current)),
        names = comment(&d.outputs.join(", ")),
        preview = d.preview,
        freqs = list(d.nodes.iter().map(|x| x.freq_hz)),
        periods = list(d.nodes.iter().map(|x| x.sample_period_s)),
    );
    if inverse {
        let r = d.preview;
        let inv = |x: &Node| x.inverse.clone().expect("an inverse node");
        let _ = write!(
            h,
            "
/* Inverse law, per node: the rows C_a A_d^i, i = 0..{r}, on (v [m/s], r [rad/s], psi [rad]). */
#define BAUV_INV_ROWS {rows}

/* C_a (I + A_d + ... + A_d^(i-1)) d, i = 0..{r} [rad]: the zero-bias fin forcing's part. */
#define BAUV_INV_DRIFT {drift}

/* Tracking-error polynomial p_0 .. p_(r-1): e[k+r] + p_(r-1) e[k+r-1] + ... + p_0 e[k] = 0. */
#define BAUV_INV_P {p}

/* C_a A_d^(r-1) B_d [rad per rad of bias]. */
#define BAUV_INV_MARKOV {markov}
",
            rows = list(d.nodes.iter().flat_map(|x| inv(x).rows.concat())),
            drift = list(d.nodes.iter().flat_map(|x| inv(x).drift)),
            p = list(d.nodes.iter().flat_map(|x| inv(x).p)),
            markov = list(d.nodes.iter().map(|x| inv(x).markov)),
        );
    } else {
        let _ = write!(
            h,
            "
/* LQR gain K per node on x_a = (v [m/s], r [rad/s], psi [rad], x_I [rad]):
 * beta = -K x_a [rad], x_I[k+1] = x_I[k] + psi_ref - psi[k].
 * Status and bound on |K - K_exact|/|K| per node, as bauv analyze gives them:
{status} */
#define BAUV_GAIN {gain}
",
            gain = list(d.nodes.iter().flat_map(|x| x.gain.clone())),
            status = d
                .nodes
                .iter()
                .map(|x| format!(
                    " *   {} Hz: {}, {}",
                    lit(x.freq_hz),
                    x.gain_status.as_deref().unwrap_or("unknown"),
                    x.gain_error_bound
                        .map_or("no bound".to_string(), |b| format!("{b:.1e}"))
                ))
                .collect::<Vec<_>>()
                .join("\n"),
        );
    }
    if estimator {
        let e = |x: &Node| x.estimator.clone().expect("an estimator node");
        let which = if d.estimator_form == Some(EstimatorForm::Current) {
            "M (innovation gain: x[k|k] = x[k|k-1] + M (y - C_m x[k|k-1]))"
        } else {
            "L (predictor gain: x[k+1|k] = A_d x[k|k-1] + B_d beta + d + L (y - C_m x[k|k-1]))"
        };
        let _ = write!(
            h,
            "
/* Estimator model per node: A_d (row by row), B_d [per rad of bias], d (the zero-bias fin
 * forcing over one sample), on (v [m/s], r [rad/s], psi [rad]). */
#define BAUV_EST_A {a}
#define BAUV_EST_B {b}
#define BAUV_EST_D {dd}

/* Filter gain per node, 3 rows x BAUV_OUTPUTS columns: {which}. */
#define BAUV_EST_GAIN {g}
",
            a = list(d.nodes.iter().flat_map(|x| e(x).a.concat())),
            b = list(d.nodes.iter().flat_map(|x| e(x).b)),
            dd = list(d.nodes.iter().flat_map(|x| e(x).d)),
            g = list(d.nodes.iter().flat_map(|x| e(x).gain.concat())),
        );
    }
    let _ = p;
    h.push_str(
        "
/* The controller's state; defined here so that it can live in static storage. */
struct bauv_controller {
    bauv_real x_i;      /* integral state x_I [rad] */
    bauv_real x_hat[3]; /* estimator prediction x[k|k-1] of (v, r, psi) */
    bauv_real y_r[3];   /* inverse law: y_r[k], ..., y_r[k + BAUV_PREVIEW - 1] [rad] */
};
typedef struct bauv_controller bauv_controller;

/* sizeof(bauv_controller). */
extern const size_t bauv_controller_size;

/* Integrator, estimate and reference history at zero: the vehicle at rest. */
void bauv_controller_init(bauv_controller *c);

/* One sample at the design frequency: y the measured outputs at the sample (BAUV_OUTPUTS
 * entries, see above), psi_ref the set point [rad] (the inverse law: y_r[k + BAUV_PREVIEW]);
 * returns beta [rad] to hold over T*. */
double bauv_controller_step(bauv_controller *c, const double *y, double psi_ref);

/* The same at fin frequency freq_hz [Hz], the numbers interpolated between the nodes. */
double bauv_controller_step_at(bauv_controller *c, double freq_hz, const double *y,
                               double psi_ref);

#endif /* BAUV_CONTROLLER_H */
",
    );
    h
}

/// `bauv_controller.c`: the same for every controller; the header's constants choose.
const SOURCE: &str = r#"/* bauv_controller.c: the controller of bauv_controller.h. C99, no allocation. The sums are
 * in the order bauv's own arithmetic does them, so that a double build agrees with bauv to
 * rounding (without fused multiply-add contraction: -std=c99 implies it in GCC, and the
 * pragma below asks clang for it). */
#include "bauv_controller.h"

#if defined(__clang__)
/* clang contracts a*b + c into a fused multiply-add by default even in C99 mode; bauv's
 * arithmetic does not. (GCC with -std=c99 does not contract.) */
#pragma STDC FP_CONTRACT OFF
#endif

const size_t bauv_controller_size = sizeof(bauv_controller);

static const double bauv_node_freq_hz[BAUV_NODES] = BAUV_NODE_FREQ_HZ;
#if BAUV_LAW_INVERSE
static const bauv_real bauv_inv_rows[BAUV_NODES * (BAUV_PREVIEW + 1) * 3] = BAUV_INV_ROWS;
static const bauv_real bauv_inv_drift[BAUV_NODES * (BAUV_PREVIEW + 1)] = BAUV_INV_DRIFT;
static const bauv_real bauv_inv_p[BAUV_NODES * BAUV_PREVIEW] = BAUV_INV_P;
static const bauv_real bauv_inv_markov[BAUV_NODES] = BAUV_INV_MARKOV;
#else
static const bauv_real bauv_gain[BAUV_NODES * 4] = BAUV_GAIN;
#endif
#if BAUV_ESTIMATOR
static const bauv_real bauv_est_a[BAUV_NODES * 9] = BAUV_EST_A;
static const bauv_real bauv_est_b[BAUV_NODES * 3] = BAUV_EST_B;
static const bauv_real bauv_est_d[BAUV_NODES * 3] = BAUV_EST_D;
static const bauv_real bauv_est_gain[BAUV_NODES * 3 * BAUV_OUTPUTS] = BAUV_EST_GAIN;
#endif

/* The node interval holding f and the weight w of its upper node: f_i <= f < f_(i+1),
 * w = (f - f_i) / (f_(i+1) - f_i); the first node (w = 0) at or below it and for NaN, the last
 * at or above it. */
static size_t bauv_interval(double f, bauv_real *w)
{
    *w = 0;
#if BAUV_NODES > 1
    if (!(f > bauv_node_freq_hz[0])) {
        return 0;
    }
    if (f >= bauv_node_freq_hz[BAUV_NODES - 1]) {
        return BAUV_NODES - 1;
    }
    {
        size_t i = 0;
        while (f >= bauv_node_freq_hz[i + 1]) {
            i++;
        }
        *w = (bauv_real)((f - bauv_node_freq_hz[i]) /
                         (bauv_node_freq_hz[i + 1] - bauv_node_freq_hz[i]));
        return i;
    }
#else
    (void)f;
    (void)bauv_node_freq_hz;
    return 0;
#endif
}

/* Entry j of a table of `width` numbers per node, at node interval i with weight w. */
static bauv_real bauv_at(const bauv_real *t, size_t width, size_t j, size_t i, bauv_real w)
{
    bauv_real a = t[i * width + j];
    if (w == 0) {
        return a;
    }
    return a + w * (t[(i + 1) * width + j] - a);
}

#if BAUV_LAW_INVERSE
/* The predicted modified output C_a A_d^m x + C_a (I + ... + A_d^(m-1)) d. */
static bauv_real bauv_pred(size_t m, const bauv_real *x, size_t i, bauv_real w)
{
    const size_t width = (BAUV_PREVIEW + 1) * 3;
    return bauv_at(bauv_inv_rows, width, 3 * m, i, w) * x[0] +
           bauv_at(bauv_inv_rows, width, 3 * m + 1, i, w) * x[1] +
           bauv_at(bauv_inv_rows, width, 3 * m + 2, i, w) * x[2] +
           bauv_at(bauv_inv_drift, BAUV_PREVIEW + 1, m, i, w);
}
#endif

void bauv_controller_init(bauv_controller *c)
{
    size_t j;
    c->x_i = 0;
    for (j = 0; j < 3; j++) {
        c->x_hat[j] = 0;
        c->y_r[j] = 0;
    }
}

double bauv_controller_step_at(bauv_controller *c, double freq_hz, const double *y,
                               double psi_ref)
{
    bauv_real w;
    size_t i = bauv_interval(freq_hz, &w);
    bauv_real x[3];
    bauv_real psi;
    bauv_real beta;
    bauv_real ref = (bauv_real)psi_ref;
    size_t r;
    size_t j;
#if BAUV_ESTIMATOR
    bauv_real innov[BAUV_OUTPUTS];
    innov[0] = (bauv_real)y[0] - c->x_hat[2];
#if BAUV_OUTPUTS > 1
    innov[1] = (bauv_real)y[1] - c->x_hat[1];
#endif
    psi = (bauv_real)y[0];
#if BAUV_ESTIMATOR_CURRENT
    for (r = 0; r < 3; r++) {
        bauv_real s = 0;
        for (j = 0; j < BAUV_OUTPUTS; j++) {
            s += bauv_at(bauv_est_gain, 3 * BAUV_OUTPUTS, r * BAUV_OUTPUTS + j, i, w) * innov[j];
        }
        x[r] = c->x_hat[r] + s;
    }
#else
    for (r = 0; r < 3; r++) {
        x[r] = c->x_hat[r];
    }
#endif
#else
    x[0] = (bauv_real)y[0];
    x[1] = (bauv_real)y[1];
    x[2] = (bauv_real)y[2];
    psi = x[2];
#endif

#if BAUV_LAW_INVERSE
    {
        bauv_real yr[BAUV_PREVIEW + 1];
        bauv_real sum = 0;
        bauv_real v;
        for (j = 0; j < BAUV_PREVIEW; j++) {
            yr[j] = c->y_r[j];
        }
        yr[BAUV_PREVIEW] = ref;
        for (j = 0; j < BAUV_PREVIEW; j++) {
            sum += bauv_at(bauv_inv_p, BAUV_PREVIEW, j, i, w) * (bauv_pred(j, x, i, w) - yr[j]);
        }
        v = ref - sum;
        beta = (v - bauv_pred(BAUV_PREVIEW, x, i, w)) / bauv_at(bauv_inv_markov, 1, 0, i, w);
        for (j = 0; j < BAUV_PREVIEW; j++) {
            c->y_r[j] = yr[j + 1];
        }
        (void)psi;
    }
#else
    beta = -(bauv_at(bauv_gain, 4, 0, i, w) * x[0] + bauv_at(bauv_gain, 4, 1, i, w) * x[1] +
             bauv_at(bauv_gain, 4, 2, i, w) * x[2] + bauv_at(bauv_gain, 4, 3, i, w) * c->x_i);
    c->x_i += ref - psi;
#endif

#if BAUV_ESTIMATOR
    {
        bauv_real next[3];
        for (r = 0; r < 3; r++) {
            bauv_real s = bauv_at(bauv_est_a, 9, 3 * r, i, w) * x[0] +
                          bauv_at(bauv_est_a, 9, 3 * r + 1, i, w) * x[1] +
                          bauv_at(bauv_est_a, 9, 3 * r + 2, i, w) * x[2];
            s += bauv_at(bauv_est_b, 3, r, i, w) * beta;
            s += bauv_at(bauv_est_d, 3, r, i, w);
#if !BAUV_ESTIMATOR_CURRENT
            {
                bauv_real g = 0;
                for (j = 0; j < BAUV_OUTPUTS; j++) {
                    g += bauv_at(bauv_est_gain, 3 * BAUV_OUTPUTS, r * BAUV_OUTPUTS + j, i, w) *
                         innov[j];
                }
                s += g;
            }
#endif
            next[r] = s;
        }
        for (r = 0; r < 3; r++) {
            c->x_hat[r] = next[r];
        }
    }
#else
    (void)r;
#endif
    (void)j;
    return (double)beta;
}

double bauv_controller_step(bauv_controller *c, const double *y, double psi_ref)
{
    return bauv_controller_step_at(c, BAUV_DESIGN_FREQ_HZ, y, psi_ref);
}
"#;

/// `check.c`: replays `vectors.csv` through the controller, then closes the loop of the
/// step run on the exact discrete model `plant` with this build's controller.
fn check(plant: &PlantNumbers, loop_deviation: f64) -> String {
    let a: Vec<f64> = plant.a.iter().flatten().copied().collect();
    format!(
        "{CHECK_HEAD}
/* The exact discrete model at the design frequency, x[k+1] = A_d x[k] + B_d beta[k] + d, on
 * (v [m/s], r [rad/s], psi [rad]): A_d row by row, B_d [per rad of bias], d. */
#define CHECK_A {a}
#define CHECK_B {b}
#define CHECK_D {d}

/* bauv's own figure for the double build's closed loop: the largest |beta - beta_bauv| of
 * the step run on the model above [rad] (the hybrid plant's samples and the discrete model
 * differ by rounding, which a loop can amplify). The double build must reproduce it. */
#define CHECK_LOOP_EXPECTED {expected}
{CHECK_BODY}",
        expected = lit(loop_deviation),
        a = list(a),
        b = list(plant.b),
        d = list(plant.d),
    )
}

const CHECK_HEAD: &str = r#"/* check.c: checks bauv_controller against bauv's own closed loop, in two ways.
 *
 * 1. Replay: every row of vectors.csv (bauv's runs: the controller's inputs and the bias
 *    bauv's law chose at every sample) goes through bauv_controller_step_at; each beta is
 *    compared with bauv's.
 * 2. Closed loop: the step run is run again on the exact discrete model at the design
 *    frequency (below), the loop closed by this build's controller; its biases are compared
 *    with bauv's, sample by sample. This is the figure that matters for a float build: the
 *    replay feeds a controller bauv's inputs whatever it answers, so its deviation can grow
 *    through the controller's own dynamics (an estimator with an integrator need not be
 *    stable by itself), while on the vehicle the loop is closed.
 *
 *   cc -std=c99 -O2 check.c bauv_controller.c -lm -o check && ./check vectors.csv
 *   cc -std=c99 -O2 -DBAUV_REAL=float check.c bauv_controller.c -lm -o check32 && ./check32
 *
 * The double build exits 0 when every replayed beta agrees with bauv's to 1e-12 relative to
 * the largest |beta| of the vectors and the closed loop's to 1e-9 relative, or to twice the
 * deviation bauv computes for this build (CHECK_LOOP_EXPECTED); a float build prints its
 * largest deviations and exits 0 when the closed loop's biases are finite. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bauv_controller.h"

#define CHECK_TOLERANCE 1e-12
#define CHECK_LOOP_TOLERANCE 1e-9
#define CHECK_LINE 4096"#;

const CHECK_BODY: &str = r#"
static const double check_a[9] = CHECK_A;
static const double check_b[3] = CHECK_B;
static const double check_d[3] = CHECK_D;

struct check_row {
    char run[64];
    double values[16];
    size_t count;
};

/* The next data row of f; 0 at the end, -1 for a row of the wrong shape. */
static int check_read(FILE *f, struct check_row *row)
{
    char line[CHECK_LINE];
    char *field;
    if (fgets(line, sizeof line, f) == NULL) {
        return 0;
    }
    field = strtok(line, ",\r\n");
    if (field == NULL || strlen(field) >= sizeof row->run) {
        return -1;
    }
    strcpy(row->run, field);
    row->count = 0;
    while ((field = strtok(NULL, ",\r\n")) != NULL && row->count < 16) {
        char *end;
        row->values[row->count++] = strtod(field, &end);
        if (end == field || *end != '\0') {
            return -1;
        }
    }
    /* run, k, t_s, freq_hz, y[0..BAUV_OUTPUTS), psi_ref, beta */
    return row->count == (size_t)(BAUV_OUTPUTS + 5) ? 1 : -1;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "vectors.csv";
    FILE *f = fopen(path, "r");
    char header[CHECK_LINE];
    char run[64] = "";
    struct check_row row;
    bauv_controller c;
    double largest_beta = 0;
    double replay_dev = 0;
    double loop_beta = 0;
    double loop_dev = 0;
    double x[3] = {0, 0, 0};
    long samples = 0;
    long runs = 0;
    long loop_samples = 0;
    int status;
    int finite = 1;
    int replay_diverged = 0;
    int is_float = sizeof(bauv_real) < sizeof(double);
    int pass;
    if (f == NULL) {
        fprintf(stderr, "check: cannot open %s\n", path);
        return 2;
    }
    if (fgets(header, sizeof header, f) == NULL) {
        fprintf(stderr, "check: %s is empty\n", path);
        fclose(f);
        return 2;
    }
    /* 1. Replay. */
    while ((status = check_read(f, &row)) == 1) {
        double beta;
        double want = row.values[BAUV_OUTPUTS + 4];
        if (strcmp(row.run, run) != 0) {
            strcpy(run, row.run);
            bauv_controller_init(&c);
            runs++;
        }
        beta = bauv_controller_step_at(&c, row.values[2], &row.values[3],
                                       row.values[BAUV_OUTPUTS + 3]);
        if (fabs(want) > largest_beta) {
            largest_beta = fabs(want);
        }
        if (!(fabs(beta - want) <= 1e300)) {
            replay_diverged = 1;
        } else if (fabs(beta - want) > replay_dev) {
            replay_dev = fabs(beta - want);
        }
        samples++;
    }
    if (status < 0) {
        fprintf(stderr, "check: %s: row %ld is not run,k,t_s,freq_hz,y..,psi_ref,beta with %d outputs\n",
                path, samples + 1, BAUV_OUTPUTS);
        fclose(f);
        return 2;
    }
    /* 2. The step run's loop on the exact discrete model. */
    rewind(f);
    if (fgets(header, sizeof header, f) == NULL) {
        fclose(f);
        return 2;
    }
    bauv_controller_init(&c);
    while (check_read(f, &row) == 1) {
        double y[3];
        double beta;
        double next[3];
        double want = row.values[BAUV_OUTPUTS + 4];
        size_t i;
        if (strcmp(row.run, "step") != 0) {
            continue;
        }
#if BAUV_OUTPUTS == 3
        y[0] = x[0];
        y[1] = x[1];
        y[2] = x[2];
#elif BAUV_OUTPUTS == 2
        y[0] = x[2];
        y[1] = x[1];
        y[2] = 0;
#else
        y[0] = x[2];
        y[1] = 0;
        y[2] = 0;
#endif
        beta = bauv_controller_step_at(&c, row.values[2], y, row.values[BAUV_OUTPUTS + 3]);
        if (!(fabs(beta) <= 1e300)) {
            finite = 0;
            break;
        }
        if (fabs(want) > loop_beta) {
            loop_beta = fabs(want);
        }
        if (fabs(beta - want) > loop_dev) {
            loop_dev = fabs(beta - want);
        }
        for (i = 0; i < 3; i++) {
            next[i] = check_a[3 * i] * x[0] + check_a[3 * i + 1] * x[1] + check_a[3 * i + 2] * x[2] +
                      check_b[i] * beta + check_d[i];
        }
        for (i = 0; i < 3; i++) {
            x[i] = next[i];
        }
        loop_samples++;
    }
    fclose(f);
    printf("%s build, replay: %ld samples in %ld runs, largest |beta| %.6e rad, largest deviation %.3e rad (%.3e relative)%s\n",
           is_float ? "float" : "double", samples, runs, largest_beta, replay_dev,
           largest_beta > 0 ? replay_dev / largest_beta : replay_dev,
           replay_diverged ? "; a replayed beta left double range" : "");
    printf("%s build, closed loop on the exact discrete model: %ld samples of the step run, largest deviation %.3e rad (%.3e relative)\n",
           is_float ? "float" : "double", loop_samples, loop_dev,
           loop_beta > 0 ? loop_dev / loop_beta : loop_dev);
    if (!finite || loop_samples == 0) {
        printf("FAIL: %s\n", finite ? "no step run in the vectors" : "a closed-loop bias is not finite");
        return 1;
    }
    if (is_float) {
        return 0;
    }
    pass = !replay_diverged && replay_dev <= CHECK_TOLERANCE * largest_beta &&
           (loop_dev <= CHECK_LOOP_TOLERANCE * loop_beta || loop_dev <= 2 * CHECK_LOOP_EXPECTED);
    if (pass) {
        printf("pass: every beta agrees to %.0e relative (replay); the closed loop to %.0e relative or to bauv's own figure for it, %.3e rad\n",
               CHECK_TOLERANCE, CHECK_LOOP_TOLERANCE, CHECK_LOOP_EXPECTED);
        return 0;
    }
    printf("FAIL: a deviation exceeds %.0e relative (replay) or %.0e (closed loop; bauv expects %.3e rad)\n",
           CHECK_TOLERANCE, CHECK_LOOP_TOLERANCE, CHECK_LOOP_EXPECTED);
    return 1;
}
"#;
