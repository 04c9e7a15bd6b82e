/* Compiled exact reference of the switch-level PWMDrive circuit (issue 11), written by hand
 * for this one circuit: the physical floor an implementation of it runs near.
 *
 * The method of tests/library/pwm_reference.py: per switch/diode mode (4 gate bits, 4 diode
 * bits) the bridge is a linear resistive network, so v_arm = V_th - R_th i and every diode's
 * auxiliary s_k = s0_k + s1_k i; the motor x' = A x + f in x = (i, w_m) is solved in closed
 * form with its two real eigenvalues, phi_m is its exact integral.  The data of each mode is
 * computed once, on first use, and cached.  Gate edges at their exact instants, diode
 * switchings at the roots of i(t) = threshold (Newton inside a bracket on the exact
 * solution), Modelica's event iteration for the diode states.
 *
 * pwm_reference.py compiles it into a shared library and calls it through ctypes:
 * pf_size(); pf_init(state, c) with c the parameter vector of pwm_reference.py's
 * parameter_vector; pf_advance_to(state, t, m) runs to time t with the duty m sampled at every
 * period start inside and returns w_m there (NaN on failure, pf_failed(state) says which);
 * pf_states(state, x) gives (i, w_m, phi_m). */
#include <math.h>
#include <string.h>

#define MAX_EVENTS 1000
#define LOOKAHEAD 1e-9       /* fraction of T after a diode event at which the others are decided */

/* parameter vector (pwm_reference._vector) */
enum { VDC, FPWM, PWM_MODE, CARRIER, TDEAD, RON, GOFF, VKNEE, RA, LA, KT, IM, GEAR, IL, BL, TAUX,
       JTOT, DAMP, TAUL, TPER, NPAR };

typedef struct {
    double vth, rth, s0[4], s1[4], ls, lf, ps[4], pf[4], ieq, weq;
    int done;
} Mode;

typedef struct {
    double c[NPAR];
    Mode mode[256];
    double x[3];            /* i, w_m, phi_m */
    int code;               /* gate bits 0-3 (A B C D), diode bits 4-7 */
    long period;            /* index of the current period */
    double done_in_period;  /* time already run in it */
    int npieces;            /* the pieces of constant gates of a period at duty scheduled_m */
    double scheduled_m, start[8], end[8];
    int gates[8];
    int failed;             /* 1: complex or repeated eigenvalues of the motor; 2: chattering */
} Floor;

static const int P_NODE[8] = {1, 1, 2, 3, 2, 3, 0, 0};
static const int N_NODE[8] = {2, 3, 0, 0, 1, 1, 2, 3};

long pf_size(void) { return (long)sizeof(Floor); }

/* ---- gates: the Boolean equations of PWM.mo, pieces of one period -------------------------- */

static int gates_at(const double *c, const double *legs, double tau)
{
    double T = c[TPER], td = c[TDEAD], a1 = legs[0], b1 = legs[1], a2 = legs[2], b2 = legs[3];
    int p1 = b1 > a1 && (b1 - a1 >= T || (a1 + td <= tau && tau < b1));
    int q1 = b1 - a1 < T && (b1 <= a1 || tau < a1 || tau >= b1 + td);
    int p2 = b2 > a2 && (b2 - a2 >= T || (a2 + td <= tau && tau < b2));
    int q2 = b2 - a2 < T && (b2 <= a2 || tau < a2 || tau >= b2 + td);
    int bip = c[PWM_MODE] == 1.0;
    int gA = p1, gC = q1 && !gA, gB = (bip && q2) || (!bip && p2);
    int gD = ((bip && p2) || (!bip && q2)) && !gB;
    return gA | gB << 1 | gC << 2 | gD << 3;
}

/* the pieces of a period at duty m (kept while the duty repeats) */
static void schedule(Floor *s, double m)
{
    const double *c = s->c;
    double T = c[TPER], legs[4], pts[10], d1, d2;
    int n = 0, i, j;
    m = fmin(1.0, fmax(-1.0, m));
    if (s->npieces > 0 && m == s->scheduled_m) return;
    s->scheduled_m = m;
    d1 = 0.5 * (1.0 + m);
    d2 = c[PWM_MODE] == 1.0 ? d1 : 0.5 * (1.0 - m);
    if (c[CARRIER] == 1.0) {
        legs[0] = 0.0; legs[1] = d1 * T; legs[2] = 0.0; legs[3] = d2 * T;
    } else {
        legs[0] = 0.5 * (1 - d1) * T; legs[1] = 0.5 * (1 + d1) * T;
        legs[2] = 0.5 * (1 - d2) * T; legs[3] = 0.5 * (1 + d2) * T;
    }
    pts[n++] = 0.0;
    pts[n++] = T;
    for (i = 0; i < 8; i++) {
        double p = legs[i / 2] + ((i & 1) ? c[TDEAD] : 0.0);
        int seen = 0;
        for (j = 0; j < n; j++) seen |= pts[j] == p;
        if (p > 0.0 && p < T && !seen) pts[n++] = p;
    }
    for (i = 1; i < n; i++)         /* insertion sort of at most 10 points */
        for (j = i; j > 0 && pts[j - 1] > pts[j]; j--) { double t = pts[j]; pts[j] = pts[j - 1]; pts[j - 1] = t; }
    s->npieces = 0;
    for (i = 0; i + 1 < n; i++) {
        int g = gates_at(c, legs, 0.5 * (pts[i] + pts[i + 1]));
        if (s->npieces > 0 && s->gates[s->npieces - 1] == g) {
            s->end[s->npieces - 1] = pts[i + 1];
        } else {
            s->start[s->npieces] = pts[i];
            s->end[s->npieces] = pts[i + 1];
            s->gates[s->npieces++] = g;
        }
    }
}

/* ---- per-mode data, once per mode ---------------------------------------------------------- */

static int mode_data(const double *c, int code, Mode *row)
{
    double G[8], J[8], ref[4] = {0.0, c[VDC], 0.0, 0.0}, Y[2][2] = {{0}}, rhs[2][2] = {{0}};
    double u[2][4] = {{0}}, det, R, L, a11, a12, a21, a22, disc, delta, mu, lf, ls, gap, f1, f2;
    int e, node, k;
    for (e = 0; e < 8; e++) {
        int on = (code >> e) & 1;
        G[e] = on ? 1.0 / c[RON] : c[GOFF];
        J[e] = (on && e >= 4) ? c[GOFF] * c[VKNEE] - c[VKNEE] / c[RON] : 0.0;
    }
    /* each armature node as a deviation from the rail it is tied to most strongly */
    for (node = 2; node < 4; node++) {
        double to_p = 0.0, to_n = 0.0;
        for (e = 0; e < 8; e++) {
            int other = P_NODE[e] == node ? N_NODE[e] : (N_NODE[e] == node ? P_NODE[e] : -1);
            if (other == 1) to_p += G[e];
            else if (other == 0) to_n += G[e];
        }
        ref[node] = to_p > to_n ? c[VDC] : 0.0;
    }
    rhs[0][1] = -1.0;
    rhs[1][1] = 1.0;
    for (e = 0; e < 8; e++) {
        int p = P_NODE[e], n = N_NODE[e];
        double known = G[e] * (ref[p] - ref[n]) + J[e];
        if (p >= 2) {
            rhs[p - 2][0] -= known;
            Y[p - 2][p - 2] += G[e];
            if (n >= 2) Y[p - 2][n - 2] -= G[e];
        }
        if (n >= 2) {
            rhs[n - 2][0] += known;
            Y[n - 2][n - 2] += G[e];
            if (p >= 2) Y[n - 2][p - 2] -= G[e];
        }
    }
    det = Y[0][0] * Y[1][1] - Y[0][1] * Y[1][0];
    for (k = 0; k < 2; k++) {
        u[k][2] = (Y[1][1] * rhs[0][k] - Y[0][1] * rhs[1][k]) / det;
        u[k][3] = (Y[0][0] * rhs[1][k] - Y[1][0] * rhs[0][k]) / det;
    }
    row->vth = ref[2] - ref[3] + u[0][2] - u[0][3];
    row->rth = -(u[1][2] - u[1][3]);
    for (k = 0; k < 4; k++) {
        int p = P_NODE[4 + k], n = N_NODE[4 + k];
        double scale = ((code >> (4 + k)) & 1) ? 1.0 / c[RON] : 1.0;
        row->s0[k] = scale * (ref[p] - ref[n] + u[0][p] - u[0][n] - c[VKNEE]);
        row->s1[k] = scale * (u[1][p] - u[1][n]);
    }
    /* the motor's two real eigenvalues, spectral projectors and equilibrium */
    R = c[RA];
    L = c[LA];
    a11 = -(R + row->rth) / L;
    a12 = -c[KT] / L;
    a21 = c[KT] / c[JTOT];
    a22 = -c[DAMP] / c[JTOT];
    disc = 0.25 * (a11 - a22) * (a11 - a22) + a12 * a21;
    if (!(disc > 0.0)) return 1;
    delta = sqrt(disc);
    mu = 0.5 * (a11 + a22);
    det = a11 * a22 - a12 * a21;
    lf = mu <= 0.0 ? mu - delta : mu + delta;
    ls = det / lf;
    gap = ls - lf;
    row->ls = ls;
    row->lf = lf;
    row->ps[0] = (ls - a22) / gap; row->ps[1] = a12 / gap; row->ps[2] = a21 / gap; row->ps[3] = (ls - a11) / gap;
    row->pf[0] = (ls - a11) / gap; row->pf[1] = -a12 / gap; row->pf[2] = -a21 / gap; row->pf[3] = (ls - a22) / gap;
    f1 = row->vth / L;
    f2 = c[TAUL];
    row->ieq = (-a22 * f1 + a12 * f2) / det;
    row->weq = (a21 * f1 - a11 * f2) / det;
    row->done = 1;
    return 0;
}

static Mode *mode_of(Floor *s, int code)
{
    Mode *row = &s->mode[code];
    if (!row->done && mode_data(s->c, code, row)) s->failed = 1;
    return row;
}

/* ---- propagation and events ---------------------------------------------------------------- */

/* i(t) and di/dt of a piece with coefficients co = (i_eq, w_eq, ci_s, ci_f, cw_s, cw_f), and
 * e = (exp(l_s t), exp(l_f t)), which the propagation to t reuses */
static double current(const Mode *row, const double *co, double t, double *slope, double *e)
{
    double a, b;
    e[0] = t == 0.0 ? 1.0 : exp(row->ls * t);
    e[1] = t == 0.0 ? 1.0 : exp(row->lf * t);
    a = co[2] * e[0];
    b = co[3] * e[1];
    *slope = row->ls * a + row->lf * b;
    return co[0] + a + b;
}

/* root of the monotone i(t) - target in [ta, tb] (fa, fb the values there): Newton kept
 * inside the bracket */
static double root(const Mode *row, const double *co, double target, double ta, double tb,
                   double fa, double fb)
{
    double d, e[2], t;
    int it;
    if (fa == 0.0) return ta;
    if (fb == 0.0) return tb;
    t = ta - fa * (tb - ta) / (fb - fa);
    for (it = 0; it < 200; it++) {
        double f = current(row, co, t, &d, e) - target, tn;
        if (f == 0.0) return t;
        if ((f > 0) == (fa > 0)) { ta = t; fa = f; } else tb = t;
        tn = d != 0.0 ? t - f / d : ta;
        if (!(ta < tn && tn < tb)) tn = 0.5 * (ta + tb);
        if (fabs(tn - t) <= 1e-15 * tb || tb - ta <= 1e-15 * tb) return tn;
        t = tn;
    }
    return t;
}

static double violation(const Mode *row, int code, int k, double i)
{
    double sk = row->s0[k] + row->s1[k] * i;
    return ((code >> (4 + k)) & 1) ? -sk : sk;
}

/* first diode switching in (0, dt]: local time, mask of the switching diodes in *mask, the
 * exponentials at that time in e */
static double first_event(const Mode *row, int code, const double *co, double dt, int *mask, double *e)
{
    double te = dt, num = -co[3] * row->lf, den = co[2] * row->ls, d, i0, ia, ib = 0.0;
    int j, k;
    *mask = 0;
    if (num != 0.0 && den != 0.0 && (num > 0) == (den > 0))
        te = fmin(dt, fmax(0.0, log(num / den) / (row->ls - row->lf)));
    i0 = current(row, co, 0.0, &d, e);
    for (j = 0; j < 2; j++) {
        double ta = j == 0 ? 0.0 : te, tb = j == 0 ? te : dt, dist = 0.0, target = 0.0, t, i;
        int best = -1;
        if (tb <= ta) continue;
        ia = (j == 1 && te > 0.0) ? ib : i0;   /* i at ta: the first piece's end, or the start */
        ib = current(row, co, tb, &d, e);
        for (k = 0; k < 4; k++) {
            double ga = violation(row, code, k, ia), gb = violation(row, code, k, ib);
            if (gb > 0 && gb > ga) {
                double tk = -row->s0[k] / row->s1[k], dk = ga <= 0 ? fabs(tk - ia) : 0.0;
                if (best < 0 || dk < dist) { best = k; dist = dk; target = tk; }
            }
        }
        if (best < 0) continue;
        t = dist > 0 ? root(row, co, target, ta, tb, ia - target, ib - target) : ta;
        i = current(row, co, t, &d, e);
        *mask = 1 << best;
        for (k = 0; k < 4; k++)     /* thresholds equal up to rounding (symmetric legs): together */
            if (violation(row, code, k, ib) > violation(row, code, k, ia) &&
                violation(row, code, k, i) >= -1e-12 * (fabs(row->s1[k] * i) + fabs(row->s0[k])))
                *mask |= 1 << k;
        return t;
    }
    return dt;   /* e: at tb = dt, the last one evaluated */
}

/* event iteration: the mode code with diode states consistent at current i */
static int resolve(Floor *s, int code, double i, int fixed)
{
    int round, k;
    for (round = 0; round < 32; round++) {
        const Mode *row = mode_of(s, code);
        int next = code & 15;
        for (k = 0; k < 4; k++) {
            int bit = 1 << (4 + k);
            if (fixed & (1 << k)) next |= code & bit;
            else if (row->s0[k] + row->s1[k] * i >= 0) next |= bit;
        }
        if (next == code) return code;
        code = next;
    }
    return code;
}

/* propagate x over dt of constant gates */
static void piece(Floor *s, int gates, double dt)
{
    double *x = s->x, co[6], t = 0.0;
    int n, code = resolve(s, gates | (s->code & 0xF0), x[0], 0);
    for (n = 0; n < MAX_EVENTS; n++) {
        const Mode *row = mode_of(s, code);
        double d0 = x[0] - row->ieq, d1 = x[1] - row->weq, h, e[2], slope;
        int mask;
        co[0] = row->ieq;
        co[1] = row->weq;
        co[2] = row->ps[0] * d0 + row->ps[1] * d1;
        co[3] = row->pf[0] * d0 + row->pf[1] * d1;
        co[4] = row->ps[2] * d0 + row->ps[3] * d1;
        co[5] = row->pf[2] * d0 + row->pf[3] * d1;
        h = first_event(row, code, co, dt - t, &mask, e);
        x[2] += co[1] * h + co[4] * (expm1(row->ls * h) / row->ls) + co[5] * (expm1(row->lf * h) / row->lf);
        x[0] = co[0] + co[2] * e[0] + co[3] * e[1];
        x[1] = co[1] + co[4] * e[0] + co[5] * e[1];
        t += h;
        if (mask == 0 || s->failed) break;
        code = resolve(s, code ^ (mask << 4), current(row, co, h + LOOKAHEAD * s->c[TPER], &slope, e), mask);
    }
    if (n == MAX_EVENTS) s->failed = 2;
    s->code = code;
}

void pf_init(Floor *s, const double *c)
{
    memset(s, 0, sizeof *s);
    memcpy(s->c, c, sizeof s->c);
}

/* from the present time to t_end at duty m (sampled at each period start inside): w_m at t_end,
 * NaN on failure.  Time is period * T + the time run in the period, as in the model. */
double pf_advance_to(Floor *s, double t_end, double m)
{
    const double T = s->c[TPER], eps = 1e-12 * T;
    while (!s->failed) {
        double stop = fmin(T, t_end - (double)s->period * T);
        int j;
        if (stop - s->done_in_period <= eps) break;
        if (s->done_in_period == 0.0) schedule(s, m);
        for (j = 0; j < s->npieces; j++) {
            double a = fmax(s->start[j], s->done_in_period), b = fmin(s->end[j], stop);
            if (b > a) piece(s, s->gates[j], b - a);
        }
        s->done_in_period = stop;
        if (stop >= T - eps) {
            s->period++;
            s->done_in_period = 0.0;
        }
    }
    return s->failed ? NAN : s->x[1];
}

int pf_failed(const Floor *s) { return s->failed; }

void pf_states(const Floor *s, double *x) { memcpy(x, s->x, sizeof s->x); }
