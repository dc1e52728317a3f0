/* lu.c - dense LU factorisation with partial pivoting, for the Newton blocks and Rosenbrock23. */
#include <math.h>
#include "runtime.h"

/* Only a zero or non-finite pivot counts as singular: a threshold relative to the largest entry
 * would reject blocks whose equations have very different scales (pressures and flows).  A
 * numerically singular block then fails in Newton's damping instead, with a message. */
int lu_factor(double *a, size_t n, int *pivots) {
    for (size_t col = 0; col < n; col++) {
        size_t p = col;
        for (size_t row = col + 1; row < n; row++)
            if (fabs(a[row * n + col]) > fabs(a[p * n + col])) p = row;
        pivots[col] = (int)p;
        if (!isfinite(a[p * n + col]) || a[p * n + col] == 0) return MODEL_ERROR;
        if (p != col) {
            for (size_t k = 0; k < n; k++) {
                double t = a[col * n + k];
                a[col * n + k] = a[p * n + k];
                a[p * n + k] = t;
            }
        }
        for (size_t row = col + 1; row < n; row++) {
            double factor = a[row * n + col] / a[col * n + col];
            a[row * n + col] = factor;
            for (size_t k = col + 1; k < n; k++) a[row * n + k] -= factor * a[col * n + k];
        }
    }
    return MODEL_OK;
}

/* Each b[row] is accumulated in a local (b may alias lu for all the compiler knows, which would
 * otherwise store and reload it at every term); same operations in the same order. */
void lu_solve(const double *lu, size_t n, const int *pivots, double *b) {
    for (size_t row = 0; row < n; row++) { /* forward: L y = P b */
        size_t p = (size_t)pivots[row];
        double sum = b[p];
        b[p] = b[row];
        for (size_t k = 0; k < row; k++) sum -= lu[row * n + k] * b[k];
        b[row] = sum;
    }
    for (size_t row = n; row-- > 0;) { /* backward: U x = y */
        double sum = b[row];
        for (size_t k = row + 1; k < n; k++) sum -= lu[row * n + k] * b[k];
        b[row] = sum / lu[row * n + row];
    }
}
