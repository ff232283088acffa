/* bauv_controller.c: the controller of bauv_controller.h. C99, no allocation. The sums are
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
