/* bauv_controller.h: a heading controller for the biorobotic AUV, written by bauv 0.1.0.
 *
 * Design point: fin frequency f = 8.0 Hz, fin position d_cg = 0.0 m, n_s = 4 fin periods
 * per sample, sample period T* = n_s / f = 0.5 s.
 * Law: optimal (LQR with integral action), Q = diag(1000.0, 1000.0, 1000.0, 1000.0), mu = 1.5.
 * Measured: y = { psi [rad] }: heading only.
 * Estimator: steady-state Kalman filter, current form (the law uses x[k|k], which already
 * uses the sample just taken).
 * Schedule: 5 nodes from 6.0 to 10.0 Hz; between nodes every number is interpolated
 * linearly in f, outside them the nearest end node's numbers are used.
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
 * drift of the zero-bias fin forcing (d's heading entry, 0.028233120080419765 rad), by
 * -0.47421599877801146 * beta [rad] (B_d's heading entry; its sign is the sign of the response).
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
#define BAUV_LAW_INVERSE 0        /* 0: optimal (LQR with integral action), 1: inverse */
#define BAUV_ESTIMATOR 1          /* 1: a Kalman filter estimates the state from y */
#define BAUV_ESTIMATOR_CURRENT 1  /* 1: current form, 0: predictor form */
#define BAUV_OUTPUTS 1             /* entries of y: psi_rad */
#define BAUV_PREVIEW 0             /* inverse law: psi_ref is y_r[k + BAUV_PREVIEW] */
#define BAUV_NODES 5               /* node frequencies of the schedule */

/* The design point. */
#define BAUV_DESIGN_FREQ_HZ 8.0  /* [Hz], what bauv_controller_step runs at */
#define BAUV_N_S 4                /* fin periods per sample */
#define BAUV_D_CG_M 0.0         /* fin position ahead of the centre of gravity [m] */
#define BAUV_SAMPLE_PERIOD_S 0.5 /* T* at the design frequency [s] */

/* The frequencies the numbers were designed and verified for [Hz]. */
#define BAUV_FREQ_MIN_HZ 6.0
#define BAUV_FREQ_MAX_HZ 10.0

/* Node frequencies [Hz], increasing. */
#define BAUV_NODE_FREQ_HZ { \
    6.0, 7.0, 8.0, 9.0, \
    10.0, \
}

/* Sample period T* = n_s / f at each node [s]. */
#define BAUV_NODE_PERIOD_S { \
    0.6666666666666666, 0.5714285714285714, 0.5, 0.4444444444444444, \
    0.4, \
}

/* LQR gain K per node on x_a = (v [m/s], r [rad/s], psi [rad], x_I [rad]):
 * beta = -K x_a [rad], x_I[k+1] = x_I[k] + psi_ref - psi[k].
 * Status and bound on |K - K_exact|/|K| per node, as bauv analyze gives them:
 *   6.0 Hz: stabilizing, 1.7e-15
 *   7.0 Hz: stabilizing, 1.1e-15
 *   8.0 Hz: stabilizing, 3.1e-13
 *   9.0 Hz: stabilizing, 1.8e-13
 *   10.0 Hz: stabilizing, 2.6e-15 */
#define BAUV_GAIN { \
    0.284009098102886, -0.38463931065719104, -0.3958098409888631, 0.09926138981885164, \
    0.3108886856381563, -0.4589806700850827, -0.5284710948292758, 0.12714077609239047, \
    0.3359373922355823, -0.5351557790515765, -0.6749291574767385, 0.15625772052304726, \
    0.35946899654228354, -0.612893863934012, -0.8342263697471133, 0.18636608185811682, \
    0.38171692443265226, -0.691992011014703, -1.005584921466016, 0.21728686039773673, \
}

/* Estimator model per node: A_d (row by row), B_d [per rad of bias], d (the zero-bias fin
 * forcing over one sample), on (v [m/s], r [rad/s], psi [rad]). */
#define BAUV_EST_A { \
    0.9459050586078902, -0.3080139974773384, 0.0, -0.9215098825429764, \
    1.089901072988976, 0.0, -0.313508394409126, 0.679840425989201, \
    1.0, 0.9347813933404026, -0.26556235914201526, 0.0, \
    -0.7945039523692392, 1.0589313397690605, 0.0, -0.23179649631574395, \
    0.5775611881488758, 1.0, 0.9302615736266102, -0.23373162460106692, \
    0.0, -0.6992734216520626, 1.039530706370637, 0.0, \
    -0.1784461344751321, 0.5026357294029378, 1.0, 0.929072593499715, \
    -0.20889312657719675, 0.0, -0.6249621189710715, 1.0267297711120178, \
    0.0, -0.14166035300571517, 0.4452489247517032, 1.0, \
    0.9296216888089318, -0.18892798484588763, 0.0, -0.5652308224635934, \
    1.0179451969795614, 0.0, -0.11521049516731383, 0.3998165225860039, \
    1.0, \
}
#define BAUV_EST_B { \
    3.8128146504928613, -3.379586705471846, -0.9481265594626683, 3.241903383039087, \
    -2.6675257848706195, -0.6524468203216583, 2.8233783703124993, -2.1843892474623527, \
    -0.47421599877801146, 2.5025769319546987, -1.8384119127162526, -0.35913099715053876, \
    2.2484137410619756, -1.580269125120256, -0.28080697552360323, \
}
#define BAUV_EST_D { \
    -0.009831327245156318, 0.08386134073905768, 0.057512308495699736, -0.005820759350272887, \
    0.061651231267899356, 0.039170642825790476, -0.0036431882623949147, 0.04737080765996038, \
    0.028233120080419765, -0.0023740540954425445, 0.03762038808362608, 0.02123249987416779, \
    -0.0015933341763370262, 0.030653756069476772, 0.01650321350211448, \
}

/* Filter gain per node, 3 rows x BAUV_OUTPUTS columns: M (innovation gain: x[k|k] = x[k|k-1] + M (y - C_m x[k|k-1])). */
#define BAUV_EST_GAIN { \
    -0.9473334411495241, 1.6926209246010517, 0.9358654328412533, -0.9592504040030562, \
    1.7052049491992478, 0.9068687649555912, -0.9553764648902922, 1.6923735541173153, \
    0.8761693846188622, -0.9416706255305272, 1.6639222827781712, 0.8449963590162934, \
    -0.9220283289829042, 1.6262113801476974, 0.8141684956927666, \
}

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
