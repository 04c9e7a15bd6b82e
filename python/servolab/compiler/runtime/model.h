/* Interface between the fixed servolab FMI 2.0 runtime and the small files
 * generated per model (config.h, model.c).
 *
 * Every variable of the model -- parameters, inputs, states, derivatives,
 * outputs and locals, of type Real, Integer or Boolean -- lives in one double
 * array `r`, indexed by its FMI value reference.  The runtime owns the FMI API,
 * the state machine, the ODE solver and event handling; the generated code
 * only evaluates the model equations.
 *
 * Relations in if-expressions (not under noEvent) are frozen between events in
 * `rel`: relation k is evaluated from the variables only by
 * model_update_relations(), which the runtime calls at initialization and at
 * every event; in between, model_evaluate() reads rel[k] and
 * model_state_indicators() reports the continuous event indicator of each
 * relation that is not a time event (whose sign change signals that the
 * relation would change; a time event's relation switches at its instant).
 */
#ifndef SERVOLAB_MODEL_H
#define SERVOLAB_MODEL_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include "config.h" /* generated: MODEL_IDENTIFIER, INSTANTIATION_TOKEN, NR, NX, NZ */

#ifndef NW
#define NW 0 /* trigger conditions of when-clauses */
#endif
#ifndef NA
#define NA 0 /* assertions */
#endif
#ifndef NLC
#define NLC 0 /* linear systems whose matrix is constant between events */
#endif
#ifndef NLS
#define NLS 0 /* their cache slots */
#endif
#ifndef NLU
#define NLU 0 /* doubles of those slots (varying matrix entries and LU factors) */
#endif
#ifndef NLP
#define NLP 0 /* pivot indices of their LU factors (n per slot) */
#endif
#ifndef NZS
#define NZS NZ /* relations that are not time events: the state event indicators */
#endif
#ifndef NH
#define NH 0 /* subexpressions of the evaluation constant between events (SLModel.held) */
#endif

/* Symbols shared between the runtime's and the generated C files but not
 * part of the FMI API: static, as the FMU is one translation unit (fmu.c
 * includes the other files), so they are neither exported nor visible to
 * other FMUs linked into the same program.  Not every model uses every one.
 * servolab's own build compiles fmu.c as two units (SL_UNIT, see fmu.c): the
 * SL_INTERNAL symbols, those one unit calls in the other, are then global
 * but hidden; the SL_UNIT_LOCAL ones stay static, compiled into each unit
 * that uses them, so that the optimizer still sees all their callers (and
 * the solver's loops over the tables unroll with the entries known). */
#if defined(__GNUC__) || defined(__clang__)
#define SL_UNIT_LOCAL static __attribute__((unused))
#else
#define SL_UNIT_LOCAL static
#endif
#if defined(SL_UNIT)
#define SL_INTERNAL extern __attribute__((visibility("hidden")))
#else
#define SL_INTERNAL SL_UNIT_LOCAL
#endif

/* The generated functions off the solver's path (initialization, the outputs at communication
 * points): GCC's -O1 takes a fraction of -O2's time on their long straight-line code, for code
 * about as fast. */
#if defined(__GNUC__) && !defined(__clang__)
#define SL_COLD __attribute__((cold, optimize("O1")))
#else
#define SL_COLD
#endif

/* Keep arrays non-empty so models without states or events compile. */
#define SL_DIM(n) ((n) > 0 ? (n) : 1)

/* Type of a variable in `r`. */
typedef enum { SL_REAL = 0, SL_INTEGER = 1, SL_BOOLEAN = 2 } SLType;

/* FMI causality of a variable, as it appears in modelDescription.xml. */
typedef enum {
    SL_PARAMETER = 0,   /* fixed parameter, settable before initialization */
    SL_CALCULATED = 1,  /* calculatedParameter, computed from parameters */
    SL_INPUT = 2,       /* input, settable at any time */
    SL_OUTPUT = 3,
    SL_LOCAL = 4,
    SL_INDEPENDENT = 5  /* not stored in r (time); unused for now */
} SLCausality;

typedef struct SLModel {
    double time;
    double r[SL_DIM(NR)];
    int rel[SL_DIM(NZ)];
    /* when-clauses: each trigger condition's value at the previous event
     * iteration step (a clause fires when one of its triggers rises), and
     * initial(), true during initialization. */
    int cond_prev[SL_DIM(NW)];
    int initial;
    /* warning-level assertions currently failing (logged once per failure) */
    int warned[SL_DIM(NA)];
    /* Set by the generated code (through sl_log_error) when an evaluation
     * fails; the runtime then returns fmi2Error. */
    int failed;
    /* The values computed from parameters, relations and discrete variables alone (and the
     * factors of the linear systems whose matrix reads nothing else) are evaluated again by the
     * next model_evaluate_derivatives: set by the runtime when it sets or restores values, by
     * the generated code when those change. */
    int held_stale;
    /* The subexpressions of the evaluation that only change at events (products of parameters
     * in a mass matrix, a gate's selected value), computed with the held values above. */
    double held[SL_DIM(NH)];
    /* Set by model_update_relations when its when-clauses left the derivative part
     * evaluated at the values it returns with (cleared by the runtime before the call). */
    int evaluated;
    /* Set by the runtime's event iteration once model_update_time_relations has switched the
     * time relations at its instant: model_update_relations then leaves them as they are, until
     * a value they may read changes (a pre value, a when-clause's assignment), which clears it.
     * 0 outside an event iteration. */
    int time_relations_fresh;
    /* Opaque pointer to the runtime's instance, for logging. */
    void *instance;
    /* ---- caches from here on: what SL_MODEL_STATE_SIZE leaves out ---- */
    /* Linear systems whose matrix only changes at events (switch modes, parameters) keep the
     * LU factors of their matrices here, a slot per mode of the few Booleans the matrix reads
     * (the slot's index their bits) or their last few matrices (sl_lu_cache): a mode seen
     * before is not factored again.  Emptied when the parameters are computed (what is kept
     * with the factors may read them). */
    double lu[SL_DIM(NLU)];
    int lu_piv[SL_DIM(NLP)];
    unsigned long lu_stamp[SL_DIM(NLS)];   /* 0: empty slot, else lu_clock at its last use (1: filled,
                                            * for a system with a slot per mode of its Booleans) */
    unsigned long lu_clock;
    int lu_last[SL_DIM(NLC)];              /* per system: the slot used last, tried first */
} SLModel;

/* The bytes of an SLModel before its caches: what the solver copies to redo an event at the end
 * of a step (a copy's caches stay valid: they depend on parameters and modes alone, and the
 * held values that pick a slot are computed again after it is restored). */
#define SL_MODEL_STATE_SIZE offsetof(SLModel, lu)

/* Tables generated in model.c */
SL_UNIT_LOCAL const unsigned int sl_state_vr[SL_DIM(NX)];      /* value reference of each state x[i] */
SL_UNIT_LOCAL const unsigned int sl_derivative_vr[SL_DIM(NX)]; /* value reference of der(x[i]) */
SL_UNIT_LOCAL const unsigned char sl_var_type[SL_DIM(NR)];     /* SLType of r[vr] */
SL_UNIT_LOCAL const unsigned char sl_var_causality[SL_DIM(NR)];/* SLCausality of r[vr] */
SL_UNIT_LOCAL const char *const sl_var_name[SL_DIM(NR)];       /* Modelica name of r[vr], for messages */
/* How each row of df/dx (per state derivative) and of dz/dx (per state event indicator) depends on
 * the mode between events: SL_ROW_SHARED if what it reads involves no discrete variable or
 * relation (the row is the same in every mode), SL_ROW_AFFINE if it is affine in the states and
 * time (the row is constant within a mode). */
#define SL_ROW_SHARED 1
#define SL_ROW_AFFINE 2
SL_UNIT_LOCAL const unsigned char sl_jacobian_rows[SL_DIM(NX)];
SL_UNIT_LOCAL const unsigned char sl_indicator_rows[SL_DIM(NZS)];
/* The relation of each of the NZS state event indicators (model_state_indicators): the NZ - NZS
 * others are time events, stepped to, never located. */
SL_UNIT_LOCAL const unsigned int sl_state_relation[SL_DIM(NZS)];

/* Set every variable to its start value / default (the values after
 * fmi2Instantiate and fmi2Reset). */
SL_UNIT_LOCAL SL_COLD void model_set_start_values(SLModel *m);

/* Compute calculated parameters and start values bound to parameter
 * expressions from the current parameter values, then check parameter
 * validity.  Called at fmi2ExitInitializationMode (and at
 * fmi2EnterInitializationMode so getters see consistent values).
 * Returns 0 on success; on a bad parameter it logs through sl_log_error and
 * returns nonzero. */
SL_UNIT_LOCAL SL_COLD int model_compute_parameters(SLModel *m);

/* From time, states, inputs, parameters and the frozen relations rel[],
 * compute the derivatives, everything the event indicators and the
 * assertions read, and the nonlinear systems (the part the solver needs at
 * every evaluation), and check the assertions.
 * Returns 0 on success, nonzero on failure (already logged). */
SL_UNIT_LOCAL int model_evaluate_derivatives(SLModel *m);

/* The rest of r -- outputs and aliases nothing reads during integration --
 * from the values of the last model_evaluate_derivatives() (same time,
 * states, inputs and relations).  The runtime calls it only when the
 * variables are read: getters, communication points, event iteration.
 * Returns 0 on success, nonzero on failure (already logged). */
SL_UNIT_LOCAL SL_COLD int model_evaluate_outputs(SLModel *m);

/* Both: every variable of r from time, states, inputs, parameters and rel[]. */
SL_UNIT_LOCAL int model_evaluate(SLModel *m);

/* The event indicators of the relations that are not time events, from the values computed
 * by the last model_evaluate_derivatives() (or model_evaluate()): z[j] belongs to relation
 * sl_state_relation[j].  Positive exactly where the relation holds (x >= c at x = c included:
 * sl_closed_indicator), negative or zero where it does not, so a sign change means the relation
 * would change. */
SL_UNIT_LOCAL void model_state_indicators(const SLModel *m, double *z);

/* One event iteration step: set pre(x) = x for the discrete variables,
 * evaluate every relation from the current variables (what they and the
 * when-clauses read is in the derivative part: model_evaluate_derivatives
 * first) into rel[], then run the when-clauses whose trigger rose (with
 * model_evaluate_derivatives between their rounds; m->evaluated = 1 if that
 * left the model evaluated at the final values).  Returns the number of
 * relations and discrete variables that changed; the runtime repeats
 * model_evaluate_derivatives + model_update_relations until it returns 0. */
SL_UNIT_LOCAL int model_update_relations(SLModel *m);

/* After initialization: check that every variable with a fixed start value
 * that is not a state (an alias or a dummy state of index reduction) got
 * that value from the states.  Returns 0, or nonzero after logging which
 * start value is inconsistent. */
SL_UNIT_LOCAL SL_COLD int model_check_initial_values(SLModel *m);

/* Earliest time event strictly after m->time, or a value >= 1e300 if none. */
SL_UNIT_LOCAL double model_next_time_event(const SLModel *m);

/* The relations that are time events alone, from m->time (their instants read parameters and
 * discrete variables only), into rel[] as model_update_relations sets them; marks what is
 * computed from them stale.  Returns the number that changed. */
SL_UNIT_LOCAL int model_update_time_relations(SLModel *m);

/* For a model affine between events: the NKEY values (discrete variables, relations) that
 * select its matrices df/dx, df/dt and those of the event indicators, from the last
 * evaluation.  Two evaluations with equal keys have equal matrices. */
SL_UNIT_LOCAL void model_mode_key(const SLModel *m, double *key);

/* Provided by the runtime for the generated code. */
SL_INTERNAL void sl_log_error(SLModel *m, const char *fmt, ...);
SL_UNIT_LOCAL void sl_log_warning(SLModel *m, const char *fmt, ...);
/* Solve A x = b in place (A is n*n row-major, overwritten by its LU factors,
 * b by x) with partial pivoting.  Returns 0, or nonzero if A is singular. */
SL_UNIT_LOCAL int sl_solve_linear(int n, double *A, double *b);
/* LU factorization with scaled partial pivoting of A (n*n row-major, in
 * place) and the solution with its factors; see linalg.c. */
SL_UNIT_LOCAL int sl_lu_factor(int n, double *A, int *piv);

/* Loops over the rows of a small linear system: unrolled (the generated code passes constant
 * sizes, and plain -O2 does not unroll nested loops), by at most 8 where n is larger. */
#if defined(__GNUC__) && !defined(__clang__)
#define SL_UNROLL _Pragma("GCC unroll 8")
#else
#define SL_UNROLL
#endif

/* The solution with the factors of sl_lu_factor (b overwritten by x).  Inline, with the
 * next one: the generated code calls them with constant sizes. */
static inline void sl_lu_solve(int n, const double *LU, const int *piv, double *b)
{
    int i, j;
    SL_UNROLL
    for (i = 0; i < n; i++) {       /* apply the interchanges */
        int p = piv[i];
        if (p != i) { double tmp = b[i]; b[i] = b[p]; b[p] = tmp; }
    }
    SL_UNROLL
    for (i = 1; i < n; i++) {       /* forward substitution, unit L */
        double s = b[i];
        SL_UNROLL
        for (j = 0; j < i; j++) s -= LU[i * n + j] * b[j];
        b[i] = s;
    }
    SL_UNROLL
    for (i = n - 1; i >= 0; i--) {  /* back substitution */
        double s = b[i];
        SL_UNROLL
        for (j = i + 1; j < n; j++) s -= LU[i * n + j] * b[j];
        b[i] = s / LU[i * n + i];
    }
}

/* The indicator z of a relation that holds at z = 0 (x >= c: z = x - c): DBL_MIN there, so that
 * it is positive exactly where the relation holds, as every indicator (model_state_indicators). */
static inline double sl_closed_indicator(double z)
{
    return z == 0.0 ? DBL_MIN : z;
}

/* A sum of terms of total size `size` (the sum of their magnitudes): zero where it cancels to
 * within rounding, as the exact solve it stands for gives. */
static inline double sl_cancelled(double sum, double size)
{
    return fabs(sum) <= 8.0 * DBL_EPSILON * size ? 0.0 : sum;
}

static inline int sl_same_entries(const double *a, const double *v, int nv)
{
    int j;
    SL_UNROLL
    for (j = 0; j < nv; j++)
        if (a[j] != v[j]) return 0;
    return 1;
}

/* The cache slot of linear system `system`, of its `slots` slots from stamp index `stamp` at
 * base (each `stride` doubles: the nv varying matrix entries, then n*n LU factors, then what
 * the generated code keeps with them), for the matrix with varying entries v: the slot used
 * last or another with the same entries (*fresh = 0), or the least recently used one with v
 * stored in it (*fresh = 1: fill and factor its LU part). */
static inline int sl_lu_cache(SLModel *m, int system, int stamp, int slots, double *base, int stride,
                              int nv, const double *v, int *fresh)
{
    unsigned long *st = m->lu_stamp + stamp;
    int j, k = m->lu_last[system], oldest = 0;
    *fresh = 0;
    if (k >= slots || !st[k] || !sl_same_entries(base + k * stride, v, nv)) {
        for (k = 0; k < slots; k++) {
            if (st[k] && sl_same_entries(base + k * stride, v, nv)) break;
            if (st[k] < st[oldest]) oldest = k;
        }
        if (k == slots) {   /* not cached: the least recently used slot */
            k = oldest;
            for (j = 0; j < nv; j++) base[k * stride + j] = v[j];
            *fresh = 1;
        }
        m->lu_last[system] = k;
    }
    st[k] = ++m->lu_clock;
    return k;
}
/* Solve the nonlinear system 0 = f(x) for the variables r[vrs[0..n-1]] by
 * damped Newton iteration from their current values; residual(m, f) and
 * jacobian(m, J) (n*n row-major) evaluate at the values in r.  Returns 0, or
 * nonzero after logging a message naming `what` and the time. */
SL_UNIT_LOCAL int sl_solve_nonlinear(SLModel *m, int n, const unsigned int *vrs,
                       void (*residual)(SLModel *m, double *f),
                       void (*jacobian)(SLModel *m, double *J), const char *what);

/* Constants the generated code may use, not defined by strict C99 <math.h>. */
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#ifndef M_E
#define M_E 2.71828182845904523536
#endif
#ifndef M_LN10
#define M_LN10 2.30258509299404568402
#endif
#ifndef NAN
#define NAN (0.0 / 0.0)
#endif

#endif
