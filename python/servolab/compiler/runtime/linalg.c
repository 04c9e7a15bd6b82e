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

/* Solve A x = b with the factors from a successful sl_lu_factor; b is
 * overwritten by x.  LU and piv are not changed (any number of right-hand
 * sides). */
/* Solve A x = b in place (see model.h): A is overwritten by its LU factors,
 * b by the solution.  Returns 0, or the nonzero code of sl_lu_factor. */
int sl_solve_linear(int n, double *A, double *b)
{
    int piv_stack[SL_LINALG_STACK_N];
    int *piv = piv_stack;
    int status;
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
