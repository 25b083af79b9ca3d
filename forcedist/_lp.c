/*
 * forcedist's own LP solver: a dense primal active-set (simplex) method on the
 * inequality form, for the small LPs of force distribution.
 *
 *     minimise c'x  s.t.  A_E x = b_E,  A_I x <= b_I        (x free, n variables)
 *
 * The iterate is a vertex: a working set W of n + 1 rows, kept with the
 * explicit inverse of their matrix (updated by one rank-one product per
 * pivot, refactorised every REFACTOR_EVERY pivots, or every n + 1 where that is more: a
 * factorisation costs (n + 1)^3, a pivot (n + 1)^2).  The extra variable t is
 * an elastic one, the same for every inequality row (A_I x - t <= b_I, and
 * -t <= 0, the "t row"), so that a first vertex is at hand:
 *
 * - Start: the equality rows that are independent (complete pivoting on A_E),
 *   and "pseudo rows" (a coordinate held at its value) for the others, so W
 *   is square and regular; x solves it, t is the largest violation.
 * - Phase I minimises t.  It ends when the t row enters W (t = 0: feasible), or
 *   at an optimum with t > 0: the multipliers are then a Farkas ray of the
 *   problem (A'y = 0, y_I >= 0, b'y = -t < 0).
 * - Phase II minimises c'x with t held at 0 (the t row stays in W).  Its
 *   optimum's multipliers y (c + A'y = 0, y_I >= 0) are the LP's dual; no
 *   blocking row is an unbounded ray.
 * - Warm start: the working set of an earlier optimum of the same structure.  When
 *   its vertex is feasible here, phase II starts from it; when it is regular but
 *   outside some inequality rows (the data moved a little: the multipliers nearly
 *   dual feasible, the vertex a little out), a dual phase pivots the violated rows in
 *   until the vertex is feasible, then phase II finishes; a dual phase that fails
 *   or runs long falls back to the cold start.
 *
 * Each pivot: the multipliers (lambda = -W^-T g), the row to leave (a pseudo
 * row with any nonzero multiplier first, then the most negative inequality
 * multiplier; Bland's smallest index after BLAND_AFTER degenerate pivots in a
 * row, so it cannot cycle), the edge (a column of W^-1), the ratio test over
 * the inequality rows (Harris's two passes with a 1e-11 relaxation: the
 * largest pivot among the nearly blocking rows, none below 1e-9 of the edge's
 * largest entry; a row is never left violated by more than the relaxation), the
 * rank-one update.  A's rows are kept compressed (force distribution's rows have
 * three or four nonzeros), read through the pattern of the entries that may be nonzero
 * where the caller knows it (the compiled gather's: lp_gathered, LPLane).  The answer's
 * x and multipliers get one step of iterative refinement on W.
 *
 * Nothing here is trusted downstream: forcedist certifies the pair (primal,
 * dual, gap) or the ray as it does any back-end's.
 */
#include "_lp.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The dense loops (the inverse's updates and products) also built for AVX2, chosen when
 * the module loads (GCC's function multiversioning, x86-64 Linux): the same arithmetic
 * in wider registers, no fused multiply-adds (ISO C's default: no contraction), so the
 * same answers bitwise; measured 6 % off a warm six-contact LP (c). */
#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__) && !defined(__clang__)
#define WIDE __attribute__((target_clones("avx2", "default")))
#else
#define WIDE
#endif

#define BLAND_AFTER 40
#define REFACTOR_EVERY 64
#define PHASE_ONE_DONE 10

typedef struct {
    int m, n, me, nv;
    const double *b, *c;
    const int *rowptr, *col;
    const double *val;
    double *Winv, *M, *x, *lam, *u, *v, *d, *g, *rhs, *slack, *alpha, *rownorm, *irownorm;
    int *ws, *pos;
    double ftol, dtol, htol;
    const double *A;  /* dense (m, n), for the equality rows of a first working set */
    double *E;
    int *used, *done, *bcol;
    int refactor_every;
} lp_t;

void lp_workspace(int m, int n, size_t *doubles, size_t *ints) {
    const size_t nv = (size_t)n + 1, mm = (size_t)m, nn = (size_t)n;
    *doubles = 2 * nv * nv + 8 * nv + 4 * (mm + 1) + mm * nn + mm * nn;
    *ints = nv + 2 * (mm + 1) + mm * nn + nn + mm + 1 + nn;
}

/* Codes of W's rows: q < m a row of A, q == m the t row, q > m the pseudo row of
 * coordinate q - m - 1 (x_0..x_{n-1}, then t). */

static double row_dot(const lp_t *p, int q, const double *vec) {
    if (q < p->m) {
        double s = 0.0;
        for (int k = p->rowptr[q]; k < p->rowptr[q + 1]; k++) {
            s += p->val[k] * vec[p->col[k]];
        }
        if (q >= p->me) {
            s -= vec[p->n];
        }
        return s;
    }
    if (q == p->m) {
        return -vec[p->n];
    }
    return vec[q - p->m - 1];
}

/* out[q] = w_q' vec for every inequality row q (row_dot's sums in its order, in one
 * loop without a call per row: the dual phase's and the ratio test's step along an edge,
 * and the slacks). */
WIDE static void ineq_dots(const lp_t *p, const double *vec, double *out) {
    const int *rowptr = p->rowptr, *col = p->col;
    const double *val = p->val;
    const double t = vec[p->n];
    int k = rowptr[p->me];
    for (int q = p->me; q < p->m; q++) {
        const int k1 = rowptr[q + 1];
        double s = 0.0;
        for (; k < k1; k++) {
            s += val[k] * vec[col[k]];
        }
        out[q] = s - t;
    }
}

static void fill_row(const lp_t *p, int q, double *out) {
    memset(out, 0, (size_t)p->nv * sizeof(double));
    if (q < p->m) {
        for (int k = p->rowptr[q]; k < p->rowptr[q + 1]; k++) {
            out[p->col[k]] = p->val[k];
        }
        if (q >= p->me) {
            out[p->n] = -1.0;
        }
    } else if (q == p->m) {
        out[p->n] = -1.0;
    } else {
        out[q - p->m - 1] = 1.0;
    }
}

/* out = w_q' Winv */
WIDE static void row_winv(const lp_t *p, int q, double *out) {
    const int nv = p->nv, n = p->n;
    const double *W = p->Winv;
    if (q < p->m) {
        if (q >= p->me) {
            const double *wt = W + (size_t)n * nv;
            for (int j = 0; j < nv; j++) {
                out[j] = -wt[j];
            }
        } else {
            memset(out, 0, (size_t)nv * sizeof(double));
        }
        for (int k = p->rowptr[q]; k < p->rowptr[q + 1]; k++) {
            const double a = p->val[k];
            const double *wr = W + (size_t)p->col[k] * nv;
            for (int j = 0; j < nv; j++) {
                out[j] += a * wr[j];
            }
        }
    } else if (q == p->m) {
        const double *wt = W + (size_t)n * nv;
        for (int j = 0; j < nv; j++) {
            out[j] = -wt[j];
        }
    } else {
        memcpy(out, W + (size_t)(q - p->m - 1) * nv, (size_t)nv * sizeof(double));
    }
}

static double rhs_of(const lp_t *p, int q) {
    if (q < p->m) {
        return p->b[q];
    }
    if (q == p->m) {
        return 0.0;
    }
    return p->x[q - p->m - 1];
}

/* W = M^-1 ((nv, nv), row-major; M is left as it was) by Gauss-Jordan in place with
 * partial pivoting: W starts as M, each step scales its pivot row and clears its column
 * from the other rows, the column then holding the inverse's (nv^3 multiply-adds against
 * 1.5 nv^3 for M and an identity side by side); the row interchanges are undone on the
 * columns at the end.  -1 when M is singular. */
WIDE static int gj_invert(const double *M, double *W, int nv) {
    int small[256];
    int *piv = nv <= 256 ? small : malloc((size_t)nv * sizeof(int));
    if (piv == NULL) {
        return -1;
    }
    memcpy(W, M, (size_t)nv * nv * sizeof(double));
    int status = 0;
    for (int j = 0; j < nv; j++) {
        int best_i = j;
        double best = fabs(W[(size_t)j * nv + j]);
        for (int i = j + 1; i < nv; i++) {
            const double a = fabs(W[(size_t)i * nv + j]);
            if (a > best) {
                best = a;
                best_i = i;
            }
        }
        if (!(best > 1e-13)) {
            status = -1;
            break;
        }
        piv[j] = best_i;
        double *wj = W + (size_t)j * nv;
        if (best_i != j) {
            double *wp = W + (size_t)best_i * nv;
            for (int k = 0; k < nv; k++) {
                const double t = wp[k];
                wp[k] = wj[k];
                wj[k] = t;
            }
        }
        const double inv = 1.0 / wj[j];
        wj[j] = 1.0;
        for (int k = 0; k < nv; k++) {
            wj[k] *= inv;
        }
        for (int i = 0; i < nv; i++) {
            if (i == j) {
                continue;
            }
            double *wi = W + (size_t)i * nv;
            const double f = wi[j];
            if (f == 0.0) {
                continue;
            }
            wi[j] = 0.0;
            for (int k = 0; k < nv; k++) {
                wi[k] -= f * wj[k];
            }
        }
    }
    if (status == 0) {
        for (int j = nv - 1; j >= 0; j--) {  /* the interchanges, undone on the columns */
            const int p = piv[j];
            if (p != j) {
                for (int i = 0; i < nv; i++) {
                    double *wi = W + (size_t)i * nv;
                    const double t = wi[p];
                    wi[p] = wi[j];
                    wi[j] = t;
                }
            }
        }
    }
    if (piv != small) {
        free(piv);
    }
    return status;
}

/* Winv = W^-1 of the working set; -1 when W is singular. */
static int refactor(lp_t *p) {
    const int nv = p->nv;
    for (int r = 0; r < nv; r++) {
        fill_row(p, p->ws[r], p->M + (size_t)r * nv);
    }
    return gj_invert(p->M, p->Winv, nv);
}

/* Winv of a first working set: its first nb rows equality rows, the pivot column of the
 * r-th in bcol[r], the others pseudo rows (x_j held, t's last).  With B the pivot
 * columns, W^-1 is E_B^-1 on the equality rows' columns, -E_B^-1 E_j on pseudo row j's,
 * and the unit on the pseudo rows' own coordinates: one (nb, nb) inverse instead of
 * the (n + 1, n + 1) one.  -1 when E_B is singular. */
static int initial_inverse(lp_t *p, int nb, const int *bcol) {
    const int nv = p->nv, n = p->n;
    double *EB = p->M, *EBinv = p->E, *W = p->Winv;
    for (int r = 0; r < nb; r++) {
        const double *row = p->A + (size_t)p->ws[r] * n;
        for (int c = 0; c < nb; c++) {
            EB[(size_t)r * nb + c] = row[bcol[c]];
        }
    }
    if (gj_invert(EB, EBinv, nb) < 0) {
        return -1;
    }
    memset(W, 0, (size_t)nv * nv * sizeof(double));
    for (int k = nb; k < nv; k++) {
        const int j = p->ws[k] - p->m - 1;  /* pseudo row of coordinate j (n: t) */
        W[(size_t)j * nv + k] = 1.0;
        if (j == n) {
            continue;  /* t is in no equality row */
        }
        for (int i = 0; i < nb; i++) {
            double s = 0.0;
            for (int r = 0; r < nb; r++) {
                s += EBinv[(size_t)i * nb + r] * p->A[(size_t)p->ws[r] * n + j];
            }
            W[(size_t)bcol[i] * nv + k] = -s;
        }
    }
    for (int i = 0; i < nb; i++) {
        for (int r = 0; r < nb; r++) {
            W[(size_t)bcol[i] * nv + r] = EBinv[(size_t)i * nb + r];
        }
    }
    return 0;
}

/* x = W^-1 rhs with one step of refinement, then the slacks. */
WIDE static void recompute(lp_t *p) {
    const int nv = p->nv;
    const double *W = p->Winv;
    double *x = p->x, *r = p->rhs, *u = p->u;
    for (int k = 0; k < nv; k++) {
        r[k] = rhs_of(p, p->ws[k]);
    }
    for (int i = 0; i < nv; i++) {
        const double *wi = W + (size_t)i * nv;
        double s = 0.0;
        for (int k = 0; k < nv; k++) {
            s += wi[k] * r[k];
        }
        u[i] = s;
    }
    memcpy(x, u, (size_t)nv * sizeof(double));
    for (int k = 0; k < nv; k++) {
        r[k] -= row_dot(p, p->ws[k], x);
    }
    for (int i = 0; i < nv; i++) {
        const double *wi = W + (size_t)i * nv;
        double s = 0.0;
        for (int k = 0; k < nv; k++) {
            s += wi[k] * r[k];
        }
        x[i] += s;
    }
    ineq_dots(p, x, p->slack);
    for (int q = p->me; q < p->m; q++) {
        p->slack[q] = p->b[q] - p->slack[q];
    }
    p->slack[p->m] = x[p->n];
}

/* lam -= Winv' v (v's zero entries skipped: g is often a unit vector). */
WIDE static void sub_winv_t(const lp_t *p, const double *v, double *lam) {
    const int nv = p->nv;
    for (int i = 0; i < nv; i++) {
        const double vi = v[i];
        if (vi != 0.0) {
            const double *wi = p->Winv + (size_t)i * nv;
            for (int k = 0; k < nv; k++) {
                lam[k] -= vi * wi[k];
            }
        }
    }
}

/* lam = -W^-T g (refined when `refine`). */
static void multipliers(lp_t *p, int refine) {
    const int nv = p->nv;
    const double *g = p->g;
    double *lam = p->lam;
    memset(lam, 0, (size_t)nv * sizeof(double));
    sub_winv_t(p, g, lam);
    if (!refine) {
        return;
    }
    /* residual g + W' lam, then lam -= W^-T residual */
    double *res = p->u, *row = p->v;
    memcpy(res, g, (size_t)nv * sizeof(double));
    for (int k = 0; k < nv; k++) {
        if (lam[k] == 0.0) {
            continue;
        }
        fill_row(p, p->ws[k], row);
        for (int j = 0; j < nv; j++) {
            res[j] += lam[k] * row[j];
        }
    }
    sub_winv_t(p, res, lam);
}

/* Replace W's row r by row q (w_q' d != 0 along the edge taken). */
WIDE static void replace(lp_t *p, int r, int q) {
    const int nv = p->nv;
    double *W = p->Winv, *u = p->u, *v = p->v;
    row_winv(p, q, v);
    const double piv = v[r];
    for (int i = 0; i < nv; i++) {
        u[i] = W[(size_t)i * nv + r];
    }
    v[r] -= 1.0;
    for (int i = 0; i < nv; i++) {
        const double f = u[i] / piv;
        if (f != 0.0) {
            double *wi = W + (size_t)i * nv;
            for (int j = 0; j < nv; j++) {
                wi[j] -= f * v[j];
            }
        }
    }
    const int old = p->ws[r];
    if (old <= p->m) {
        p->pos[old] = -1;
    }
    p->ws[r] = q;
    if (q <= p->m) {
        p->pos[q] = r;
    }
}

static int run_phase(lp_t *p, int phase, int *iterations, int max_iterations) {
    const int nv = p->nv, n = p->n, m = p->m, me = p->me;
    double *x = p->x, *lam = p->lam, *d = p->d, *slack = p->slack, *alpha = p->alpha;
    int degenerate = 0, since = 0;
    for (;;) {
        if (*iterations >= max_iterations) {
            return LP_ITERATION_LIMIT;
        }
        multipliers(p, 0);
        const int bland = degenerate > BLAND_AFTER;
        /* pricing: a pseudo row with a nonzero multiplier, else the most negative */
        int r = -1, r_pseudo = 0;
        double best = 0.0;
        for (int k = 0; k < nv; k++) {
            const int q = p->ws[k];
            if (q < me || q == m) {
                continue;
            }
            const int pseudo = q > m;
            const double score = pseudo ? fabs(lam[k]) : -lam[k];
            if (!(score > p->dtol)) {
                continue;
            }
            if (bland) {
                if (r < 0 || q < p->ws[r]) {
                    r = k;
                }
            } else if ((pseudo && !r_pseudo) || (pseudo == r_pseudo && score > best)) {
                r = k;
                r_pseudo = pseudo;
                best = score;
            }
        }
        if (r < 0) {
            return LP_OPTIMAL;
        }
        /* the edge: off row r, into its feasible side */
        const double sign = (p->ws[r] > m && lam[r] > 0.0) ? 1.0 : -1.0;
        double dn = 0.0;
        for (int i = 0; i < nv; i++) {
            d[i] = sign * p->Winv[(size_t)i * nv + r];
            if (fabs(d[i]) > dn) {
                dn = fabs(d[i]);
            }
        }
        /* ratio test, pass 1: the relaxed step bound */
        const double ptol = 1e-9 * dn;
        double theta = INFINITY;
        ineq_dots(p, d, alpha);
        for (int q = me; q < m; q++) {
            const double a = alpha[q];
            if (p->pos[q] < 0 && a > ptol * p->rownorm[q]) {
                /* the relaxation counts from the row's own slack, so that a row the
                 * relaxation left violated is never violated by more than htol */
                const double s = slack[q] + (bland ? 0.0 : p->htol);
                const double th = s > 0.0 ? s / a : 0.0;
                if (th < theta) {
                    theta = th;
                }
            }
        }
        const int t_free = phase == 1 && p->pos[m] < 0;
        alpha[m] = -d[n];
        if (t_free && alpha[m] > ptol) {
            const double s = x[n] + (bland ? 0.0 : p->htol);
            const double th = s > 0.0 ? s / alpha[m] : 0.0;
            if (th < theta) {
                theta = th;
            }
        }
        if (theta == INFINITY) {
            return phase == 2 ? LP_UNBOUNDED : LP_NUMERICAL;
        }
        /* pass 2: among the rows blocking within theta, the largest pivot (Bland: the
         * smallest index); the t row first in phase I */
        int q_in = -1;
        double a_in = 0.0;
        if (t_free && alpha[m] > ptol) {
            const double s = x[n] > 0.0 ? x[n] : 0.0;
            if (s / alpha[m] <= theta) {
                q_in = m;
                a_in = alpha[m];
            }
        }
        if (q_in < 0) {
            for (int q = me; q < m; q++) {
                const double a = alpha[q];
                if (p->pos[q] >= 0 || !(a > ptol * p->rownorm[q])) {
                    continue;
                }
                const double s = slack[q] > 0.0 ? slack[q] : 0.0;
                if (s / a <= theta) {
                    if (bland ? q_in < 0 : a > a_in) {
                        q_in = q;
                        a_in = a;
                    }
                }
            }
        }
        if (q_in < 0) {
            return LP_NUMERICAL;
        }
        const double s_in = q_in == m ? x[n] : slack[q_in];
        const double step = s_in > 0.0 ? s_in / a_in : 0.0;
        for (int i = 0; i < nv; i++) {
            x[i] += step * d[i];
        }
        for (int q = me; q < m; q++) {
            slack[q] -= step * alpha[q];
        }
        if (q_in < m) {
            slack[q_in] = 0.0;
        }
        degenerate = step > 0.0 ? 0 : degenerate + 1;
        replace(p, r, q_in);
        ++*iterations;
        if (q_in == m) {
            x[n] = 0.0;
            recompute(p);
            return PHASE_ONE_DONE;
        }
        if (++since >= p->refactor_every) {
            since = 0;
            if (refactor(p) < 0) {
                return LP_NUMERICAL;
            }
            recompute(p);
        }
    }
}

/* The largest violation of an inequality row by x (after recompute). */
static double violation(const lp_t *p) {
    double worst = 0.0;
    for (int q = p->me; q < p->m; q++) {
        if (-p->slack[q] > worst) {
            worst = -p->slack[q];
        }
    }
    return worst;
}

/* The answer's multipliers into y (m): the rows of A in W; inequality rows >= 0. */
static void write_multipliers(const lp_t *p, double *y) {
    memset(y, 0, (size_t)p->m * sizeof(double));
    for (int k = 0; k < p->nv; k++) {
        const int q = p->ws[k];
        if (q < p->m) {
            const double l = p->lam[k];
            y[q] = (q >= p->me && l < 0.0) ? 0.0 : l;
        }
    }
}

static int finish(lp_t *p, double *x_out, double *y_out, int *iterations,
                  int max_iterations, int fresh);

/* Whether x (after recompute) satisfies every equality row within ftol. */
static int equalities_hold(const lp_t *p) {
    for (int i = 0; i < p->me; i++) {
        if (fabs(row_dot(p, i, p->x) - p->b[i]) > p->ftol) {
            return 0;
        }
    }
    return 1;
}

/* A working set kept from an earlier optimum (`basis`, n + 1 row codes) as the start:
 * 0 when it is singular, lacks the t row or leaves an equality row unsatisfied; 1 when
 * it leaves no inequality row violated (phase II can start from it); 2 when it is
 * otherwise fit but some inequality rows are violated (the dual phase first). */
static int warm(lp_t *p, const int *basis) {
    const int nv = p->nv, m = p->m;
    for (int q = 0; q <= m; q++) {
        p->pos[q] = -1;
    }
    for (int k = 0; k < nv; k++) {
        const int q = basis[k];
        if (q < 0 || q > m || p->pos[q] >= 0) {  /* pseudo rows are not kept */
            return 0;
        }
        p->ws[k] = q;
        p->pos[q] = k;
    }
    if (p->pos[m] < 0) {
        return 0;
    }
    memset(p->x, 0, (size_t)nv * sizeof(double));
    if (refactor(p) < 0) {
        return 0;
    }
    recompute(p);
    if (!equalities_hold(p)) {
        return 0;
    }
    return violation(p) <= p->ftol ? 1 : 2;
}

/* The inequality row outside W of the largest violation over its largest coefficient
 * (the first among equals), -1 when none is violated by more than ftol: the test made
 * without branches (whether a row is violated is data, which a branch mispredicts), by
 * the coefficients' inverses (a division a row was most of the scan's time). */
static int most_violated(const lp_t *p) {
    const double ftol = p->ftol;
    const double *slack = p->slack, *irownorm = p->irownorm;
    const int *pos = p->pos;
    int q = -1;
    double worst = 0.0;
    for (int i = p->me; i < p->m; i++) {
        const double s = -slack[i];
        const double viol = s * irownorm[i];
        const int take = (pos[i] < 0) & (s > ftol) & (viol > worst);
        worst = take ? viol : worst;
        q = take ? i : q;
    }
    return q;
}

/* The dual phase from a warm working set that some inequality rows violate: the
 * problem's data changed a little since the working set was optimal, so its
 * multipliers are nearly those of the new optimum (nearly dual feasible) while its
 * vertex is a little outside.  Each pivot takes the most violated row q into W
 * (violations over the rows' largest coefficients) and lets out the row r whose
 * multiplier first reaches zero as q's grows: with v = W^-T w_q, the multipliers go to
 * lam - tau v and q's to tau, so r is the inequality row with v_r > 0 of the smallest
 * max(lam_r, 0) / v_r (the largest v_r among ties; equality rows and the t row never
 * leave).  The vertex moves off row r onto row q, which it then satisfies.  It ends at
 * the first vertex that violates no row (LP_OPTIMAL: phase II then finishes from a
 * feasible start), or gives up (any other status: the caller starts cold) when no row
 * can leave (the problem may be infeasible, which the cold start proves with a ray) or
 * after 2 (n + 1) + 20 pivots (a dual phase that long is no warm start). */
static int run_dual(lp_t *p, int *iterations, int max_iterations) {
    const int nv = p->nv, n = p->n, m = p->m, me = p->me;
    double *lam = p->lam, *v = p->v, *d = p->d, *x = p->x;
    const int cap = *iterations + 2 * nv + 20;
    int since = 0, fresh = 1;
    memcpy(p->g, p->c, (size_t)n * sizeof(double));
    p->g[n] = 0.0;
    for (;;) {
        const int q = most_violated(p);
        if (q < 0) {
            if (fresh) {
                return LP_OPTIMAL;
            }
            recompute(p);  /* the slacks updated along the way, made fresh to confirm */
            fresh = 1;
            continue;
        }
        if (*iterations >= max_iterations || *iterations >= cap) {
            return LP_ITERATION_LIMIT;
        }
        multipliers(p, 0);
        row_winv(p, q, v);
        double vmax = 0.0;
        for (int k = 0; k < nv; k++) {
            if (fabs(v[k]) > vmax) {
                vmax = fabs(v[k]);
            }
        }
        const double ptol = 1e-9 * vmax;
        int r = -1;
        double best = INFINITY, v_r = 0.0;
        for (int k = 0; k < nv; k++) {
            const int w = p->ws[k];
            if (w < me || w >= m || !(v[k] > ptol)) {
                continue;
            }
            const double ratio = (lam[k] > 0.0 ? lam[k] : 0.0) / v[k];
            if (ratio < best || (ratio == best && v[k] > v_r)) {
                best = ratio;
                r = k;
                v_r = v[k];
            }
        }
        if (r < 0) {
            return LP_INFEASIBLE;
        }
        /* the step off row r onto row q: x += sigma d, d = -W^-1 e_r (w_q' d = -v_r) */
        const double sigma = -p->slack[q] / v_r;
        for (int i = 0; i < nv; i++) {
            const double di = -p->Winv[(size_t)i * nv + r];
            d[i] = di;
            x[i] += sigma * di;
        }
        ineq_dots(p, d, p->alpha);
        for (int i = me; i < m; i++) {
            p->slack[i] -= sigma * p->alpha[i];
        }
        p->slack[q] = 0.0;
        replace(p, r, q);
        ++*iterations;
        fresh = 0;
        if (++since >= p->refactor_every) {
            since = 0;
            if (refactor(p) < 0) {
                return LP_NUMERICAL;
            }
            recompute(p);
            fresh = 1;
        }
    }
}

/* One attempt from a first working set (equality rows and pseudo rows holding x at
 * 0, or at its current value when `keep_x`): phase I when needed, then phase II.  On
 * LP_OPTIMAL p->x and p->lam hold the vertex and its multipliers. */
static int attempt(lp_t *p, int keep_x, double *x_out, double *y_out, int *iterations,
                   int max_iterations) {
    const int n = p->n, m = p->m, me = p->me, nv = p->nv;
    /* the first working set: independent equality rows (complete pivoting), pseudo rows */
    memcpy(p->E, p->A, (size_t)me * n * sizeof(double));
    memset(p->used, 0, (size_t)n * sizeof(int));
    memset(p->done, 0, (size_t)(me > 0 ? me : 1) * sizeof(int));
    double emax = 0.0;
    for (size_t k = 0; k < (size_t)me * n; k++) {
        if (fabs(p->E[k]) > emax) {
            emax = fabs(p->E[k]);
        }
    }
    int nws = 0;
    for (int step = 0; step < me; step++) {
        int bi = -1, bj = -1;
        double best = 0.0;
        for (int i = 0; i < me; i++) {
            if (p->done[i]) {
                continue;
            }
            for (int j = 0; j < n; j++) {
                const double a = fabs(p->E[(size_t)i * n + j]);
                if (!p->used[j] && a > best) {
                    best = a;
                    bi = i;
                    bj = j;
                }
            }
        }
        if (bi < 0 || !(best > 1e-10 * emax)) {
            break;
        }
        p->done[bi] = 1;
        p->used[bj] = 1;
        p->bcol[nws] = bj;
        p->ws[nws++] = bi;
        const double *ei = p->E + (size_t)bi * n;
        for (int i = 0; i < me; i++) {
            if (p->done[i]) {
                continue;
            }
            double *ek = p->E + (size_t)i * n;
            const double f = ek[bj] / ei[bj];
            if (f != 0.0) {
                for (int j = 0; j < n; j++) {
                    ek[j] -= f * ei[j];
                }
            }
        }
    }
    const int nb = nws;
    for (int j = 0; j < n; j++) {
        if (!p->used[j]) {
            p->ws[nws++] = m + 1 + j;
        }
    }
    p->ws[nws++] = m + 1 + n;
    for (int q = 0; q <= m; q++) {
        p->pos[q] = -1;
    }
    for (int k = 0; k < nv; k++) {
        if (p->ws[k] <= m) {
            p->pos[p->ws[k]] = k;
        }
    }
    if (!keep_x) {
        memset(p->x, 0, (size_t)nv * sizeof(double));
    }
    if (initial_inverse(p, nb, p->bcol) < 0 && refactor(p) < 0) {
        return LP_NUMERICAL;
    }
    recompute(p);
    for (int i = 0; i < me; i++) {  /* dependent equality rows must hold */
        if (!p->done[i] && fabs(row_dot(p, i, p->x) - p->b[i]) > p->ftol) {
            memset(y_out, 0, (size_t)m * sizeof(double));  /* no ray */
            return LP_INFEASIBLE;
        }
    }
    double worst = 0.0;
    for (int q = me; q < m; q++) {
        if (-p->slack[q] > worst) {
            worst = -p->slack[q];
        }
    }
    int status;
    if (worst > p->ftol) {
        p->x[n] = worst;  /* the pseudo row of t holds it there */
        for (int q = me; q < m; q++) {
            p->slack[q] += worst;
        }
        p->slack[m] = worst;
        memset(p->g, 0, (size_t)nv * sizeof(double));
        p->g[n] = 1.0;
        status = run_phase(p, 1, iterations, max_iterations);
        if (status == LP_OPTIMAL) {
            if (p->x[n] > p->ftol) {  /* t > 0 at its minimum: the multipliers are a ray */
                multipliers(p, 1);
                write_multipliers(p, y_out);
                return LP_INFEASIBLE;
            }
            /* t = 0 without its row in W: swap the t row in for the row that carries it */
            row_winv(p, m, p->v);
            int r = -1;
            double best = 0.0;
            for (int k = 0; k < nv; k++) {
                if (p->ws[k] >= me && fabs(p->v[k]) > best) {
                    best = fabs(p->v[k]);
                    r = k;
                }
            }
            if (r < 0) {
                return LP_NUMERICAL;
            }
            replace(p, r, m);
            p->x[n] = 0.0;
            recompute(p);
        } else if (status != PHASE_ONE_DONE) {
            return status;
        }
    } else {
        /* feasible from the start: the t row takes the place of t's pseudo row */
        const int r = nv - 1;
        for (int i = 0; i < nv; i++) {
            p->Winv[(size_t)i * nv + r] = -p->Winv[(size_t)i * nv + r];
        }
        p->ws[r] = m;
        p->pos[m] = r;
        p->x[n] = 0.0;
        p->slack[m] = 0.0;
    }
    return finish(p, x_out, y_out, iterations, max_iterations, 0);
}

/* Phase II from a feasible working set (the t row in it, t = 0), and the check of its
 * optimum on fresh slacks (`fresh`: x and the slacks are fresh from a recompute on entry,
 * as the warm start leaves them, so that an optimum reached without a pivot is checked
 * on them as they are: the same numbers a recompute would give). */
static int finish(lp_t *p, double *x_out, double *y_out, int *iterations,
                  int max_iterations, int fresh) {
    const int n = p->n, m = p->m;
    memcpy(p->g, p->c, (size_t)n * sizeof(double));
    p->g[n] = 0.0;
    const int before = *iterations;
    const int status = run_phase(p, 2, iterations, max_iterations);
    if (status == LP_UNBOUNDED) {
        double dn = 0.0;
        for (int j = 0; j < n; j++) {
            if (fabs(p->d[j]) > dn) {
                dn = fabs(p->d[j]);
            }
        }
        for (int j = 0; j < n; j++) {
            x_out[j] = dn > 0.0 ? p->d[j] / dn : 0.0;
        }
        memset(y_out, 0, (size_t)m * sizeof(double));
        return LP_UNBOUNDED;
    }
    if (status != LP_OPTIMAL) {
        return status;
    }
    if (!(fresh && *iterations == before)) {
        recompute(p);
    }
    if (violation(p) > p->ftol) {
        /* the updated inverse drifted (an ill-conditioned working set): a fresh one */
        if (refactor(p) < 0) {
            return LP_NUMERICAL;
        }
        recompute(p);
        if (violation(p) > p->ftol) {
            return LP_NUMERICAL;
        }
    }
    return LP_OPTIMAL;
}

int lp_solve_dense(const double *A, const double *b, const double *c, int m, int n, int me,
                   double *x_out, double *y_out, int max_iterations, int *iterations,
                   double *work, int *iwork, int *basis, int *warmed, const int *pattern) {
    lp_t p;
    const int nv = n + 1;
    const size_t vv = (size_t)nv * nv;
    p.m = m;
    p.n = n;
    p.me = me;
    p.nv = nv;
    p.b = b;
    p.c = c;
    p.Winv = work;
    p.M = p.Winv + vv;
    p.x = p.M + vv;
    p.lam = p.x + nv;
    p.u = p.lam + nv;
    p.v = p.u + nv;
    p.d = p.v + nv;
    p.g = p.d + nv;
    p.rhs = p.g + nv;
    double *spare = p.rhs + nv;
    spare += nv;
    p.slack = spare;
    p.alpha = p.slack + m + 1;
    p.rownorm = p.alpha + m + 1;
    p.irownorm = p.rownorm + m + 1;
    double *val = p.irownorm + m + 1;
    double *E = val + (size_t)m * n;
    p.ws = iwork;
    p.pos = p.ws + nv;
    int *rowptr = p.pos + m + 1;
    int *col = rowptr + m + 1;
    int *used = col + (size_t)m * n;
    int *done = used + n;
    int *bcol = done + m + 1;
    *iterations = 0;
    if (max_iterations <= 0) {
        max_iterations = 20 * (m + nv) + 100;
    }

    /* A in compressed rows; the tolerances */
    double bmax = 0.0, cmax = 0.0;
    const int *pcol = pattern != NULL ? pattern + m + 1 : NULL;
    int nnz = 0;
    for (int q = 0; q < m; q++) {
        rowptr[q] = nnz;
        double rn = q >= me ? 1.0 : 0.0;
        /* the row's entries that may be nonzero (the pattern's, in column order), else all */
        const int k0 = pattern != NULL ? pattern[q] : 0;
        const int k1 = pattern != NULL ? pattern[q + 1] : n;
        for (int k = k0; k < k1; k++) {
            const int j = pcol != NULL ? pcol[k] : k;
            const double a = A[(size_t)q * n + j];
            if (!isfinite(a)) {
                return LP_NUMERICAL;
            }
            if (a != 0.0) {
                val[nnz] = a;
                col[nnz] = j;
                nnz++;
                if (fabs(a) > rn) {
                    rn = fabs(a);
                }
            }
        }
        p.rownorm[q] = rn;
        p.irownorm[q] = 1.0 / rn;
        if (!isfinite(b[q])) {
            return LP_NUMERICAL;
        }
        if (fabs(b[q]) > bmax) {
            bmax = fabs(b[q]);
        }
    }
    rowptr[m] = nnz;
    for (int j = 0; j < n; j++) {
        if (!isfinite(c[j])) {
            return LP_NUMERICAL;
        }
        if (fabs(c[j]) > cmax) {
            cmax = fabs(c[j]);
        }
    }
    p.rowptr = rowptr;
    p.col = col;
    p.val = val;
    p.ftol = 1e-9 * (1.0 + bmax);
    p.htol = 1e-11 * (1.0 + bmax);
    p.dtol = 1e-9 * (1.0 + cmax);

    p.A = A;
    p.E = E;
    p.used = used;
    p.done = done;
    p.bcol = bcol;
    /* (at 64 contacts, n + 1 = 194: one refactorisation a warm LP (c) instead of 1.7,
     * 2.5 -> 2.1 ms; at 32 the same time; the answers' objectives the same) */
    p.refactor_every = nv > REFACTOR_EVERY ? nv : REFACTOR_EVERY;
    int status = LP_NUMERICAL;
    int from_basis = basis != NULL && basis[0] >= 0 ? warm(&p, basis) : 0;
    if (from_basis == 2) {  /* regular but outside: the dual phase to a feasible vertex */
        from_basis = run_dual(&p, iterations, max_iterations) == LP_OPTIMAL &&
                     equalities_hold(&p);
    }
    if (warmed != NULL) {
        *warmed = from_basis;
    }
    if (from_basis) {
        status = finish(&p, x_out, y_out, iterations, max_iterations, 1);
    } else {
        status = attempt(&p, 0, x_out, y_out, iterations, max_iterations);
    }
    if (status == LP_NUMERICAL) {
        /* an ill-conditioned working set spoilt the updated inverse: once more from
         * the point reached, refactorising eight times as often */
        p.refactor_every = p.refactor_every / 8;
        status = attempt(&p, 1, x_out, y_out, iterations, max_iterations);
    }
    if (status != LP_OPTIMAL) {
        if (basis != NULL) {
            basis[0] = -1;
        }
        return status;
    }
    multipliers(&p, 1);
    memcpy(x_out, p.x, (size_t)n * sizeof(double));
    write_multipliers(&p, y_out);
    if (basis != NULL) {
        memcpy(basis, p.ws, (size_t)nv * sizeof(int));
    }
    return LP_OPTIMAL;
}
