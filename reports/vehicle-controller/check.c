/* check.c: checks bauv_controller against bauv's own closed loop, in two ways.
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
#define CHECK_LINE 4096
/* The exact discrete model at the design frequency, x[k+1] = A_d x[k] + B_d beta[k] + d, on
 * (v [m/s], r [rad/s], psi [rad]): A_d row by row, B_d [per rad of bias], d. */
#define CHECK_A { \
    0.9302615736266102, -0.23373162460106692, 0.0, -0.6992734216520626, \
    1.039530706370637, 0.0, -0.1784461344751321, 0.5026357294029378, \
    1.0, \
}
#define CHECK_B { \
    2.8233783703124993, -2.1843892474623527, -0.47421599877801146, \
}
#define CHECK_D { \
    -0.0036431882623949147, 0.04737080765996038, 0.028233120080419765, \
}

/* bauv's own figure for the double build's closed loop: the largest |beta - beta_bauv| of
 * the step run on the model above [rad] (the hybrid plant's samples and the discrete model
 * differ by rounding, which a loop can amplify). The double build must reproduce it. */
#define CHECK_LOOP_EXPECTED 1.19348975147e-15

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
