/* forcedist's own dense LP solver (see _lp.c). */
#ifndef FORCEDIST_LP_H
#define FORCEDIST_LP_H

#include <stddef.h>

enum {
    LP_OPTIMAL = 0,
    LP_INFEASIBLE = 1,
    LP_UNBOUNDED = 2,
    LP_ITERATION_LIMIT = 3,
    LP_NUMERICAL = 4,
};

/* Workspace sizes (doubles, ints) of one solve of an (m, n) problem. */
void lp_workspace(int m, int n, size_t *doubles, size_t *ints);

/* Solve min c'x s.t. A[:me] x = b[:me], A[me:] x <= b[me:] (A dense, row-major (m, n)).
 * On LP_OPTIMAL x (n) is the vertex and y (m) the multipliers (c + A'y = 0, y >= 0 on the
 * inequality rows); on LP_INFEASIBLE y is a Farkas ray (A'y = 0, y >= 0 on the inequality
 * rows, b'y < 0); on LP_UNBOUNDED x is a ray (A[:me] x = 0, A[me:] x <= 0, c'x < 0).
 * `work` and `iwork` hold at least lp_workspace's counts.  Returns the status; *iterations
 * gets the pivots made.  `basis` (n + 1 ints, or NULL): on entry, when basis[0] >= 0, the
 * working set of an earlier optimum of the same structure to start from (used when it
 * is regular here: from its vertex when feasible, else after a dual phase to a feasible
 * vertex, else the cold start); on exit the optimum's working set,
 * or basis[0] = -1 when the status is not LP_OPTIMAL.  *warmed (when not NULL) says
 * whether the solve started from `basis`.  `pattern` (or NULL: every entry is read): the
 * entries of A that may be nonzero, as compressed rows (m + 1 row starts, then the
 * columns, increasing within each row); A is zero everywhere else. */
int lp_solve_dense(const double *A, const double *b, const double *c, int m, int n, int me,
                   double *x, double *y, int max_iterations, int *iterations, double *work,
                   int *iwork, int *basis, int *warmed, const int *pattern);

#endif
