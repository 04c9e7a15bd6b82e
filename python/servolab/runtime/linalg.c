/* servolab runtime: dense linear solver for the generated code. */
#include <math.h>
#include <float.h>
#include <stdlib.h>
#include "model.h"

#ifndef SL_LINALG_STACK_N   /* systems up to this size need no heap memory */
#define SL_LINALG_STACK_N 64
#endif

/* Solve A x = b in place by LU decomposition with scaled partial pivoting
 * (rows are implicitly equilibrated by their largest absolute entry, so the
 * result and the singularity test do not depend on the units of each
 * equation).  A is n*n row-major and is overwritten by its (row-permuted) LU
 * factors; b is overwritten by the solution.
 * Returns 0 on success, or k+1 if the matrix is numerically singular at
 * elimination step k: a zero row, a NaN/Inf entry, or a scaled pivot
 * |a_pk| / rowmax_p <= n * DBL_EPSILON. */
int sl_solve_linear(int n, double *A, double *b)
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
        if (!(pmax > thresh)) { status = k + 1; goto done; }
        if (p != k) {
            double tmp;
            for (j = 0; j < n; j++) {
                tmp = A[k * n + j]; A[k * n + j] = A[p * n + j]; A[p * n + j] = tmp;
            }
            tmp = b[k]; b[k] = b[p]; b[p] = tmp;
            tmp = scale[k]; scale[k] = scale[p]; scale[p] = tmp;
        }
        {
            double piv = A[k * n + k];
            for (i = k + 1; i < n; i++) {
                double l = A[i * n + k] / piv;
                A[i * n + k] = l;
                if (l != 0.0) {
                    for (j = k + 1; j < n; j++) A[i * n + j] -= l * A[k * n + j];
                    b[i] -= l * b[k];
                }
            }
        }
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= A[i * n + j] * b[j];
        b[i] = s / A[i * n + i];
    }
done:
    if (scale != scale_stack) free(scale);
    return status;
}
