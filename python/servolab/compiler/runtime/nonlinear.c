/* Damped Newton iteration for the nonlinear algebraic loops of the model. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "model.h"

#define SL_NEWTON_MAX_ITERATIONS 100
#define SL_NEWTON_MAX_HALVINGS 30

static double max_norm(int n, const double *f)
{
    double norm = 0.0;
    int i;
    for (i = 0; i < n; ++i) {
        double a = fabs(f[i]);
        if (!(a <= norm)) norm = a; /* also propagates NaN */
    }
    return norm;
}

int sl_solve_nonlinear(SLModel *m, int n, const unsigned int *vrs,
                       void (*residual)(SLModel *m, double *f),
                       void (*jacobian)(SLModel *m, double *J), const char *what)
{
    /* n is small (one algebraic loop), so plain heap buffers are fine */
    double *x = (double *)calloc((size_t)(4 * n + n * n), sizeof(double));
    double *f, *dx, *ftrial, *J;
    double norm, trial_norm, lambda;
    int it, i, k, status = 1;
    if (!x) {
        sl_log_error(m, "out of memory solving nonlinear system for %s", what);
        return 1;
    }
    f = x + n;
    dx = f + n;
    ftrial = dx + n;
    J = ftrial + n;
    for (i = 0; i < n; ++i) x[i] = m->r[vrs[i]];
    residual(m, f);
    norm = max_norm(n, f);
    for (it = 0; it < SL_NEWTON_MAX_ITERATIONS; ++it) {
        int small_step = 1;
        if (norm == 0.0) { status = 0; break; }
        jacobian(m, J);
        for (i = 0; i < n; ++i) dx[i] = -f[i];
        if (sl_solve_linear(n, J, dx)) {
            sl_log_error(m, "singular Jacobian of the nonlinear system for %s at t = %.17g", what, m->time);
            break;
        }
        for (i = 0; i < n; ++i)
            if (fabs(dx[i]) > 1e-13 * (1.0 + fabs(x[i]))) break;
        if (i == n) { /* the Newton correction is at round-off level: converged */
            for (i = 0; i < n; ++i) m->r[vrs[i]] = x[i] + dx[i];
            status = 0;
            break;
        }
        /* halve the step until the residual decreases (keeps exp() from overflowing) */
        lambda = 1.0;
        for (k = 0; k < SL_NEWTON_MAX_HALVINGS; ++k) {
            for (i = 0; i < n; ++i) m->r[vrs[i]] = x[i] + lambda * dx[i];
            residual(m, ftrial);
            trial_norm = max_norm(n, ftrial);
            if (trial_norm < norm) break;
            lambda *= 0.5;
        }
        for (i = 0; i < n; ++i) {
            double step = lambda * dx[i];
            if (fabs(step) > 1e-13 * (1.0 + fabs(x[i]))) small_step = 0;
            x[i] += step;
            m->r[vrs[i]] = x[i];
            f[i] = ftrial[i];
        }
        norm = trial_norm;
        if (norm != norm) {
            sl_log_error(m, "nonlinear system for %s gave NaN at t = %.17g", what, m->time);
            break;
        }
        /* a full Newton step this small means quadratic convergence has finished */
        if (small_step && lambda == 1.0) { status = 0; break; }
        if (small_step) {
            sl_log_error(m, "nonlinear system for %s stagnates at t = %.17g (residual %g)", what, m->time, norm);
            break;
        }
    }
    if (status != 0 && it == SL_NEWTON_MAX_ITERATIONS)
        sl_log_error(m, "nonlinear system for %s did not converge at t = %.17g (residual %g)", what, m->time, norm);
    free(x);
    return status;
}
