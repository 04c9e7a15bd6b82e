/* servolab runtime: FMI 2.0 API (Model Exchange and Co-Simulation).
 *
 * Build (shared library, plain fmi2XXX names):
 *   gcc -std=c99 -O2 -Wall -Wextra -fPIC -shared -I<gen> -I<runtime> -I<fmpy c-code> \
 *       fmi2.c solver.c linalg.c model.c -o <MODEL_IDENTIFIER>.so -lm
 * (recommended in addition: -fvisibility=hidden, so that only the fmi2
 * functions are exported).
 *
 * Logging: error messages (category logStatusError) and warnings
 * (logStatusWarning) are always passed to the logger; all other messages
 * (logEvents, ...) only if debug logging is on for their category.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <math.h>
#include <float.h>
#include <stdlib.h>

#include "fmi2Functions.h"
#include "model.h"
#include "solver.h"

#ifndef DEFAULT_TOLERANCE
#define DEFAULT_TOLERANCE 1e-6
#endif
#ifndef SL_MAX_ME_EVENT_ITER   /* fmi2NewDiscreteStates calls at one event */
#define SL_MAX_ME_EVENT_ITER 100
#endif

/* ---- states of the FMI state machine ----------------------------------- */
enum {
    ST_INSTANTIATED   = 1 << 0,
    ST_INIT           = 1 << 1,
    ST_EVENT          = 1 << 2,   /* ME */
    ST_CONT           = 1 << 3,   /* ME */
    ST_STEP_COMPLETE  = 1 << 4,   /* CS */
    ST_STEP_FAILED    = 1 << 5,   /* CS (never entered: no fmi2Discard) */
    ST_STEP_CANCELED  = 1 << 6,   /* CS (never entered: no async doStep) */
    ST_TERMINATED     = 1 << 7,
    ST_ERROR          = 1 << 8,
    ST_FATAL          = 1 << 9
};

#define MASK_ANY        (~0)
#define MASK_GET        (ST_INIT | ST_EVENT | ST_CONT | ST_STEP_COMPLETE | ST_STEP_FAILED | \
                         ST_STEP_CANCELED | ST_TERMINATED | ST_ERROR)
#define MASK_SET        (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_STEP_COMPLETE)
#define MASK_FMUSTATE   (ST_INSTANTIATED | MASK_GET)
#define MASK_RESET      (ST_INSTANTIATED | MASK_GET)
#define MASK_TERMINATE  (ST_EVENT | ST_CONT | ST_STEP_COMPLETE | ST_STEP_FAILED)

/* ---- log categories ----------------------------------------------------- */
enum {
    LOG_EVENTS = 0, LOG_SINGULAR, LOG_NONLINEAR, LOG_WARNING, LOG_ERROR, LOG_ALL, LOG_NCAT
};
static const char *const log_category_names[LOG_NCAT] = {
    "logEvents", "logSingularLinearSystems", "logNonlinearSystems",
    "logStatusWarning", "logStatusError", "logAll"
};

/* ---- instance ----------------------------------------------------------- */

/* Everything that belongs to the simulation state (saved by fmi2GetFMUstate). */
typedef struct {
    SLModel m;
    SLSolver solver;
    int state;
    int dirty;          /* r must be re-evaluated before it is read */
    int params_dirty;   /* a parameter was set in initialization mode */
    double start_time, stop_time, tolerance;
    int stop_time_defined, tolerance_defined;
    int me_event_iter;  /* fmi2NewDiscreteStates calls at the current event */
    double last_successful_time;
    int terminate_flag;
} SLDynamic;

typedef struct {
    char *name;
    fmi2Type type;
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory alloc_mem;
    fmi2CallbackFreeMemory free_mem;
    fmi2ComponentEnvironment env;
    int logging_on;
    unsigned log_mask;               /* bit i: category i enabled */
    unsigned char is_state[SL_DIM(NR)];
    SLDynamic d;
} SLInstance;

/* serialized FMU state header */
#define SL_STATE_MAGIC 0x534c5354u /* "SLST" */
typedef struct {
    unsigned magic;
    unsigned size;
    unsigned token_hash;
    unsigned nr, nx, nz;
} SLStateHeader;

/* ---- logging ------------------------------------------------------------ */

static void vlog_msg(SLInstance *c, fmi2Status status, int cat, const char *fmt, va_list ap)
{
    char buf[1024];
    if (!c || !c->logger) return;
    if (status < fmi2Warning) {
        if (!c->logging_on || !(c->log_mask & (1u << cat))) return;
    }
    vsnprintf(buf, sizeof buf, fmt, ap);
    c->logger(c->env, c->name ? c->name : "", status, log_category_names[cat], buf);
}

#if defined(__GNUC__)
#define SL_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define SL_PRINTF(a, b)
#endif

static void log_msg(SLInstance *c, fmi2Status status, int cat, const char *fmt, ...) SL_PRINTF(4, 5);
static void log_msg(SLInstance *c, fmi2Status status, int cat, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog_msg(c, status, cat, fmt, ap);
    va_end(ap);
}

#define LOG_ERR(c, ...)  log_msg((c), fmi2Error, LOG_ERROR, __VA_ARGS__)

void sl_log_error(SLModel *m, const char *fmt, ...)
{
    va_list ap;
    if (!m) return;
    m->failed = 1;
    va_start(ap, fmt);
    vlog_msg((SLInstance *)m->instance, fmi2Error, LOG_ERROR, fmt, ap);
    va_end(ap);
}

void sl_log_warning(SLModel *m, const char *fmt, ...)
{
    va_list ap;
    if (!m) return;
    va_start(ap, fmt);
    vlog_msg((SLInstance *)m->instance, fmi2Warning, LOG_WARNING, fmt, ap);
    va_end(ap);
}

void sl_rt_log_event(SLModel *m, const char *fmt, ...)
{
    va_list ap;
    if (!m) return;
    va_start(ap, fmt);
    vlog_msg((SLInstance *)m->instance, fmi2OK, LOG_EVENTS, fmt, ap);
    va_end(ap);
}

/* ---- evaluation helpers (also used by the solver) ----------------------- */

static const char *var_name(unsigned vr)
{
    return (vr < (unsigned)NR && sl_var_name[vr]) ? sl_var_name[vr] : "?";
}

/* NaN/Inf check of the derivatives, or (all) of every variable. */
static int check_finite(SLModel *m, int all)
{
    int i;
    for (i = 0; i < NX; i++) {
        double v = m->r[sl_derivative_vr[i]];
        if (!(fabs(v) <= DBL_MAX)) {
            sl_log_error(m, "derivative %s = %g (not finite) at t=%.17g",
                         var_name(sl_derivative_vr[i]), v, m->time);
            return -1;
        }
    }
    for (i = 0; all && i < NR; i++) {
        double v = m->r[i];
        if (!(fabs(v) <= DBL_MAX)) {
            sl_log_error(m, "variable %s = %g (not finite) at t=%.17g", var_name((unsigned)i),
                         v, m->time);
            return -1;
        }
    }
    return 0;
}

static int evaluate(SLModel *m, int check_all)
{
    int rc;
    m->failed = 0;
    rc = model_evaluate(m);
    if (rc || m->failed) {
        if (!m->failed) sl_log_error(m, "model evaluation failed at t=%.17g", m->time);
        m->failed = 1;
        return -1;
    }
    return check_finite(m, check_all);
}

int sl_rt_evaluate(SLModel *m) { return evaluate(m, 1); }

/* The solver's inner evaluations check only the derivatives; every variable is
 * checked at the communication points (sl_rt_check_finite) and at events. */
int sl_rt_evaluate_derivatives(SLModel *m) { return evaluate(m, 0); }

int sl_rt_check_finite(SLModel *m) { return check_finite(m, 1); }

/* Expects r evaluated.  Returns the number of relation-update rounds that
 * changed something (0: relations were already consistent), -1 on error. */
int sl_rt_event_iteration(SLModel *m)
{
    int iter;
    for (iter = 0; iter <= SL_MAX_EVENT_ITER; iter++) {
        int changed = model_update_relations(m);
        if (m->failed) return -1;
        if (changed == 0) return iter;
        if (sl_rt_evaluate(m)) return -1;
    }
    sl_log_error(m, "event chattering at t=%.17g: relations still changing after %d "
                 "event iterations", m->time, SL_MAX_EVENT_ITER);
    return -1;
}

static int compute_parameters(SLInstance *c)
{
    SLModel *m = &c->d.m;
    int rc;
    m->failed = 0;
    rc = model_compute_parameters(m);
    if (rc || m->failed) {
        if (!m->failed) sl_log_error(m, "invalid parameter values");
        return -1;
    }
    c->d.params_dirty = 0;
    return 0;
}

/* Bring r up to date for a getter; in initialization mode this includes the
 * calculated parameters and a consistent set of relations. */
static int ensure_evaluated(SLInstance *c)
{
    SLModel *m = &c->d.m;
    if (!c->d.dirty) return 0;
    if (c->d.state == ST_INIT) {
        if (c->d.params_dirty && compute_parameters(c)) return -1;
        if (sl_rt_evaluate(m)) return -1;
        if (sl_rt_event_iteration(m) < 0) return -1;
    } else if (c->type == fmi2CoSimulation) {
        /* inputs set between steps: outputs consistent with them, relations
         * (diode states, ...) included, as the next doStep would start */
        if (sl_rt_evaluate(m)) return -1;
        if (sl_rt_event_iteration(m) < 0) return -1;
    } else {
        if (sl_rt_evaluate(m)) return -1;
    }
    c->d.dirty = 0;
    return 0;
}

/* ---- state machine helpers ---------------------------------------------- */

static const char *state_name(int st)
{
    switch (st) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INIT: return "initialization mode";
    case ST_EVENT: return "event mode";
    case ST_CONT: return "continuous-time mode";
    case ST_STEP_COMPLETE: return "step complete";
    case ST_STEP_FAILED: return "step failed";
    case ST_STEP_CANCELED: return "step canceled";
    case ST_TERMINATED: return "terminated";
    case ST_ERROR: return "error";
    case ST_FATAL: return "fatal";
    default: return "unknown";
    }
}

static int bad_state(SLInstance *c, const char *fn, int mask)
{
    if (!c) return 1;
    if (c->d.state & mask) return 0;
    LOG_ERR(c, "%s: not allowed in state '%s'", fn, state_name(c->d.state));
    return 1;
}

#define CHECK_STATE(fn, mask)                                         \
    SLInstance *c = (SLInstance *)comp;                               \
    if (!c) return fmi2Error;                                         \
    if (bad_state(c, fn, mask)) return fmi2Error

static fmi2Status fail(SLInstance *c)
{
    c->d.state = ST_ERROR;
    return fmi2Error;
}

static int null_arg(SLInstance *c, const char *fn, const void *p, size_t n, const char *what)
{
    if (n > 0 && !p) {
        LOG_ERR(c, "%s: argument %s is NULL", fn, what);
        return 1;
    }
    return 0;
}

/* ---- memory ------------------------------------------------------------- */

static void *mem_alloc(SLInstance *c, size_t n)
{
    void *p = c->alloc_mem ? c->alloc_mem(1, n) : calloc(1, n);
    if (p) memset(p, 0, n);
    return p;
}

static void mem_free(SLInstance *c, void *p)
{
    if (!p) return;
    if (c->free_mem) c->free_mem(p); else free(p);
}

/* ---- instance (re)initialization --------------------------------------- */

static void reset_dynamic(SLInstance *c)
{
    SLDynamic *d = &c->d;
    memset(d, 0, sizeof *d);
    d->m.instance = c;
    d->m.time = 0.0;
    model_set_start_values(&d->m);
    d->m.failed = 0;
    d->state = ST_INSTANTIATED;
    d->dirty = 1;
    d->params_dirty = 1;
    d->tolerance = DEFAULT_TOLERANCE;
    d->stop_time = DBL_MAX;
    sl_solver_init(&d->solver, DEFAULT_TOLERANCE);
}

/* ---- common functions --------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    size_t i;
    int k;
    SLInstance *c = (SLInstance *)comp;
    if (!c) return fmi2Error;
    c->logging_on = loggingOn ? 1 : 0;
    if (nCategories == 0) {
        c->log_mask = loggingOn ? ~0u : 0u;
        return fmi2OK;
    }
    if (!categories) { LOG_ERR(c, "fmi2SetDebugLogging: categories is NULL"); return fmi2Error; }
    for (i = 0; i < nCategories; i++) {
        int found = -1;
        for (k = 0; k < LOG_NCAT; k++)
            if (categories[i] && strcmp(categories[i], log_category_names[k]) == 0) found = k;
        if (found < 0) {
            LOG_ERR(c, "fmi2SetDebugLogging: unknown log category '%s'",
                    categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
        if (found == LOG_ALL) c->log_mask = loggingOn ? ~0u : 0u;
        else if (loggingOn) c->log_mask |= 1u << found;
        else c->log_mask &= ~(1u << found);
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    SLInstance tmp, *c;
    size_t len;
    int i;
    (void)fmuResourceLocation;
    (void)visible;

    /* a temporary instance so that errors can be logged before allocation */
    memset(&tmp, 0, sizeof tmp);
    tmp.name = (char *)(instanceName ? instanceName : "?");
    if (functions) {
        tmp.logger = functions->logger;
        tmp.alloc_mem = functions->allocateMemory;
        tmp.free_mem = functions->freeMemory;
        tmp.env = functions->componentEnvironment;
    }
    if (!functions) return NULL;
    if (!instanceName || !instanceName[0]) {
        LOG_ERR(&tmp, "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        LOG_ERR(&tmp, "fmi2Instantiate: wrong GUID %s (expected %s)",
                fmuGUID ? fmuGUID : "(null)", INSTANTIATION_TOKEN);
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        LOG_ERR(&tmp, "fmi2Instantiate: unknown fmuType %d", (int)fmuType);
        return NULL;
    }
    if ((tmp.alloc_mem == NULL) != (tmp.free_mem == NULL)) {
        LOG_ERR(&tmp, "fmi2Instantiate: allocateMemory and freeMemory must both be given");
        return NULL;
    }
    c = (SLInstance *)mem_alloc(&tmp, sizeof(SLInstance));
    if (!c) {
        LOG_ERR(&tmp, "fmi2Instantiate: out of memory");
        return NULL;
    }
    *c = tmp;
    len = strlen(instanceName);
    c->name = (char *)mem_alloc(c, len + 1);
    if (!c->name) {
        LOG_ERR(&tmp, "fmi2Instantiate: out of memory");
        mem_free(c, c);
        return NULL;
    }
    memcpy(c->name, instanceName, len + 1);
    c->type = fmuType;
    c->logging_on = loggingOn ? 1 : 0;
    c->log_mask = loggingOn ? ~0u : 0u;
    for (i = 0; i < NX; i++)
        if (sl_state_vr[i] < (unsigned)NR) c->is_state[sl_state_vr[i]] = 1;
    reset_dynamic(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    SLInstance *c = (SLInstance *)comp;
    if (!c) return;
    mem_free(c, c->name);
    c->name = NULL;
    mem_free(c, c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CHECK_STATE("fmi2SetupExperiment", ST_INSTANTIATED);
    if (toleranceDefined && !(tolerance > 0.0 && tolerance < 1.0)) {
        LOG_ERR(c, "fmi2SetupExperiment: invalid tolerance %g", tolerance);
        return fmi2Error;
    }
    if (stopTimeDefined && stopTime < startTime) {
        LOG_ERR(c, "fmi2SetupExperiment: stopTime %g < startTime %g", stopTime, startTime);
        return fmi2Error;
    }
    c->d.tolerance_defined = toleranceDefined ? 1 : 0;
    c->d.tolerance = toleranceDefined ? tolerance : DEFAULT_TOLERANCE;
    c->d.start_time = startTime;
    c->d.stop_time_defined = stopTimeDefined ? 1 : 0;
    c->d.stop_time = stopTimeDefined ? stopTime : DBL_MAX;
    c->d.m.time = startTime;
    c->d.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    CHECK_STATE("fmi2EnterInitializationMode", ST_INSTANTIATED);
    c->d.m.time = c->d.start_time;
    c->d.m.initial = 1; /* initial() is true until initialization ends */
    if (compute_parameters(c)) return fail(c);
    c->d.state = ST_INIT;
    c->d.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    SLModel *m;
    CHECK_STATE("fmi2ExitInitializationMode", ST_INIT);
    m = &c->d.m;
    if (compute_parameters(c)) return fail(c);
    if (sl_rt_evaluate(m)) return fail(c);
    if (sl_rt_event_iteration(m) < 0) return fail(c);
    if (model_check_initial_values(m)) return fail(c);
    m->initial = 0;
    c->d.dirty = 0;
    c->d.me_event_iter = 0;
    c->d.terminate_flag = 0;
    if (c->type == fmi2ModelExchange) {
        c->d.state = ST_EVENT;
    } else {
        sl_solver_init(&c->d.solver, c->d.tolerance);
        c->d.last_successful_time = m->time;
        c->d.state = ST_STEP_COMPLETE;
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    CHECK_STATE("fmi2Terminate", MASK_TERMINATE);
    if (c->type == fmi2CoSimulation) {
        const SLSolver *s = &c->d.solver;
        log_msg(c, fmi2OK, LOG_ALL, "solver statistics at t=%.17g: %ld steps, %ld rejected, "
                "%ld evaluations, %ld state events, %ld time events", c->d.m.time, s->n_steps,
                s->n_rejected, s->n_evals, s->n_state_events, s->n_time_events);
    }
    c->d.state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    CHECK_STATE("fmi2Reset", MASK_RESET);
    reset_dynamic(c);
    return fmi2OK;
}

/* ---- getters ------------------------------------------------------------ */

static const char *type_name(int t)
{
    return t == SL_REAL ? "Real" : t == SL_INTEGER ? "Integer" : t == SL_BOOLEAN ? "Boolean" : "?";
}

static int check_vr(SLInstance *c, const char *fn, fmi2ValueReference vr, int type)
{
    if (vr >= (fmi2ValueReference)NR) {
        LOG_ERR(c, "%s: invalid value reference %u", fn, (unsigned)vr);
        return 1;
    }
    if (sl_var_type[vr] != type) {
        LOG_ERR(c, "%s: variable %s (vr %u) is of type %s, not %s", fn, var_name(vr),
                (unsigned)vr, type_name(sl_var_type[vr]), type_name(type));
        return 1;
    }
    return 0;
}

static fmi2Status get_values(fmi2Component comp, const char *fn, const fmi2ValueReference vr[],
                             size_t nvr, void *value, int type)
{
    size_t i;
    CHECK_STATE(fn, MASK_GET);
    if (nvr == 0) return fmi2OK;
    if (null_arg(c, fn, vr, nvr, "vr") || null_arg(c, fn, value, nvr, "value")) return fmi2Error;
    for (i = 0; i < nvr; i++)
        if (check_vr(c, fn, vr[i], type)) return fmi2Error;
    if (ensure_evaluated(c)) return fail(c);
    for (i = 0; i < nvr; i++) {
        double v = c->d.m.r[vr[i]];
        if (type == SL_REAL) ((fmi2Real *)value)[i] = v;
        else if (type == SL_INTEGER) ((fmi2Integer *)value)[i] = (fmi2Integer)lrint(v);
        else ((fmi2Boolean *)value)[i] = v != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    return get_values(c, "fmi2GetReal", vr, nvr, value, SL_REAL);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    return get_values(c, "fmi2GetInteger", vr, nvr, value, SL_INTEGER);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    return get_values(c, "fmi2GetBoolean", vr, nvr, value, SL_BOOLEAN);
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    CHECK_STATE("fmi2GetString", MASK_GET);
    (void)vr; (void)value;
    if (nvr == 0) return fmi2OK;
    LOG_ERR(c, "fmi2GetString: the model has no String variables (vr %u)",
            vr ? (unsigned)vr[0] : 0u);
    return fmi2Error;
}

/* ---- setters ------------------------------------------------------------ */

static int check_settable(SLInstance *c, const char *fn, fmi2ValueReference vr, int type)
{
    int st = c->d.state;
    if (check_vr(c, fn, vr, type)) return 1;
    if (c->is_state[vr]) {
        if (st & (ST_INSTANTIATED | ST_INIT)) return 0;
        LOG_ERR(c, "%s: the start value of state %s can only be set before "
                "fmi2ExitInitializationMode", fn, var_name(vr));
        return 1;
    }
    switch (sl_var_causality[vr]) {
    case SL_PARAMETER:
        if (st & (ST_INSTANTIATED | ST_INIT)) return 0;
        LOG_ERR(c, "%s: parameter %s is fixed and cannot be set after "
                "fmi2ExitInitializationMode", fn, var_name(vr));
        return 1;
    case SL_INPUT:
        return 0;
    case SL_CALCULATED:
        LOG_ERR(c, "%s: %s is a calculated parameter and cannot be set", fn, var_name(vr));
        return 1;
    case SL_OUTPUT:
        LOG_ERR(c, "%s: %s is an output and cannot be set", fn, var_name(vr));
        return 1;
    default:
        LOG_ERR(c, "%s: %s is not settable (local variable)", fn, var_name(vr));
        return 1;
    }
}

static fmi2Status set_values(fmi2Component comp, const char *fn, const fmi2ValueReference vr[],
                             size_t nvr, const void *value, int type)
{
    size_t i;
    CHECK_STATE(fn, MASK_SET);
    if (nvr == 0) return fmi2OK;
    if (null_arg(c, fn, vr, nvr, "vr") || null_arg(c, fn, value, nvr, "value")) return fmi2Error;
    for (i = 0; i < nvr; i++)
        if (check_settable(c, fn, vr[i], type)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        double v;
        if (type == SL_REAL) v = ((const fmi2Real *)value)[i];
        else if (type == SL_INTEGER) v = (double)((const fmi2Integer *)value)[i];
        else v = ((const fmi2Boolean *)value)[i] ? 1.0 : 0.0;
        if (type == SL_REAL && !(fabs(v) <= DBL_MAX)) {
            LOG_ERR(c, "%s: value %g for %s is not finite", fn, v, var_name(vr[i]));
            return fmi2Error;
        }
        c->d.m.r[vr[i]] = v;
        if (sl_var_causality[vr[i]] == SL_PARAMETER && c->d.state == ST_INIT)
            c->d.params_dirty = 1;
    }
    c->d.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    return set_values(c, "fmi2SetReal", vr, nvr, value, SL_REAL);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    return set_values(c, "fmi2SetInteger", vr, nvr, value, SL_INTEGER);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    return set_values(c, "fmi2SetBoolean", vr, nvr, value, SL_BOOLEAN);
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    CHECK_STATE("fmi2SetString", MASK_SET);
    (void)value;
    if (nvr == 0) return fmi2OK;
    LOG_ERR(c, "fmi2SetString: the model has no String variables (vr %u)",
            vr ? (unsigned)vr[0] : 0u);
    return fmi2Error;
}

/* ---- FMU state ---------------------------------------------------------- */

static unsigned token_hash(void)
{
    const char *p = INSTANTIATION_TOKEN;
    unsigned h = 2166136261u;
    while (*p) { h ^= (unsigned char)*p++; h *= 16777619u; }
    return h;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    SLDynamic *s;
    CHECK_STATE("fmi2GetFMUstate", MASK_FMUSTATE);
    if (!FMUstate) { LOG_ERR(c, "fmi2GetFMUstate: FMUstate is NULL"); return fmi2Error; }
    s = (SLDynamic *)*FMUstate;
    if (!s) {
        s = (SLDynamic *)mem_alloc(c, sizeof(SLDynamic));
        if (!s) { LOG_ERR(c, "fmi2GetFMUstate: out of memory"); return fmi2Error; }
    }
    *s = c->d;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate)
{
    CHECK_STATE("fmi2SetFMUstate", MASK_FMUSTATE);
    if (!FMUstate) { LOG_ERR(c, "fmi2SetFMUstate: FMUstate is NULL"); return fmi2Error; }
    c->d = *(const SLDynamic *)FMUstate;
    c->d.m.instance = c;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    SLInstance *c = (SLInstance *)comp;
    if (!c) return fmi2Error;
    if (!FMUstate) return fmi2OK;
    mem_free(c, *FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size)
{
    CHECK_STATE("fmi2SerializedFMUstateSize", MASK_FMUSTATE);
    (void)FMUstate;
    if (!size) { LOG_ERR(c, "fmi2SerializedFMUstateSize: size is NULL"); return fmi2Error; }
    *size = sizeof(SLStateHeader) + sizeof(SLDynamic);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    SLStateHeader hd;
    CHECK_STATE("fmi2SerializeFMUstate", MASK_FMUSTATE);
    if (!FMUstate || !serializedState || size < sizeof hd + sizeof(SLDynamic)) {
        LOG_ERR(c, "fmi2SerializeFMUstate: invalid arguments (buffer of %lu bytes, "
                "%lu needed)", (unsigned long)size,
                (unsigned long)(sizeof hd + sizeof(SLDynamic)));
        return fmi2Error;
    }
    hd.magic = SL_STATE_MAGIC;
    hd.size = (unsigned)sizeof(SLDynamic);
    hd.token_hash = token_hash();
    hd.nr = NR; hd.nx = NX; hd.nz = NZ;
    memcpy(serializedState, &hd, sizeof hd);
    memcpy(serializedState + sizeof hd, FMUstate, sizeof(SLDynamic));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    SLStateHeader hd;
    SLDynamic *s;
    CHECK_STATE("fmi2DeSerializeFMUstate", MASK_FMUSTATE);
    if (!serializedState || !FMUstate || size != sizeof hd + sizeof(SLDynamic)) {
        LOG_ERR(c, "fmi2DeSerializeFMUstate: invalid arguments or wrong size %lu",
                (unsigned long)size);
        return fmi2Error;
    }
    memcpy(&hd, serializedState, sizeof hd);
    if (hd.magic != SL_STATE_MAGIC || hd.size != sizeof(SLDynamic) ||
        hd.token_hash != token_hash() || hd.nr != NR || hd.nx != NX || hd.nz != NZ) {
        LOG_ERR(c, "fmi2DeSerializeFMUstate: the serialized state does not belong to this "
                "model or build");
        return fmi2Error;
    }
    s = (SLDynamic *)*FMUstate;
    if (!s) {
        s = (SLDynamic *)mem_alloc(c, sizeof(SLDynamic));
        if (!s) { LOG_ERR(c, "fmi2DeSerializeFMUstate: out of memory"); return fmi2Error; }
    }
    memcpy(s, serializedState + sizeof hd, sizeof(SLDynamic));
    s->m.instance = c;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp,
                                        const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    CHECK_STATE("fmi2GetDirectionalDerivative", MASK_GET);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown;
    (void)dvKnown; (void)dvUnknown;
    LOG_ERR(c, "fmi2GetDirectionalDerivative: not provided by this FMU");
    return fmi2Error;
}

/* ---- Model Exchange ----------------------------------------------------- */

static int not_type(SLInstance *c, const char *fn, fmi2Type t)
{
    if (c->type == t) return 0;
    LOG_ERR(c, "%s: only available for %s", fn,
            t == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    return 1;
}

#define CHECK_ME(fn, mask)                                            \
    CHECK_STATE(fn, mask);                                            \
    if (not_type(c, fn, fmi2ModelExchange)) return fmi2Error

#define CHECK_CS(fn, mask)                                            \
    CHECK_STATE(fn, mask);                                            \
    if (not_type(c, fn, fmi2CoSimulation)) return fmi2Error

fmi2Status fmi2EnterEventMode(fmi2Component comp)
{
    CHECK_ME("fmi2EnterEventMode", ST_EVENT | ST_CONT);
    c->d.me_event_iter = 0;
    c->d.state = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info)
{
    SLModel *m;
    int changed;
    double tnext;
    CHECK_ME("fmi2NewDiscreteStates", ST_EVENT);
    if (!info) { LOG_ERR(c, "fmi2NewDiscreteStates: eventInfo is NULL"); return fmi2Error; }
    m = &c->d.m;
    if (++c->d.me_event_iter > SL_MAX_ME_EVENT_ITER) {
        LOG_ERR(c, "fmi2NewDiscreteStates: event chattering at t=%.17g (more than %d "
                "event iterations)", m->time, SL_MAX_ME_EVENT_ITER);
        return fail(c);
    }
    if (sl_rt_evaluate(m)) return fail(c);
    changed = model_update_relations(m);
    if (m->failed) return fail(c);
    c->d.dirty = changed > 0;
    if (changed > 0)
        sl_rt_log_event(m, "event at t=%.17g: %d relation(s) changed", m->time, changed);
    tnext = model_next_time_event(m);
    info->newDiscreteStatesNeeded = changed > 0 ? fmi2True : fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = tnext < 1e300 ? fmi2True : fmi2False;
    info->nextEventTime = tnext < 1e300 ? tnext : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp)
{
    CHECK_ME("fmi2EnterContinuousTimeMode", ST_EVENT);
    c->d.me_event_iter = 0;
    c->d.state = ST_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    CHECK_ME("fmi2CompletedIntegratorStep", ST_CONT);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!enterEventMode || !terminateSimulation) {
        LOG_ERR(c, "fmi2CompletedIntegratorStep: NULL argument");
        return fmi2Error;
    }
    if (ensure_evaluated(c)) return fail(c);
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time)
{
    CHECK_ME("fmi2SetTime", ST_EVENT | ST_CONT);
    if (!(fabs(time) <= DBL_MAX)) { LOG_ERR(c, "fmi2SetTime: time is not finite"); return fmi2Error; }
    c->d.m.time = time;
    c->d.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx)
{
    size_t i;
    CHECK_ME("fmi2SetContinuousStates", ST_CONT);
    if (nx != (size_t)NX) {
        LOG_ERR(c, "fmi2SetContinuousStates: nx = %lu, expected %d", (unsigned long)nx, NX);
        return fmi2Error;
    }
    if (null_arg(c, "fmi2SetContinuousStates", x, nx, "x")) return fmi2Error;
    for (i = 0; i < nx; i++) {
        if (!(fabs(x[i]) <= DBL_MAX)) {
            LOG_ERR(c, "fmi2SetContinuousStates: state %s = %g is not finite at t=%.17g",
                    var_name(sl_state_vr[i]), x[i], c->d.m.time);
            return fmi2Error;
        }
        c->d.m.r[sl_state_vr[i]] = x[i];
    }
    c->d.dirty = 1;
    return fmi2OK;
}

#define MASK_ME_GET (ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED | ST_ERROR)

static int check_n(SLInstance *c, const char *fn, size_t n, int expected, const void *p)
{
    if (n != (size_t)expected) {
        LOG_ERR(c, "%s: array size %lu, expected %d", fn, (unsigned long)n, expected);
        return 1;
    }
    return null_arg(c, fn, p, n, "array");
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx)
{
    size_t i;
    CHECK_ME("fmi2GetDerivatives", MASK_ME_GET);
    if (check_n(c, "fmi2GetDerivatives", nx, NX, derivatives)) return fmi2Error;
    if (ensure_evaluated(c)) return fail(c);
    for (i = 0; i < nx; i++) derivatives[i] = c->d.m.r[sl_derivative_vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real eventIndicators[], size_t ni)
{
    double z[SL_DIM(NZ)];
    size_t i;
    CHECK_ME("fmi2GetEventIndicators", MASK_ME_GET);
    if (check_n(c, "fmi2GetEventIndicators", ni, NZ, eventIndicators)) return fmi2Error;
    if (ni == 0) return fmi2OK;
    if (ensure_evaluated(c)) return fail(c);
    model_event_indicators(&c->d.m, z);
    for (i = 0; i < ni; i++) eventIndicators[i] = z[i];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx)
{
    size_t i;
    CHECK_ME("fmi2GetContinuousStates", MASK_ME_GET);
    if (check_n(c, "fmi2GetContinuousStates", nx, NX, x)) return fmi2Error;
    if (c->d.state == ST_INIT && ensure_evaluated(c)) return fail(c);
    for (i = 0; i < nx; i++) x[i] = c->d.m.r[sl_state_vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[], size_t nx)
{
    size_t i;
    CHECK_ME("fmi2GetNominalsOfContinuousStates", ST_INSTANTIATED | MASK_ME_GET);
    if (check_n(c, "fmi2GetNominalsOfContinuousStates", nx, NX, x_nominal)) return fmi2Error;
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ---- Co-Simulation ------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    CHECK_CS("fmi2SetRealInputDerivatives", ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE);
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    LOG_ERR(c, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[])
{
    CHECK_CS("fmi2GetRealOutputDerivatives", MASK_GET);
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    LOG_ERR(c, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    SLModel *m;
    double t, t_end;
    CHECK_CS("fmi2DoStep", ST_STEP_COMPLETE);
    (void)noSetFMUStatePriorToCurrentPoint;
    m = &c->d.m;
    t = m->time;
    if (!(communicationStepSize >= 0.0) || !(fabs(communicationStepSize) <= DBL_MAX)) {
        LOG_ERR(c, "fmi2DoStep: invalid communication step size %g at t=%.17g",
                communicationStepSize, t);
        return fmi2Error;
    }
    if (!(fabs(currentCommunicationPoint - t) <= 1e-9 * fmax(1.0, fabs(t)))) {
        LOG_ERR(c, "fmi2DoStep: currentCommunicationPoint %.17g does not match the "
                "FMU time %.17g", currentCommunicationPoint, t);
        return fmi2Error;
    }
    t_end = currentCommunicationPoint + communicationStepSize;
    if (c->d.stop_time_defined &&
        t_end > c->d.stop_time + 1e-12 * fmax(1.0, fabs(c->d.stop_time))) {
        LOG_ERR(c, "fmi2DoStep: step to t=%.17g goes beyond the stop time %.17g",
                t_end, c->d.stop_time);
        return fmi2Error;
    }
    if (t_end <= t) {   /* zero step: nothing to integrate */
        if (ensure_evaluated(c)) return fail(c);
        return fmi2OK;
    }
    if (sl_solver_integrate(&c->d.solver, m, t_end)) {
        c->d.last_successful_time = c->d.solver.t_ok;
        c->d.dirty = 1;
        return fail(c);
    }
    m->time = t_end;
    if (sl_rt_check_finite(m)) {
        c->d.dirty = 1;
        return fail(c);
    }
    c->d.dirty = 0;
    c->d.last_successful_time = t_end;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    CHECK_CS("fmi2CancelStep", ST_STEP_COMPLETE | ST_STEP_FAILED | ST_STEP_CANCELED);
    LOG_ERR(c, "fmi2CancelStep: fmi2DoStep is never asynchronous (no pending step)");
    return fmi2Error;
}

#define MASK_STATUS (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_STEP_CANCELED | ST_TERMINATED | ST_ERROR)

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK_CS("fmi2GetStatus", MASK_STATUS);
    if (!value) return fmi2Error;
    if (s == fmi2DoStepStatus) {
        *value = c->d.state == ST_ERROR ? fmi2Error : fmi2OK;
        return fmi2OK;
    }
    LOG_ERR(c, "fmi2GetStatus: status kind %d not available", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK_CS("fmi2GetRealStatus", MASK_STATUS);
    if (!value) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = c->d.last_successful_time;
        return fmi2OK;
    }
    LOG_ERR(c, "fmi2GetRealStatus: status kind %d not available", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    CHECK_CS("fmi2GetIntegerStatus", MASK_STATUS);
    (void)value;
    LOG_ERR(c, "fmi2GetIntegerStatus: status kind %d not available", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK_CS("fmi2GetBooleanStatus", MASK_STATUS);
    if (!value) return fmi2Error;
    if (s == fmi2Terminated) {
        *value = c->d.terminate_flag ? fmi2True : fmi2False;
        return fmi2OK;
    }
    LOG_ERR(c, "fmi2GetBooleanStatus: status kind %d not available", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    CHECK_CS("fmi2GetStringStatus", MASK_STATUS);
    if (!value) return fmi2Error;
    if (s == fmi2PendingStatus) {
        *value = "";
        return fmi2OK;
    }
    LOG_ERR(c, "fmi2GetStringStatus: status kind %d not available", (int)s);
    return fmi2Discard;
}
