/* servolab runtime: dense linear solver for the generated code and the
 * Rosenbrock solver. */
#include <math.h>
#include <float.h>
#include <stdlib.h>
#include "model.h"
#include "solver.h"

#ifndef SL_LINALG_STACK_N   /* systems up to this size need no heap memory */
#define SL_LINALG_STACK_N 64
#endif

/* LU factorization with scaled partial pivoting (rows are implicitly
 * equilibrated by their largest absolute entry, so the pivot choice and the
 * singularity test do not depend on the units of each equation).
 * A (n*n row-major) is overwritten by the row-permuted factors: the unit
 * lower triangle L below the diagonal, U on and above it.  piv[k] is the
 * row exchanged with row k at elimination step k (LAPACK-style interchange
 * sequence).  Returns 0 on success, or k+1 if the matrix is numerically
 * singular at elimination step k: a zero row, a NaN/Inf entry (reported as
 * 1), or a scaled pivot |a_pk| / rowmax_p <= n * DBL_EPSILON. */
int sl_lu_factor(int n, double *A, int *piv)
{
    int i, j, k, status = 0;
    double scale_stack[SL_LINALG_STACK_N];
    double *scale = scale_stack;
    double thresh;

    if (n <= 0) return 0;
    if (n > SL_LINALG_STACK_N) {
        scale = (double *)malloc(sizeof(double) * (size_t)n);
        if (!scale) return 1;
    }
    thresh = (double)n * DBL_EPSILON;

    for (i = 0; i < n; i++) {
        double smax = 0.0;
        for (j = 0; j < n; j++) {
            double v = fabs(A[i * n + j]);
            if (!(v <= DBL_MAX)) { status = 1; goto done; }  /* NaN or Inf */
            if (v > smax) smax = v;
        }
        if (smax == 0.0) { status = 1; goto done; }
        scale[i] = 1.0 / smax;
    }

    for (k = 0; k < n; k++) {
        int p = k;
        double pmax = fabs(A[k * n + k]) * scale[k];
        for (i = k + 1; i < n; i++) {
            double v = fabs(A[i * n + k]) * scale[i];
            if (v > pmax) { pmax = v; p = i; }
        }
        piv[k] = p;
        if (!(pmax > thresh)) { status = k + 1; goto done; }
        if (p != k) {
            double tmp;
            for (j = 0; j < n; j++) {
                tmp = A[k * n + j]; A[k * n + j] = A[p * n + j]; A[p * n + j] = tmp;
            }
            tmp = scale[k]; scale[k] = scale[p]; scale[p] = tmp;
        }
        {
            double pv = A[k * n + k];
            for (i = k + 1; i < n; i++) {
                double l = A[i * n + k] / pv;
                A[i * n + k] = l;
                if (l != 0.0)
                    for (j = k + 1; j < n; j++) A[i * n + j] -= l * A[k * n + j];
            }
        }
    }
done:
    if (scale != scale_stack) free(scale);
    return status;
}

/* sl_lu_factor and sl_lu_solve for n = 2 written out (a planar arm's mass matrix, solved at
 * every evaluation): the same operations, tests and result codes, a tenth of the instructions
 * of the loops over n. */
static int solve_2(double *A, double *b)
{
    double a0 = fabs(A[0]), a1 = fabs(A[1]), a2 = fabs(A[2]), a3 = fabs(A[3]);
    double s0, s1, l, tmp;
    const double thresh = 2.0 * DBL_EPSILON;
    if (!(a0 <= DBL_MAX && a1 <= DBL_MAX && a2 <= DBL_MAX && a3 <= DBL_MAX)) return 1;
    if ((a0 == 0.0 && a1 == 0.0) || (a2 == 0.0 && a3 == 0.0)) return 1;
    s0 = 1.0 / (a1 > a0 ? a1 : a0);
    s1 = 1.0 / (a3 > a2 ? a3 : a2);
    if (a2 * s1 > a0 * s0) {       /* interchange the rows */
        if (!(a2 * s1 > thresh)) return 1;
        tmp = A[0]; A[0] = A[2]; A[2] = tmp;
        tmp = A[1]; A[1] = A[3]; A[3] = tmp;
        tmp = b[0]; b[0] = b[1]; b[1] = tmp;
        s1 = s0;
    } else if (!(a0 * s0 > thresh)) {
        return 1;
    }
    l = A[2] / A[0];
    A[2] = l;
    if (l != 0.0) A[3] -= l * A[1];
    if (!(fabs(A[3]) * s1 > thresh)) return 2;
    b[1] -= l * b[0];
    b[1] = b[1] / A[3];
    b[0] = (b[0] - A[1] * b[1]) / A[0];
    return 0;
}

/* Solve A x = b in place (see model.h): A is overwritten by its LU factors,
 * b by the solution.  Returns 0, or the nonzero code of sl_lu_factor. */
int sl_solve_linear(int n, double *A, double *b)
{
    int piv_stack[SL_LINALG_STACK_N];
    int *piv = piv_stack;
    int status;
    if (n == 2) return solve_2(A, b);
    if (n <= 0) return 0;
    if (n > SL_LINALG_STACK_N) {
        piv = (int *)malloc(sizeof(int) * (size_t)n);
        if (!piv) return 1;
    }
    status = sl_lu_factor(n, A, piv);
    if (status == 0) sl_lu_solve(n, A, piv, b);
    if (piv != piv_stack) free(piv);
    return status;
}
