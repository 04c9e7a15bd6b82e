/* servolab runtime: embedded ODE solver for Co-Simulation.
 *
 * Methods (a "step + dense output" pair each; the step-size control, event
 * location and time-event driver in solver.c is shared by both):
 *   SL_METHOD_DOPRI5 (0)  explicit Dormand-Prince 5(4), FSAL, local
 *                     extrapolation, 4th-order dense output.  For non-stiff
 *                     models (the default).
 *   SL_METHOD_RODAS4 (1)  Rosenbrock method RODAS4 of Hairer & Wanner
 *                     (Solving ODE II, 2nd ed. 1996, Sect. IV.7; the
 *                     coefficient set of their code RODAS, METH=1): order 4
 *                     with embedded order 3, L-stable and stiffly accurate
 *                     (both solutions), 3rd-order dense output.  Linearly
 *                     implicit: per step one LU factorization of
 *                     W = I/(h*gamma) - J and six solves; J = df/dx by forward
 *                     differences of model_evaluate (NX evaluations,
 *                     perturbation sqrt(eps)*max(|x_j|, 1)) and df/dt by a
 *                     forward difference (1 evaluation), both at the step
 *                     start and reused only when a step is retried from the
 *                     same point.  For stiff models (switched power
 *                     electronics with ideal switches Ron/Goff).  Costs
 *                     NX + 7 evaluations per step.
 *   SL_METHOD_EXPONENTIAL (2)  exact integration of models that are affine
 *                     in their states and time between events
 *                     (SL_JACOBIAN_CONSTANT, checked by the code generator):
 *                     J and df/dt once per segment between events (NX + 1
 *                     evaluations), then the matrix exponential of the
 *                     augmented system (Pade (6,6), scaling and squaring):
 *                     no truncation error, one evaluation per step, exact
 *                     dense output; L-stable by construction.  Switched
 *                     linear circuits: PWM-driven H-bridges.
 * Selection: the compile-time macro SL_SOLVER_METHOD (e.g. in config.h;
 * default 0 = Dormand-Prince) gives the value that sl_solver_init stores in
 * SLSolver.method; changing s->method after sl_solver_init (before the
 * next sl_solver_integrate) selects the method at run time.
 *
 * Tolerances: rtol is the relative tolerance from fmi2SetupExperiment (or
 * DEFAULT_TOLERANCE).  The absolute tolerance of every state is
 *   atol = rtol * SL_ATOL_SCALE
 * (default SL_ATOL_SCALE = 1e-2, i.e. states are assumed to have a nominal
 * magnitude around 1 and values below 1e-2 are controlled absolutely).  The
 * weighted RMS norm  sqrt(mean((err_i / (atol + rtol*max(|x0_i|,|x1_i|)))^2))
 * of the embedded error estimate must be <= 1 for a step to be accepted.
 *
 * Event location: after each accepted step the event indicators at the step
 * start and end are compared (a relation is true iff its indicator is > 0,
 * so a change of (z > 0) is a crossing; this treats zero -> nonzero
 * transitions correctly; a change towards the value the frozen relation
 * already has is ignored, see crossed() in solver.c).  The earliest crossing is located on the dense
 * output by a safeguarded secant/bisection iteration to a bracket of width
 * <= SL_EVENT_TOL (default 1e-10 s, relaxed only where double precision of
 * the time value makes it impossible); the state is set at the right end of
 * the bracket (where the indicator has changed) and an event iteration is
 * performed.  Time events (model_next_time_event) are stepped to exactly.
 */
#ifndef SERVOLAB_SOLVER_H
#define SERVOLAB_SOLVER_H

#include "model.h"

#define SL_METHOD_DOPRI5 0
#define SL_METHOD_RODAS4 1
#define SL_METHOD_EXPONENTIAL 2
#define SL_NUM_METHODS 3
/* SL_JACOBIAN_CONSTANT (config.h): 1 if the model is affine in its states
 * and time between events, so df/dx and df/dt only change at events and
 * doStep boundaries and the Rosenbrock method keeps its Jacobian over
 * accepted steps. */
#ifndef SL_JACOBIAN_CONSTANT
#define SL_JACOBIAN_CONSTANT 0
#endif

#ifndef SL_SOLVER_METHOD
#define SL_SOLVER_METHOD SL_METHOD_DOPRI5
#endif
#if SL_SOLVER_METHOD < 0 || SL_SOLVER_METHOD >= SL_NUM_METHODS
#error "unknown SL_SOLVER_METHOD (0 = Dormand-Prince, 1 = Rosenbrock RODAS4, 2 = exponential)"
#endif
#if SL_SOLVER_METHOD == SL_METHOD_EXPONENTIAL && !SL_JACOBIAN_CONSTANT
#error "the exponential method needs a model affine in its states between events"
#endif

#ifndef SL_ATOL_SCALE
#define SL_ATOL_SCALE 1e-2
#endif
#ifndef SL_EVENT_TOL
#define SL_EVENT_TOL 1e-10
#endif
#ifndef SL_MAX_STEPS          /* accepted + rejected steps per integrate call */
#define SL_MAX_STEPS 1000000L
#endif
#ifndef SL_MAX_EVENT_ITER     /* relation-update iterations at one event */
#define SL_MAX_EVENT_ITER 100
#endif
#ifndef SL_MAX_SAME_TIME_EVENTS /* consecutive events (nearly) at the same time */
#define SL_MAX_SAME_TIME_EVENTS 1000
#endif
/* Two events closer than this (seconds, widened where double precision of
 * the time value requires) count as "at the same time" for the chattering
 * guard.  It is 10x the event bracket SL_EVENT_TOL, so that a sliding-mode
 * chatter (events about one bracket width apart) is caught as well as
 * repeated events at exactly the same instant. */
#ifndef SL_CHATTER_WINDOW
#define SL_CHATTER_WINDOW (10.0 * SL_EVENT_TOL)
#endif

/* Plain data only (no pointers): fmi2GetFMUstate copies it by value. */
typedef struct SLSolver {
    int method;             /* SL_METHOD_DOPRI5 or SL_METHOD_RODAS4 */
    double rtol, atol;
    double h;               /* step size suggestion kept across calls; 0 = none */
    double t_ok;            /* last time reached with an accepted, consistent state */
    /* statistics (cumulative since instantiation/reset) */
    long n_steps, n_rejected, n_evals, n_state_events, n_time_events;
    /* chattering guard */
    double last_event_time;
    long same_time_events;
    long n_jacobians, n_lu;         /* Rosenbrock only */
    /* work arrays */
    double x0[SL_DIM(NX)], x1[SL_DIM(NX)], xt[SL_DIM(NX)];
    double f1[SL_DIM(NX)];        /* f(t1, x1) at the end of a step (FSAL) */
    double k[7][SL_DIM(NX)];      /* k[0] = f(t, x0); stages (DOPRI) / U_1..U_6 (RODAS) */
    double cont[5][SL_DIM(NX)];   /* dense output coefficients */
    double z0[SL_DIM(NZ)], z1[SL_DIM(NZ)], zt[SL_DIM(NZ)];
    /* Rosenbrock: Jacobian, df/dt, LU factors of W */
    int jac_valid;                /* jac, ft belong to the current (t, x0) */
    double jac[SL_DIM(NX) * SL_DIM(NX)], lu[SL_DIM(NX) * SL_DIM(NX)];
    double ft[SL_DIM(NX)];
    int piv[SL_DIM(NX)];
    /* dz/dx and dz/dt with J: for a model affine between events the event
     * indicators are affine too, and the exponential method locates events
     * on z0 + dz/dx (x - x0) + dz/dt (t - t0) without evaluating the model */
    double zjac[SL_DIM(NZ) * SL_DIM(NX)], zdt[SL_DIM(NZ)];
    /* A time event exactly at the end of a doStep is handled there (the outputs
     * at t_end are the values after it), but the master sets the inputs valid
     * at t_end only afterwards: the model as it was just before that event is
     * kept, and the next doStep redoes the event with the new inputs (a PWM
     * period starting at t_end samples the duty commanded at t_end). */
    int has_pending;
    SLModel pending;
} SLSolver;

/* Reset statistics and step-size memory; method = SL_SOLVER_METHOD. */
void sl_solver_init(SLSolver *s, double rtol);

/* Integrate the model from m->time to exactly t_end, handling state and time
 * events.  On return m->time == t_end and r is evaluated there.  On error
 * (already logged) the time and states are reset to the last accepted point
 * s->t_ok (r is then not evaluated) and nonzero is returned. */
int sl_solver_integrate(SLSolver *s, SLModel *m, double t_end);

/* Provided by linalg.c ------------------------------------------------ */
/* LU factorization with scaled partial pivoting of A (n*n row-major, in
 * place) and row interchanges piv[n]; returns 0 or nonzero if singular
 * (same test and codes as sl_solve_linear). */
int sl_lu_factor(int n, double *A, int *piv);
/* Solve with the factors of sl_lu_factor; b (n) is overwritten by x. */
void sl_lu_solve(int n, const double *LU, const int *piv, double *b);

/* Provided by fmi2.c --------------------------------------------------- */
/* model_evaluate + failure / NaN / Inf check (logs).  0 on success. */
int sl_rt_evaluate(SLModel *m);
int sl_rt_evaluate_derivatives(SLModel *m);
int sl_rt_check_finite(SLModel *m);
/* Event iteration at the current time: model_update_relations, re-evaluate,
 * until no relation changes (logs, errors on chattering).  Expects r to be
 * evaluated on entry; on success r is evaluated with the final relations.
 * Returns 0 on success. */
int sl_rt_event_iteration(SLModel *m);
/* Debug message of category logEvents (only if enabled). */
void sl_rt_log_event(SLModel *m, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#endif
