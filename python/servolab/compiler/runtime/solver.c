/* servolab runtime: embedded adaptive ODE solver with event location.
 * See solver.h for the method, tolerances and event handling. */
#include <math.h>
#include <float.h>
#include <string.h>
#include "solver.h"

/* ---- Dormand-Prince 5(4) coefficients ---------------------------------- */
#define C2 (1.0 / 5.0)
#define C3 (3.0 / 10.0)
#define C4 (4.0 / 5.0)
#define C5 (8.0 / 9.0)
#define A21 (1.0 / 5.0)
#define A31 (3.0 / 40.0)
#define A32 (9.0 / 40.0)
#define A41 (44.0 / 45.0)
#define A42 (-56.0 / 15.0)
#define A43 (32.0 / 9.0)
#define A51 (19372.0 / 6561.0)
#define A52 (-25360.0 / 2187.0)
#define A53 (64448.0 / 6561.0)
#define A54 (-212.0 / 729.0)
#define A61 (9017.0 / 3168.0)
#define A62 (-355.0 / 33.0)
#define A63 (46732.0 / 5247.0)
#define A64 (49.0 / 176.0)
#define A65 (-5103.0 / 18656.0)
#define A71 (35.0 / 384.0)
#define A73 (500.0 / 1113.0)
#define A74 (125.0 / 192.0)
#define A75 (-2187.0 / 6784.0)
#define A76 (11.0 / 84.0)
/* error coefficients: 5th-order weights minus 4th-order weights */
#define E1 (71.0 / 57600.0)
#define E3 (-71.0 / 16695.0)
#define E4 (71.0 / 1920.0)
#define E5 (-17253.0 / 339200.0)
#define E6 (22.0 / 525.0)
#define E7 (-1.0 / 40.0)
/* 4th-order continuous extension (Shampine / Hairer-Norsett-Wanner) */
#define D1 (-12715105075.0 / 11282082432.0)
#define D3 (87487479700.0 / 32700410799.0)
#define D4 (-10690763975.0 / 1880347072.0)
#define D5 (701980252875.0 / 199316789632.0)
#define D6 (-1453857185.0 / 822651844.0)
#define D7 (69997945.0 / 29380423.0)

/* ---- RODAS4 coefficients ------------------------------------------------
 * Hairer & Wanner, Solving Ordinary Differential Equations II, 2nd ed.
 * (Springer 1996), Sect. IV.7, the coefficient set of their code RODAS
 * (METH=1), in the transformed variables U_i = sum_j gamma_ij h k_j, i.e.
 *   (I/(h*gamma) - J) U_i = f(t + c_i h, x0 + sum_j<i a_ij U_j)
 *                           + sum_j<i (c_ij / h) U_j + h d_i df/dt,
 *   x1 = x0 + sum_j<5 a_5j U_j + U_5 + U_6  (stiffly accurate, c_5 = c_6 = 1),
 *   embedded 3rd-order solution x1 - U_6 (the argument of stage 6),
 *   dense output x(t0 + s h) = (1-s) x0 + s (x1 + (1-s)(H2 + s H3)),
 *   H2 = sum_j<=5 h2_j U_j, H3 = sum_j<=5 h3_j U_j.
 * Checked (scratch script): recovering the classical form alpha = A Gamma,
 * b = m Gamma, Gamma^-1 = I/gamma - C gives sum alpha_ij = c_i,
 * sum gamma_ij = d_i and all 8 Rosenbrock order conditions up to order 4
 * (HW II, Table IV.7.1) to 1e-15, the embedded ones up to order 3, R(inf)=0
 * for both; empirical orders 4 (solution), 3 (dense output, local O(h^4)).
 * Row 5 of a (stage 6) is a_4j, 1: U_6 is evaluated at x1 - U_6. */
#define RO_GAMMA 0.25
static const double ro_c[6] = { 0.0, 0.386, 0.21, 0.63, 1.0, 1.0 };
static const double ro_d[6] = { 0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0 };
static const double ro_a[6][5] = {
    { 0.0, 0.0, 0.0, 0.0, 0.0 },
    { 1.544, 0.0, 0.0, 0.0, 0.0 },
    { 0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0 },
    { 3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0 },
    { 1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 0.0 },
    { 1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0 } };
static const double ro_cc[6][5] = {
    { 0.0, 0.0, 0.0, 0.0, 0.0 },
    { -5.6688, 0.0, 0.0, 0.0, 0.0 },
    { -2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0 },
    { -0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0 },
    { 7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0.0 },
    { 8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
      -6.058818238834054 } };
static const double ro_h2[5] = { 10.12623508344586, -7.487995877610167, -34.80091861555747,
                                 -7.992771707568823, 1.025137723295662 };
static const double ro_h3[5] = { -0.6762803392801253, 6.087714651680015, 16.43084320892478,
                                 24.76722511418386, -6.594389125716872 };

/* step-size controller */
#define SAFETY 0.9
#define FAC_MIN 0.2
/* step reduction after a failed (singular) Rosenbrock matrix */
#define FAC_SINGULAR 0.25

/* ---- helpers ------------------------------------------------------------ */

static void set_states(SLModel *m, const double *x)
{
    int i;
    for (i = 0; i < NX; i++) m->r[sl_state_vr[i]] = x[i];
    (void)x;
}

static void get_states(const SLModel *m, double *x)
{
    int i;
    for (i = 0; i < NX; i++) x[i] = m->r[sl_state_vr[i]];
    (void)x;
}

static void get_derivatives(const SLModel *m, double *f)
{
    int i;
    for (i = 0; i < NX; i++) f[i] = m->r[sl_derivative_vr[i]];
    (void)f;
}

/* Evaluate the derivative part of the model at (t, x) (outputs are left
 * stale: see sl_rt_evaluate_outputs); derivatives into f (may be NULL). */
static int eval_at(SLSolver *s, SLModel *m, double t, const double *x, double *f)
{
    m->time = t;
    set_states(m, x);
    s->n_evals++;
    if (sl_rt_evaluate_derivatives(m)) return -1;
    if (f) get_derivatives(m, f);
    return 0;
}

static void dopri_dense(SLSolver *s, double theta, double *x)
{
    int i;
    double th1 = 1.0 - theta;
    for (i = 0; i < NX; i++)
        x[i] = s->cont[0][i] + theta * (s->cont[1][i] + th1 * (s->cont[2][i]
               + theta * (s->cont[3][i] + th1 * s->cont[4][i])));
    (void)x; (void)th1;
}

/* Relation k is true iff its indicator is > 0.  An indicator has crossed
 * between zref (step start) and z if its sign class (z > 0) changed AND the
 * new class disagrees with the frozen relation, i.e. the relation would
 * change.  The second condition suppresses spurious events when a relation
 * was switched at an instant where its indicator is exactly 0 (e.g.
 * time >= T switched by a time event at T, z = time - T). */
static int crossed(const SLModel *m, const double *zref, const double *z)
{
    int k;
    for (k = 0; k < NZS; k++) {
        int p = z[k] > 0.0;
        if ((zref[k] > 0.0) != p && p != (m->rel[sl_state_relation[k]] != 0)) return 1;
    }
    (void)m; (void)zref; (void)z;
    return 0;
}

static void copy_z(double *dst, const double *src)
{
    if (NZS > 0) memcpy(dst, src, sizeof(double) * (size_t)NZS);
}

static void copy_x(double *dst, const double *src)
{
    if (NX > 0) memcpy(dst, src, sizeof(double) * (size_t)NX);
}

void sl_solver_init(SLSolver *s, double rtol)
{
    memset(s, 0, sizeof(*s));
    if (!(rtol > 0.0)) rtol = 1e-6;
    if (rtol < 1e-13) rtol = 1e-13;
    s->rtol = rtol;
    s->atol = rtol * SL_ATOL_SCALE;
    s->h = 0.0;
    s->last_event_time = -DBL_MAX;
    s->method = SL_SOLVER_METHOD;
    s->spec_mode = -1;
}

/* Initial step size (Hairer, Norsett, Wanner, Solving ODE I, II.4), limited
 * to hmax.  Uses one extra evaluation at t + h0 <= t + hmax. */
static int initial_step(SLSolver *s, SLModel *m, double t, double hmax, double *h_out)
{
    int i;
    double dnf = 0.0, dny = 0.0, der2 = 0.0, h, h1, der12;
    if (NX == 0) { *h_out = hmax; return 0; }
    for (i = 0; i < NX; i++) {
        double sk = s->atol + s->rtol * fabs(s->x0[i]);
        dnf += (s->k[0][i] / sk) * (s->k[0][i] / sk);
        dny += (s->x0[i] / sk) * (s->x0[i] / sk);
    }
    if (dnf <= 1e-10 || dny <= 1e-10) h = 1e-6;
    else h = 0.01 * sqrt(dny / dnf);
    if (h > hmax) h = hmax;
    for (i = 0; i < NX; i++) s->xt[i] = s->x0[i] + h * s->k[0][i];
    if (eval_at(s, m, t + h, s->xt, s->k[1])) return -1;
    for (i = 0; i < NX; i++) {
        double sk = s->atol + s->rtol * fabs(s->x0[i]);
        double d = (s->k[1][i] - s->k[0][i]) / sk;
        der2 += d * d;
    }
    der2 = sqrt(der2) / h;
    der12 = fmax(der2, sqrt(dnf));
    if (der12 <= 1e-15) h1 = fmax(1e-6, h * 1e-3);
    else h1 = pow(0.01 / der12, 0.2);
    h = fmin(100.0 * h, h1);
    if (h > hmax) h = hmax;
    *h_out = h;
    return 0;
}

/* Weighted RMS norm of the error estimate e (see solver.h); NaN -> huge. */
static double error_norm(const SLSolver *s, const double *e)
{
    int i;
    double sum = 0.0, err;
    for (i = 0; i < NX; i++) {
        double sk = s->atol + s->rtol * fmax(fabs(s->x0[i]), fabs(s->x1[i]));
        sum += (e[i] / sk) * (e[i] / sk);
    }
    err = NX > 0 ? sqrt(sum / NX) : 0.0;
    (void)e;
    if (!(err == err)) err = 1e10; /* NaN guard (cannot normally happen) */
    return err;
}

/* ---- method interface -----------------------------------------------------
 * step(s, m, t, h, t1, &err): one step from (t, x0) with k[0] = f(t, x0) to
 *   t1 (h = t1 - t).  Leaves x1, f1 = f(t1, x1) and the model evaluated at
 *   (t1, x1); the error norm in *err.  Returns 0, -1 on evaluation failure
 *   (logged: fatal), or 1 if the step cannot be done with this h (retry with
 *   a smaller one).
 * prepare_dense(s, h): dense output coefficients of the last step (called
 *   only after an accepted step, before dense()).
 * dense(s, theta, x): x(t + theta*h), 0 <= theta <= 1.
 * err_exp: exponent of the controller, 1 / (order of the embedded method + 1).
 */
typedef struct {
    int (*step)(SLSolver *s, SLModel *m, double t, double h, double t1, double *err);
    void (*prepare_dense)(SLSolver *s, double h);
    void (*dense)(SLSolver *s, double theta, double *x);
    double err_exp, fac_max;
} SLMethod;

/* ---- Dormand-Prince 5(4) ------------------------------------------------- */

static int dopri_step(SLSolver *s, SLModel *m, double t, double h, double t1, double *err)
{
    int i;
    double (*k)[SL_DIM(NX)] = s->k;
    double *x0 = s->x0, *xt = s->xt, *x1 = s->x1, *f1 = s->f1;

    for (i = 0; i < NX; i++) xt[i] = x0[i] + h * A21 * k[0][i];
    if (eval_at(s, m, t + C2 * h, xt, k[1])) return -1;
    for (i = 0; i < NX; i++) xt[i] = x0[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
    if (eval_at(s, m, t + C3 * h, xt, k[2])) return -1;
    for (i = 0; i < NX; i++) xt[i] = x0[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
    if (eval_at(s, m, t + C4 * h, xt, k[3])) return -1;
    for (i = 0; i < NX; i++)
        xt[i] = x0[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
    if (eval_at(s, m, t + C5 * h, xt, k[4])) return -1;
    for (i = 0; i < NX; i++)
        xt[i] = x0[i] + h * (A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i]
                             + A65 * k[4][i]);
    if (eval_at(s, m, t1, xt, k[5])) return -1;
    for (i = 0; i < NX; i++)
        x1[i] = x0[i] + h * (A71 * k[0][i] + A73 * k[2][i] + A74 * k[3][i] + A75 * k[4][i]
                             + A76 * k[5][i]);
    if (eval_at(s, m, t1, x1, f1)) return -1;

    for (i = 0; i < NX; i++)   /* error estimate into xt (no longer needed) */
        xt[i] = h * (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i]
                     + E6 * k[5][i] + E7 * f1[i]);
    *err = error_norm(s, xt);
    return 0;
}

static void dopri_prepare_dense(SLSolver *s, double h)
{
    int i;
    double (*k)[SL_DIM(NX)] = s->k;
    const double *f1 = s->f1;
    for (i = 0; i < NX; i++) {
        double ydiff = s->x1[i] - s->x0[i];
        double bspl = h * k[0][i] - ydiff;
        s->cont[0][i] = s->x0[i];
        s->cont[1][i] = ydiff;
        s->cont[2][i] = bspl;
        s->cont[3][i] = ydiff - h * f1[i] - bspl;
        s->cont[4][i] = h * (D1 * k[0][i] + D3 * k[2][i] + D4 * k[3][i] + D5 * k[4][i]
                             + D6 * k[5][i] + D7 * f1[i]);
    }
    (void)f1;
}

/* ---- Rosenbrock RODAS4 ---------------------------------------------------- */

/* Jacobian J = df/dx (jac, row-major: jac[i*NX + j] = df_i/dx_j) and ft = df/dt, with the
 * indicators' dz/dx, dz/dt, at (t, x0) by forward differences from f0 = k[0], z0: state
 * perturbations rel_dx * max(|x_j|, 1), time perturbation dt (0: sqrt(eps * max(1e-5, |t|)),
 * as the RODAS code).  Uses xt and f1 as scratch. */
static int fd_jacobian(SLSolver *s, SLModel *m, double t, double rel_dx, double dt)
{
    int i, j;
    double tt;
    for (j = 0; j < NX; j++) {
        double del;
        copy_x(s->xt, s->x0);
        del = rel_dx * fmax(fabs(s->x0[j]), 1.0);
        s->xt[j] = s->x0[j] + del;
        del = s->xt[j] - s->x0[j];       /* exactly representable increment */
        if (eval_at(s, m, t, s->xt, s->f1)) return -1;
        for (i = 0; i < NX; i++) s->jac[i * NX + j] = (s->f1[i] - s->k[0][i]) / del;
        model_state_indicators(m, s->zt);
        for (i = 0; i < NZS; i++) s->zjac[i * NX + j] = (s->zt[i] - s->z0[i]) / del;
    }
#if SL_TIME_INVARIANT
    /* nothing the solver evaluates reads time (code generator): df/dt = dz/dt = 0 */
    (void)tt; (void)dt;
    memset(s->ft, 0, sizeof s->ft);
    memset(s->zdt, 0, sizeof s->zdt);
#else
    if (!(dt > 0.0)) dt = sqrt(DBL_EPSILON * fmax(1e-5, fabs(t)));
    tt = t + dt;
    dt = tt - t;
    if (eval_at(s, m, tt, s->x0, s->f1)) return -1;
    for (i = 0; i < NX; i++) s->ft[i] = (s->f1[i] - s->k[0][i]) / dt;
    model_state_indicators(m, s->zt);
    for (i = 0; i < NZS; i++) s->zdt[i] = (s->zt[i] - s->z0[i]) / dt;
#endif
    s->n_jacobians++;
    s->jac_version = ++s->jac_counter;
    s->jac_valid = 1;
    return 0;
}

static int rodas_step(SLSolver *s, SLModel *m, double t, double h, double t1, double *err)
{
    int i, j, st;
    double (*u)[SL_DIM(NX)] = s->k + 1;   /* U_1..U_6 in k[1..6] */
    double *x0 = s->x0, *xt = s->xt, *fs = s->f1;
    double fac = 1.0 / (h * RO_GAMMA);

    if (!s->jac_valid && fd_jacobian(s, m, t, sqrt(DBL_EPSILON), 0.0)) return -1;
    /* W = I/(h gamma) - J */
    for (i = 0; i < NX * NX; i++) s->lu[i] = -s->jac[i];
    for (i = 0; i < NX; i++) s->lu[i * NX + i] += fac;
    s->n_lu++;
    if (sl_lu_factor(NX, s->lu, s->piv)) return 1;

    for (st = 0; st < 6; st++) {
        double ts = (st >= 4) ? t1 : t + ro_c[st] * h;
        if (st == 0) {
            copy_x(fs, s->k[0]);
        } else {
            for (i = 0; i < NX; i++) {
                double v = x0[i];
                for (j = 0; j < st; j++) v += ro_a[st][j] * u[j][i];
                xt[i] = v;
            }
            if (eval_at(s, m, ts, xt, fs)) return -1;
        }
        for (i = 0; i < NX; i++) {
            double v = fs[i] + h * ro_d[st] * s->ft[i];
            for (j = 0; j < st; j++) v += (ro_cc[st][j] / h) * u[j][i];
            u[st][i] = v;
        }
        sl_lu_solve(NX, s->lu, s->piv, u[st]);
    }
    /* xt holds the stage-6 argument = embedded solution; x1 = xt + U_6 */
    for (i = 0; i < NX; i++) s->x1[i] = xt[i] + u[5][i];
    if (eval_at(s, m, t1, s->x1, s->f1)) return -1;
    *err = error_norm(s, u[5]);
    return 0;
}

static void rodas_prepare_dense(SLSolver *s, double h)
{
    int i, j;
    double (*u)[SL_DIM(NX)] = s->k + 1;
    for (i = 0; i < NX; i++) {
        double a2 = 0.0, a3 = 0.0;
        for (j = 0; j < 5; j++) {
            a2 += ro_h2[j] * u[j][i];
            a3 += ro_h3[j] * u[j][i];
        }
        s->cont[0][i] = s->x0[i];
        s->cont[1][i] = s->x1[i];
        s->cont[2][i] = a2;
        s->cont[3][i] = a3;
    }
    (void)h; (void)u;
}

static void rodas_dense(SLSolver *s, double theta, double *x)
{
    int i;
    double th1 = 1.0 - theta;
    for (i = 0; i < NX; i++)
        x[i] = th1 * s->cont[0][i]
               + theta * (s->cont[1][i] + th1 * (s->cont[2][i] + theta * s->cont[3][i]));
    (void)x; (void)th1;
}

/* ---- exponential integration ----------------------------------------------
 *
 * Between events f(t0 + tau, x0 + y) = f0 + J y + ft tau + g(tau, y) with J = df/dx and
 * ft = df/dt at the step start and g the nonlinear remainder, zero for a model affine between
 * events (SL_JACOBIAN_CONSTANT).  A step solves
 *   y' = J y + f0 + ft tau + u3 tau^2,   y(0) = 0
 * exactly.  Affine model: u3 = 0, the exact solution (no truncation error, every step
 * accepted, exact dense output).  Otherwise u3 = D / h^2 with D = g(h, U - x0) at the
 * exponential Rosenbrock-Euler solution U (the solution for u3 = 0): the method exprb32 of
 * Hochbruck, Ostermann & Schweitzer (SIAM J. Numer. Anal. 47, 2009), order 3 and exact for the
 * affine part, with U as the embedded order-2 solution (error 2 h phi_3(hJ) D) and the same
 * formula at tau < h as its continuous extension.
 *
 * The solution is the power series y(tau) = sum_k c_k tau^k, k c_k = J c_(k-1) + (f0, ft, u3)
 * for k = 1, 2, 3, summed until its terms fall below double precision (|J h| <=
 * SL_TAYLOR_NORM): dense output and event location are then polynomial evaluations.
 * Longer (stiff) steps use the phi_k(hJ) matrices (models up to 16 states, scaling and
 * modified squaring, kept per Jacobian and step size), else the matrix exponential of the
 * augmented system z = (y, 1, tau, tau^2), Pade (6,6) with scaling and squaring.
 *
 * J, ft and the indicators' dz/dx, dz/dt are finite differences, exact for an affine model up
 * to rounding (perturbations of a percent of the states keep it small).  For an affine model
 * they depend only on the mode (switch and diode states, model_mode_key): a cache of
 * SL_MODE_SLOTS modes serves a mode seen before without evaluating the model. */
#define SL_NA SL_EXP_N

/* E = expm(M) (n*n row-major, n <= SL_NA) by scaling and squaring with the (6,6) Pade
 * approximant, in the solver's work arrays.  Returns nonzero if the Pade denominator is
 * singular. */
static int expm(SLSolver *s, int n, const double *M, double *E)
{
    static const double c[7] = {1.0, 0.5, 5.0 / 44.0, 1.0 / 66.0, 1.0 / 792.0, 1.0 / 15840.0,
                                1.0 / 665280.0};
    double *X = s->ework[2], *P = s->ework[3], *T = s->ework[4], *N = s->ework[5],
        *D = s->ework[6], *col = s->ecol;
    int *piv = s->epiv, i, j, k, q, squarings = 0;
    double norm = 0.0, scale = 1.0;
    for (i = 0; i < n; i++) {
        double row = 0.0;
        for (j = 0; j < n; j++) row += fabs(M[i * n + j]);
        if (row > norm) norm = row;
    }
    if (!(norm <= DBL_MAX)) return 1;
    while (norm * scale > 0.5) { scale *= 0.5; squarings++; }
    for (i = 0; i < n * n; i++) {
        X[i] = M[i] * scale;
        P[i] = X[i];
        N[i] = c[1] * X[i];
        D[i] = -c[1] * X[i];
    }
    for (i = 0; i < n; i++) { N[i * n + i] += 1.0; D[i * n + i] += 1.0; }
    for (q = 2; q <= 6; q++) {
        for (i = 0; i < n; i++)                       /* P = P X */
            for (j = 0; j < n; j++) {
                double acc = 0.0;
                for (k = 0; k < n; k++) acc += P[i * n + k] * X[k * n + j];
                T[i * n + j] = acc;
            }
        for (i = 0; i < n * n; i++) {
            P[i] = T[i];
            N[i] += c[q] * P[i];
            D[i] += (q % 2 ? -c[q] : c[q]) * P[i];
        }
    }
    if (sl_lu_factor(n, D, piv)) return 1;             /* E = D^-1 N */
    for (j = 0; j < n; j++) {
        for (i = 0; i < n; i++) col[i] = N[i * n + j];
        sl_lu_solve(n, D, piv, col);
        for (i = 0; i < n; i++) E[i * n + j] = col[i];
    }
    for (q = 0; q < squarings; q++) {                  /* E = E^(2^s) */
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                double acc = 0.0;
                for (k = 0; k < n; k++) acc += E[i * n + k] * E[k * n + j];
                T[i * n + j] = acc;
            }
        for (i = 0; i < n * n; i++) E[i] = T[i];
    }
    return 0;
}

static int nonzero(const double *v)
{
    int i;
    for (i = 0; i < NX; i++)
        if (v[i] != 0.0) return 1;
    (void)v;
    return 0;
}

/* x = x0 + y(tau) from the matrix exponential of the augmented system
 *   z = (y, 1, tau, tau^2),  z' = [J f0 u2 u3; 0 0 0 0; 0 1 0 0; 0 0 2 0] z,
 * with the columns of u2 and u3 only where they are nonzero. */
static int exp_matrix_solution(SLSolver *s, double tau, double *x)
{
    double *A = s->ework[0], *E = s->ework[1];
    int i, j, p = nonzero(s->u3) ? 3 : nonzero(s->u2) ? 2 : 1, n = NX + p;
    if (n > SL_NA) return 1;   /* not compiled for the exponential method */
    for (i = 0; i < n * n; i++) A[i] = 0.0;
    for (i = 0; i < NX; i++) {
        for (j = 0; j < NX; j++) A[i * n + j] = s->jac[i * NX + j] * tau;
        A[i * n + NX] = s->k[0][i] * tau;
        if (p > 1) A[i * n + NX + 1] = s->u2[i] * tau;
        if (p > 2) A[i * n + NX + 2] = s->u3[i] * tau;
    }
    if (p > 1) A[(NX + 1) * n + NX] = tau;
    if (p > 2) A[(NX + 2) * n + NX + 1] = 2.0 * tau;
    if (expm(s, n, A, E)) return 1;
    for (i = 0; i < NX; i++) x[i] = s->x0[i] + E[i * n + NX];
    return 0;
}

static double max_abs(const double *v)
{
    int i;
    double big = 0.0;
    for (i = 0; i < NX; i++)
        if (fabs(v[i]) > big) big = fabs(v[i]);
    (void)v;
    return big;
}

/* The coefficients c_1..c_K of the series y(tau) = sum_k c_k tau^k of y' = J y + f0 + u2 tau +
 * u3 tau^2, y(0) = 0, on [0, h] into c[0..K-1] (f0 NULL: zero); returns K: the terms after c_K,
 * bounded by |J h|^(k-3) |F| / k! with F = (h f0, h^2 u2, h^3 u3) (infinity norms), are below
 * double precision relative to scale + |F|; 0 if that takes more than SL_TAYLOR_TERMS terms. */
static int series_terms(SLSolver *s, double h, const double *f0, const double *u2, const double *u3,
                        double scale, double (*c)[SL_DIM(NX)])
{
    int i, j, k, n;
    double nu = s->jnorm * h, f = (f0 ? max_abs(f0) * h : 0.0) + (max_abs(u2) * h + max_abs(u3) * h * h) * h;
    double bound = f, limit = 0x1p-54 * (scale + f), acc[SL_DIM(NX)];
    if (SL_JT_N < NX) return 0;   /* not compiled for the exponential method */
    for (n = 3; n <= SL_TAYLOR_TERMS && bound > limit; n++) bound *= nu / (n + 1);
    if (n > SL_TAYLOR_TERMS) return 0;
    /* c_k = (J c_(k-1) + forcing) / k by columns of J (rows of its transpose, kept per
     * Jacobian): the states' sums are independent, so the compiler can vectorize them (same
     * order of operations) */
    if (s->jt_version != s->jac_version || !s->jt_version) {
        for (i = 0; i < NX; i++)
            for (j = 0; j < NX; j++) s->jt[j * NX + i] = s->jac[i * NX + j];
        s->jt_version = s->jac_version;
    }
    for (i = 0; i < NX; i++) c[0][i] = f0 ? f0[i] : 0.0;
    for (k = 2; k <= n; k++) {
        const double *prev = c[k - 2];
        double *cur = c[k - 1], inv = 1.0 / k;
        const double *forcing = (k == 2) ? u2 : (k == 3) ? u3 : NULL;
        for (i = 0; i < NX; i++) acc[i] = forcing ? forcing[i] : 0.0;
        for (j = 0; j < NX; j++) {
            const double p = prev[j], *col = s->jt + j * NX;
            for (i = 0; i < NX; i++) acc[i] += col[i] * p;
        }
        for (i = 0; i < NX; i++) cur[i] = acc[i] * inv;
    }
    (void)j; (void)acc;
    return n;
}

/* The step's series x0 + y(tau) with the current f0, u2, u3 into poly, s->npoly = K. */
static void exp_series(SLSolver *s, double h)
{
    s->npoly = series_terms(s, h, s->k[0], s->u2, s->u3, max_abs(s->x0), s->poly);
}

static void exp_poly_eval(const SLSolver *s, double tau, double *x)
{
    int i, k;
    double v[SL_DIM(NX)];
    for (i = 0; i < NX; i++) v[i] = 0.0;
    for (k = s->npoly - 1; k >= 0; k--)   /* Horner, all states at once */
        for (i = 0; i < NX; i++) v[i] = v[i] * tau + s->poly[k][i];
    for (i = 0; i < NX; i++) x[i] = s->x0[i] + v[i] * tau;
    (void)k; (void)tau; (void)x; (void)v;
}

#if SL_PHI_N > 0
/* C = A B, NX x NX row-major. */
static void mat_mul(const double *A, const double *B, double *C)
{
    int i, j, k;
    for (i = 0; i < NX; i++)
        for (j = 0; j < NX; j++) {
            double acc = 0.0;
            for (k = 0; k < NX; k++) acc += A[i * NX + k] * B[k * NX + j];
            C[i * NX + j] = acc;
        }
    (void)A; (void)B; (void)C; (void)k;
}

/* Slot q := tau phi_1, tau^2 phi_2, 2 tau^3 phi_3 of tau J, from F[k] = phi_k(tau J). */
static void phi_keep(SLSolver *s, int q, double tau, double *const F[4])
{
    int i;
    for (i = 0; i < NX * NX; i++) {
        s->phi[q][0][i] = tau * F[1][i];
        s->phi[q][1][i] = tau * tau * F[2][i];
        s->phi[q][2][i] = 2.0 * tau * tau * tau * F[3][i];
    }
    s->phi_version[q] = s->jac_version;
    s->phi_h[q] = tau;
}

/* The slot holding the phi matrices of the current Jacobian and step h (-1 if they cannot
 * be computed), built if missing by scaling and modified squaring (Skaflestad & Wright, Appl.
 * Numer. Math. 59, 2009): the Taylor series of phi_k(Z) = sum_i Z^i / (i + k)! at
 * Z = h J / 2^s with |Z| <= 1/2, then s doublings
 *   phi_k(2Z) = 2^-k (e^Z phi_k(Z) + sum_(j=1..k) phi_j(Z) / (k - j)!),
 * four NX x NX products each.  The level before the last is the midpoint h/2, where a
 * non-affine step evaluates its remainder: kept in the other slot.  A step is then three
 * matrix-vector products; h is matched to the rounding of time (steps to communication
 * points t_k - t_(k-1) differ in the last bits of t). */
static int exp_phi(SLSolver *s, double h)
{
    double *F[4] = { s->ework[0], s->ework[1], s->ework[2], s->ework[3] };
    double *Z = s->ework[4], *P = s->ework[5], *T = s->ework[6];
    const double tol = 8.0 * DBL_EPSILON * fmax(h, fabs(s->tstep));
    double scale = 1.0, nu, bound = 1.0, inv_fact[SL_TAYLOR_TERMS + 4];
    int i, k, d, q, squarings = 0;
    for (q = 0; q < 2; q++)
        if (s->phi_version[q] == s->jac_version && fabs(s->phi_h[q] - h) <= tol) return q;
    if (!(s->jnorm * h <= DBL_MAX)) return -1;
    while (s->jnorm * h * scale > 0.5) { scale *= 0.5; squarings++; }
    nu = s->jnorm * h * scale;
    inv_fact[0] = 1.0;
    for (i = 1; i < SL_TAYLOR_TERMS + 4; i++) inv_fact[i] = inv_fact[i - 1] / i;
    for (i = 0; i < NX * NX; i++) {
        Z[i] = s->jac[i] * (h * scale);
        P[i] = (i % (NX + 1) == 0) ? 1.0 : 0.0;
        for (k = 0; k < 4; k++) F[k][i] = P[i] * inv_fact[k];
    }
    for (i = 1; i < SL_TAYLOR_TERMS && bound > 0x1p-54; i++) {   /* P = Z^i */
        int j;
        mat_mul(P, Z, T);
        memcpy(P, T, sizeof(double) * (size_t)(NX * NX));
        for (j = 0; j < NX * NX; j++)
            for (k = 0; k < 4; k++) F[k][j] += P[j] * inv_fact[i + k];
        bound *= nu / (i + 1);
    }
    q = 1 - s->phi_last;
    for (d = 0; d < squarings; d++) {
        if (d == squarings - 1) phi_keep(s, 1 - q, 0.5 * h, F);
        mat_mul(F[0], F[3], T);
        for (i = 0; i < NX * NX; i++) F[3][i] = 0.125 * (T[i] + 0.5 * F[1][i] + F[2][i] + F[3][i]);
        mat_mul(F[0], F[2], T);
        for (i = 0; i < NX * NX; i++) F[2][i] = 0.25 * (T[i] + F[1][i] + F[2][i]);
        mat_mul(F[0], F[1], T);
        for (i = 0; i < NX * NX; i++) F[1][i] = 0.5 * (T[i] + F[1][i]);
        mat_mul(F[0], F[0], T);
        memcpy(F[0], T, sizeof(double) * (size_t)(NX * NX));
    }
    phi_keep(s, q, h, F);
    s->phi_last = q;
    return q;
}

/* x0 + y(tau) from the phi matrices of tau; nonzero if they cannot be computed. */
static int exp_phi_solution(SLSolver *s, double tau, double *x)
{
    int i, j, q = exp_phi(s, tau);
    if (q < 0) return 1;
    for (i = 0; i < NX; i++) {
        double v = s->x0[i];
        for (j = 0; j < NX; j++)
            v += s->phi[q][0][i * NX + j] * s->k[0][j] + s->phi[q][1][i * NX + j] * s->u2[j]
                 + s->phi[q][2][i * NX + j] * s->u3[j];
        x[i] = v;
    }
    return 0;
}
#endif

#if SL_SPECTRAL
/* ---- spectral propagation of an affine mode ----------------------------------------------
 *
 * Where a mode's J has real eigenvalues lambda_j and a well-conditioned matrix V of
 * eigenvectors, the step's y' = J y + f0, y(0) = 0 (affine and time-invariant: no u2, u3) is
 *   y(tau) = V (g .* E(tau)),  g = V^-1 f0,  E_j = expm1(lambda_j tau) / lambda_j  (tau if 0),
 * and an indicator z0 + dz/dx y(tau) is a sum of NX exponentials: the step, its dense output
 * and each Newton step of event location cost NX exponentials and a product instead of a
 * series whose length grows with |J h|.  The decomposition is computed once per mode (shifted
 * QR for the eigenvalues, inverse iteration for the vectors) and kept with the mode's Jacobian;
 * a mode with complex or clustered eigenvalues, or whose decomposition does not hold to
 * rounding, keeps the series. */

/* The eigenvalues of A (NX x NX row-major, overwritten) by the QR algorithm with Wilkinson
 * shifts (Householder reflections), deflating at the bottom row; nonzero if they are not all
 * real (a complex pair never deflates). */
static int real_eigenvalues(double *A, double norm, double *lam)
{
    double v[NX][NX], vv[NX];
    int hi = NX - 1, iter = 0, i, j, k, c;
    while (hi > 0) {
        double off = 0.0, mu, b, cc, d, half, root;
        for (j = 0; j < hi; j++) off = fmax(off, fabs(A[hi * NX + j]));
        if (off <= DBL_EPSILON * norm) { lam[hi] = A[hi * NX + hi]; hi--; iter = 0; continue; }
        if (++iter > 100) return 1;
        /* the eigenvalue of the trailing 2 x 2 block nearer its last entry */
        b = A[(hi - 1) * NX + hi];
        cc = A[hi * NX + hi - 1];
        d = A[hi * NX + hi];
        half = 0.5 * (A[(hi - 1) * NX + hi - 1] - d);
        root = half * half + b * cc;
        mu = d;
        if (root >= 0.0 && half + copysign(sqrt(root), half) != 0.0)
            mu = d - b * cc / (half + copysign(sqrt(root), half));
        if (iter % 16 == 15) mu = d + off;   /* an exceptional shift out of a cycle */
        /* A - mu I = Q R, Q = H_0 ... H_(hi-1) by reflections v[k]; then A = R Q + mu I */
        for (i = 0; i <= hi; i++) A[i * NX + i] -= mu;
        for (k = 0; k < hi; k++) {
            double alpha = 0.0;
            for (i = k; i <= hi; i++) alpha += A[i * NX + k] * A[i * NX + k];
            alpha = -copysign(sqrt(alpha), A[k * NX + k]);
            for (i = k; i <= hi; i++) v[k][i] = A[i * NX + k];
            v[k][k] -= alpha;
            vv[k] = 0.0;
            for (i = k; i <= hi; i++) vv[k] += v[k][i] * v[k][i];
            if (vv[k] == 0.0) continue;
            for (c = k; c <= hi; c++) {
                double dot = 0.0;
                for (i = k; i <= hi; i++) dot += v[k][i] * A[i * NX + c];
                dot *= 2.0 / vv[k];
                for (i = k; i <= hi; i++) A[i * NX + c] -= dot * v[k][i];
            }
        }
        for (k = 0; k < hi; k++) {
            if (vv[k] == 0.0) continue;
            for (i = 0; i <= hi; i++) {
                double dot = 0.0;
                for (c = k; c <= hi; c++) dot += A[i * NX + c] * v[k][c];
                dot *= 2.0 / vv[k];
                for (c = k; c <= hi; c++) A[i * NX + c] -= dot * v[k][c];
            }
        }
        for (i = 0; i <= hi; i++) A[i * NX + i] += mu;
    }
    lam[0] = A[0];
    return 0;
}

/* v := the eigenvector of J for lambda (|v| = 1, infinity norm): two steps of inverse
 * iteration from (1, ..., 1) with J - (lambda + delta) I, delta = 1024 eps |J| (not singular
 * to sl_lu_factor; another eigenvector's share shrinks by delta / gap per step); nonzero if it
 * cannot be factored. */
static int eigenvector(const double *J, double lambda, double norm, double *v)
{
    double B[NX * NX], big;
    int piv[NX], i, round;
    for (i = 0; i < NX * NX; i++) B[i] = J[i];
    for (i = 0; i < NX; i++) { B[i * NX + i] -= lambda + 1024.0 * DBL_EPSILON * norm; v[i] = 1.0; }
    if (sl_lu_factor(NX, B, piv)) return 1;
    for (round = 0; round < 2; round++) {
        sl_lu_solve(NX, B, piv, v);
        for (big = 0.0, i = 0; i < NX; i++) big = fmax(big, fabs(v[i]));
        for (i = 0; i < NX; i++) v[i] /= big;
    }
    return 0;
}

/* B = D^-1 J D with D = diag(d) powers of two that bring each state's row and column of B to
 * comparable norms (Parlett & Reinsch, as LAPACK's dgebal): exact, and the eigenvectors of B
 * better conditioned where the states' units differ by orders of magnitude. */
static void balance(const double *J, double *B, double *d)
{
    int i, j, done = 0;
    memcpy(B, J, sizeof(double) * NX * NX);
    for (i = 0; i < NX; i++) d[i] = 1.0;
    while (!done) {
        done = 1;
        for (i = 0; i < NX; i++) {
            double c = 0.0, r = 0.0, f = 1.0, sum;
            for (j = 0; j < NX; j++)
                if (j != i) { c += fabs(B[j * NX + i]); r += fabs(B[i * NX + j]); }
            if (c == 0.0 || r == 0.0) continue;
            sum = c + r;
            while (c < 0.5 * r) { f *= 2.0; c *= 4.0; }
            while (c > 2.0 * r) { f *= 0.5; c *= 0.25; }
            if ((c + r) / f >= 0.95 * sum) continue;
            done = 0;
            d[i] *= f;
            for (j = 0; j < NX; j++) { B[i * NX + j] /= f; B[j * NX + i] *= f; }
        }
    }
}

/* e->lam, vec, vinv, zvec of the mode's J (e->jac, e->zjac, e->norm) from the decomposition
 * B = W diag(lam) W^-1 of the balanced B = D^-1 J D: vec = D W, vinv = W^-1 D^-1.
 * e->spectral = 0 where it does not hold to rounding: eigenvalues not all real, an eigenpair
 * with a residual above 64 eps |B|, or |W| |W^-1| above SL_SPECTRAL_COND. */
static void spectral_decompose(SLModeEntry *e)
{
    double B[NX * NX], A[NX * NX], d[NX], v[NX], W[NX * NX], lu[NX * NX];
    double norm = 0.0, wnorm = 0.0, inorm = 0.0;
    int piv[NX], i, j, k;
    e->spectral = 0;
    if (!(e->norm > 0.0 && e->norm <= DBL_MAX)) return;
    balance(e->jac, B, d);
    for (i = 0; i < NX; i++) {
        double row = 0.0;
        for (j = 0; j < NX; j++) row += fabs(B[i * NX + j]);
        norm = fmax(norm, row);
    }
    memcpy(A, B, sizeof A);
    if (real_eigenvalues(A, norm, e->lam)) return;
    for (j = 0; j < NX; j++) {
        double res = 0.0;
        /* within its rounding of zero an eigenvalue is zero (an integrator's): E_j = tau */
        if (fabs(e->lam[j]) <= 4.0 * NX * DBL_EPSILON * norm) e->lam[j] = 0.0;
        if (eigenvector(B, e->lam[j], norm, v)) return;
        for (i = 0; i < NX; i++) {
            double r = -e->lam[j] * v[i];
            for (k = 0; k < NX; k++) r += B[i * NX + k] * v[k];
            res = fmax(res, fabs(r));
            W[i * NX + j] = v[i];
        }
        if (!(res <= 64.0 * DBL_EPSILON * norm)) return;
    }
    memcpy(lu, W, sizeof lu);
    if (sl_lu_factor(NX, lu, piv)) return;
    for (j = 0; j < NX; j++) {
        for (i = 0; i < NX; i++) v[i] = (i == j) ? 1.0 : 0.0;
        sl_lu_solve(NX, lu, piv, v);
        for (i = 0; i < NX; i++) e->vinv[i * NX + j] = v[i] / d[j];
    }
    for (i = 0; i < NX; i++) {
        double rw = 0.0, ri = 0.0;
        for (j = 0; j < NX; j++) {
            rw += fabs(W[i * NX + j]);
            ri += fabs(e->vinv[i * NX + j] * d[j]);
            e->vec[i * NX + j] = d[i] * W[i * NX + j];
        }
        wnorm = fmax(wnorm, rw);
        inorm = fmax(inorm, ri);
    }
    if (!(wnorm * inorm <= SL_SPECTRAL_COND)) return;
    for (i = 0; i < NZS; i++)
        for (j = 0; j < NX; j++) {
            double acc = 0.0;
            for (k = 0; k < NX; k++) acc += e->zjac[i * NX + k] * e->vec[k * NX + j];
            e->zvec[i * NX + j] = acc;
        }
    e->spectral = 1;
}

/* x0 + y(tau) of the step's spectral solution (spec_g holds g_j / lambda_j, or g_j for a zero
 * eigenvalue). */
static void spectral_solution(const SLSolver *s, double tau, double *x)
{
    const SLModeEntry *e = &s->modes[s->spec_mode];
    double E[NX];
    int i, j;
    for (j = 0; j < NX; j++)
        E[j] = s->spec_g[j] * ((e->lam[j] != 0.0) ? expm1(e->lam[j] * tau) : tau);
    for (i = 0; i < NX; i++) {
        double acc = s->x0[i];
        for (j = 0; j < NX; j++) acc += e->vec[i * NX + j] * E[j];
        x[i] = acc;
    }
}

/* The step from x0 by the decomposition of the current mode into x; nonzero where the mode
 * has none or an exponential would overflow. */
static int spectral_propagate(SLSolver *s, double h, double *x)
{
    const SLModeEntry *e;
    int i, j;
    s->spectral = 0;
    if (s->spec_mode < 0) return 1;
    e = &s->modes[s->spec_mode];
    for (j = 0; j < NX; j++)
        if (!(e->lam[j] * h <= 700.0)) return 1;
    for (i = 0; i < NX; i++) {
        double g = 0.0;
        for (j = 0; j < NX; j++) g += e->vinv[i * NX + j] * s->k[0][j];
        s->spec_g[i] = (e->lam[i] != 0.0) ? g / e->lam[i] : g;
    }
    s->spectral = 1;
    s->n_spectral++;
    spectral_solution(s, h, x);
    return 0;
}
#endif

/* y(h) for the current f0, u2, u3: the series where it converges, else the phi matrices
 * (small models) or the augmented matrix exponential. */
static int exp_propagate(SLSolver *s, double h, double *x)
{
    s->npoly = 0;
#if SL_SPECTRAL
    if (spectral_propagate(s, h, x) == 0) return 0;
#endif
    if (s->jnorm * h <= SL_TAYLOR_NORM) exp_series(s, h);
    if (s->npoly > 0) { exp_poly_eval(s, h, x); return 0; }
#if SL_PHI_N > 0
    if (exp_phi_solution(s, h, x) == 0) return 0;
#endif
    return exp_matrix_solution(s, h, x);
}

static double inf_norm(const double *a)
{
    int i, j;
    double norm = 0.0;
    for (i = 0; i < NX; i++) {
        double row = 0.0;
        for (j = 0; j < NX; j++) row += fabs(a[i * NX + j]);
        if (row > norm) norm = row;
    }
    (void)a;
    return norm;
}

#if SL_MODE_SLOTS > 0
/* Whether the rows of J and dz/dx (bits of sl_jacobian_rows, sl_indicator_rows) that the mode
 * selects (shared = 0) or does not select (shared = SL_ROW_SHARED) include one that is not affine,
 * i.e. one that changes along the solution and is kept for SL_JAC_REUSE steps only. */
static int rows_expire(unsigned char shared)
{
    int i;
    for (i = 0; i < NX; i++)
        if ((sl_jacobian_rows[i] & SL_ROW_SHARED) == shared && !(sl_jacobian_rows[i] & SL_ROW_AFFINE)) return 1;
    for (i = 0; i < NZS; i++)
        if ((sl_indicator_rows[i] & SL_ROW_SHARED) == shared && !(sl_indicator_rows[i] & SL_ROW_AFFINE)) return 1;
    return 0;
}

/* Copy the rows of J, ft, dz/dx, dz/dt with the bit `shared` (as rows_expire) from src to dst. */
static void copy_rows(SLModeEntry *dst, const SLModeEntry *src, unsigned char shared)
{
    int i;
    for (i = 0; i < NX; i++)
        if ((sl_jacobian_rows[i] & SL_ROW_SHARED) == shared) {
            memcpy(dst->jac + i * NX, src->jac + i * NX, sizeof(double) * (size_t)NX);
            dst->ft[i] = src->ft[i];
        }
    for (i = 0; i < NZS; i++)
        if ((sl_indicator_rows[i] & SL_ROW_SHARED) == shared) {
            memcpy(dst->zjac + i * NX, src->zjac + i * NX, sizeof(double) * (size_t)NX);
            dst->zdt[i] = src->zdt[i];
        }
}

static void entry_store(SLSolver *s, SLModeEntry *e)
{
    memcpy(e->jac, s->jac, sizeof s->jac);
    memcpy(e->ft, s->ft, sizeof s->ft);
    memcpy(e->zjac, s->zjac, sizeof s->zjac);
    memcpy(e->zdt, s->zdt, sizeof s->zdt);
    e->norm = s->jnorm;
    e->version = e->shared_version = s->jac_version;
    e->born = s->n_steps;
    e->used = ++s->mode_clock;
}

static void entry_load(SLSolver *s, const SLModeEntry *e)
{
    memcpy(s->jac, e->jac, sizeof s->jac);
    memcpy(s->ft, e->ft, sizeof s->ft);
    memcpy(s->zjac, e->zjac, sizeof s->zjac);
    memcpy(s->zdt, e->zdt, sizeof s->zdt);
    s->jnorm = e->norm;
    s->jac_version = e->version;
    s->jac_valid = 1;
    s->n_mode_hits++;
}
#endif

/* J, ft, dz/dx, dz/dt and |J| at the step start (the model is evaluated at (t, x0), k[0] and
 * z0 are its derivatives and indicators), by forward differences, kept per mode (the key of
 * model_mode_key).  Affine model: exact per mode.  Otherwise rows the mode does not select
 * (the mechanics under switched electrics: sl_jacobian_rows) are kept once for all modes;
 * rows that are not affine are reused for SL_JAC_REUSE accepted steps (the remainder g then
 * holds their change, and the error estimate sees it) and computed afresh after a rejected
 * step. */
static int exp_jacobian(SLSolver *s, SLModel *m, double t)
{
    /* an affine model is exact for any perturbation: large ones keep rounding small */
    const double rel_dx = SL_JACOBIAN_CONSTANT ? 1e-2 : sqrt(DBL_EPSILON);
    const double dt = SL_JACOBIAN_CONSTANT ? 1e-4 * fmax(1.0, fabs(t)) : 0.0;
#if SL_MODE_SLOTS > 0
    double key[SL_DIM(NKEY)] = {0.0};
    SLModeEntry *e = NULL, *slot = &s->modes[0];
    int q;
    model_mode_key(m, key);
    for (q = 0; q < SL_MODE_SLOTS && !e; q++) {
        if (s->modes[q].used && (NKEY == 0 || memcmp(s->modes[q].key, key, sizeof(double) * (size_t)NKEY) == 0))
            e = &s->modes[q];
        else if (s->modes[q].used < slot->used)
            slot = &s->modes[q];
    }
    if (e && (SL_JACOBIAN_CONSTANT
              || (!s->jac_refresh && !(s->n_steps - e->born > SL_JAC_REUSE && rows_expire(0))
                  && s->shared.used
                  && !(s->n_steps - s->shared.born > SL_JAC_REUSE && rows_expire(SL_ROW_SHARED))))) {
        if (!SL_JACOBIAN_CONSTANT && e->shared_version != s->shared.version) {
            copy_rows(e, &s->shared, SL_ROW_SHARED);
            e->norm = inf_norm(e->jac);
            e->version = ++s->jac_counter;
            e->shared_version = s->shared.version;
        }
        e->used = ++s->mode_clock;
        entry_load(s, e);
#if SL_SPECTRAL
        s->spec_mode = e->spectral ? (int)(e - s->modes) : -1;
#endif
        return 0;
    }
    if (fd_jacobian(s, m, t, rel_dx, dt)) return -1;
    s->jac_refresh = 0;
    s->jnorm = inf_norm(s->jac);
    if (!e) {
        e = slot;
        memcpy(e->key, key, sizeof e->key);
    }
    entry_store(s, e);
#if SL_SPECTRAL
    spectral_decompose(e);
    s->spec_mode = e->spectral ? (int)(e - s->modes) : -1;
#endif
    if (!SL_JACOBIAN_CONSTANT) {
        entry_store(s, &s->shared);
    }
    return 0;
#else
    if (fd_jacobian(s, m, t, rel_dx, dt)) return -1;
    s->jac_refresh = 0;
    s->jnorm = inf_norm(s->jac);
    return 0;
#endif
}

/* x0 + y(tau) of the last propagation, tau in [0, h]. */
static int exp_solution(SLSolver *s, double tau, double *x)
{
#if SL_SPECTRAL
    if (s->spectral) { spectral_solution(s, tau, x); return 0; }
#endif
    if (s->npoly > 0) { exp_poly_eval(s, tau, x); return 0; }
#if SL_PHI_N > 0
    if (exp_phi_solution(s, tau, x) == 0) return 0;
#endif
    return exp_matrix_solution(s, tau, x);
}

#if !SL_JACOBIAN_CONSTANT
/* The remainder g = f(t + tau, x) - f0 - J (x - x0) - ft tau at (tau, x) into g. */
static int exp_remainder(SLSolver *s, SLModel *m, double t, double tau, const double *x, double *g)
{
    int i, j;
    if (eval_at(s, m, t + tau, x, g)) return -1;
    for (i = 0; i < NX; i++) {
        double d = s->k[0][i] + s->ft[i] * tau;
        for (j = 0; j < NX; j++) d += s->jac[i * NX + j] * (x[j] - s->x0[j]);
        g[i] -= d;
    }
    (void)j;
    return 0;
}
#endif

#if !SL_JACOBIAN_CONSTANT
/* The corrector on the predictor's series (in poly): by linearity the corrected solution is the
 * predictor plus the solution of y' = J y + du2 tau + u3 tau^2, y(0) = 0 (the remainder's
 * interpolation); that series (far smaller forcing: fewer terms to double precision relative to
 * x0) is added to poly term by term, x1 evaluated from the sum.  The error estimate, the
 * difference to the linear interpolation (forcing lin tau), is the series of (du2 - lin, u3).
 * Nonzero if a series needs more than SL_TAYLOR_TERMS terms. */
static int exp_correct(SLSolver *s, double h, const double *du2, const double *u3, const double *lin,
                       double *err)
{
    double diff[SL_DIM(NX)], e[SL_DIM(NX)], scale = max_abs(s->x0);
    int i, k, n;
    for (i = 0; i < NX; i++) {
        diff[i] = du2[i] - lin[i];
        s->u2[i] = s->ft[i] + du2[i];
        s->u3[i] = u3[i];
    }
    n = series_terms(s, h, NULL, diff, s->u3, scale, s->dpoly);
    if (n == 0) return 1;
    for (i = 0; i < NX; i++) {
        double v = 0.0;
        for (k = n - 1; k >= 0; k--) v = v * h + s->dpoly[k][i];
        e[i] = v * h;
    }
    n = series_terms(s, h, NULL, du2, s->u3, scale, s->dpoly);
    if (n == 0) return 1;
    for (k = s->npoly; k < n; k++) memset(s->poly[k], 0, sizeof s->poly[k]);
    if (n > s->npoly) s->npoly = n;
    for (k = 0; k < n; k++)
        for (i = 0; i < NX; i++) s->poly[k][i] += s->dpoly[k][i];
    exp_poly_eval(s, h, s->x1);
    *err = error_norm(s, e);
    return 0;
}
#endif

/* The event indicators at tau after the step start and the states x, from dz/dx and dz/dt:
 * exact for a model affine between events. */
static void affine_indicators(const SLSolver *s, double tau, const double *x, double *z)
{
    int i, j;
    for (i = 0; i < NZS; i++) {
        double v = s->z0[i] + s->zdt[i] * tau;
        for (j = 0; j < NX; j++) v += s->zjac[i * NX + j] * (x[j] - s->x0[j]);
        z[i] = v;
    }
    (void)j; (void)x; (void)z;
}

static int exponential_step(SLSolver *s, SLModel *m, double t, double h, double t1, double *err)
{
    if (!s->jac_valid && exp_jacobian(s, m, t)) return -1;
    s->hstep = h;
    s->tstep = t;
    memcpy(s->u2, s->ft, sizeof s->u2);
    memset(s->u3, 0, sizeof s->u3);
    if (exp_propagate(s, h, s->x1)) return 1;
    *err = 0.0;
#if !SL_JACOBIAN_CONSTANT
    {   /* the remainder g along the predictor U (at h/2 and h), interpolated by
         * g(tau) = a tau + b tau^2 (g(0) = 0), integrated exactly: the corrector.  Exact for
         * the affine part; a Jacobian reused from earlier in the mode leaves its change in
         * the linear term a, which the interpolation captures. */
        int i;
        double *g_half = s->k[1], *g_end = s->k[2], *linear = s->k[3];
        double *du2 = s->k[4], *u3 = s->k[5], *lin = s->k[6];
        if (exp_solution(s, 0.5 * h, s->xt)) return 1;
        if (exp_remainder(s, m, t, 0.5 * h, s->xt, g_half)) return -1;
        if (exp_remainder(s, m, t, h, s->x1, g_end)) return -1;
        for (i = 0; i < NX; i++) {
            du2[i] = (4.0 * g_half[i] - g_end[i]) / h;
            u3[i] = 2.0 * (g_end[i] - 2.0 * g_half[i]) / (h * h);
            lin[i] = g_end[i] / h;                  /* linear interpolation only: for the error */
        }
        if (s->npoly > 0 && exp_correct(s, h, du2, u3, lin, err) == 0) return eval_at(s, m, t1, s->x1, s->f1);
        /* the predictor was no series: propagate both interpolations in full */
        for (i = 0; i < NX; i++) {
            s->u2[i] = s->ft[i] + lin[i];
            s->u3[i] = 0.0;
        }
        if (exp_propagate(s, h, linear)) return 1;
        for (i = 0; i < NX; i++) {
            s->u2[i] = s->ft[i] + du2[i];
            s->u3[i] = u3[i];
        }
        if (exp_propagate(s, h, s->x1)) return 1;
        for (i = 0; i < NX; i++) linear[i] = s->x1[i] - linear[i];
        *err = error_norm(s, linear);
    }
#else
    {   /* affine: the indicators at the step end follow from dz/dx, dz/dt; where they show a
         * crossing, the model is evaluated only at the event exp_locate finds, and at a time
         * event only once the event's relations switched (enter_time_event) */
        affine_indicators(s, h, s->x1, s->z1);
        s->z1_predicted = s->to_time_event || (NZS > 0 && crossed(m, s->z0, s->z1));
        if (s->z1_predicted) return 0;
    }
#endif
    if (eval_at(s, m, t1, s->x1, s->f1)) return -1;
    return 0;
}

static void exponential_prepare_dense(SLSolver *s, double h)
{
    (void)s; (void)h;   /* the step keeps its series (or matrix data) for the dense output */
}

static void exponential_dense(SLSolver *s, double theta, double *x)
{
    if (exp_solution(s, theta * s->hstep, x)) copy_x(x, s->x0);
}

/* p(tau) = sum_j a[j] tau^j (j <= n) and p'(tau). */
static double poly_value(const double *a, int n, double tau, double *slope)
{
    double p = a[n], d = 0.0;
    int j;
    for (j = n - 1; j >= 0; j--) {
        d = d * tau + p;
        p = p * tau + a[j];
    }
    *slope = d;
    return p;
}

/* An indicator along the step: the polynomial a[0..n] in tau or, spectral (ne >= 0),
 * a[0] + a[1] tau + sum_j w_j expm1(lam_j tau) over the ne nonzero eigenvalues. */
typedef struct SLPath {
    int n;
    double a[SL_TAYLOR_TERMS + 1];
#if SL_SPECTRAL
    int ne;
    double lam[NX], w[NX], wl[NX], slope0;   /* wl_j = w_j lam_j; the slope at 0 */
#endif
} SLPath;

/* The path's value at tau and its slope; em (spectral, if not NULL): the exponentials there. */
static double path_value(const SLPath *p, double tau, double *slope, double *em)
{
#if SL_SPECTRAL
    if (p->ne >= 0) {
        double v = p->a[0] + p->a[1] * tau, d = p->slope0;
        int j;
        for (j = 0; j < p->ne; j++) {
            double e = expm1(p->lam[j] * tau);
            v += p->w[j] * e;
            d += p->wl[j] * e;
            if (em) em[j] = e;
        }
        *slope = d;
        return v;
    }
#endif
    (void)em;
    return poly_value(p->a, p->n, tau, slope);
}

/* A bound of |p''| where path_value left the exponentials em: the sum of the exponential terms'
 * magnitudes (spectral); infinite for a polynomial, which is not bounded here. */
static double path_bend(const SLPath *p, const double *em)
{
#if SL_SPECTRAL
    if (p->ne >= 0) {
        double b = 0.0;
        int j;
        for (j = 0; j < p->ne; j++) b += fabs(p->wl[j] * p->lam[j]) * (1.0 + em[j]);
        return b;
    }
#endif
    (void)p; (void)em;
    return INFINITY;
}

/* Smallest tau in (0, h] (to rounding of t0 + tau) at which (p(tau) > 0) differs from
 * positive_at_0, given p(h) = p_h that differs: Newton on a bracket.  It ends when the bracket
 * closes (an iterate converged is nudged across the root, so that it closes from both sides)
 * or, where the path bounds |p''|, when Newton's error bound |p''| / (2 |p'|) step^2, taken
 * twice, puts the root within a quarter of the rounding of its time of the next iterate: then
 * tau is half that rounding past it, without the evaluations that would close the bracket.
 * h_is_root: h is another indicator's root, tested first as this one's (indicators crossing
 * together). */
static double path_root(const SLPath *path, int positive_at_0, double t0, double h, double p_h,
                        int h_is_root)
{
    double lo = 0.0, hi = h, tau, slope, p, em[SL_DIM(NX)];
    double tol = 2.0 * DBL_EPSILON * fmax(fabs(t0), fabs(t0 + h));
    int iter, flat = 0;
    if (h_is_root && h > tol) {
        double before = path_value(path, h - tol, &slope, NULL);
        if ((before > 0.0) == positive_at_0) return h;
    }
    tau = h * path->a[0] / (path->a[0] - p_h);   /* secant on the bracket */
    for (iter = 0; iter < 100; iter++) {
        double next;
        if (!(tau > lo && tau < hi)) tau = 0.5 * (lo + hi);
        p = path_value(path, tau, &slope, em);
        if ((p > 0.0) == positive_at_0) lo = tau; else hi = tau;
        if (hi - lo <= tol) break;
        flat = (p == 0.0) ? flat + 1 : 0;
        if (slope == 0.0 || flat > 1) {
            /* bisected: where the computed path is 0 over many ulps (a nudge found 0 again),
             * nudges would crawl */
            next = 0.5 * (lo + hi);
        } else {
            /* the rounding of the root's own time (tol is that of the step's end) */
            double step = p / slope, ulp = DBL_EPSILON * fabs(t0 + tau), miss;
            next = tau - step;
            /* a step this small is where the bound can hold: only then is it computed */
            if (fabs(step) < 0x1p-20 * h && next > lo && next < hi) {
                miss = fabs(path_bend(path, em) / slope) * step * step;
                if (miss <= 0.25 * ulp) return fmin(hi, next + miss + 0.5 * ulp);
            }
            if (fabs(next - tau) < 0.5 * tol) next = (tau == lo) ? tau + 0.5 * tol : tau - 0.5 * tol;
        }
        tau = next;
    }
    return hi;
}

/* Indicator k along the step into path. */
static void indicator_path(const SLSolver *s, int k, SLPath *path)
{
    int i, j;
    path->a[0] = s->z0[k];
#if SL_SPECTRAL
    path->ne = -1;
    if (s->spectral) {
        /* z0 + zdt tau + sum_j w_j E_j(tau), w_j = (dz/dx V)_kj g_j: the zero eigenvalues'
         * terms are linear, the others' w_j expm1(lambda_j tau) (spec_g holds g_j / lambda_j)
         * with slope w_j lambda_j (1 + expm1) */
        const SLModeEntry *e = &s->modes[s->spec_mode];
        path->ne = 0;
        path->n = 1;
        path->a[1] = s->zdt[k];
        path->slope0 = 0.0;
        for (j = 0; j < NX; j++) {
            double w = e->zvec[k * NX + j] * s->spec_g[j];
            if (e->lam[j] == 0.0) {
                path->a[1] += w;
            } else {
                path->lam[path->ne] = e->lam[j];
                path->w[path->ne] = w;
                path->wl[path->ne++] = w * e->lam[j];
                path->slope0 += w * e->lam[j];
            }
        }
        path->slope0 += path->a[1];
        return;
    }
#endif
    path->n = s->npoly;
    for (j = 1; j <= s->npoly; j++) {
        double v = (j == 1) ? s->zdt[k] : 0.0;
        for (i = 0; i < NX; i++) v += s->zjac[k * NX + i] * s->poly[j - 1][i];
        path->a[j] = v;
    }
}

/* Whether every indicator crossed at the model point (indicators zt, derivatives f) has its
 * root within `window` before it by a Newton step on dz/dt = dz/dt + dz/dx f. */
static int roots_just_before(const SLSolver *s, const SLModel *m, const double *f, double window)
{
    int i, k;
    for (k = 0; k < NZS; k++) {
        double slope = s->zdt[k], back;
        int p = s->zt[k] > 0.0;
        if ((s->z0[k] > 0.0) == p || p == (m->rel[sl_state_relation[k]] != 0)) continue;
        for (i = 0; i < NX; i++) slope += s->zjac[k * NX + i] * f[i];
        back = s->zt[k] / slope;
        if (!(back >= 0.0 && back <= window)) return 0;
    }
    (void)i; (void)f;
    return 1;
}

/* Event location on the series: each crossed indicator along the step is the polynomial
 * z0 + dz/dt tau + dz/dx y(tau) (exact for an affine model; a sum of exponentials on a
 * spectral step), its root is found by Newton, and the event is the first time at or after
 * the earliest root that shows the crossing.  Affine (by_model = 0): aimed a few ulps past the
 * root, where the model's rounding mostly agrees, and shown by the indicators from dz/dx and
 * dz/dt (zt, exact to rounding) without evaluating the model; by_model = 1 or not affine: the
 * model shows it; the polynomial is made to meet the
 * model's indicator at the step end, a root the model does not confirm is corrected by
 * Newton steps on the model's value, and the bracket's left end, SL_EVENT_TOL / 2 earlier,
 * must not show the crossing.  Returns 0 with the states at *tev in xt, the indicators in zt
 * and (not affine) the model evaluated there, 1 where this does not apply (the caller
 * brackets with model evaluations), -1 on failure. */
static int exp_locate(SLSolver *s, SLModel *m, double t0, double h, double t1, double *tev,
                      int by_model)
{
    SLPath path, first;
    double best = h, gap, half, clear = t0;
    double f[SL_DIM(NX)];
    int k, kfirst = -1, tries;
    if ((s->npoly == 0 && !s->spectral) || !s->jac_valid) return 1;
    for (k = 0; k < NZS; k++) {
        int p0 = s->z0[k] > 0.0, p1 = s->z1[k] > 0.0;
        double slope, p_end;
        if (p0 == p1 || p1 == (m->rel[sl_state_relation[k]] != 0)) continue;
        indicator_path(s, k, &path);
        /* not affine: dz/dx is a difference quotient (perhaps a few steps old); the mismatch
         * at the step end spread linearly */
        if (!SL_JACOBIAN_CONSTANT) path.a[1] += (s->z1[k] - path_value(&path, h, &slope, NULL)) / h;
        /* the path's value at the step end is z1 (to rounding): crossed */
        p_end = (kfirst < 0) ? s->z1[k] : path_value(&path, best, &slope, NULL);
        if ((p_end > 0.0) == p0) continue;   /* it crosses after an earlier root */
        best = path_root(&path, p0, t0, best, p_end, kfirst >= 0);
        kfirst = k;
        if (!SL_JACOBIAN_CONSTANT) first = path;
    }
    if (kfirst < 0) return 1;
    /* not affine: the bracket's half width; the model's root lies on either side of the
     * series' one, so the event is aimed half of the Newton test's window (below) after that,
     * where the first evaluation mostly shows the crossing */
    half = fmax(0.5 * SL_EVENT_TOL, 8.0 * DBL_EPSILON * fabs(t1));
    gap = SL_JACOBIAN_CONSTANT ? 4.0 * DBL_EPSILON * fabs(t0 + best) : 0.125 * half;
    for (tries = 0; tries < 6; tries++) {
        double te = t0 + best + gap, step = 0.0, slope = 0.0;
        if (te >= t1) te = t1;
        exponential_dense(s, (te - t0) / h, s->xt);
        if (te == t1) copy_x(s->xt, s->x1);
        if (SL_JACOBIAN_CONSTANT && !by_model) {
            affine_indicators(s, te - t0, s->xt, s->zt);
        } else {
            if (eval_at(s, m, te, s->xt, f)) return -1;
            model_state_indicators(m, s->zt);
            if (!SL_JACOBIAN_CONSTANT) path_value(&first, te - t0, &slope, NULL);
        }
        if (crossed(m, s->z0, s->zt)) {
            /* not affine: a Newton step from the model's values at te must place the root of
             * every crossed indicator less than a quarter of the bracket's half width before te
             * (dz/dx may be a few steps old: a slope off by up to 4x still puts the root inside
             * the bracket); else the bracket's left end must not show the crossing */
            double ta = te - half;
            if (!SL_JACOBIAN_CONSTANT && ta > clear && !roots_just_before(s, m, f, 0.25 * half)) {
                exponential_dense(s, (ta - t0) / h, s->xt);
                if (eval_at(s, m, ta, s->xt, NULL)) return -1;
                model_state_indicators(m, s->zt);
                if (crossed(m, s->z0, s->zt)) return 1;
                exponential_dense(s, (te - t0) / h, s->xt);
                if (te == t1) copy_x(s->xt, s->x1);
                if (eval_at(s, m, te, s->xt, NULL)) return -1;
                model_state_indicators(m, s->zt);
            }
            *tev = te;
            return 0;
        }
        if (te == t1) return 1;
        clear = te;
        gap = (gap == 0.0) ? 2.0 * DBL_EPSILON * fabs(te) + DBL_MIN : 4.0 * gap;
        if (!SL_JACOBIAN_CONSTANT) {
            if (slope != 0.0) step = -s->zt[kfirst] / slope;
            if (step > 0.0) gap = te - t0 - best + step + 2.0 * DBL_EPSILON * fabs(te);
        }
    }
    return 1;
}

/* affine: no error, steps as long as the events allow; exprb32: embedded order 2 */
#if SL_JACOBIAN_CONSTANT
#define EXP_ERR_EXP 0.25
#define EXP_FAC_MAX 1e6
#else
#define EXP_ERR_EXP (1.0 / 3.0)
#define EXP_FAC_MAX 5.0
#endif

/* Indexed by the generated method ids (config.h); a method added to the
 * Python table without an implementation here is a compile error. */
#if SL_NUM_METHODS != 3
#error "solver.c implements 3 methods; SOLVER_METHODS in servolab.compiler.codegen lists another number"
#endif
static const SLMethod sl_methods[SL_NUM_METHODS] = {
    [SL_METHOD_DOPRI5] = { dopri_step, dopri_prepare_dense, dopri_dense, 0.2, 10.0 },
    [SL_METHOD_RODAS4] = { rodas_step, rodas_prepare_dense, rodas_dense, 0.25, 6.0 },
    [SL_METHOD_EXPONENTIAL] = { exponential_step, exponential_prepare_dense, exponential_dense,
                                EXP_ERR_EXP, EXP_FAC_MAX }
};

/* Locate the earliest indicator crossing in (t0, t1] on the dense output.
 * On entry z0 = indicators at t0 (reference), z1 = at t1 (crossed).
 * Bracket [a, b]: no crossing at a, crossing at b.  Safeguarded secant on
 * the earliest crossing indicator, with bisection whenever the same end is
 * kept twice in a row (Illinois-type safeguard).  Returns *tev = b.  The
 * bracket closes to SL_EVENT_TOL, or to the rounding of t where the
 * indicators along the step are exact (affine model, exponential method):
 * the event is then at its root. */
static int locate_event(SLSolver *s, SLModel *m, const SLMethod *meth, double t0, double h,
                        double t1, double *tev)
{
    double a = t0, b = t1;
    double za[SL_DIM(NZS)], zb[SL_DIM(NZS)];
    const int exact = SL_JACOBIAN_CONSTANT && s->method == SL_METHOD_EXPONENTIAL && s->jac_valid;
    double tol = fmax(exact ? 0.0 : SL_EVENT_TOL, 8.0 * DBL_EPSILON * fmax(fabs(t0), fabs(t1)));
    int kept_a = 0, kept_b = 0, iter;

    copy_z(za, s->z0);
    copy_z(zb, s->z1);
    for (iter = 0; iter < 500 && b - a > tol; iter++) {
        double w = b - a, tc = b;
        int k, changed;
        if (kept_a >= 2 || kept_b >= 2) {
            tc = a + 0.5 * w;
            kept_a = kept_b = 0;
        } else {
            for (k = 0; k < NZS; k++) {
                int p = zb[k] > 0.0;
                if ((s->z0[k] > 0.0) != p && p != (m->rel[sl_state_relation[k]] != 0)) {
                    double d = za[k] - zb[k];
                    double tk = (d != 0.0) ? a + w * (za[k] / d) : a + 0.5 * w;
                    if (tk < tc) tc = tk;
                }
            }
        }
        /* keep the trial point strictly inside, at least tol/2 from the ends,
         * so that a good secant estimate closes the bracket from both sides */
        if (tc < a + 0.45 * tol) tc = a + 0.45 * tol;
        if (tc > b - 0.45 * tol) tc = b - 0.45 * tol;
        if (!(tc > a && tc < b)) tc = a + 0.5 * w; /* NaN or degenerate */
        meth->dense(s, (tc - t0) / h, s->xt);
        if (exact) {
            affine_indicators(s, tc - t0, s->xt, s->zt);   /* exact: no evaluation needed */
        } else {
            if (eval_at(s, m, tc, s->xt, NULL)) return -1;
            model_state_indicators(m, s->zt);
        }
        changed = crossed(m, s->z0, s->zt);
        if (changed) { b = tc; copy_z(zb, s->zt); kept_a++; kept_b = 0; }
        else         { a = tc; copy_z(za, s->zt); kept_b++; kept_a = 0; }
    }
    *tev = b;
    (void)za; (void)zb;
    return 0;
}

/* An affine model's event at t located on its indicators zt along the step (states xt), the
 * model not evaluated there: the relations of the crossed indicators take the values zt gives
 * them and the model is evaluated once, in the new mode, where the event iteration starts,
 * instead of first in the old mode to see the crossing.  Returns 1 (relations restored, the
 * model to be evaluated again) where the new mode's model puts a flipped relation's indicator
 * within rounding of zero on the other side: the caller then locates the event with the model
 * (exp_locate's by_model); -1 on failure. */
static int enter_crossed_mode(SLSolver *s, SLModel *m, double t)
{
    int k, disagree = 0;
    unsigned char flipped[SL_DIM(NZS)];
    for (k = 0; k < NZS; k++) {
        int p = s->zt[k] > 0.0, *rel = &m->rel[sl_state_relation[k]];
        flipped[k] = (s->z0[k] > 0.0) != p && p != (*rel != 0);
        if (flipped[k]) {
            *rel = p;
            m->held_stale = 1;
        }
    }
    if (eval_at(s, m, t, s->xt, NULL)) return -1;
    /* dz/dx and dz/dt are difference quotients, exact to rounding: where the model, in the new
     * mode, puts a flipped relation's indicator within rounding of zero on the other side, the
     * crossing may be the quotients' alone, and nothing may act on that mode (the iteration's
     * first round runs the when-clauses): the relations are restored.  An indicator the new
     * mode moves away from zero (it depends on the relation that switched) is the iteration's
     * to decide. */
    model_state_indicators(m, s->zt);
    for (k = 0; k < NZS; k++) {
        double near = 1024.0 * DBL_EPSILON * (fabs(s->z0[k]) + fabs(s->z1[k]));
        if (flipped[k] && (s->zt[k] > 0.0) != (m->rel[sl_state_relation[k]] != 0) && fabs(s->zt[k]) <= near)
            disagree = 1;
    }
    if (!disagree) return 0;
    for (k = 0; k < NZS; k++)
        if (flipped[k]) m->rel[sl_state_relation[k]] = !m->rel[sl_state_relation[k]];
    m->held_stale = 1;
    return 1;
}

/* A time event at the end of an affine step that left the model unevaluated there: the time
 * relations switch first and the model is evaluated once, with them, where the event iteration
 * starts (when-clauses sample values at the event with its relations), instead of first in the
 * old mode, which the iteration's first round would discard.  The model's time and states
 * are the event's. */
static int enter_time_event(SLSolver *s, SLModel *m)
{
    model_update_time_relations(m);
    s->n_evals++;
    return sl_rt_evaluate_derivatives(m);
}

/* The model at time t, states x, as it is before the event there at the end of a doStep: the
 * next doStep redoes that event from it with the inputs the master set at t. */
static void keep_pending(SLSolver *s, SLModel *m, double t, const double *x)
{
    m->time = t;
    set_states(m, x);
    memcpy(&s->pending, m, SL_MODEL_STATE_SIZE);
    s->has_pending = 1;
}

/* Bookkeeping shared by state and time events; returns -1 on chattering. */
static int count_event(SLSolver *s, SLModel *m, double t)
{
    double window = fmax(SL_CHATTER_WINDOW, 64.0 * DBL_EPSILON * fabs(t));
    if (fabs(t - s->last_event_time) <= window) {
        if (++s->same_time_events > SL_MAX_SAME_TIME_EVENTS) {
            sl_log_error(m, "event chattering at t=%.17g: more than %d consecutive events "
                         "less than %g s apart", t, SL_MAX_SAME_TIME_EVENTS, window);
            return -1;
        }
    } else {
        s->same_time_events = 0;
    }
    s->last_event_time = t;
    return 0;
}

/* After an event at the current model point (evaluated by eval_at): event
 * iteration, then reload x0, k[0], z0 from the model. */
static int restart_after_event(SLSolver *s, SLModel *m)
{
    if (sl_rt_event_iteration(m, 0) < 0) return -1;
    get_states(m, s->x0);
    get_derivatives(m, s->k[0]);
    model_state_indicators(m, s->z0);
    s->jac_valid = 0;
    return 0;
}

static int integrate(SLSolver *s, SLModel *m, double t_end)
{
    double t = m->time, t_next, hmin;
    long steps = 0;
    int last_rejected = 0;
    int nchanged;
    const SLMethod *meth;

    if (s->method < 0 || s->method >= SL_NUM_METHODS) {
        sl_log_error(m, "solver: unknown method %d", s->method);
        return -1;
    }
    meth = &sl_methods[s->method];

    if (s->has_pending) {
        /* redo the time event at this instant with the inputs set since */
        s->has_pending = 0;
        if (s->pending.time == t) {
            int vr;
            void *instance = m->instance;
            for (vr = 0; vr < NR; vr++)
                if (sl_var_causality[vr] == SL_INPUT) s->pending.r[vr] = m->r[vr];
            memcpy(m, &s->pending, SL_MODEL_STATE_SIZE);
            m->instance = instance;
            m->held_stale = 1;
        }
    }
    /* Fresh start (inputs may have changed): evaluate, bring relations up to
     * date (an input change may switch a relation), no FSAL reuse. */
    s->t_ok = t;
    get_states(m, s->x0);
    if (eval_at(s, m, t, s->x0, NULL)) return -1;
    nchanged = sl_rt_event_iteration(m, 0);
    if (nchanged < 0) return -1;
    if (nchanged > 0) {
        sl_rt_log_event(m, "event at t=%.17g (relations changed at start of step)", t);
        if (count_event(s, m, t)) return -1;
    }
    get_states(m, s->x0);
    get_derivatives(m, s->k[0]);
    model_state_indicators(m, s->z0);
    s->jac_valid = 0;
    t_next = model_next_time_event(m);

    while (t < t_end) {
        double t_stop = t_end, h, h_unclipped, t1, err = 0.0, fac;
        int clipped = 0, time_event = 0, rc;

        if (t_next > t && t_next <= t_end) { t_stop = t_next; time_event = 1; }
        /* an event a rounding error before the end of the step is at its end */
        if (time_event && t_end - t_next <= 1e-13 * fmax(1.0, fabs(t_end))) t_stop = t_end;

        if (s->h <= 0.0) {
            if (initial_step(s, m, t, t_stop - t, &s->h)) return -1;
        }
        h = h_unclipped = s->h;
        if (t + h * (1.0 + 1e-9) >= t_stop) { h = t_stop - t; clipped = 1; }
        t1 = clipped ? t_stop : t + h;
        h = t1 - t;

        if (++steps > SL_MAX_STEPS) {
            sl_log_error(m, "solver: more than %ld steps between t=%.17g and t=%.17g "
                         "(now at t=%.17g, h=%g)", (long)SL_MAX_STEPS, m->time, t_end, t, h);
            return -1;
        }

        s->to_time_event = SL_JACOBIAN_CONSTANT && s->method == SL_METHOD_EXPONENTIAL && clipped && time_event;
        rc = meth->step(s, m, t, h, t1, &err);
        if (rc < 0) return -1;
        if (rc > 0) fac = FAC_SINGULAR;   /* step impossible with this h */
        else fac = (err > 0.0) ? SAFETY * pow(err, -meth->err_exp) : meth->fac_max;

        if (rc > 0 || err > 1.0) {   /* reject */
            s->n_rejected++;
            if (!SL_JACOBIAN_CONSTANT && s->method == SL_METHOD_EXPONENTIAL) {
                s->jac_valid = 0;      /* a reused Jacobian may be the cause: a fresh one */
                s->jac_refresh = 1;
            }
            last_rejected = 1;
            s->h = h * (rc > 0 ? FAC_SINGULAR : fmax(FAC_MIN, fmin(1.0, fac)));
            hmin = 16.0 * DBL_EPSILON * fmax(1.0, fabs(t));
            if (s->h < hmin) {
                if (rc > 0)
                    sl_log_error(m, "solver: step size underflow at t=%.17g (h=%g): singular "
                                 "Rosenbrock matrix I/(h*gamma) - df/dx", t, s->h);
                else
                    sl_log_error(m, "solver: step size underflow at t=%.17g (h=%g, error norm %g)",
                                 t, s->h, err);
                return -1;
            }
            continue;
        }

        /* accepted step */
        s->n_steps++;
        {
            double hnew = h * fmax(FAC_MIN, fmin(last_rejected ? 1.0 : meth->fac_max, fac));
            /* a step shortened to hit t_stop says little about the step size:
             * keep the earlier suggestion unless the controller allows more */
            if (clipped && h < 0.9 * h_unclipped && hnew < h_unclipped) hnew = h_unclipped;
            s->h = hnew;
        }
        last_rejected = 0;
        if (s->z1_predicted) s->z1_predicted = 0;   /* z1 from the step, the model not at t1 */
        else model_state_indicators(m, s->z1);      /* model is at (t1, x1) */

        if (NZS > 0 && crossed(m, s->z0, s->z1)) {
            /* with a time event at the same instant at the doStep's end, the model as it is
             * before both is kept for the redo with the inputs set at t_end */
            const int redo = clipped && time_event && t1 == t_end;
            double tev;
            int located = 1, rc = 0;
            meth->prepare_dense(s, h);
            if (s->method == SL_METHOD_EXPONENTIAL) located = exp_locate(s, m, t, h, t1, &tev, 0);
            if (located == 0 && SL_JACOBIAN_CONSTANT) {
                if (redo && tev == t1) keep_pending(s, m, tev, s->xt);
                rc = enter_crossed_mode(s, m, tev);
                if (rc > 0) located = exp_locate(s, m, t, h, t1, &tev, 1);   /* the model decides */
                if (rc < 0) located = -1;
            }
            if (located < 0) return -1;
            if (located > 0) {
                if (locate_event(s, m, meth, t, h, t1, &tev)) return -1;
                meth->dense(s, (tev - t) / h, s->xt);
                if (tev == t1) copy_x(s->xt, s->x1);
                if (eval_at(s, m, tev, s->xt, NULL)) return -1;
            }
            if (redo && tev == t1 && (located > 0 || rc > 0 || !SL_JACOBIAN_CONSTANT))
                keep_pending(s, m, tev, s->xt);
            s->n_state_events++;
            sl_rt_log_event(m, "state event at t=%.17g (step [%.17g, %.17g])", tev, t, t1);
            if (count_event(s, m, tev)) return -1;
            if (restart_after_event(s, m)) return -1;
            t = tev;
            s->t_ok = t;
            t_next = model_next_time_event(m);
            continue;
        }

        /* no state event: FSAL */
        t = t1;
        s->t_ok = t;
        copy_x(s->x0, s->x1);
        copy_x(s->k[0], s->f1);
        copy_z(s->z0, s->z1);
#if !SL_JACOBIAN_CONSTANT
        s->jac_valid = 0;   /* df/dx and df/dt change along the solution */
#endif
        if (clipped && time_event && t1 == t_stop) {
            if (s->to_time_event) {   /* the step did not evaluate at t1 (its k[0] is reloaded below) */
                m->time = t1;
                set_states(m, s->x1);
            }
            if (t1 == t_end) keep_pending(s, m, t1, s->x1);
            s->n_time_events++;
            sl_rt_log_event(m, "time event at t=%.17g", t);
            if (count_event(s, m, t)) return -1;
            if (s->to_time_event && enter_time_event(s, m)) return -1;
            if (restart_after_event(s, m)) return -1;
            t_next = model_next_time_event(m);
        }
    }
    /* the inner evaluations computed only the derivative part: the outputs at t_end */
    if (sl_rt_evaluate_outputs(m)) return -1;
    m->time = t_end;
    return 0;
}

int sl_solver_integrate(SLSolver *s, SLModel *m, double t_end)
{
    int rc = integrate(s, m, t_end);
    if (rc) {
        /* back to the last accepted, consistent point */
        m->time = s->t_ok;
        set_states(m, s->x0);
    }
    return rc;
}
