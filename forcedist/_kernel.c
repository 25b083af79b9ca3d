/*
 * forcedist._kernel: the per-solve checks and parameters in compiled code.
 *
 * Six computations run on every solve, and on a few contacts numpy's per-call
 * cost (about a microsecond a call) is most of their time:
 *
 *   certify(A, b, c, P, x, y, zero, nonneg, soc)
 *       the optimality certificate of a primal-dual pair of the conic problem
 *       min 1/2 x'Px + c'x  s.t.  A x + s = b, s in K
 *       (forcedist.solvers.native.certify.certify_optimal), on dense A and P;
 *   verify(V, q, wrench, mus, kind, scale, directions, floor, limits)
 *       the equilibrium residual of equation (3), the friction, normal-limit
 *       and metric checks of one force set
 *       (forcedist.model.solution.verify), through the stance's verification
 *       matrix V (6 + 3n, 3n);
 *   friction_rows(out, directions, axes, normals, mus)
 *       the unit rows of equation (10) in world axes, a parameter of every
 *       polyhedral problem (forcedist.formulations.convex.StanceProblem);
 *   margin(V, q, wrench, Gpinv, mus, kind, scale, directions)
 *       the stability proof of a force set: balanced exactly, its smallest
 *       friction margin (forcedist.model.certificates.primal_proof);
 *   stance_values(G, w, a, b, moment_rows, length, wrench, force, ...)
 *       a stance's shared parameters in the problem's units (G, w, and the
 *       friction rows or the cone's coefficients), the same as
 *       StanceProblem.set_stance's numpy;
 *   gather(sources, sizes, plan, coef, targets)
 *       a compiled problem's parameter-to-data map, from the parameters' arrays
 *       into the back-end's data (forcedist.solvers.native.compiler).
 *
 * Beside them: lp_solve, forcedist's own simplex (_lp.c); the lanes, which run a
 * compiled problem's gather, its back-end and the certificate in one call (LPLane on
 * the simplex, DaqpLane on DAQP's C entry point daqp_quadprog, whose address and struct
 * layout the caller vouches for: forcedist.solvers.native.daqp_), daqp_batch (DAQP on a
 * batch), and Express, an express lane's first step (stance_values, a lane, check).
 *
 * Each computes what its numpy version computes, in the same order of
 * operations where it matters (the results agree to rounding; the tests hold
 * them to it), and all are pure functions of their arguments (a Gather keeps only the
 * plan it checked when it was made).  Arrays come
 * C-contiguous float64 (the callers' arrays are; int64 for plans and states),
 * anything else is a TypeError: read straight off a numpy array where the module is
 * built against numpy's headers (FD_NUMPY, setup.py; get_view below), through the buffer
 * protocol otherwise.  Nothing here keeps state of its own (lp_solve's warm start and
 * memo live in the caller's arrays).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>
#ifdef FD_THREADS
#include <pthread.h>
#endif

#include "_lp.h"

#ifdef FD_NUMPY
#define NPY_NO_DEPRECATED_API NPY_1_23_API_VERSION
#include <numpy/arrayobject.h>
#endif

/* A buffer of obj, as PyObject_GetBuffer gives it, with a shortcut for what the kernel
 * is handed on every solve: an exact numpy array of float64 or int64 values in native
 * order, aligned and C-contiguous (writable when asked) is read off the array itself,
 * without numpy's buffer export (its format string and cached info: about 0.1 us an
 * array, a dozen arrays a solve).  The view then holds no reference (view->obj NULL,
 * which PyBuffer_Release passes over): the caller's reference keeps the array alive
 * for the call, as it does for every argument.  Anything else goes through the
 * buffer protocol. */
static int get_view(PyObject *obj, Py_buffer *view, int flags) {
#ifdef FD_NUMPY
    if (PyArray_CheckExact(obj)) {
        PyArrayObject *a = (PyArrayObject *)obj;
        const int f = PyArray_FLAGS(a), t = PyArray_TYPE(a);
        if ((t == NPY_DOUBLE || t == NPY_INT64) && PyArray_ISNOTSWAPPED(a) &&
            (f & NPY_ARRAY_C_CONTIGUOUS) && (f & NPY_ARRAY_ALIGNED) &&
            (!(flags & PyBUF_WRITABLE) || (f & NPY_ARRAY_WRITEABLE))) {
            view->buf = PyArray_DATA(a);
            view->obj = NULL;
            view->len = (Py_ssize_t)PyArray_NBYTES(a);
            view->itemsize = 8;
            view->readonly = !(f & NPY_ARRAY_WRITEABLE);
            view->ndim = PyArray_NDIM(a);
            view->format = t == NPY_DOUBLE ? "d" : "q";
            view->shape = (Py_ssize_t *)PyArray_DIMS(a);
            view->strides = (Py_ssize_t *)PyArray_STRIDES(a);
            view->suboffsets = NULL;
            view->internal = NULL;
            return 0;
        }
    }
#endif
    return PyObject_GetBuffer(obj, view, flags);
}

/* Entries past this mean a diverged back-end (certify.HUGE). */
#define HUGE_ENTRY 1e100

typedef struct {
    Py_buffer view;
    int held;
} Buf;

static int get_doubles(PyObject *obj, Buf *buf, Py_ssize_t expected, const char *name) {
    buf->held = 0;
    if (get_view(obj, &buf->view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        return -1;
    }
    buf->held = 1;
    const char *fmt = buf->view.format;
    if (fmt == NULL || !(strcmp(fmt, "d") == 0 || strcmp(fmt, "<d") == 0 ||
                         strcmp(fmt, "=d") == 0)) {
        PyErr_Format(PyExc_TypeError, "%s must hold float64 values", name);
        return -1;
    }
    if (expected >= 0 && buf->view.len != expected * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s has %zd values, expected %zd", name,
                     buf->view.len / (Py_ssize_t)sizeof(double), expected);
        return -1;
    }
    return 0;
}

static void release(Buf *buf) {
    if (buf->held) {
        PyBuffer_Release(&buf->view);
        buf->held = 0;
    }
}

#define DATA(b_) ((const double *)(b_).view.buf)
#define COUNT(b_) ((b_).view.len / (Py_ssize_t)sizeof(double))

/* max |v_i| over v[0..n), NaN when one is NaN, 0 for n = 0. */
static double inf_norm(const double *v, Py_ssize_t n) {
    double worst = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double a = fabs(v[i]);
        if (a > worst) {
            worst = a;
        } else if (a != a) {
            return NAN;
        }
    }
    return worst;
}

/* Largest ||u|| - t over the second-order blocks (t, u) of v from row `start`
 * (0 when every block is inside; NaN propagates). */
static double soc_violation(const double *v, Py_ssize_t start, const Py_ssize_t *sizes,
                            Py_ssize_t count) {
    double worst = 0.0;
    Py_ssize_t row = start;
    for (Py_ssize_t k = 0; k < count; k++) {
        Py_ssize_t q = sizes[k];
        double t = v[row], norm;
        if (q == 3) {
            norm = hypot(v[row + 1], v[row + 2]);
        } else {
            double sum = 0.0;
            for (Py_ssize_t j = 1; j < q; j++) {
                sum += v[row + j] * v[row + j];
            }
            norm = sqrt(sum);
        }
        double excess = norm - t;
        if (excess > worst) {
            worst = excess;
        } else if (excess != excess) {
            return NAN;
        }
        row += q;
    }
    return worst;
}

static double nan_max(double a, double b) {
    if (a != a || b != b) {
        return NAN;
    }
    return a > b ? a : b;
}

/* The certificate (certify's) of (x, y) into out: primal, dual, gap, pobj, dobj; -1 (out
 * untouched) when x or y has an entry not finite or past HUGE_ENTRY.  work holds m + 2n
 * doubles; P is NULL for a linear objective.  pattern: NULL, or A's entries that may be
 * nonzero (dense_pattern's: m + 1 row starts, then their columns in order), the others
 * being zero: A x and A'y are then summed over those alone, in the same order (the same
 * numbers: x is finite, so the zeros left out add nothing; a six-contact LP (c) reads
 * 288 of its 1,254 entries). */
static int certify_core(const double *Ad, const double *bd, const double *cd, const double *Pd,
                        const double *xd, const double *yd, Py_ssize_t m, Py_ssize_t n,
                        Py_ssize_t zero, Py_ssize_t nonneg, const Py_ssize_t *sizes,
                        Py_ssize_t cones, double *work, double *out, const int *pattern) {
    const int quadratic = Pd != NULL;
    const double x_norm = inf_norm(xd, n), y_norm = inf_norm(yd, m);
    if (!(x_norm < HUGE_ENTRY && y_norm < HUGE_ENTRY)) {
        return -1;
    }
    double *s = work, *residual = work + m, *Px = work + m + n;
    /* s = b - A x; residual = A'y + c + P x */
    for (Py_ssize_t j = 0; j < n; j++) {
        residual[j] = 0.0;
    }
    if (pattern != NULL) {
        const int *col = pattern + m + 1;
        for (Py_ssize_t i = 0; i < m; i++) {
            const double *row = Ad + i * n;
            double dot = 0.0, yi = yd[i];
            for (int k = pattern[i]; k < pattern[i + 1]; k++) {
                const int j = col[k];
                dot += row[j] * xd[j];
                residual[j] += row[j] * yi;
            }
            s[i] = bd[i] - dot;
        }
    } else {
        for (Py_ssize_t i = 0; i < m; i++) {
            const double *row = Ad + i * n;
            double dot = 0.0, yi = yd[i];
            for (Py_ssize_t j = 0; j < n; j++) {
                dot += row[j] * xd[j];
                residual[j] += row[j] * yi;
            }
            s[i] = bd[i] - dot;
        }
    }
    double quad = 0.0;
    for (Py_ssize_t j = 0; j < n; j++) {
        residual[j] += cd[j];
    }
    if (quadratic) {
        for (Py_ssize_t i = 0; i < n; i++) {
            const double *row = Pd + i * n;
            double dot = 0.0;
            for (Py_ssize_t j = 0; j < n; j++) {
                dot += row[j] * xd[j];
            }
            Px[i] = dot;
            residual[i] += dot;
            quad += xd[i] * dot;
        }
    }
    const double b_norm = inf_norm(bd, m), c_norm = inf_norm(cd, n);
    const double zero_v = inf_norm(s, zero), r_norm = inf_norm(residual, n);
    double nonneg_v = 0.0, y_cone = 0.0;
    for (Py_ssize_t i = zero; i < zero + nonneg; i++) {
        if (-s[i] > nonneg_v || s[i] != s[i]) {
            nonneg_v = nan_max(nonneg_v, -s[i]);
        }
        if (-yd[i] > y_cone || yd[i] != yd[i]) {
            y_cone = nan_max(y_cone, -yd[i]);
        }
    }
    double worst = nan_max(zero_v, nonneg_v);
    if (cones) {
        worst = nan_max(worst, soc_violation(s, zero + nonneg, sizes, cones));
        y_cone = nan_max(y_cone, soc_violation(yd, zero + nonneg, sizes, cones));
    }
    const double primal = worst / (1.0 + b_norm);
    const double dual = nan_max(r_norm / (1.0 + c_norm), y_cone / (1.0 + y_norm));
    double linear = 0.0, by = 0.0;
    for (Py_ssize_t j = 0; j < n; j++) {
        linear += cd[j] * xd[j];
    }
    for (Py_ssize_t i = 0; i < m; i++) {
        by += bd[i] * yd[i];
    }
    const double pobj = 0.5 * quad + linear;
    const double dobj = -0.5 * quad - by;
    const double gap = fabs(pobj - dobj) / (1.0 + fabs(pobj));
    out[0] = primal;
    out[1] = dual;
    out[2] = gap;
    out[3] = pobj;
    out[4] = dobj;
    return 0;
}

/* The second-order cones' sizes from `osoc` (a tuple of ints) into a new array (*sizes,
 * for PyMem_Free), their count into *cones: -1 with an exception set when osoc is not a
 * tuple, a size is below 1, or zero + nonneg + the sizes is not m (y's rows). */
static int cone_sizes(PyObject *osoc, Py_ssize_t zero, Py_ssize_t nonneg, Py_ssize_t m,
                      Py_ssize_t **sizes, Py_ssize_t *cones) {
    if (!PyTuple_Check(osoc)) {
        PyErr_SetString(PyExc_TypeError, "soc must be a tuple of cone sizes");
        return -1;
    }
    *cones = PyTuple_GET_SIZE(osoc);
    *sizes = PyMem_Malloc(sizeof(Py_ssize_t) * (size_t)(*cones + 1));
    if (*sizes == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    Py_ssize_t total = zero + nonneg;
    for (Py_ssize_t k = 0; k < *cones; k++) {
        const Py_ssize_t q = PyLong_AsSsize_t(PyTuple_GET_ITEM(osoc, k));
        if (q == -1 && PyErr_Occurred()) {
            return -1;
        }
        if (q < 1) {
            PyErr_SetString(PyExc_ValueError, "a second-order cone has at least one row");
            return -1;
        }
        (*sizes)[k] = q;
        total += q;
    }
    if (zero < 0 || nonneg < 0 || total != m) {
        PyErr_Format(PyExc_ValueError, "the cone has %zd rows, y has %zd", total, m);
        return -1;
    }
    return 0;
}

/* certify's and certify_many's data for N instances of (m, n): A, b, c (and P unless
 * oP is None) as float64 buffers of N rows, the cones' sizes (cone_sizes) and a work
 * array of m + 2n + 1 doubles (PyMem_Free both): -1 with an exception set. */
/* What certify_inputs (and the x and y beside them) hold, released. */
static void certify_release(Buf *A, Buf *b, Buf *c, Buf *P, Buf *x, Buf *y,
                            Py_ssize_t *sizes, double *work) {
    PyMem_Free(sizes);
    PyMem_Free(work);
    release(A);
    release(b);
    release(c);
    release(P);
    release(x);
    release(y);
}

static int certify_inputs(PyObject *oA, PyObject *ob, PyObject *oc, PyObject *oP,
                          PyObject *osoc, Py_ssize_t N, Py_ssize_t m, Py_ssize_t n,
                          Py_ssize_t zero, Py_ssize_t nonneg, Buf *A, Buf *b, Buf *c, Buf *P,
                          Py_ssize_t **sizes, Py_ssize_t *cones, double **work) {
    if (get_doubles(oA, A, N * m * n, "A") < 0 || get_doubles(ob, b, N * m, "b") < 0 ||
        get_doubles(oc, c, N * n, "c") < 0) {
        return -1;
    }
    if (oP != Py_None && get_doubles(oP, P, N * n * n, "P") < 0) {
        return -1;
    }
    if (cone_sizes(osoc, zero, nonneg, m, sizes, cones) < 0) {
        return -1;
    }
    *work = PyMem_Malloc(sizeof(double) * (size_t)(m + 2 * n + 1));
    if (*work == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    return 0;
}

PyDoc_STRVAR(certify_doc,
"certify(A, b, c, P, x, y, zero, nonneg, soc) -> None or (primal, dual, gap, pobj, dobj)\n\n"
"The optimality certificate of (x, y) for min 1/2 x'Px + c'x s.t. A x + s = b, s in K,\n"
"K = {0}^zero x R+^nonneg x the second-order cones of sizes `soc` (a tuple of ints).\n"
"A is dense (m, n) C-ordered, P dense (n, n) or None.  Returns None when x or y has an\n"
"entry that is not finite or past 1e100 (a diverged back-end's); otherwise the relative\n"
"primal and dual violations, the relative gap and both objectives (without offset), as\n"
"forcedist.solvers.native.certify.certify_optimal defines them.");

static PyObject *certify(PyObject *self, PyObject *args) {
    PyObject *oA, *ob, *oc, *oP, *ox, *oy, *osoc;
    Py_ssize_t zero, nonneg;
    if (!PyArg_ParseTuple(args, "OOOOOOnnO", &oA, &ob, &oc, &oP, &ox, &oy, &zero, &nonneg,
                          &osoc)) {
        return NULL;
    }
    Buf A = {0}, b = {0}, c = {0}, P = {0}, x = {0}, y = {0};
    PyObject *result = NULL;
    double *work = NULL;
    Py_ssize_t *sizes = NULL;
    Py_ssize_t cones = 0;

    if (get_doubles(ox, &x, -1, "x") < 0 || get_doubles(oy, &y, -1, "y") < 0) {
        goto done;
    }
    const Py_ssize_t n = COUNT(x), m = COUNT(y);
    const int quadratic = oP != Py_None;
    if (certify_inputs(oA, ob, oc, oP, osoc, 1, m, n, zero, nonneg, &A, &b, &c, &P, &sizes,
                       &cones, &work) < 0) {
        goto done;
    }
    double out[5];
    if (certify_core(DATA(A), DATA(b), DATA(c), quadratic ? DATA(P) : NULL, DATA(x), DATA(y),
                     m, n, zero, nonneg, sizes, cones, work, out, NULL) < 0) {
        Py_INCREF(Py_None);
        result = Py_None;
        goto done;
    }
    result = Py_BuildValue("(ddddd)", out[0], out[1], out[2], out[3], out[4]);

done:
    certify_release(&A, &b, &c, &P, &x, &y, sizes, work);
    return result;
}

PyDoc_STRVAR(certify_many_doc,
"certify_many(A, b, c, P, x, y, zero, nonneg, soc, out) -> None\n\n"
"certify on N instances at once: A (N, m, n), b (N, m), c (N, n), P (N, n, n) or None,\n"
"x (N, n), y (N, m), all float64 C-ordered; writes out (N, 6): [1 when the certificate\n"
"was computed (0: an entry of x or y not finite or past 1e100, the rest of the row\n"
"then NaN), primal, dual, gap, pobj, dobj] per instance, as certify's.");

static PyObject *certify_many(PyObject *self, PyObject *args) {
    PyObject *oA, *ob, *oc, *oP, *ox, *oy, *osoc, *oout;
    Py_ssize_t zero, nonneg;
    if (!PyArg_ParseTuple(args, "OOOOOOnnOO", &oA, &ob, &oc, &oP, &ox, &oy, &zero, &nonneg,
                          &osoc, &oout)) {
        return NULL;
    }
    Buf A = {0}, b = {0}, c = {0}, P = {0}, x = {0}, y = {0}, out = {0};
    PyObject *result = NULL;
    double *work = NULL;
    Py_ssize_t *sizes = NULL, cones = 0;
    if (get_view(oout, &out.view,
                 PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
        goto done;
    }
    out.held = 1;
    if (out.view.format == NULL || strcmp(out.view.format, "d") != 0 || COUNT(out) % 6 != 0) {
        PyErr_SetString(PyExc_ValueError, "out must be float64 (N, 6)");
        goto done;
    }
    const Py_ssize_t N = COUNT(out) / 6;
    if (get_doubles(ox, &x, -1, "x") < 0 || get_doubles(oy, &y, -1, "y") < 0) {
        goto done;
    }
    if (N == 0 || COUNT(x) % N != 0 || COUNT(y) % N != 0) {
        PyErr_SetString(PyExc_ValueError, "x and y must have N rows (out's)");
        goto done;
    }
    const Py_ssize_t n = COUNT(x) / N, m = COUNT(y) / N;
    const int quadratic = oP != Py_None;
    if (certify_inputs(oA, ob, oc, oP, osoc, N, m, n, zero, nonneg, &A, &b, &c, &P, &sizes,
                       &cones, &work) < 0) {
        goto done;
    }
    {
        double *o = (double *)out.view.buf;
        const double *Ad = DATA(A), *bd = DATA(b), *cd = DATA(c), *xd = DATA(x), *yd = DATA(y);
        const double *Pd = quadratic ? DATA(P) : NULL;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < N; i++) {
            double *row = o + 6 * i;
            if (certify_core(Ad + i * m * n, bd + i * m, cd + i * n,
                             Pd != NULL ? Pd + i * n * n : NULL, xd + i * n, yd + i * m, m, n,
                             zero, nonneg, sizes, cones, work, row + 1, NULL) < 0) {
                row[0] = 0.0;
                for (int k = 1; k < 6; k++) {
                    row[k] = NAN;
                }
            } else {
                row[0] = 1.0;
            }
        }
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;

done:
    certify_release(&A, &b, &c, &P, &x, &y, sizes, work);
    release(&out);
    return result;
}

/* Neumaier's compensated sum of non-negative terms (verify's sum of force magnitudes,
 * which the numpy path takes with math.fsum: the two agree to an ulp or so). */
static double compensated_sum(const double *v, Py_ssize_t n) {
    double sum = 0.0, carry = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double t = sum + v[i];
        if (fabs(sum) >= fabs(v[i])) {
            carry += (sum - t) + v[i];
        } else {
            carry += (v[i] - t) + sum;
        }
        sum = t;
    }
    return sum + carry;
}

/* The arguments every check of a force set takes: q (3n,) for n >= 1 contacts, the
 * verification matrix V (6 + 3n, 3n), the wrench (6,) and mus (n,); -1 with an exception
 * set when one is off (the buffers held so far are released by the caller). */
static int force_set(PyObject *oV, PyObject *oq, PyObject *ow, PyObject *omu, Buf *V, Buf *q,
                     Buf *w, Buf *mu) {
    if (get_doubles(oq, q, -1, "q") < 0) {
        return -1;
    }
    const Py_ssize_t dof = COUNT(*q), n = dof / 3;
    if (dof % 3 != 0 || n == 0) {
        PyErr_SetString(PyExc_ValueError, "q must hold 3 values a contact, for one or more");
        return -1;
    }
    if (get_doubles(oV, V, (6 + dof) * dof, "V") < 0 || get_doubles(ow, w, 6, "wrench") < 0 ||
        get_doubles(omu, mu, n, "mus") < 0) {
        return -1;
    }
    return 0;
}

/* A friction model's kind (0 the pyramid, 1 the cone, 2 polyhedral with tangent
 * directions (k, 2), held in dir with k in facets); -1 with an exception set when off. */
static int friction_form(int kind, PyObject *odir, Buf *dir, Py_ssize_t *facets) {
    *facets = 0;
    if (kind == 2) {
        if (get_doubles(odir, dir, -1, "directions") < 0) {
            return -1;
        }
        *facets = COUNT(*dir) / 2;
        if (*facets < 3 || COUNT(*dir) != 2 * *facets) {
            PyErr_SetString(PyExc_ValueError, "directions must be (k, 2) with k >= 3");
            return -1;
        }
    } else if (kind != 0 && kind != 1) {
        PyErr_Format(PyExc_ValueError, "unknown friction kind %d", kind);
        return -1;
    }
    return 0;
}

/* V q - w on the first six rows of V (6 + 3n, 3n) in compensated arithmetic (Ogita, Rump
 * and Oishi's Dot2, the wrench's term included: a residual is a difference that
 * cancels), and the foot-frame components z (3n) = the other rows times q. */
static void residual_and_components(const double *V, const double *q, const double *w,
                                    Py_ssize_t dof, double res[6], double *z) {
    for (Py_ssize_t i = 0; i < 6; i++) {
        const double *row = V + i * dof;
        double sum = -w[i], carry = 0.0;
        for (Py_ssize_t j = 0; j < dof; j++) {
            const double p = row[j] * q[j], perr = fma(row[j], q[j], -p);
            const double t = sum + p, bb = t - sum;
            carry += ((sum - (t - bb)) + (p - bb)) + perr;
            sum = t;
        }
        res[i] = sum + carry;
    }
    for (Py_ssize_t i = 6; i < 6 + dof; i++) {
        const double *row = V + i * dof;
        double dot = 0.0;
        for (Py_ssize_t j = 0; j < dof; j++) {
            dot += row[j] * q[j];
        }
        z[i - 6] = dot;
    }
}

/* verify's quantities of one force set q (3n) (see verify's docstring). */
typedef struct {
    double force_res, moment_res, max_force, sum_force, ratio, min_normal, friction, limits;
    int loaded;
} Checks;

static void verify_core(const double *V, const double *q, const double *w, const double *mu,
                        Py_ssize_t dof, int kind, double scale, const double *dir,
                        Py_ssize_t facets, double floor_, const double *lim, double *work,
                        Checks *out) {
    const Py_ssize_t n = dof / 3;
    const int limited = lim != NULL;
    const double *Vd = V, *qd = q, *wd = w, *mud = mu;
    double *z = work, *mags = work + dof;
    double r[6];
    residual_and_components(Vd, qd, wd, dof, r, z);
    const double force_res = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const double moment_res = sqrt(r[3] * r[3] + r[4] * r[4] + r[5] * r[5]);
    double max_force = 0.0, ratio = -1.0, min_normal = INFINITY, fric = 0.0, limit = 0.0;
    int loaded = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double a = qd[3 * i], b = qd[3 * i + 1], c = qd[3 * i + 2];
        const double mag = sqrt(a * a + b * b + c * c);
        mags[i] = mag;
        if (mag > max_force) {
            max_force = mag;
        }
        const double zx = z[3 * i], zy = z[3 * i + 1], zn = z[3 * i + 2];
        if (zn > floor_) {
            const double rr = hypot(zx, zy) / zn;
            if (!loaded || rr > ratio) {
                ratio = rr;
            }
            loaded = 1;
        }
        if (zn < min_normal) {
            min_normal = zn;
        }
        double excess = 0.0;
        if (kind == 0) {
            const double ax = fabs(zx), ay = fabs(zy), mm = scale * mud[i];
            excess = ((ax >= ay ? ax : ay) - mm * zn);
            if (excess > 0.0) {
                excess /= sqrt(1.0 + mm * mm);
            }
        } else if (kind == 1) {
            const double t = hypot(zx, zy), mm = mud[i];
            if (t > mm * zn) {
                excess = (mm * t <= -zn) ? hypot(t, zn) : (t - mm * zn) / sqrt(1.0 + mm * mm);
            }
        } else {
            const double *u = dir, mm = scale * mud[i];
            double tangential = -INFINITY;
            for (Py_ssize_t j = 0; j < facets; j++) {
                const double d = zx * u[2 * j] + zy * u[2 * j + 1];
                if (d > tangential) {
                    tangential = d;
                }
            }
            excess = (tangential - mm * zn) / sqrt(1.0 + mm * mm);
        }
        if (excess > fric) {
            fric = excess;
        }
        if (limited) {
            const double over = zn - lim[i];
            if (over > limit) {
                limit = over;
            }
        }
    }
    const double sum_force = compensated_sum(mags, n);
    out->force_res = force_res;
    out->moment_res = moment_res;
    out->max_force = max_force;
    out->sum_force = sum_force;
    out->ratio = ratio;
    out->min_normal = min_normal;
    out->friction = fric;
    out->limits = limit;
    out->loaded = loaded;
}

/* verify's checks of q (3n = dof values) into k: the friction model's form (its
 * directions into dir), the limits (into lim, when not None), the workspace; 0, or -1
 * with an exception set (the caller releases dir and lim). */
static int checks_of(const double *V, const double *q, const double *w, const double *mu,
                     Py_ssize_t dof, int kind, double scale, PyObject *odir, double floor_,
                     PyObject *olim, Buf *dir, Buf *lim, Checks *k) {
    const Py_ssize_t n = dof / 3;
    Py_ssize_t facets = 0;
    if (friction_form(kind, odir, dir, &facets) < 0) {
        return -1;
    }
    const int limited = olim != Py_None;
    if (limited && get_doubles(olim, lim, n, "limits") < 0) {
        return -1;
    }
    double *work = PyMem_Malloc(sizeof(double) * (size_t)(dof + n));
    if (work == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    verify_core(V, q, w, mu, dof, kind, scale, kind == 2 ? DATA(*dir) : NULL, facets, floor_,
                limited ? DATA(*lim) : NULL, work, k);
    PyMem_Free(work);
    return 0;
}

PyDoc_STRVAR(verify_doc,
"verify(V, q, wrench, mus, kind, scale, directions, floor, limits)\n"
"    -> (force_res, moment_res, max_force, sum_force, ratio, min_normal, friction, limits)\n\n"
"One force set's checks (forcedist.model.solution.verify) for n contacts: V the stance's\n"
"verification matrix (6 + 3n, 3n), q the stacked forces (3n,), wrench the load wrench about\n"
"the centroid (6,), mus (n,).  kind 0: the inscribed four-sided pyramid; 1: the cone;\n"
"2: a polyhedral model with unit tangent directions (k, 2); scale mu'/mu.  floor is the\n"
"normal force below which a contact counts as unloaded; limits (n,) the normal-force\n"
"limits or None.  The residuals are absolute norms (N and N m); ratio is None when no\n"
"contact is loaded.");

static PyObject *verify(PyObject *self, PyObject *args) {
    PyObject *oV, *oq, *ow, *omu, *odir, *olim;
    int kind;
    double scale, floor_;
    if (!PyArg_ParseTuple(args, "OOOOidOdO", &oV, &oq, &ow, &omu, &kind, &scale, &odir,
                          &floor_, &olim)) {
        return NULL;
    }
    Buf V = {0}, q = {0}, w = {0}, mu = {0}, dir = {0}, lim = {0};
    PyObject *result = NULL;
    if (force_set(oV, oq, ow, omu, &V, &q, &w, &mu) < 0) {
        goto done;
    }
    Checks k;
    if (checks_of(DATA(V), DATA(q), DATA(w), DATA(mu), COUNT(q), kind, scale, odir, floor_,
                  olim, &dir, &lim, &k) < 0) {
        goto done;
    }
    const double force_res = k.force_res, moment_res = k.moment_res, max_force = k.max_force;
    const double sum_force = k.sum_force, ratio = k.ratio, min_normal = k.min_normal;
    const double fric = k.friction, limit = k.limits;
    const int loaded = k.loaded;
    PyObject *oratio = loaded ? PyFloat_FromDouble(ratio) : (Py_INCREF(Py_None), Py_None);
    if (oratio == NULL) {
        goto done;
    }
    result = Py_BuildValue("(ddddNddd)", force_res, moment_res, max_force, sum_force, oratio,
                           min_normal, fric, limit);

done:
    release(&V);
    release(&q);
    release(&w);
    release(&mu);
    release(&dir);
    release(&lim);
    return result;
}


/* verify's dict keys, interned once at import: the violations' three, the metrics' six */
static const char *const check_names[9] = {
    "friction", "normal_limits", "linear_constraints", "max_force", "sum_force",
    "max_friction_ratio", "min_normal_force", "force_residual", "moment_residual"};
static PyObject *check_keys[9];

/* A dict of count floats under keys, in order; at index `special` the object `obj`
   (its reference stolen) instead of a float.  NULL on error (obj released). */
static PyObject *float_dict(PyObject *const *keys, const double *values, int count,
                            int special, PyObject *obj) {
    PyObject *d = PyDict_New();
    if (d == NULL) {
        Py_XDECREF(obj);
        return NULL;
    }
    for (int i = 0; i < count; i++) {
        PyObject *v = i == special ? obj : PyFloat_FromDouble(values[i]);
        if (v == NULL || PyDict_SetItem(d, keys[i], v) < 0) {
            Py_XDECREF(v);
            if (i < special) {
                Py_XDECREF(obj);
            }
            Py_DECREF(d);
            return NULL;
        }
        Py_DECREF(v);
    }
    return d;
}

PyDoc_STRVAR(check_doc,
"check(V, x, start, unit, forces, wrench, mus, kind, scale, directions, floor, limits,\n"
"      load, size, residual_tol, force_tol) -> (verified, violations, metrics)\n\n"
"A solver's answer made forces and verified in one call: forces (3n,) = unit *\n"
"x[start:start + 3n], or with forces None x[start:] read in place as the forces (unit\n"
"unused), then verify's checks of them (its arguments V, wrench, mus, kind, scale,\n"
"directions, floor and limits), judged as forcedist.model.solution.verify judges\n"
"them for a stance without linear constraints: the residuals over load (N) and load *\n"
"max(size, 1e-12) (N m), verified when both are within residual_tol and the friction and\n"
"limit violations within force_tol * load.  Returns the verdict and verify's two dicts.");

static PyObject *check_impl(PyObject *oV, PyObject *ox, Py_ssize_t start, double unit,
                            PyObject *oforces, PyObject *ow, PyObject *omu, int kind,
                            double scale, PyObject *odir, double floor_, PyObject *olim,
                            double load, double size, double residual_tol, double force_tol);

static PyObject *check(PyObject *self, PyObject *args) {
    PyObject *oV, *ox, *oforces, *ow, *omu, *odir, *olim;
    Py_ssize_t start;
    int kind;
    double unit, scale, floor_, load, size, residual_tol, force_tol;
    if (!PyArg_ParseTuple(args, "OOndOOOidOdOdddd", &oV, &ox, &start, &unit, &oforces, &ow,
                          &omu, &kind, &scale, &odir, &floor_, &olim, &load, &size,
                          &residual_tol, &force_tol)) {
        return NULL;
    }
    return check_impl(oV, ox, start, unit, oforces, ow, omu, kind, scale, odir, floor_, olim,
                      load, size, residual_tol, force_tol);
}

/* check on its arguments as C values (also Express's last step). */
static PyObject *check_impl(PyObject *oV, PyObject *ox, Py_ssize_t start, double unit,
                            PyObject *oforces, PyObject *ow, PyObject *omu, int kind,
                            double scale, PyObject *odir, double floor_, PyObject *olim,
                            double load, double size, double residual_tol, double force_tol) {
    Buf V = {0}, x = {0}, w = {0}, mu = {0}, dir = {0}, lim = {0};
    Py_buffer forces;
    int forces_held = 0;
    PyObject *result = NULL;
    if (get_doubles(ox, &x, -1, "x") < 0) {
        goto done;
    }
    if (start < 0 || start > COUNT(x)) {
        PyErr_SetString(PyExc_ValueError, "start is out of x's range");
        goto done;
    }
    Py_ssize_t dof;
    if (oforces == Py_None) {  /* x[start:] are the forces themselves */
        dof = COUNT(x) - start;
    } else {
        if (get_view(oforces, &forces, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                     PyBUF_WRITABLE) < 0) {
            goto done;
        }
        forces_held = 1;
        dof = forces.len / (Py_ssize_t)sizeof(double);
        if (forces.format == NULL || strcmp(forces.format, "d") != 0) {
            PyErr_SetString(PyExc_ValueError, "forces must be float64");
            goto done;
        }
    }
    const Py_ssize_t n = dof / 3;
    if (dof % 3 != 0 || n == 0) {
        PyErr_SetString(PyExc_ValueError, "the forces must be 3 values a contact");
        goto done;
    }
    if (start < 0 || start + dof > COUNT(x)) {
        PyErr_SetString(PyExc_ValueError, "x[start:start + 3n] is out of range");
        goto done;
    }
    if (get_doubles(oV, &V, (6 + dof) * dof, "V") < 0 || get_doubles(ow, &w, 6, "wrench") < 0 ||
        get_doubles(omu, &mu, n, "mus") < 0) {
        goto done;
    }
    const double *xd = DATA(x) + start;
    const double *q = xd;
    if (forces_held) {
        double *out = forces.buf;
        for (Py_ssize_t j = 0; j < dof; j++) {
            out[j] = xd[j] * unit;
        }
        q = out;
    }
    Checks k;
    if (checks_of(DATA(V), q, DATA(w), DATA(mu), dof, kind, scale, odir, floor_, olim, &dir,
                  &lim, &k) < 0) {
        goto done;
    }
    const double force_res = k.force_res / load;
    const double moment_res = k.moment_res / (load * (size > 1e-12 ? size : 1e-12));
    double worst = k.friction;  /* Python's max(friction, limits, 0.0): NaN only first */
    if (k.limits > worst) {
        worst = k.limits;
    }
    if (0.0 > worst) {
        worst = 0.0;
    }
    const int ok = force_res <= residual_tol && moment_res <= residual_tol &&
                   worst <= force_tol * load;
    PyObject *ratio = k.loaded ? PyFloat_FromDouble(k.ratio) : (Py_INCREF(Py_None), Py_None);
    if (ratio == NULL) {
        goto done;
    }
    {
        const double viol[3] = {k.friction, k.limits, 0.0};
        const double met[6] = {k.max_force, k.sum_force, 0.0, k.min_normal, force_res,
                               moment_res};
        PyObject *dv = float_dict(check_keys, viol, 3, -1, NULL);
        if (dv == NULL) {
            Py_DECREF(ratio);
            goto done;
        }
        PyObject *dm = float_dict(check_keys + 3, met, 6, 2, ratio);  /* ratio stolen */
        if (dm == NULL) {
            Py_DECREF(dv);
            goto done;
        }
        result = Py_BuildValue("(NNN)", PyBool_FromLong(ok), dv, dm);
    }

done:
    if (forces_held) {
        PyBuffer_Release(&forces);
    }
    release(&V);
    release(&x);
    release(&w);
    release(&mu);
    release(&dir);
    release(&lim);
    return result;
}

/* The rows of friction_rows into o (n k, 3); with `scaled`, m_i = scale * mus_i. */
static void write_rows(double *o, const double *u, Py_ssize_t k, const double *R,
                       const double *nn, const double *m, Py_ssize_t n, double scale,
                       int scaled) {
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *x = R + 9 * i, *y = R + 9 * i + 3, *normal = nn + 3 * i;
        const double mi = scaled ? scale * m[i] : m[i], root = sqrt(1.0 + mi * mi);
        for (Py_ssize_t j = 0; j < k; j++) {
            const double u0 = u[2 * j], u1 = u[2 * j + 1];
            for (int a = 0; a < 3; a++) {
                const double t = u0 * x[a] + u1 * y[a];
                *o++ = (t - mi * normal[a]) / root;
            }
        }
    }
}

PyDoc_STRVAR(friction_rows_doc,
"friction_rows(out, directions, axes, normals, mus)\n\n"
"The unit friction rows of equation (10) in world axes, written into out (n k, 3):\n"
"row j of contact i is (u_j0 x_i + u_j1 y_i - m_i n_i) / sqrt(1 + m_i^2), with the\n"
"facets' tangent directions u (k, 2), the foot axes x_i, y_i (rows 0 and 1 of axes (n, 3, 3)),\n"
"the unit normals n_i (n, 3) and the polyhedral coefficients m_i = mu_i' (n,).");

static PyObject *friction_rows(PyObject *self, PyObject *args) {
    PyObject *oout, *odir, *oaxes, *onorm, *omu;
    if (!PyArg_ParseTuple(args, "OOOOO", &oout, &odir, &oaxes, &onorm, &omu)) {
        return NULL;
    }
    Buf dir = {0}, axes = {0}, normals = {0}, mu = {0};
    Py_buffer out;
    int out_held = 0;
    PyObject *result = NULL;
    if (get_doubles(omu, &mu, -1, "mus") < 0 || get_doubles(odir, &dir, -1, "directions") < 0) {
        goto done;
    }
    const Py_ssize_t n = COUNT(mu), k = COUNT(dir) / 2;
    if (COUNT(dir) != 2 * k || get_doubles(oaxes, &axes, 9 * n, "axes") < 0 ||
        get_doubles(onorm, &normals, 3 * n, "normals") < 0) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_ValueError, "directions must be (k, 2)");
        }
        goto done;
    }
    if (get_view(oout, &out, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
        goto done;
    }
    out_held = 1;
    if (out.format == NULL || strcmp(out.format, "d") != 0 ||
        out.len != 3 * n * k * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "out must be float64 with %zd values", 3 * n * k);
        goto done;
    }
    write_rows((double *)out.buf, DATA(dir), k, DATA(axes), DATA(normals), DATA(mu), n, 1.0, 0);
    Py_INCREF(Py_None);
    result = Py_None;

done:
    if (out_held) {
        PyBuffer_Release(&out);
    }
    release(&dir);
    release(&axes);
    release(&normals);
    release(&mu);
    return result;
}

PyDoc_STRVAR(margin_doc,
"margin(V, q, wrench, Gpinv, mus, kind, scale, directions) -> (margin, force_res, moment_res)\n\n"
"The stability proof of one force set (forcedist.model.certificates.primal_proof): q\n"
"(3n,) balanced as q' = q + G+ (w - G q) with G+ the stance's grasp pseudo-inverse Gpinv\n"
"(3n, 6) and G q the first six rows of V (6 + 3n, 3n), then the smallest friction margin\n"
"(N) of q' over the contacts (kind 0 or 2: the polyhedral models' distance inside the side\n"
"planes, mu' = scale mu; 1: the cone's distance inside its surface) and the absolute norms\n"
"of q''s force and moment residuals.");

static PyObject *margin_impl(PyObject *oV, PyObject *oq, PyObject *ow, PyObject *oG,
                             PyObject *omu, int kind, double scale, PyObject *odir);

static PyObject *margin(PyObject *self, PyObject *args) {
    PyObject *oV, *oq, *ow, *oG, *omu, *odir;
    int kind;
    double scale;
    if (!PyArg_ParseTuple(args, "OOOOOidO", &oV, &oq, &ow, &oG, &omu, &kind, &scale, &odir)) {
        return NULL;
    }
    return margin_impl(oV, oq, ow, oG, omu, kind, scale, odir);
}

/* margin on its arguments as C values (also a verdict's answer in Express). */
static PyObject *margin_impl(PyObject *oV, PyObject *oq, PyObject *ow, PyObject *oG,
                             PyObject *omu, int kind, double scale, PyObject *odir) {
    Buf V = {0}, q = {0}, w = {0}, G = {0}, mu = {0}, dir = {0};
    PyObject *result = NULL;
    double *work = NULL;
    if (force_set(oV, oq, ow, omu, &V, &q, &w, &mu) < 0) {
        goto done;
    }
    const Py_ssize_t dof = COUNT(q), n = dof / 3;
    if (get_doubles(oG, &G, dof * 6, "Gpinv") < 0) {
        goto done;
    }
    Py_ssize_t facets = 0;
    if (friction_form(kind, odir, &dir, &facets) < 0) {
        goto done;
    }
    work = PyMem_Malloc(sizeof(double) * (size_t)(2 * dof));
    if (work == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    const double *Vd = DATA(V), *qd = DATA(q), *wd = DATA(w), *Gd = DATA(G), *mud = DATA(mu);
    double *balanced = work, *v = work + dof;  /* v: the balanced set's components */
    double r[6];
    for (int i = 0; i < 6; i++) {
        const double *row = Vd + i * dof;
        double dot = 0.0;
        for (Py_ssize_t j = 0; j < dof; j++) {
            dot += row[j] * qd[j];
        }
        r[i] = wd[i] - dot;
    }
    for (Py_ssize_t j = 0; j < dof; j++) {
        const double *row = Gd + j * 6;
        double dot = 0.0;
        for (int i = 0; i < 6; i++) {
            dot += row[i] * r[i];
        }
        balanced[j] = qd[j] + dot;
    }
    double res[6];
    residual_and_components(Vd, balanced, wd, dof, res, v);
    double worst = INFINITY;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double zx = v[3 * i], zy = v[3 * i + 1], zn = v[3 * i + 2];
        double m;
        if (kind == 1) {
            const double mm = mud[i];
            m = (mm * zn - hypot(zx, zy)) / sqrt(1.0 + mm * mm);
        } else {
            const double mm = scale * mud[i];
            double tangential;
            if (kind == 0) {
                tangential = zx;
                if (zy > tangential) tangential = zy;
                if (-zx > tangential) tangential = -zx;
                if (-zy > tangential) tangential = -zy;
            } else {
                const double *u = DATA(dir);
                tangential = -INFINITY;
                for (Py_ssize_t j = 0; j < facets; j++) {
                    const double d = u[2 * j] * zx + u[2 * j + 1] * zy;
                    if (d > tangential) {
                        tangential = d;
                    }
                }
            }
            m = (mm * zn - tangential) / sqrt(1.0 + mm * mm);
        }
        if (m < worst || m != m) {
            worst = m;
        }
    }
    result = Py_BuildValue("(ddd)", worst,
                           sqrt(res[0] * res[0] + res[1] * res[1] + res[2] * res[2]),
                           sqrt(res[3] * res[3] + res[4] * res[4] + res[5] * res[5]));

done:
    PyMem_Free(work);
    release(&V);
    release(&q);
    release(&w);
    release(&G);
    release(&mu);
    release(&dir);
    return result;
}

PyDoc_STRVAR(gather_doc,
"gather(sources, sizes, plan, coef, targets) -> None\n\n"
"A compiled problem's parameter-to-data map applied from the parameters' own arrays\n"
"(forcedist.solvers.native.compiler.NativeProblem.data_of): for every row k of plan\n"
"(K, 4) int64, targets[plan[k, 2]][plan[k, 3]] = coef[k] * sources[plan[k, 0]][plan[k, 1]].\n"
"sources and targets are tuples of float64 arrays (targets writable), sources[i] of\n"
"sizes[i] (int64) values; a wrong size or an index out of range is a ValueError, before\n"
"anything is written.");

#define MAX_ARRAYS 32

/* A buffer of 64-bit integers (numpy's int64 is "l" or "q"). */
static int is_int64(const Py_buffer *b) {
    const char *f = b->format;
    return f != NULL && b->itemsize == 8 &&
           (strcmp(f, "q") == 0 || strcmp(f, "l") == 0 || strcmp(f, "<q") == 0 ||
            strcmp(f, "<l") == 0 || strcmp(f, "=q") == 0 || strcmp(f, "=l") == 0);
}

/* The sources' and targets' buffers of a gather: float64, C-contiguous, targets
 * writable.  Returns the count held (all on success; the caller releases them). */
static int gather_buffers(PyObject *osources, PyObject *otargets, Buf *src, Buf *dst,
                          Py_ssize_t *got_s, Py_ssize_t *got_t) {
    const Py_ssize_t ns = PyTuple_GET_SIZE(osources), nt = PyTuple_GET_SIZE(otargets);
    for (*got_s = 0; *got_s < ns; (*got_s)++) {
        if (get_doubles(PyTuple_GET_ITEM(osources, *got_s), &src[*got_s], -1, "a source") < 0) {
            release(&src[*got_s]);  /* held when only its format was wrong */
            return -1;
        }
    }
    for (*got_t = 0; *got_t < nt; (*got_t)++) {
        Buf *t = &dst[*got_t];
        t->held = 0;
        if (get_view(PyTuple_GET_ITEM(otargets, *got_t), &t->view,
                     PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
            return -1;
        }
        t->held = 1;
        if (t->view.format == NULL || strcmp(t->view.format, "d") != 0) {
            PyErr_SetString(PyExc_TypeError, "a target must hold float64 values");
            release(t);
            return -1;
        }
    }
    return 0;
}

/* A plan's rows against the sources' and targets' counts: -1 (a ValueError set) when a
 * row is out of range. */
static int check_plan(const long long *P, Py_ssize_t K, Py_ssize_t ns, const long long *src_n,
                      Py_ssize_t nt, const long long *dst_n) {
    for (Py_ssize_t k = 0; k < K; k++) {
        const long long *row = P + 4 * k;
        if (row[0] < 0 || row[0] >= ns || row[2] < 0 || row[2] >= nt || row[1] < 0 ||
            row[1] >= src_n[row[0]] || row[3] < 0 || row[3] >= dst_n[row[2]]) {
            PyErr_Format(PyExc_ValueError, "plan row %zd is out of range", k);
            return -1;
        }
    }
    return 0;
}

static void scatter(const long long *P, const double *c, Py_ssize_t K, const Buf *src,
                    Buf *dst) {
    for (Py_ssize_t k = 0; k < K; k++) {
        const long long *row = P + 4 * k;
        ((double *)dst[row[2]].view.buf)[row[3]] = c[k] * DATA(src[row[0]])[row[1]];
    }
}

static PyObject *gather(PyObject *self, PyObject *args) {
    PyObject *osources, *osizes, *oplan, *ocoef, *otargets;
    if (!PyArg_ParseTuple(args, "O!OOOO!", &PyTuple_Type, &osources, &osizes, &oplan, &ocoef,
                          &PyTuple_Type, &otargets)) {
        return NULL;
    }
    const Py_ssize_t ns = PyTuple_GET_SIZE(osources), nt = PyTuple_GET_SIZE(otargets);
    if (ns > MAX_ARRAYS || nt > MAX_ARRAYS) {
        PyErr_Format(PyExc_ValueError, "at most %d sources and targets", MAX_ARRAYS);
        return NULL;
    }
    Buf src[MAX_ARRAYS], dst[MAX_ARRAYS], coef = {0};
    Py_buffer plan, sizes;
    int plan_held = 0, sizes_held = 0;
    Py_ssize_t got_s = 0, got_t = 0;
    PyObject *result = NULL;
    long long dst_n[MAX_ARRAYS];
    if (gather_buffers(osources, otargets, src, dst, &got_s, &got_t) < 0) {
        goto done;
    }
    if (get_doubles(ocoef, &coef, -1, "coef") < 0) {
        goto done;
    }
    if (get_view(osizes, &sizes, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        goto done;
    }
    sizes_held = 1;
    if (!is_int64(&sizes) || sizes.len != ns * 8) {
        PyErr_SetString(PyExc_TypeError, "sizes must be int64, one per source");
        goto done;
    }
    for (Py_ssize_t i = 0; i < ns; i++) {
        if (COUNT(src[i]) != ((const long long *)sizes.buf)[i]) {
            PyErr_Format(PyExc_ValueError, "source %zd has %zd values, expected %lld", i,
                         COUNT(src[i]), ((const long long *)sizes.buf)[i]);
            goto done;
        }
    }
    if (get_view(oplan, &plan, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        goto done;
    }
    plan_held = 1;
    if (!is_int64(&plan)) {
        PyErr_SetString(PyExc_TypeError, "plan must hold int64 values");
        goto done;
    }
    const Py_ssize_t K = COUNT(coef);
    if (plan.len != 4 * K * 8) {
        PyErr_SetString(PyExc_ValueError, "plan must be (K, 4) for K coefficients");
        goto done;
    }
    for (Py_ssize_t j = 0; j < nt; j++) {
        dst_n[j] = COUNT(dst[j]);
    }
    if (check_plan(plan.buf, K, ns, sizes.buf, nt, dst_n) < 0) {
        goto done;
    }
    scatter(plan.buf, DATA(coef), K, src, dst);
    Py_INCREF(Py_None);
    result = Py_None;

done:
    if (plan_held) {
        PyBuffer_Release(&plan);
    }
    if (sizes_held) {
        PyBuffer_Release(&sizes);
    }
    release(&coef);
    for (Py_ssize_t i = 0; i < got_s; i++) {
        release(&src[i]);
    }
    for (Py_ssize_t i = 0; i < got_t; i++) {
        release(&dst[i]);
    }
    return result;
}

/* ----- Gather: a plan checked once ------------------------------------------------ */

/* The plan is kept as runs of one (source, target) pair, the rows sorted by that pair,
 * so that the scatter's loop reads two index arrays and the coefficients in order; a plan
 * that writes a target entry twice is refused (its order would then matter). */
typedef struct {
    PyObject_HEAD
    Py_ssize_t ns, nt, K, runs;
    long long src_n[MAX_ARRAYS], dst_n[MAX_ARRAYS];
    Py_ssize_t *run_start;  /* runs + 1 */
    int *run_src, *run_dst; /* runs */
    Py_ssize_t *from, *to;  /* K */
    double *coef;           /* K */
} GatherObject;

static void Gather_dealloc(GatherObject *self) {
    PyMem_Free(self->run_start);
    PyMem_Free(self->run_src);
    PyMem_Free(self->run_dst);
    PyMem_Free(self->from);
    PyMem_Free(self->to);
    PyMem_Free(self->coef);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* The plan's rows by (source, target) pair, in runs (counting sort, stable). */
static int Gather_runs(GatherObject *self, const long long *P, const double *coef) {
    const Py_ssize_t K = self->K, pairs = self->ns * self->nt;
    Py_ssize_t *count = PyMem_Calloc((size_t)pairs + 1, sizeof(Py_ssize_t));
    self->from = PyMem_Malloc((size_t)(K + 1) * sizeof(Py_ssize_t));
    self->to = PyMem_Malloc((size_t)(K + 1) * sizeof(Py_ssize_t));
    self->coef = PyMem_Malloc((size_t)(K + 1) * sizeof(double));
    self->run_start = PyMem_Malloc((size_t)(pairs + 1) * sizeof(Py_ssize_t));
    self->run_src = PyMem_Malloc((size_t)(pairs + 1) * sizeof(int));
    self->run_dst = PyMem_Malloc((size_t)(pairs + 1) * sizeof(int));
    if (count == NULL || self->from == NULL || self->to == NULL || self->coef == NULL ||
        self->run_start == NULL || self->run_src == NULL || self->run_dst == NULL) {
        PyMem_Free(count);
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t k = 0; k < K; k++) {
        count[P[4 * k] * self->nt + P[4 * k + 2] + 1]++;
    }
    for (Py_ssize_t p = 0; p < pairs; p++) {
        count[p + 1] += count[p];
    }
    self->runs = 0;
    for (Py_ssize_t p = 0; p < pairs; p++) {
        if (count[p + 1] > count[p]) {
            self->run_start[self->runs] = count[p];
            self->run_src[self->runs] = (int)(p / self->nt);
            self->run_dst[self->runs] = (int)(p % self->nt);
            self->runs++;
        }
    }
    self->run_start[self->runs] = K;
    for (Py_ssize_t k = 0; k < K; k++) {
        const Py_ssize_t at = count[P[4 * k] * self->nt + P[4 * k + 2]]++;
        self->from[at] = (Py_ssize_t)P[4 * k + 1];
        self->to[at] = (Py_ssize_t)P[4 * k + 3];
        self->coef[at] = coef[k];
    }
    PyMem_Free(count);
    return 0;
}

/* n int64 counts from a sequence of ints into out (at most MAX_ARRAYS). */
static Py_ssize_t counts_of(PyObject *seq, long long *out, const char *name) {
    PyObject *fast = PySequence_Fast(seq, name);
    if (fast == NULL) {
        return -1;
    }
    const Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
    if (n > MAX_ARRAYS) {
        PyErr_Format(PyExc_ValueError, "at most %d sources and targets", MAX_ARRAYS);
        Py_DECREF(fast);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyLong_AsLongLong(PySequence_Fast_GET_ITEM(fast, i));
        if (out[i] == -1 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
        if (out[i] < 0) {
            PyErr_Format(PyExc_ValueError, "%s must be counts >= 0", name);
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return n;
}

static PyObject *Gather_new(PyTypeObject *type, PyObject *args, PyObject *kwds) {
    PyObject *osizes, *oplan, *ocoef, *otargets;
    static char *kwlist[] = {"sizes", "plan", "coef", "target_sizes", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOOO", kwlist, &osizes, &oplan, &ocoef,
                                     &otargets)) {
        return NULL;
    }
    GatherObject *self = (GatherObject *)type->tp_alloc(type, 0);
    if (self == NULL) {
        return NULL;
    }
    Buf coef = {0};
    Py_buffer plan;
    int plan_held = 0;
    if ((self->ns = counts_of(osizes, self->src_n, "sizes")) < 0 ||
        (self->nt = counts_of(otargets, self->dst_n, "target_sizes")) < 0) {
        goto fail;
    }
    if (get_doubles(ocoef, &coef, -1, "coef") < 0) {
        goto fail;
    }
    if (get_view(oplan, &plan, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        goto fail;
    }
    plan_held = 1;
    self->K = COUNT(coef);
    if (!is_int64(&plan) || plan.len != 4 * self->K * 8) {
        PyErr_SetString(PyExc_ValueError, "plan must be int64 (K, 4) for K coefficients");
        goto fail;
    }
    if (check_plan(plan.buf, self->K, self->ns, self->src_n, self->nt, self->dst_n) < 0) {
        goto fail;
    }
    {
        Py_ssize_t total = 0, offsets[MAX_ARRAYS];
        for (Py_ssize_t j = 0; j < self->nt; j++) {
            offsets[j] = total;
            total += (Py_ssize_t)self->dst_n[j];
        }
        char *seen = PyMem_Calloc((size_t)total + 1, 1);
        if (seen == NULL) {
            PyErr_NoMemory();
            goto fail;
        }
        const long long *P = plan.buf;
        for (Py_ssize_t k = 0; k < self->K; k++) {
            const Py_ssize_t at = offsets[P[4 * k + 2]] + (Py_ssize_t)P[4 * k + 3];
            if (seen[at]) {
                PyMem_Free(seen);
                PyErr_Format(PyExc_ValueError, "plan row %zd writes a target entry again", k);
                goto fail;
            }
            seen[at] = 1;
        }
        PyMem_Free(seen);
    }
    if (Gather_runs(self, plan.buf, DATA(coef)) < 0) {
        goto fail;
    }
    PyBuffer_Release(&plan);
    release(&coef);
    return (PyObject *)self;

fail:
    if (plan_held) {
        PyBuffer_Release(&plan);
    }
    release(&coef);
    Py_DECREF(self);
    return NULL;
}

/* The plan on one instance: the sources' values from row src_row of each source (rows of
 * src_n[i] values), written into row dst_row of each target (rows of dst_n[j]). */
static void gather_run(const GatherObject *g, const Buf *src, Py_ssize_t src_row, Buf *dst,
                       Py_ssize_t dst_row) {
    const Py_ssize_t *fi = g->from, *ti = g->to;
    const double *c = g->coef;
    for (Py_ssize_t r = 0; r < g->runs; r++) {
        const int si = g->run_src[r], tj = g->run_dst[r];
        const double *from = DATA(src[si]) + src_row * (Py_ssize_t)g->src_n[si];
        double *to = (double *)dst[tj].view.buf + dst_row * (Py_ssize_t)g->dst_n[tj];
        for (Py_ssize_t k = g->run_start[r]; k < g->run_start[r + 1]; k++) {
            to[ti[k]] = c[k] * from[fi[k]];
        }
    }
}

/* A Gather's call or many's arguments (sources, targets) checked and their buffers taken
 * (*got_s, *got_t of them, for gather_release): -1 with an exception set. */
static int gather_arguments(const GatherObject *self, PyObject *args, Buf *src, Buf *dst,
                            Py_ssize_t *got_s, Py_ssize_t *got_t) {
    PyObject *osources, *otargets;
    *got_s = *got_t = 0;
    if (!PyArg_ParseTuple(args, "O!O!", &PyTuple_Type, &osources, &PyTuple_Type, &otargets)) {
        return -1;
    }
    if (PyTuple_GET_SIZE(osources) != self->ns || PyTuple_GET_SIZE(otargets) != self->nt) {
        PyErr_Format(PyExc_ValueError, "this gather takes %zd sources and %zd targets",
                     self->ns, self->nt);
        return -1;
    }
    return gather_buffers(osources, otargets, src, dst, got_s, got_t);
}

static void gather_release(Buf *src, Py_ssize_t got_s, Buf *dst, Py_ssize_t got_t) {
    for (Py_ssize_t i = 0; i < got_s; i++) {
        release(&src[i]);
    }
    for (Py_ssize_t i = 0; i < got_t; i++) {
        release(&dst[i]);
    }
}

/* Whether every target holds one instance of the gather's (dst_n[j] values): -1 with a
 * ValueError naming the first that does not. */
static int targets_sized(const GatherObject *g, const Buf *dst) {
    for (Py_ssize_t j = 0; j < g->nt; j++) {
        if (COUNT(dst[j]) != g->dst_n[j]) {
            PyErr_Format(PyExc_ValueError, "target %zd has %zd values, expected %lld", j,
                         COUNT(dst[j]), g->dst_n[j]);
            return -1;
        }
    }
    return 0;
}

static PyObject *Gather_call(GatherObject *self, PyObject *args, PyObject *kwds) {
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "a Gather takes (sources, targets)");
        return NULL;
    }
    Buf src[MAX_ARRAYS], dst[MAX_ARRAYS];
    Py_ssize_t got_s = 0, got_t = 0;
    PyObject *result = NULL;
    if (gather_arguments(self, args, src, dst, &got_s, &got_t) < 0) {
        goto done;
    }
    for (Py_ssize_t i = 0; i < self->ns; i++) {
        if (COUNT(src[i]) != self->src_n[i]) {
            PyErr_Format(PyExc_ValueError, "source %zd has %zd values, expected %lld", i,
                         COUNT(src[i]), self->src_n[i]);
            goto done;
        }
    }
    if (targets_sized(self, dst) < 0) {
        goto done;
    }
    gather_run(self, src, 0, dst, 0);
    Py_INCREF(Py_None);
    result = Py_None;

done:
    gather_release(src, got_s, dst, got_t);
    return result;
}

/* g.many(sources, targets): the plan on N stacked instances.  Source i holds N rows of
 * src_n[i] values and target j N rows of dst_n[j] (C order); row k of each target is
 * written from row k of the sources, only at the plan's entries (the others untouched). */
static PyObject *Gather_many(GatherObject *self, PyObject *args) {
    Buf src[MAX_ARRAYS], dst[MAX_ARRAYS];
    Py_ssize_t got_s = 0, got_t = 0, count = -1;
    PyObject *result = NULL;
    if (gather_arguments(self, args, src, dst, &got_s, &got_t) < 0) {
        goto done;
    }
    /* the instance count: the same from every array with entries per instance */
    for (Py_ssize_t i = 0; i < self->ns + self->nt; i++) {
        const int is_src = i < self->ns;
        const Py_ssize_t at = is_src ? i : i - self->ns;
        const long long per = is_src ? self->src_n[at] : self->dst_n[at];
        const Py_ssize_t have = is_src ? COUNT(src[at]) : COUNT(dst[at]);
        if (per == 0 ? have != 0 : (have % per != 0 || (count >= 0 && have / per != count))) {
            PyErr_Format(PyExc_ValueError, "%s %zd has %zd values: not N rows of %lld with "
                         "the others' N", is_src ? "source" : "target", at, have, per);
            goto done;
        }
        if (per > 0 && count < 0) {
            count = have / (Py_ssize_t)per;
        }
    }
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t row = 0; row < count; row++) {
        gather_run(self, src, row, dst, row);
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;

done:
    gather_release(src, got_s, dst, got_t);
    return result;
}

static PyMethodDef Gather_methods[] = {
    {"many", (PyCFunction)Gather_many, METH_VARARGS,
     "many(sources, targets): the plan on N stacked instances: source i (N, its size),\n"
     "target j (N, its size), C-ordered; instance k's targets from its sources, only at\n"
     "the plan's entries (the others are left as they are)."},
    {NULL, NULL, 0, NULL},
};

PyDoc_STRVAR(Gather_doc,
"Gather(sizes, plan, coef, target_sizes)\n\n"
"gather's plan checked once: sizes (the sources' counts) and target_sizes (the targets')\n"
"are sequences of ints, plan (K, 4) int64 and coef (K,) float64 are copied.  Called as\n"
"g(sources, targets) it does what gather(sources, sizes, plan, coef, targets) does, each\n"
"call checking only the arrays' counts against the sizes given here.");

static PyTypeObject GatherType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "forcedist._kernel.Gather",
    .tp_basicsize = sizeof(GatherObject),
    .tp_dealloc = (destructor)Gather_dealloc,
    .tp_call = (ternaryfunc)Gather_call,
    .tp_methods = Gather_methods,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = Gather_doc,
    .tp_new = Gather_new,
};

PyDoc_STRVAR(stance_values_doc,
"stance_values(G, w, a, b, moment_rows, length, wrench, force, directions, axes, normals,\n"
"              mus, scale) -> None\n\n"
"A stance's shared parameter values in the problem's units\n"
"(forcedist.formulations.convex.StanceProblem.set_stance), written into the given arrays:\n"
"G (3, 3n) = moment_rows / length; w (6,) = the wrench's force over force and its moment\n"
"over force * length; with directions (k, 2), a (n k, 3) = friction_rows of m_i = scale\n"
"mus_i (b None); without (None: the cone), a (n, 3) = mus_i n_i and b (n,) =\n"
"sqrt(1 + mus_i^2).  The same operations as the numpy path, in the same order.");

static int get_out(PyObject *obj, Py_buffer *view, Py_ssize_t count, const char *name) {
    if (get_view(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
        return -1;
    }
    if (view->format == NULL || strcmp(view->format, "d") != 0 ||
        view->len != count * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s must be float64 with %zd values", name, count);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static PyObject *stance_values_impl(PyObject *oG, PyObject *ow, PyObject *oa, PyObject *ob,
                                    PyObject *omr, double length, PyObject *owr, double force,
                                    PyObject *odir, PyObject *oaxes, PyObject *onorm,
                                    PyObject *omu, double scale);

static PyObject *stance_values(PyObject *self, PyObject *args) {
    PyObject *oG, *ow, *oa, *ob, *omr, *owr, *odir, *oaxes, *onorm, *omu;
    double length, force, scale;
    if (!PyArg_ParseTuple(args, "OOOOOdOdOOOOd", &oG, &ow, &oa, &ob, &omr, &length, &owr,
                          &force, &odir, &oaxes, &onorm, &omu, &scale)) {
        return NULL;
    }
    return stance_values_impl(oG, ow, oa, ob, omr, length, owr, force, odir, oaxes, onorm,
                              omu, scale);
}

/* stance_values on its arguments as C values (also Express's first step). */
static PyObject *stance_values_impl(PyObject *oG, PyObject *ow, PyObject *oa, PyObject *ob,
                                    PyObject *omr, double length, PyObject *owr, double force,
                                    PyObject *odir, PyObject *oaxes, PyObject *onorm,
                                    PyObject *omu, double scale) {
    Buf mr = {0}, wr = {0}, dir = {0}, axes = {0}, normals = {0}, mu = {0};
    Py_buffer G, w, a, b;
    int held = 0;  /* how many of G, w, a, b are held */
    PyObject *result = NULL;
    const int cone = odir == Py_None;
    if (get_doubles(omu, &mu, -1, "mus") < 0) {
        goto done;
    }
    const Py_ssize_t n = COUNT(mu);
    Py_ssize_t k = 0;
    if (!cone) {
        if (get_doubles(odir, &dir, -1, "directions") < 0) {
            goto done;
        }
        k = COUNT(dir) / 2;
        if (COUNT(dir) != 2 * k) {
            PyErr_SetString(PyExc_ValueError, "directions must be (k, 2)");
            goto done;
        }
    } else if (ob == Py_None) {
        PyErr_SetString(PyExc_ValueError, "the cone's values need b");
        goto done;
    }
    if (get_doubles(omr, &mr, 9 * n, "moment_rows") < 0 ||
        get_doubles(owr, &wr, 6, "wrench") < 0 || get_doubles(oaxes, &axes, 9 * n, "axes") < 0 ||
        get_doubles(onorm, &normals, 3 * n, "normals") < 0) {
        goto done;
    }
    if (get_out(oG, &G, 9 * n, "G") < 0) {
        goto done;
    }
    held = 1;
    if (get_out(ow, &w, 6, "w") < 0) {
        goto done;
    }
    held = 2;
    if (get_out(oa, &a, cone ? 3 * n : 3 * n * k, "a") < 0) {
        goto done;
    }
    held = 3;
    if (cone) {
        if (get_out(ob, &b, n, "b") < 0) {
            goto done;
        }
        held = 4;
    }
    double *g = (double *)G.buf;
    const double *m = DATA(mr);
    for (Py_ssize_t i = 0; i < 9 * n; i++) {
        g[i] = m[i] / length;
    }
    const double *v = DATA(wr), fl = force * length;
    double *wo = (double *)w.buf;
    wo[0] = v[0] / force;
    wo[1] = v[1] / force;
    wo[2] = v[2] / force;
    wo[3] = v[3] / fl;
    wo[4] = v[4] / fl;
    wo[5] = v[5] / fl;
    const double *mus = DATA(mu), *nn = DATA(normals);
    if (cone) {
        double *ao = (double *)a.buf, *bo = (double *)b.buf;
        for (Py_ssize_t i = 0; i < n; i++) {
            for (int c = 0; c < 3; c++) {
                ao[3 * i + c] = mus[i] * nn[3 * i + c];
            }
            bo[i] = sqrt(1.0 + mus[i] * mus[i]);
        }
    } else {
        write_rows((double *)a.buf, DATA(dir), k, DATA(axes), nn, mus, n, scale, 1);
    }
    Py_INCREF(Py_None);
    result = Py_None;

done:
    if (held >= 1) {
        PyBuffer_Release(&G);
    }
    if (held >= 2) {
        PyBuffer_Release(&w);
    }
    if (held >= 3) {
        PyBuffer_Release(&a);
    }
    if (held >= 4) {
        PyBuffer_Release(&b);
    }
    release(&mr);
    release(&wr);
    release(&dir);
    release(&axes);
    release(&normals);
    release(&mu);
    return result;
}

/* A kept working set (int64 (n + 2,): n + 1 row codes, then the misses in a row) as the
 * solver's ints, a code out of range as -1 (no start); and the solver's back into it. */
static void basis_in(const long long *kept, int *ibasis, Py_ssize_t n, Py_ssize_t m) {
    for (Py_ssize_t k = 0; k <= n; k++) {
        ibasis[k] = (kept[k] >= 0 && kept[k] <= m) ? (int)kept[k] : -1;
    }
}

static void basis_out(long long *kept, const int *ibasis, Py_ssize_t n, long long misses) {
    for (Py_ssize_t k = 0; k <= n; k++) {
        kept[k] = ibasis[0] < 0 ? -1 : ibasis[k];
    }
    kept[n + 1] = misses;
}

/* The entries of a gather's dense target (m, n) that may be nonzero: those the gather
 * writes and those nonzero now (the rest stay zero), as lp_solve_dense's pattern (m + 1
 * row starts, then the columns in order); NULL when out of memory (every entry is then
 * read).  PyMem_RawFree it. */
static int *dense_pattern(const GatherObject *g, Py_ssize_t target, const double *A,
                          Py_ssize_t m, Py_ssize_t n) {
    const size_t mn = (size_t)m * (size_t)n;
    unsigned char *mark = PyMem_RawCalloc(mn > 0 ? mn : 1, 1);
    if (mark == NULL) {
        return NULL;
    }
    size_t count = 0;
    for (size_t k = 0; k < mn; k++) {
        mark[k] = A[k] != 0.0;
    }
    for (Py_ssize_t r = 0; r < g->runs; r++) {
        if (g->run_dst[r] == target) {
            for (Py_ssize_t k = g->run_start[r]; k < g->run_start[r + 1]; k++) {
                mark[g->to[k]] = 1;
            }
        }
    }
    for (size_t k = 0; k < mn; k++) {
        count += mark[k];
    }
    int *pattern = PyMem_RawMalloc(((size_t)m + 1 + count) * sizeof(int));
    if (pattern != NULL) {
        int *col = pattern + m + 1, at = 0;
        for (Py_ssize_t q = 0; q < m; q++) {
            pattern[q] = at;
            for (Py_ssize_t j = 0; j < n; j++) {
                if (mark[(size_t)q * n + j]) {
                    col[at++] = (int)j;
                }
            }
        }
        pattern[m] = at;
    }
    PyMem_RawFree(mark);
    return pattern;
}

/* The memo (lp_solve's) after an instance of status `status`: its data and answer when
 * optimal, else no optimum. */
static void memo_record(double *rec, long long status, const double *A, const double *b,
                        const double *c, const double *x, const double *y, int m, int n) {
    const size_t mn = (size_t)m * (size_t)n;
    rec[0] = status == 0 ? 1.0 : 0.0;
    if (status == 0) {
        memcpy(rec + 1, A, mn * sizeof(double));
        memcpy(rec + 1 + mn, b, (size_t)m * sizeof(double));
        memcpy(rec + 1 + mn + m, c, (size_t)n * sizeof(double));
        memcpy(rec + 1 + mn + m + n, x, (size_t)n * sizeof(double));
        memcpy(rec + 1 + mn + m + 2 * n, y, (size_t)m * sizeof(double));
    }
}

/* One instance of lp_solve, with its warm start (ibasis, *misses; NULL: none) and memo
 * (rec; NULL: none): the loop body of lp_solve and of an LPLane's call. */
static long long solve_instance(const double *A, const double *b, const double *c, int m,
                                int n, int zero, double *x, double *y, int max_iterations,
                                long long *iterations, double *work, int *iwork, int *ibasis,
                                long long *misses, double *rec, const int *pattern) {
    const size_t mn = (size_t)m * (size_t)n, bytes_A = mn * sizeof(double);
    if (rec != NULL && rec[0] == 1.0 && memcmp(rec + 1, A, bytes_A) == 0 &&
        memcmp(rec + 1 + mn, b, (size_t)m * sizeof(double)) == 0 &&
        memcmp(rec + 1 + mn + m, c, (size_t)n * sizeof(double)) == 0) {
        memcpy(x, rec + 1 + mn + m + n, (size_t)n * sizeof(double));
        memcpy(y, rec + 1 + mn + m + 2 * n, (size_t)m * sizeof(double));
        *iterations = 0;
        return 0;
    }
    int it = 0, warmed = 0;
    if (ibasis != NULL && ibasis[0] >= 0 && *misses >= 2 && *misses % 16 != 0) {
        ibasis[0] = -1;  /* skip this try: the working set is rewritten below */
    }
    const int had = ibasis != NULL && ibasis[0] >= 0;
    const long long status = lp_solve_dense(A, b, c, m, n, zero, x, y, max_iterations, &it,
                                            work, iwork, ibasis, &warmed, pattern);
    *iterations = it;
    if (ibasis != NULL) {
        *misses = warmed ? 0 : *misses + (had || *misses > 0);
    }
    if (rec != NULL) {
        memo_record(rec, status, A, b, c, x, y, m, n);
    }
    return status;
}

PyDoc_STRVAR(lp_solve_doc,
"lp_solve(A, b, c, m, n, zero, x, y, status, iterations, max_iterations, basis=None)\n\n"
"forcedist's own LP solver (_lp.c) on N instances of min c'x s.t. A[:zero] x = b[:zero],\n"
"A[zero:] x <= b[zero:]: A (N, m, n) dense, b (N, m), c (N, n); writes x (N, n), y (N, m)\n"
"and the int64 status (N,) (0 optimal, 1 infeasible with y a Farkas ray, 2 unbounded with\n"
"x a ray, 3 iteration limit, 4 numerical trouble) and iterations (N,).  max_iterations 0:\n"
"20 (m + n + 1) + 100.  basis: None, or an int64 (n + 2,) state kept between calls: [:n+1]\n"
"a working set, [n+1] the count of warm starts missed in a row.  On entry, when\n"
"basis[0] >= 0, the first instance starts from that working set (an earlier optimum's,\n"
"taken when regular: a dual phase first when its vertex is outside), and each instance\n"
"from the one before it; after two\n"
"misses in a row only every 16th instance tries (a failed try costs a factorisation).\n"
"On exit the last optimum's working set (basis[0] = -1 when the last instance was not\n"
"optimal).  memo: None, or a float64 (1 + m n + m + n + n + m,) record kept between calls:\n"
"[0] 1 when it holds an optimum, then that instance's A, b, c, x and y; an instance whose\n"
"A, b and c equal the record's bitwise gets its x and y (status 0, 0 iterations: a warm\n"
"start would reach the same vertex through other rounding), and each optimum is recorded.\n"
"The GIL is released while it solves.");

static PyObject *lp_solve(PyObject *self, PyObject *args) {
    PyObject *oA, *ob, *oc, *ox, *oy, *ostatus, *oiter, *obasis = Py_None, *omemo = Py_None;
    Py_ssize_t m, n, zero;
    int max_iterations;
    if (!PyArg_ParseTuple(args, "OOOnnnOOOOi|OO", &oA, &ob, &oc, &m, &n, &zero, &ox, &oy,
                          &ostatus, &oiter, &max_iterations, &obasis, &omemo)) {
        return NULL;
    }
    if (m < 0 || n < 0 || zero < 0 || zero > m || m > (1 << 20) || n > (1 << 20)) {
        PyErr_SetString(PyExc_ValueError, "need 0 <= zero <= m and sizes below 2**20");
        return NULL;
    }
    Buf A = {0}, b = {0}, c = {0};
    Py_buffer x, y, status, iters, basis, memo;
    int hx = 0, hy = 0, hs = 0, hi = 0, hb = 0, hm = 0;
    int *ibasis = NULL;
    PyObject *result = NULL;
    double *work = NULL;
    int *iwork = NULL;
    if (get_doubles(ob, &b, -1, "b") < 0 || get_doubles(oc, &c, -1, "c") < 0) {
        goto done;
    }
    const Py_ssize_t N = m > 0 ? COUNT(b) / m : (n > 0 ? COUNT(c) / n : 0);
    if (COUNT(b) != N * m || COUNT(c) != N * n) {
        PyErr_SetString(PyExc_ValueError, "b must be (N, m) and c (N, n)");
        goto done;
    }
    if (get_doubles(oA, &A, N * m * n, "A") < 0) {
        goto done;
    }
    if (get_out(ox, &x, N * n, "x") < 0) {
        goto done;
    }
    hx = 1;
    if (get_out(oy, &y, N * m, "y") < 0) {
        goto done;
    }
    hy = 1;
    if (get_view(ostatus, &status, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                 PyBUF_WRITABLE) < 0) {
        goto done;
    }
    hs = 1;
    if (get_view(oiter, &iters, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                 PyBUF_WRITABLE) < 0) {
        goto done;
    }
    hi = 1;
    if (!is_int64(&status) || status.len != N * 8 || !is_int64(&iters) || iters.len != N * 8) {
        PyErr_SetString(PyExc_TypeError, "status and iterations must be int64 (N,)");
        goto done;
    }
    if (obasis != Py_None) {
        if (get_view(obasis, &basis, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                     PyBUF_WRITABLE) < 0) {
            goto done;
        }
        hb = 1;
        if (!is_int64(&basis) || basis.len != (n + 2) * 8) {
            PyErr_SetString(PyExc_TypeError, "basis must be int64 (n + 2,)");
            goto done;
        }
        ibasis = PyMem_RawMalloc((size_t)(n + 1) * sizeof(int));
        if (ibasis == NULL) {
            PyErr_NoMemory();
            goto done;
        }
        const long long *pb0 = basis.buf;
        basis_in(pb0, ibasis, n, m);
    }
    if (omemo != Py_None) {
        if (get_out(omemo, &memo, 1 + m * n + 2 * (m + n), "memo") < 0) {
            goto done;
        }
        hm = 1;
    }
    size_t nd, ni;
    lp_workspace((int)m, (int)n, &nd, &ni);
    work = PyMem_RawMalloc(nd * sizeof(double) + 8);
    iwork = PyMem_RawMalloc(ni * sizeof(int) + 8);
    if (work == NULL || iwork == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    {
        const double *pA = DATA(A), *pb = DATA(b), *pc = DATA(c);
        double *px = x.buf, *py = y.buf;
        long long *ps = status.buf, *pi = iters.buf;
        long long misses = ibasis != NULL ? ((long long *)basis.buf)[n + 1] : 0;
        if (misses < 0) {
            misses = 0;
        }
        Py_BEGIN_ALLOW_THREADS
        double *rec = hm ? memo.buf : NULL;
        for (Py_ssize_t k = 0; k < N; k++) {
            ps[k] = solve_instance(pA + k * m * n, pb + k * m, pc + k * n, (int)m, (int)n,
                                   (int)zero, px + k * n, py + k * m, max_iterations, &pi[k],
                                   work, iwork, ibasis, &misses, rec, NULL);
        }
        Py_END_ALLOW_THREADS
        if (ibasis != NULL) {
            long long *pb0 = basis.buf;
            basis_out(pb0, ibasis, n, misses);
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;

done:
    PyMem_RawFree(work);
    PyMem_RawFree(iwork);
    PyMem_RawFree(ibasis);
    if (hm) {
        PyBuffer_Release(&memo);
    }
    if (hb) {
        PyBuffer_Release(&basis);
    }
    if (hi) {
        PyBuffer_Release(&iters);
    }
    if (hs) {
        PyBuffer_Release(&status);
    }
    if (hy) {
        PyBuffer_Release(&y);
    }
    if (hx) {
        PyBuffer_Release(&x);
    }
    release(&A);
    release(&b);
    release(&c);
    return result;
}

/* lp_gathered's instances lo..hi-1 on one thread: its own workspace, working set and
 * targets (the first chunk's are the caller's, with the memo). */
typedef struct {
    const GatherObject *g;
    const Buf *src;
    Buf dst[MAX_ARRAYS];
    Py_ssize_t lo, hi, m, n, zero;
    long long at[4];
    int max_iterations;
    double *work, *cwork, *rec;
    int *iwork, *ibasis;
    const int *pattern;
    long long misses;
    double *x, *y, *cert, *b_out, *c_out, *off;
    long long *status, *iterations;
} gathered_chunk;

/* Instances per thread below which lp_gathered adds no thread, and its most threads. */
#define GATHERED_CHUNK 16
#define GATHERED_THREADS 64

static void *gathered_chunk_run(void *arg) {
    gathered_chunk *ch = arg;
    const Py_ssize_t m = ch->m, n = ch->n, zero = ch->zero;
    const double *A = DATA(ch->dst[ch->at[0]]), *b = DATA(ch->dst[ch->at[1]]);
    const double *c = DATA(ch->dst[ch->at[2]]), *offset = DATA(ch->dst[ch->at[3]]);
    for (Py_ssize_t k = ch->lo; k < ch->hi; k++) {
        gather_run(ch->g, ch->src, k, ch->dst, 0);
        memcpy(ch->b_out + k * m, b, (size_t)m * sizeof(double));
        memcpy(ch->c_out + k * n, c, (size_t)n * sizeof(double));
        ch->off[k] = offset[0];
        double *xk = ch->x + k * n, *yk = ch->y + k * m, *ck = ch->cert + 6 * k;
        ch->status[k] = solve_instance(A, b, c, (int)m, (int)n, (int)zero, xk, yk,
                                       ch->max_iterations, &ch->iterations[k], ch->work,
                                       ch->iwork, ch->ibasis, &ch->misses, ch->rec,
                                       ch->pattern);
        if (ch->status[k] == 0 && certify_core(A, b, c, NULL, xk, yk, m, n, zero, m - zero,
                                               NULL, 0, ch->cwork, ck + 1, ch->pattern) == 0) {
            ck[0] = 1.0;
        } else {
            ck[0] = 0.0;
            for (int q = 1; q < 6; q++) {
                ck[q] = NAN;
            }
        }
    }
    return NULL;
}

/* The chunks run, the first on this thread and each other on a thread of its own (one
 * after another on this thread where threads are not at hand or one fails to start). */
static void gathered_run(gathered_chunk *chunks, int count) {
#ifdef FD_THREADS
    pthread_t ids[GATHERED_THREADS];
    int started[GATHERED_THREADS] = {0};
    for (int t = 1; t < count; t++) {
        started[t] = pthread_create(&ids[t], NULL, gathered_chunk_run, &chunks[t]) == 0;
    }
    gathered_chunk_run(&chunks[0]);
    for (int t = 1; t < count; t++) {
        if (started[t]) {
            pthread_join(ids[t], NULL);
        } else {
            gathered_chunk_run(&chunks[t]);
        }
    }
#else
    for (int t = 0; t < count; t++) {
        gathered_chunk_run(&chunks[t]);
    }
#endif
}

PyDoc_STRVAR(lp_gathered_doc,
"lp_gathered(gather, targets, at, sources, m, n, zero, x, y, status, iterations,\n"
"            max_iterations, basis, memo, cert, b_out, c_out, offset_out, threads=1) -> None\n\n"
"lp_solve on N instances whose data a Gather makes from their sources, each\n"
"instance's made in the single instance's targets just before it is solved and\n"
"certified there (no (N, m, n) array): gather from row k of each source (sources: a\n"
"tuple of N rows of each of the gather's sources, or one array of N rows for a gather of\n"
"one source, such as the parameter vectors) into targets, whose entries at (the int64\n"
"(4,) positions in targets of the dense A, b, c and the offset) are the instance's data;\n"
"then lp_solve's loop body with\n"
"the warm start basis and the memo (as lp_solve's), and on an optimum certify's checks\n"
"into cert (N, 6) ([1 when computed, primal, dual, gap, pobj, dobj]; 0 and NaN\n"
"otherwise); b, c and the offset copied out (N, m), (N, n), (N,).  threads > 1: the\n"
"instances split in that many runs of consecutive ones (at most one per 16 instances),\n"
"each on a thread of its own with its own warm start (from the kept working set) and\n"
"copies of the targets; after it, as after one pass, the targets hold the last\n"
"instance's data and basis and memo its optimum.  The GIL is released while it solves.");

static PyObject *lp_gathered(PyObject *self, PyObject *args) {
    PyObject *ogather, *otargets, *oat, *ovec, *ox, *oy, *ostatus, *oiter, *obasis, *omemo;
    PyObject *ocert, *obout, *ocout, *ooff;
    Py_ssize_t m, n, zero;
    int max_iterations, threads = 1;
    if (!PyArg_ParseTuple(args, "O!O!OOnnnOOOOiOOOOOO|i", &GatherType, &ogather, &PyTuple_Type,
                          &otargets, &oat, &ovec, &m, &n, &zero, &ox, &oy, &ostatus, &oiter,
                          &max_iterations, &obasis, &omemo, &ocert, &obout, &ocout, &ooff,
                          &threads)) {
        return NULL;
    }
    GatherObject *g = (GatherObject *)ogather;
    if (m < 0 || n < 0 || zero < 0 || zero > m || m > (1 << 20) || n > (1 << 20)) {
        PyErr_SetString(PyExc_ValueError, "need 0 <= zero <= m and sizes below 2**20");
        return NULL;
    }
    /* the sources: a tuple of the gather's (N rows each), or the one array of N rows */
    const Py_ssize_t given = PyTuple_Check(ovec) ? PyTuple_GET_SIZE(ovec) : 1;
    if (g->ns != given || PyTuple_GET_SIZE(otargets) != g->nt) {
        PyErr_Format(PyExc_ValueError, "the gather takes %zd sources and %zd targets, "
                     "given %zd and %zd", g->ns, g->nt, given, PyTuple_GET_SIZE(otargets));
        return NULL;
    }
    PyObject *sources = PyTuple_Check(ovec) ? (Py_INCREF(ovec), ovec) : PyTuple_Pack(1, ovec);
    if (sources == NULL) {
        return NULL;
    }
    Buf src[MAX_ARRAYS], dst[MAX_ARRAYS];
    Py_ssize_t got_s = 0, got_t = 0;
    Py_buffer at, x, y, status, iters, basis, memo, cert, bout, cout, off;
    int h[11] = {0};
    Py_buffer *views[11] = {&at, &x, &y, &status, &iters, &basis, &memo, &cert, &bout, &cout,
                            &off};
    PyObject *objs[11] = {oat, ox, oy, ostatus, oiter, obasis, omemo, ocert, obout, ocout,
                          ooff};
    PyObject *result = NULL;
    double *work = NULL;
    int *iwork = NULL, *pattern = NULL;
    gathered_chunk *chunks = NULL;
    if (gather_buffers(sources, otargets, src, dst, &got_s, &got_t) < 0) {
        goto done;
    }
    for (int i = 0; i < 11; i++) {
        if (get_view(objs[i], views[i], PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                     (i == 0 ? 0 : PyBUF_WRITABLE)) < 0) {
            goto done;
        }
        h[i] = 1;
    }
    const Py_ssize_t width = (Py_ssize_t)g->src_n[0];
    const Py_ssize_t N = width > 0 ? COUNT(src[0]) / width : 0;
    for (Py_ssize_t i = 0; i < g->ns; i++) {
        if (g->src_n[i] <= 0 || COUNT(src[i]) != N * (Py_ssize_t)g->src_n[i]) {
            PyErr_SetString(PyExc_ValueError, "the sources must be N rows of the gather's "
                            "sources each");
            goto done;
        }
    }
    if (targets_sized(g, dst) < 0) {
        goto done;
    }
    const long long *ai = at.buf;
    if (!is_int64(&at) || at.len != 4 * 8) {
        PyErr_SetString(PyExc_TypeError, "at must be int64 (4,)");
        goto done;
    }
    for (int k = 0; k < 4; k++) {
        const long long want = k == 0 ? m * n : k == 1 ? m : k == 2 ? n : 1;
        if (ai[k] < 0 || ai[k] >= g->nt || g->dst_n[ai[k]] != want) {
            PyErr_SetString(PyExc_ValueError, "at must name the targets of A (dense), b, c "
                            "and the offset");
            goto done;
        }
    }
    const int dbl[11] = {0, 1, 1, 0, 0, 0, 1, 1, 1, 1, 1};
    const Py_ssize_t counts[11] = {4, N * n, N * m, N, N, n + 2, 1 + m * n + 2 * (m + n),
                                   6 * N, N * m, N * n, N};
    for (int i = 1; i < 11; i++) {
        const int ok = dbl[i] ? (views[i]->format != NULL && strcmp(views[i]->format, "d") == 0)
                              : is_int64(views[i]);
        if (!ok || views[i]->len != counts[i] * 8) {
            PyErr_Format(PyExc_ValueError, "argument %d must be %s with %zd values", i + 4,
                         dbl[i] ? "float64" : "int64", counts[i]);
            goto done;
        }
    }
    if (threads < 1) {
        threads = 1;
    }
    if (threads > N / GATHERED_CHUNK) {  /* a thread is worth its start on enough instances */
        threads = N / GATHERED_CHUNK > 1 ? (int)(N / GATHERED_CHUNK) : 1;
    }
    if (threads > GATHERED_THREADS) {
        threads = GATHERED_THREADS;
    }
    size_t nd, ni, extra = 0;
    lp_workspace((int)m, (int)n, &nd, &ni);
    for (Py_ssize_t j = 0; j < g->nt; j++) {
        extra += (size_t)g->dst_n[j];
    }
    const size_t per_d = nd + (size_t)(m + 2 * n + 1) + extra + 8;
    const size_t per_i = ni + (size_t)(n + 1) + 8;
    work = PyMem_RawMalloc((size_t)threads * per_d * sizeof(double));
    iwork = PyMem_RawMalloc((size_t)threads * per_i * sizeof(int));
    chunks = PyMem_RawMalloc((size_t)threads * sizeof(gathered_chunk));
    if (work == NULL || iwork == NULL || chunks == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    pattern = dense_pattern(g, (Py_ssize_t)ai[0], DATA(dst[ai[0]]), m, n);
    {
        long long *pb0 = basis.buf;
        const long long misses = pb0[n + 1] < 0 ? 0 : pb0[n + 1];
        for (int t = 0; t < threads; t++) {
            gathered_chunk *ch = &chunks[t];
            double *wt = work + (size_t)t * per_d;
            int *it = iwork + (size_t)t * per_i;
            ch->g = g;
            ch->src = src;
            ch->lo = N * t / threads;
            ch->hi = N * (t + 1) / threads;
            ch->m = m;
            ch->n = n;
            ch->zero = zero;
            ch->max_iterations = max_iterations;
            ch->work = wt;
            ch->cwork = wt + nd;
            ch->iwork = it;
            ch->ibasis = it + ni;
            ch->pattern = pattern;
            basis_in(pb0, ch->ibasis, n, m);
            ch->misses = misses;
            /* the first chunk works in the targets themselves (with the memo); the others
             * in copies of them (what the gather does not write stays as it is there) */
            ch->rec = t == 0 ? memo.buf : NULL;
            double *copy = wt + nd + (size_t)(m + 2 * n + 1);
            for (Py_ssize_t j = 0; j < g->nt; j++) {
                ch->dst[j] = dst[j];
                if (t > 0) {
                    memcpy(copy, dst[j].view.buf, (size_t)g->dst_n[j] * sizeof(double));
                    ch->dst[j].view.buf = copy;
                    copy += g->dst_n[j];
                }
            }
            for (int k = 0; k < 4; k++) {
                ch->at[k] = ai[k];
            }
            ch->x = x.buf;
            ch->y = y.buf;
            ch->cert = cert.buf;
            ch->b_out = bout.buf;
            ch->c_out = cout.buf;
            ch->off = off.buf;
            ch->status = status.buf;
            ch->iterations = iters.buf;
        }
        Py_BEGIN_ALLOW_THREADS
        gathered_run(chunks, threads);
        Py_END_ALLOW_THREADS
        /* as after one pass: the targets hold the last instance, the kept working set and
         * the memo the last optimum's */
        gathered_chunk *last = &chunks[threads - 1];
        basis_out(pb0, last->ibasis, n, last->misses);
        if (threads > 1) {
            for (Py_ssize_t j = 0; j < g->nt; j++) {
                memcpy(dst[j].view.buf, last->dst[j].view.buf,
                       (size_t)g->dst_n[j] * sizeof(double));
            }
            if (last->hi > last->lo) {
                const Py_ssize_t k = N - 1;
                memo_record(memo.buf, ((const long long *)status.buf)[k], DATA(dst[ai[0]]),
                            DATA(dst[ai[1]]), DATA(dst[ai[2]]), (double *)x.buf + k * n,
                            (double *)y.buf + k * m, (int)m, (int)n);
            }
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;

done:
    PyMem_RawFree(work);
    PyMem_RawFree(iwork);
    PyMem_RawFree(chunks);
    PyMem_RawFree(pattern);
    for (int i = 0; i < 11; i++) {
        if (h[i]) {
            PyBuffer_Release(views[i]);
        }
    }
    gather_release(src, got_s, dst, got_t);
    Py_DECREF(sources);
    return result;
}

/* ----- LPLane: gather, simplex and certificate in one call ---------------------------- */

typedef struct {
    PyObject_HEAD
    GatherObject *gather;
    PyObject *targets;     /* tuple of the gather's targets */
    PyObject *arrays[7];   /* dense A, b, c, x, y, basis, memo (held) */
    Py_ssize_t m, n, zero;
    int max_iterations;
    double *work, *cwork;
    int *iwork, *ibasis;
    int *pattern;          /* A's entries that may be nonzero (dense_pattern), or NULL */
} LPLaneObject;

static void LPLane_dealloc(LPLaneObject *self) {
    Py_XDECREF(self->gather);
    Py_XDECREF(self->targets);
    for (int i = 0; i < 7; i++) {
        Py_XDECREF(self->arrays[i]);
    }
    PyMem_Free(self->work);
    PyMem_Free(self->cwork);
    PyMem_Free(self->iwork);
    PyMem_Free(self->ibasis);
    PyMem_RawFree(self->pattern);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* A held array's buffer with `count` items of 8 bytes (float64, or int64 when `integer`). */
static int lane_buffer(PyObject *obj, Py_buffer *view, Py_ssize_t count, int integer,
                       const char *name) {
    if (get_view(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
        return -1;
    }
    const int ok = integer ? is_int64(view)
                           : (view->format != NULL && strcmp(view->format, "d") == 0);
    if (!ok || view->len != count * 8) {
        PyErr_Format(PyExc_ValueError, "%s must be %s with %zd values", name,
                     integer ? "int64" : "float64", count);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static const char *LANE_NAMES[7] = {"A", "b", "c", "x", "y", "basis", "memo"};

static Py_ssize_t lane_count(const LPLaneObject *self, int i) {
    const Py_ssize_t m = self->m, n = self->n;
    const Py_ssize_t counts[7] = {m * n, m, n, n, m, n + 2, 1 + m * n + 2 * (m + n)};
    return counts[i];
}

/* *out = dense_pattern of the lane's dense A when A is one of the gather's targets (the
 * same array; NULL otherwise, or where none could be made): what a lane's simplex and
 * certificate read A through.  -1 with an exception set when A's buffer is unfit. */
static int lane_pattern(GatherObject *gather, PyObject *targets, PyObject *A, Py_ssize_t m,
                        Py_ssize_t n, int **out) {
    for (Py_ssize_t j = 0; j < PyTuple_GET_SIZE(targets); j++) {
        if (PyTuple_GET_ITEM(targets, j) == A) {
            Py_buffer view;
            if (lane_buffer(A, &view, m * n, 0, "A") < 0) {
                return -1;
            }
            *out = dense_pattern(gather, j, view.buf, m, n);
            PyBuffer_Release(&view);
            break;
        }
    }
    return 0;
}

static PyObject *LPLane_new(PyTypeObject *type, PyObject *args, PyObject *kwds) {
    PyObject *ogather, *otargets, *o[7];
    Py_ssize_t m, n, zero;
    int max_iterations;
    static char *kwlist[] = {"gather", "targets", "A", "b", "c", "m", "n", "zero", "x", "y",
                             "basis", "memo", "max_iterations", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!O!OOOnnnOOOOi", kwlist, &GatherType,
                                     &ogather, &PyTuple_Type, &otargets, &o[0], &o[1], &o[2],
                                     &m, &n, &zero, &o[3], &o[4], &o[5], &o[6],
                                     &max_iterations)) {
        return NULL;
    }
    if (m < 0 || n < 0 || zero < 0 || zero > m || m > (1 << 20) || n > (1 << 20)) {
        PyErr_SetString(PyExc_ValueError, "need 0 <= zero <= m and sizes below 2**20");
        return NULL;
    }
    if (PyTuple_GET_SIZE(otargets) != ((GatherObject *)ogather)->nt) {
        PyErr_SetString(PyExc_ValueError, "targets must be the gather's");
        return NULL;
    }
    LPLaneObject *self = (LPLaneObject *)type->tp_alloc(type, 0);
    if (self == NULL) {
        return NULL;
    }
    self->m = m;
    self->n = n;
    self->zero = zero;
    self->max_iterations = max_iterations;
    Py_INCREF(ogather);
    self->gather = (GatherObject *)ogather;
    Py_INCREF(otargets);
    self->targets = otargets;
    for (int i = 0; i < 7; i++) {
        Py_buffer view;
        if (lane_buffer(o[i], &view, lane_count(self, i), i == 5, LANE_NAMES[i]) < 0) {
            Py_DECREF(self);
            return NULL;
        }
        PyBuffer_Release(&view);
        Py_INCREF(o[i]);
        self->arrays[i] = o[i];
    }
    size_t nd, ni;
    lp_workspace((int)m, (int)n, &nd, &ni);
    self->work = PyMem_Malloc(nd * sizeof(double) + 8);
    self->cwork = PyMem_Malloc((size_t)(m + 2 * n + 1) * sizeof(double));
    self->iwork = PyMem_Malloc(ni * sizeof(int) + 8);
    self->ibasis = PyMem_Malloc((size_t)(n + 1) * sizeof(int));
    if (self->work == NULL || self->cwork == NULL || self->iwork == NULL ||
        self->ibasis == NULL) {
        Py_DECREF(self);
        return PyErr_NoMemory();
    }
    /* A's pattern, when A is one of the gather's targets (the same array) */
    if (lane_pattern(self->gather, otargets, o[0], m, n, &self->pattern) < 0) {
        Py_DECREF(self);
        return NULL;
    }
    return (PyObject *)self;
}

/* A lane's call (sources, info): its arguments checked, the gather run on them into the
 * lane's targets; *info is the info array (borrowed).  -1 with an exception set. */
static int lane_gather(GatherObject *gather, PyObject *targets, PyObject *args,
                       PyObject *kwds, const char *kind, PyObject **info) {
    PyObject *osources;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_Format(PyExc_TypeError, "%s takes (sources, info)", kind);
        return -1;
    }
    if (!PyArg_ParseTuple(args, "O!O", &PyTuple_Type, &osources, info)) {
        return -1;
    }
    PyObject *gargs = PyTuple_Pack(2, osources, targets);
    if (gargs == NULL) {
        return -1;
    }
    PyObject *done = Gather_call(gather, gargs, NULL);
    Py_DECREF(gargs);
    if (done == NULL) {
        return -1;
    }
    Py_DECREF(done);
    return 0;
}

static PyObject *LPLane_call(LPLaneObject *self, PyObject *args, PyObject *kwds) {
    PyObject *oinfo, *result = NULL;
    if (lane_gather(self->gather, self->targets, args, kwds, "an LPLane", &oinfo) < 0) {
        return NULL;
    }
    Py_buffer v[7], info;
    int held = 0, info_held = 0;
    for (; held < 7; held++) {
        if (lane_buffer(self->arrays[held], &v[held], lane_count(self, held), held == 5,
                        LANE_NAMES[held]) < 0) {
            goto done;
        }
    }
    if (lane_buffer(oinfo, &info, 7, 0, "info") < 0) {
        goto done;
    }
    info_held = 1;
    {
        const Py_ssize_t m = self->m, n = self->n;
        const double *A = v[0].buf, *b = v[1].buf, *c = v[2].buf;
        double *x = v[3].buf, *y = v[4].buf, *rec = v[6].buf, *out = info.buf;
        long long *basis = v[5].buf;
        int *ibasis = self->ibasis;
        basis_in(basis, ibasis, n, m);
        long long misses = basis[n + 1] < 0 ? 0 : basis[n + 1], iterations = 0, status;
        int certified = -1;
        Py_BEGIN_ALLOW_THREADS
        status = solve_instance(A, b, c, (int)m, (int)n, (int)self->zero, x, y,
                                self->max_iterations, &iterations, self->work, self->iwork,
                                ibasis, &misses, rec, self->pattern);
        if (status == 0) {
            certified = certify_core(A, b, c, NULL, x, y, m, n, self->zero, m - self->zero,
                                     NULL, 0, self->cwork, out + 1, self->pattern);
        }
        Py_END_ALLOW_THREADS
        basis_out(basis, ibasis, n, misses);
        out[0] = certified == 0 ? 1.0 : 0.0;
        out[6] = (double)iterations;
        result = PyLong_FromLongLong(status);
    }

done:
    if (info_held) {
        PyBuffer_Release(&info);
    }
    for (int i = 0; i < held; i++) {
        PyBuffer_Release(&v[i]);
    }
    return result;
}

PyDoc_STRVAR(LPLane_doc,
"LPLane(gather, targets, A, b, c, m, n, zero, x, y, basis, memo, max_iterations)\n\n"
"A compiled LP's whole native solve in one call, for a program solved again and again:\n"
"lane(sources, info) -> status runs gather(sources, targets) (the parameters into the\n"
"data A (dense, one of the targets), b and c), then lp_solve on them with the warm start\n"
"`basis` and the `memo` (as lp_solve's), then, on an optimum, certify's checks.  Writes\n"
"x, y and info (float64 (7,)): [1 when the certificate was computed (0: an entry not\n"
"finite or huge, or no optimum), primal, dual, gap, pobj, dobj, iterations].  Returns\n"
"lp_solve's status code.  The arrays are checked when the lane is made and at each call.");

static PyTypeObject LPLaneType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "forcedist._kernel.LPLane",
    .tp_basicsize = sizeof(LPLaneObject),
    .tp_dealloc = (destructor)LPLane_dealloc,
    .tp_call = (ternaryfunc)LPLane_call,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = LPLane_doc,
    .tp_new = LPLane_new,
};

/* ----- DaqpLane: gather, DAQP and certificate in one call ----------------------------- */

/* DAQP's C entry point and the three structs it takes, declared by their layout in
 * DAQP 0.11 (its api.h and types.h, double precision).  Nothing here links to DAQP:
 * the caller hands over the addresses of daqp_quadprog and daqp_default_settings in the
 * daqp module it has loaded, and only for a DAQP version whose layout this is
 * (forcedist.solvers.native.daqp_.C_API_VERSIONS). */
typedef struct {
    int n, m, ms;
    double *H, *f, *A, *bupper, *blower;
    int *sense;
    int *break_points;
    int nh;
    int problem_type;
} DaqpProblem;

typedef struct {
    double primal_tol, dual_tol, zero_tol, pivot_tol, progress_tol;
    int cycle_tol, iter_limit;
    double fval_bound, eps_prox, eta_prox, rho_soft, rel_subopt, abs_subopt, sing_tol,
        refactor_tol, time_limit, w_soft;
    int eq_reduction, presolve;
} DaqpSettings;

typedef struct {
    double *x, *lam;
    double fval, soft_slack;
    int exitflag, iter, nodes;
    double solve_time, setup_time;
} DaqpResult;

typedef void (*daqp_quadprog_fn)(DaqpResult *, DaqpProblem *, DaqpSettings *);
typedef void (*daqp_defaults_fn)(DaqpSettings *);

/* The settings daqp.solve takes by keyword, and where each lives in DaqpSettings. */
static const struct {
    const char *name;
    size_t offset;
    int integer;
} DAQP_FIELDS[] = {
    {"primal_tol", offsetof(DaqpSettings, primal_tol), 0},
    {"dual_tol", offsetof(DaqpSettings, dual_tol), 0},
    {"zero_tol", offsetof(DaqpSettings, zero_tol), 0},
    {"pivot_tol", offsetof(DaqpSettings, pivot_tol), 0},
    {"progress_tol", offsetof(DaqpSettings, progress_tol), 0},
    {"cycle_tol", offsetof(DaqpSettings, cycle_tol), 1},
    {"iter_limit", offsetof(DaqpSettings, iter_limit), 1},
    {"fval_bound", offsetof(DaqpSettings, fval_bound), 0},
    {"eps_prox", offsetof(DaqpSettings, eps_prox), 0},
    {"eta_prox", offsetof(DaqpSettings, eta_prox), 0},
    {"rho_soft", offsetof(DaqpSettings, rho_soft), 0},
    {"rel_subopt", offsetof(DaqpSettings, rel_subopt), 0},
    {"abs_subopt", offsetof(DaqpSettings, abs_subopt), 0},
    {"sing_tol", offsetof(DaqpSettings, sing_tol), 0},
    {"refactor_tol", offsetof(DaqpSettings, refactor_tol), 0},
    {"time_limit", offsetof(DaqpSettings, time_limit), 0},
    {"w_soft", offsetof(DaqpSettings, w_soft), 0},
    {"eq_reduction", offsetof(DaqpSettings, eq_reduction), 1},
    {"presolve", offsetof(DaqpSettings, presolve), 1},
};
#define DAQP_FIELD_COUNT ((Py_ssize_t)(sizeof(DAQP_FIELDS) / sizeof(DAQP_FIELDS[0])))

/* DAQP's defaults with the settings of `options` (a dict of daqp.solve's keywords). */
static int daqp_settings(PyObject *options, daqp_defaults_fn defaults, DaqpSettings *out) {
    defaults(out);
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(options, &pos, &key, &value)) {
        const char *name = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : NULL;
        if (name == NULL) {
            PyErr_SetString(PyExc_TypeError, "DAQP's settings are named by strings");
            return -1;
        }
        Py_ssize_t k = 0;
        while (k < DAQP_FIELD_COUNT && strcmp(DAQP_FIELDS[k].name, name) != 0) {
            k++;
        }
        if (k == DAQP_FIELD_COUNT) {
            PyErr_Format(PyExc_ValueError, "DAQP has no setting %s", name);
            return -1;
        }
        char *at = (char *)out + DAQP_FIELDS[k].offset;
        if (DAQP_FIELDS[k].integer) {
            const long v = PyLong_AsLong(value);
            if (v == -1 && PyErr_Occurred()) {
                return -1;
            }
            if (v < INT_MIN || v > INT_MAX) {
                PyErr_Format(PyExc_ValueError, "DAQP's %s is out of range", name);
                return -1;
            }
            *(int *)at = (int)v;
        } else {
            const double v = PyFloat_AsDouble(value);
            if (v == -1.0 && PyErr_Occurred()) {
                return -1;
            }
            *(double *)at = v;
        }
    }
    return 0;
}

/* One DAQP solve of min 1/2 x'Px + c'x s.t. A x <= b, the first `zero` rows
 * equalities (P NULL: DAQP's LP mode), into x and y (DAQP's multipliers); blower and
 * sense are scratch of m entries.  Returns DAQP's exit flag. */
static int daqp_run(daqp_quadprog_fn quadprog, const DaqpSettings *kept, double *A,
                    double *b, double *c, double *P, Py_ssize_t m, Py_ssize_t n,
                    Py_ssize_t zero, double *x, double *y, double *blower, int *sense,
                    int *iterations) {
    for (Py_ssize_t i = 0; i < m; i++) {
        blower[i] = i < zero ? b[i] : -1e20;  /* session.BIG */
        sense[i] = i < zero ? 5 : 0;          /* 5: an equality */
    }
    DaqpProblem problem = {(int)n, (int)m, 0, P, c, A, b, blower, sense, NULL, 0, 0};
    DaqpSettings settings = *kept;
    DaqpResult res = {x, y, 0.0, 0.0, 0, 0, 0, 0.0, 0.0};
    quadprog(&res, &problem, &settings);
    *iterations = res.iter;
    return res.exitflag;
}

typedef struct {
    PyObject_HEAD
    GatherObject *gather;
    PyObject *targets;     /* tuple of the gather's targets */
    PyObject *arrays[6];   /* dense A, b, c, dense P (or None), x, y (held) */
    Py_ssize_t m, n, zero;
    daqp_quadprog_fn quadprog;
    DaqpSettings settings;
    double *blower, *cwork;
    int *sense;
    int *pattern;          /* A's entries that may be nonzero (dense_pattern), or NULL */
} DaqpLaneObject;

static void DaqpLane_dealloc(DaqpLaneObject *self) {
    Py_XDECREF(self->gather);
    Py_XDECREF(self->targets);
    for (int i = 0; i < 6; i++) {
        Py_XDECREF(self->arrays[i]);
    }
    PyMem_Free(self->blower);
    PyMem_Free(self->cwork);
    PyMem_Free(self->sense);
    PyMem_RawFree(self->pattern);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static const char *DAQP_LANE_NAMES[6] = {"A", "b", "c", "P", "x", "y"};

static Py_ssize_t daqp_lane_count(const DaqpLaneObject *self, int i) {
    const Py_ssize_t m = self->m, n = self->n;
    const Py_ssize_t counts[6] = {m * n, m, n, n * n, n, m};
    return counts[i];
}

static PyObject *DaqpLane_new(PyTypeObject *type, PyObject *args, PyObject *kwds) {
    PyObject *ogather, *otargets, *o[6], *options;
    Py_ssize_t m, n, zero;
    unsigned long long quadprog, defaults;
    static char *kwlist[] = {"gather", "targets", "A", "b", "c", "P", "m", "n", "zero", "x",
                             "y", "quadprog", "defaults", "settings", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!O!OOOOnnnOOKKO!", kwlist, &GatherType,
                                     &ogather, &PyTuple_Type, &otargets, &o[0], &o[1], &o[2],
                                     &o[3], &m, &n, &zero, &o[4], &o[5], &quadprog, &defaults,
                                     &PyDict_Type, &options)) {
        return NULL;
    }
    if (m < 1 || n < 1 || zero < 0 || zero > m || m > (1 << 20) || n > (1 << 20)) {
        PyErr_SetString(PyExc_ValueError, "need 0 <= zero <= m, m and n from 1 to 2**20");
        return NULL;
    }
    if (quadprog == 0 || defaults == 0) {
        PyErr_SetString(PyExc_ValueError, "need DAQP's entry points");
        return NULL;
    }
    if (PyTuple_GET_SIZE(otargets) != ((GatherObject *)ogather)->nt) {
        PyErr_SetString(PyExc_ValueError, "targets must be the gather's");
        return NULL;
    }
    DaqpLaneObject *self = (DaqpLaneObject *)type->tp_alloc(type, 0);
    if (self == NULL) {
        return NULL;
    }
    self->m = m;
    self->n = n;
    self->zero = zero;
    self->quadprog = (daqp_quadprog_fn)(uintptr_t)quadprog;
    Py_INCREF(ogather);
    self->gather = (GatherObject *)ogather;
    Py_INCREF(otargets);
    self->targets = otargets;
    for (int i = 0; i < 6; i++) {
        Py_INCREF(o[i]);
        self->arrays[i] = o[i];
        if (o[i] == Py_None && i == 3) {
            continue;  /* a linear objective: DAQP's LP mode */
        }
        Py_buffer view;
        if (lane_buffer(o[i], &view, daqp_lane_count(self, i), 0, DAQP_LANE_NAMES[i]) < 0) {
            Py_DECREF(self);
            return NULL;
        }
        PyBuffer_Release(&view);
    }
    if (daqp_settings(options, (daqp_defaults_fn)(uintptr_t)defaults, &self->settings) < 0) {
        Py_DECREF(self);
        return NULL;
    }
    self->blower = PyMem_Malloc((size_t)m * sizeof(double));
    self->cwork = PyMem_Malloc((size_t)(m + 2 * n + 1) * sizeof(double));
    self->sense = PyMem_Malloc((size_t)m * sizeof(int));
    if (self->blower == NULL || self->cwork == NULL || self->sense == NULL) {
        Py_DECREF(self);
        return PyErr_NoMemory();
    }
    /* A's pattern, when A is one of the gather's targets (the same array): the certificate reads A through it */
    if (lane_pattern(self->gather, otargets, o[0], m, n, &self->pattern) < 0) {
        Py_DECREF(self);
        return NULL;
    }
    return (PyObject *)self;
}

static PyObject *DaqpLane_call(DaqpLaneObject *self, PyObject *args, PyObject *kwds) {
    PyObject *oinfo, *result = NULL;
    if (lane_gather(self->gather, self->targets, args, kwds, "a DaqpLane", &oinfo) < 0) {
        return NULL;
    }
    Py_buffer v[6], info;
    int held[6] = {0, 0, 0, 0, 0, 0}, info_held = 0;
    for (int i = 0; i < 6; i++) {
        if (i == 3 && self->arrays[3] == Py_None) {
            continue;
        }
        if (lane_buffer(self->arrays[i], &v[i], daqp_lane_count(self, i), 0,
                        DAQP_LANE_NAMES[i]) < 0) {
            goto done;
        }
        held[i] = 1;
    }
    if (lane_buffer(oinfo, &info, 7, 0, "info") < 0) {
        goto done;
    }
    info_held = 1;
    {
        const Py_ssize_t m = self->m, n = self->n, zero = self->zero;
        double *A = v[0].buf, *b = v[1].buf, *c = v[2].buf;
        double *P = held[3] ? v[3].buf : NULL, *x = v[4].buf, *y = v[5].buf;
        double *out = info.buf;
        int certified = -1, iterations = 0, flag;
        Py_BEGIN_ALLOW_THREADS
        flag = daqp_run(self->quadprog, &self->settings, A, b, c, P, m, n, zero, x, y,
                        self->blower, self->sense, &iterations);
        if (flag == 1 || flag == 2) {
            certified = certify_core(A, b, c, P, x, y, m, n, zero, m - zero, NULL, 0,
                                     self->cwork, out + 1, self->pattern);
        }
        Py_END_ALLOW_THREADS
        out[0] = certified == 0 ? 1.0 : 0.0;
        out[6] = (double)iterations;
        result = PyLong_FromLong(flag == 1 || flag == 2 ? 0 : flag);
    }

done:
    if (info_held) {
        PyBuffer_Release(&info);
    }
    for (int i = 0; i < 6; i++) {
        if (held[i]) {
            PyBuffer_Release(&v[i]);
        }
    }
    return result;
}

PyDoc_STRVAR(DaqpLane_doc,
"DaqpLane(gather, targets, A, b, c, P, m, n, zero, x, y, quadprog, defaults, settings)\n\n"
"A compiled LP's or QP's whole DAQP solve in one call: lane(sources, info) -> code runs\n"
"gather(sources, targets) (the parameters into the dense A, b, c and P, all among the\n"
"targets; P None for an LP), then DAQP's daqp_quadprog (at the address `quadprog`, with\n"
"daqp_default_settings at `defaults` and the dict `settings` of daqp.solve's keywords\n"
"over them) on min 1/2 x'Px + c'x s.t. A x <= b, the first `zero` rows equalities, then,\n"
"on an optimum, certify's checks.  Writes x, y (DAQP's multipliers: the conic dual) and\n"
"info as LPLane's.  Returns 0 for DAQP's exit flags 1 and 2 (optimal, soft optimal),\n"
"else the exit flag.  The arrays are checked when the lane is made and at each call.");

static PyTypeObject DaqpLaneType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "forcedist._kernel.DaqpLane",
    .tp_basicsize = sizeof(DaqpLaneObject),
    .tp_dealloc = (destructor)DaqpLane_dealloc,
    .tp_call = (ternaryfunc)DaqpLane_call,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = DaqpLane_doc,
    .tp_new = DaqpLane_new,
};

/* ----- Express: a stance's parameter values, a lane and the check in one call ---------- */

typedef struct {
    PyObject_HEAD
    PyObject *values;     /* stance_values' leading arguments (G, w, a, b) */
    PyObject *directions; /* stance_values' directions (None: the cone) */
    double mu_scale;
    PyObject *lane;       /* an LPLane or DaqpLane (any callable lane(sources, info)) */
    PyObject *sources;    /* the lane's sources, tuple, the frames' slots to be set */
    Py_ssize_t *frame_slots;
    Py_ssize_t frames;
    PyObject *info;       /* float64 (7,) */
    PyObject *offset;     /* float64 (1,): the objective's constant, after the gather */
    double tol;
    PyObject *x;          /* the lane's answer */
    Py_ssize_t start;
    int kind;             /* check's friction form */
    double scale, loaded;
    PyObject *check_directions;
    /* the answer it builds itself (answer=, NULL: none): the Solution type, its method,
     * friction and solver names, the certificate's "certified_by", the objective's power
     * of the load scale and whether the objective is minimised */
    PyObject *solution_type, *method, *friction, *route, *certified_by;
    int power, minimise;
    /* a verdict's answer (marginal >= 0): stable where the primal proof's margin is above
     * marginal times the load scale; whether the program minimises (its dual bound) */
    double marginal;
    int program_minimise;
} ExpressObject;

static void Express_dealloc(ExpressObject *self) {
    Py_XDECREF(self->values);
    Py_XDECREF(self->directions);
    Py_XDECREF(self->lane);
    Py_XDECREF(self->sources);
    Py_XDECREF(self->info);
    Py_XDECREF(self->offset);
    Py_XDECREF(self->x);
    Py_XDECREF(self->check_directions);
    Py_XDECREF(self->solution_type);
    Py_XDECREF(self->method);
    Py_XDECREF(self->friction);
    Py_XDECREF(self->route);
    Py_XDECREF(self->certified_by);
    PyMem_Free(self->frame_slots);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *Express_new(PyTypeObject *type, PyObject *args, PyObject *kwds) {
    PyObject *values, *directions, *lane, *sources, *slots, *info, *offset, *x, *cdir;
    PyObject *answer = Py_None;
    double mu_scale, tol, scale, loaded;
    Py_ssize_t start;
    int kind;
    static char *kwlist[] = {"values", "directions", "mu_scale", "lane", "sources",
                             "frame_slots", "info", "offset", "tol", "x", "start", "kind",
                             "scale", "check_directions", "loaded", "answer", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!OdOO!O!OOdOnidOd|O", kwlist,
                                     &PyTuple_Type, &values, &directions, &mu_scale, &lane,
                                     &PyTuple_Type, &sources, &PyTuple_Type, &slots, &info,
                                     &offset, &tol, &x, &start, &kind, &scale, &cdir, &loaded,
                                     &answer)) {
        return NULL;
    }
    if (PyTuple_GET_SIZE(values) != 4 || !PyCallable_Check(lane)) {
        PyErr_SetString(PyExc_ValueError, "values must be (G, w, a, b) and lane callable");
        return NULL;
    }
    PyObject *spec[5] = {NULL, NULL, NULL, NULL, NULL};
    int power = 0, minimise = 1, program_minimise = 1;
    double marginal = -1.0;
    if (answer != Py_None) {
        if (!PyArg_ParseTuple(answer, "O!UUUUip|dp", &PyType_Type, &spec[0], &spec[1],
                              &spec[2], &spec[3], &spec[4], &power, &minimise, &marginal,
                              &program_minimise)) {
            return NULL;
        }
        if (power < 0 || power > 2) {
            PyErr_SetString(PyExc_ValueError, "the objective's power must be 0, 1 or 2");
            return NULL;
        }
    }
    const Py_ssize_t count = PyTuple_GET_SIZE(slots), ns = PyTuple_GET_SIZE(sources);
    ExpressObject *self = (ExpressObject *)type->tp_alloc(type, 0);
    if (self == NULL) {
        return NULL;
    }
    self->frame_slots = PyMem_Malloc((size_t)(count + 1) * sizeof(Py_ssize_t));
    if (self->frame_slots == NULL) {
        Py_DECREF(self);
        return PyErr_NoMemory();
    }
    for (Py_ssize_t k = 0; k < count; k++) {
        const Py_ssize_t at = PyLong_AsSsize_t(PyTuple_GET_ITEM(slots, k));
        if (at == -1 && PyErr_Occurred()) {
            Py_DECREF(self);
            return NULL;
        }
        if (at < 0 || at >= ns) {
            PyErr_SetString(PyExc_ValueError, "a frame slot is out of the sources' range");
            Py_DECREF(self);
            return NULL;
        }
        self->frame_slots[k] = at;
    }
    self->frames = count;
    PyObject *held[8] = {values, directions, lane, sources, info, offset, x, cdir};
    for (int i = 0; i < 8; i++) {
        Py_INCREF(held[i]);
    }
    self->values = values;
    self->directions = directions;
    self->lane = lane;
    self->sources = sources;
    self->info = info;
    self->offset = offset;
    self->x = x;
    self->check_directions = cdir;
    self->mu_scale = mu_scale;
    self->tol = tol;
    self->start = start;
    self->kind = kind;
    self->scale = scale;
    self->loaded = loaded;
    self->solution_type = Py_XNewRef(spec[0]);  /* (all NULL without answer=) */
    self->method = Py_XNewRef(spec[1]);
    self->friction = Py_XNewRef(spec[2]);
    self->route = Py_XNewRef(spec[3]);
    self->certified_by = Py_XNewRef(spec[4]);
    self->power = power;
    self->minimise = minimise;
    self->marginal = marginal;
    self->program_minimise = program_minimise;
    Buf probe[3];
    const Py_ssize_t sizes[3] = {7, 1, -1};
    PyObject *arrays[3] = {info, offset, x};
    for (int i = 0; i < 3; i++) {
        if (get_doubles(arrays[i], &probe[i], sizes[i], i == 0 ? "info" : i == 1 ? "offset"
                                                                        : "x") < 0) {
            for (int j = 0; j <= i; j++) {
                release(&probe[j]);
            }
            Py_DECREF(self);
            return NULL;
        }
    }
    for (int i = 0; i < 3; i++) {
        release(&probe[i]);
    }
    return (PyObject *)self;
}

/* A new tuple of `items`' references (n of them). */
static PyObject *pack(PyObject *const *items, Py_ssize_t n) {
    PyObject *t = PyTuple_New(n);
    if (t == NULL) {
        return NULL;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        Py_INCREF(items[i]);
        PyTuple_SET_ITEM(t, i, items[i]);
    }
    return t;
}

static PyObject *solution_fields[13];
static const char *const solution_names[13] = {
    "method", "friction", "solver", "status", "forces", "objective", "metrics", "verified",
    "violations", "solve_time_s", "build_time_s", "extras", "message"};
#define ANSWER_KEYS 24
static PyObject *answer_keys[ANSWER_KEYS];
static const char *const answer_names[ANSWER_KEYS] = {
    "kind", "optimal", "certified", "primal", "dual", "gap", "tol", "by", "duals", "kkt",
    "certified_by", "force_N", "length_m", "origin_m", "scale", "cached", "stable",
    "verdict", "primal", "margin_N", "force_closure", "margin_bounds_N", "verdict_proof",
    "margin"};

/* A dict of n (key, value) pairs, the values' references stolen (NULL among them: NULL,
 * every value released). */
static PyObject *dict_of(PyObject *const *keys, PyObject **values, int n) {
    PyObject *d = PyDict_New();
    int ok = d != NULL;
    for (int i = 0; i < n; i++) {
        ok = ok && values[i] != NULL && PyDict_SetItem(d, keys[i], values[i]) == 0;
    }
    for (int i = 0; i < n; i++) {
        Py_XDECREF(values[i]);
    }
    if (!ok) {
        Py_XDECREF(d);
        return NULL;
    }
    return d;
}

/* The express lane's answer, as forcedist.formulations.express.Express.__call__ makes it
 * from the fused call's results (the same fields in the same order, the same records):
 * the Solution, built without its __init__ (its fields set in one __dict__, status
 * "optimal" known valid); Py_None (a new reference) where the forces are not verified or
 * the objective is not finite (the caller then decides, as the Python lane does); NULL
 * with an exception set. */
static PyObject *express_answer(ExpressObject *self, PyObject *checked, PyObject *forces,
                                PyObject *centroid, const double *r, double optimum,
                                double force, double length, double elapsed, double lower,
                                double off) {
    const int verdict = self->marginal >= 0.0;
    /* a verdict's objective is 0; its margin (N) the optimum times the load scale */
    const double objective = verdict ? 0.0 : optimum * pow(force, (double)self->power);
    const double margin_N = optimum * force;
    PyObject *verified = PyTuple_GET_ITEM(checked, 0);
    if (verified != Py_True || !isfinite(objective) ||
        (verdict && !(lower > self->marginal * force && isfinite(margin_N)))) {
        Py_RETURN_NONE;
    }
    Buf c = {0};
    if (get_doubles(centroid, &c, 3, "centroid") < 0) {
        return NULL;
    }
    const double *o = DATA(c);
    PyObject *origin = Py_BuildValue("[ddd]", o[0], o[1], o[2]);
    release(&c);
    PyObject **K = answer_keys;
    PyObject *kkt_values[7] = {Py_NewRef(K[1]), Py_NewRef(Py_True), PyFloat_FromDouble(r[1]),
                               PyFloat_FromDouble(r[2]), PyFloat_FromDouble(r[3]),
                               PyFloat_FromDouble(self->tol), Py_NewRef(K[8])};
    PyObject *kkt_keys[7] = {K[0], K[2], K[3], K[4], K[5], K[6], K[7]};
    PyObject *kkt = dict_of(kkt_keys, kkt_values, 7);
    PyObject *scale_values[3] = {PyFloat_FromDouble(force), PyFloat_FromDouble(length),
                                 origin};
    PyObject *scale_keys[3] = {K[11], K[12], K[13]};
    PyObject *scale = dict_of(scale_keys, scale_values, 3);
    PyObject *extras;
    if (verdict) {  /* margin_verdict's records of a stable stance, by its primal proof */
        const double dual_objective = r[5] + off;
        const double upper = (self->program_minimise ? dual_objective : -dual_objective) *
                             force;
        PyObject *extras_values[10] = {
            kkt, Py_NewRef(self->certified_by), Py_NewRef(K[16]), PyFloat_FromDouble(margin_N),
            Py_NewRef(Py_False), Py_BuildValue("[dd]", lower, upper), Py_NewRef(K[18]),
            PyFloat_FromDouble(margin_N / force), scale, Py_NewRef(Py_True)};
        PyObject *extras_keys[10] = {K[9], K[10], K[17], K[19], K[20], K[21], K[22], K[23],
                                     K[14], K[15]};
        extras = dict_of(extras_keys, extras_values, 10);
    } else {
        PyObject *extras_values[4] = {kkt, Py_NewRef(self->certified_by), scale,
                                      Py_NewRef(Py_True)};
        PyObject *extras_keys[4] = {K[9], K[10], K[14], K[15]};
        extras = dict_of(extras_keys, extras_values, 4);
    }
    if (extras == NULL) {
        return NULL;
    }
    PyTypeObject *type = (PyTypeObject *)self->solution_type;
    PyObject *fields = PyDict_New();
    PyObject *empty = PyTuple_New(0);
    PyObject *sol = empty != NULL ? type->tp_new(type, empty, NULL) : NULL;
    Py_XDECREF(empty);
    if (fields == NULL || sol == NULL) {
        Py_XDECREF(fields);
        Py_XDECREF(sol);
        Py_DECREF(extras);
        return NULL;
    }
    /* Solution's fields, in their order */
    PyObject *items[13][2] = {
        {solution_fields[0], self->method}, {solution_fields[1], self->friction},
        {solution_fields[2], self->route}, {solution_fields[3], K[1]},
        {solution_fields[4], forces}, {solution_fields[5], NULL},
        {solution_fields[6], PyTuple_GET_ITEM(checked, 2)}, {solution_fields[7], Py_True},
        {solution_fields[8], PyTuple_GET_ITEM(checked, 1)}, {solution_fields[9], NULL},
        {solution_fields[10], NULL}, {solution_fields[11], extras},
        {solution_fields[12], Py_None}};
    PyObject *numbers[3] = {PyFloat_FromDouble(objective), PyFloat_FromDouble(elapsed),
                            PyFloat_FromDouble(0.0)};
    items[5][1] = numbers[0];
    items[9][1] = numbers[1];
    items[10][1] = numbers[2];
    int ok = numbers[0] != NULL && numbers[1] != NULL && numbers[2] != NULL;
    for (int i = 0; i < 13 && ok; i++) {
        ok = PyDict_SetItem(fields, items[i][0], items[i][1]) == 0;
    }
    for (int i = 0; i < 3; i++) {
        Py_XDECREF(numbers[i]);
    }
    Py_DECREF(extras);
    if (ok) {
        ok = PyObject_GenericSetDict(sol, fields, NULL) == 0;
    }
    Py_DECREF(fields);
    if (!ok) {
        Py_DECREF(sol);
        return NULL;
    }
    return sol;
}

static PyObject *Express_call(ExpressObject *self, PyObject *args, PyObject *kwds) {
    PyObject *moment_rows, *wrench, *axes, *normals, *mus, *V, *forces, *centroid = Py_None;
    PyObject *grasp_pinv = Py_None;
    double size, force, residual_tol, force_tol;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "an Express takes positional arguments");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "OdOdOOOOOdd|OO", &moment_rows, &size, &wrench, &force, &axes,
                          &normals, &mus, &V, &forces, &residual_tol, &force_tol, &centroid,
                          &grasp_pinv)) {
        return NULL;
    }
    const double length = size < 1e-12 ? 1e-12 : size;
    PyObject *result = NULL, *call = NULL, *got = NULL, *sources = NULL;
    /* 1. the stance's values into G, w, a, b */
    {
        PyObject *v[4];
        for (Py_ssize_t i = 0; i < 4; i++) {
            v[i] = PyTuple_GET_ITEM(self->values, i);
        }
        got = stance_values_impl(v[0], v[1], v[2], v[3], moment_rows, length, wrench, force,
                                 self->directions, axes, normals, mus, self->mu_scale);
        if (got == NULL) {
            return NULL;
        }
        Py_CLEAR(got);
    }
    /* 2. the lane, the frames in their slots */
    const Py_ssize_t ns = PyTuple_GET_SIZE(self->sources);
    sources = PyTuple_New(ns);  /* a fresh tuple: the template is never written */
    if (sources == NULL) {
        return NULL;
    }
    for (Py_ssize_t i = 0; i < ns; i++) {
        PyObject *item = PyTuple_GET_ITEM(self->sources, i);
        Py_INCREF(item);
        PyTuple_SET_ITEM(sources, i, item);
    }
    for (Py_ssize_t k = 0; k < self->frames; k++) {
        const Py_ssize_t at = self->frame_slots[k];
        PyObject *old = PyTuple_GET_ITEM(sources, at);
        Py_INCREF(axes);
        PyTuple_SET_ITEM(sources, at, axes);
        Py_DECREF(old);
    }
    PyObject *items2[2] = {sources, self->info};
    call = pack(items2, 2);
    Py_CLEAR(sources);
    if (call == NULL) {
        return NULL;
    }
    struct timespec t0, t1;
    timespec_get(&t0, TIME_UTC);
    got = PyObject_Call(self->lane, call, NULL);
    timespec_get(&t1, TIME_UTC);
    Py_CLEAR(call);
    if (got == NULL) {
        return NULL;
    }
    const long code = PyLong_AsLong(got);
    Py_CLEAR(got);
    if (code == -1 && PyErr_Occurred()) {
        return NULL;
    }
    Buf info = {0}, offset = {0};
    if (get_doubles(self->info, &info, 7, "info") < 0 ||
        get_doubles(self->offset, &offset, 1, "offset") < 0) {
        goto done;
    }
    const double *r = DATA(info);
    const double tol = self->tol;
    /* certify.within's rule: primal, dual and gap within tol, the gap finite */
    if (code != 0 || r[0] != 1.0 || !(r[1] <= tol && r[2] <= tol && r[3] <= tol &&
                                      isfinite(r[3]))) {
        Py_INCREF(Py_None);
        result = Py_None;  /* no certified optimum: the short path decides */
        goto done;
    }
    const double elapsed = (double)(t1.tv_sec - t0.tv_sec) +
                           1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    const double off = DATA(offset)[0];
    PyObject *checked;
    /* 3. the forces out of x and verify's checks (forces None: no check asked) */
    if (forces == Py_None) {
        Py_INCREF(Py_None);
        checked = Py_None;
    } else {
        checked = check_impl(V, self->x, self->start, force, forces, wrench, mus, self->kind,
                             self->scale, self->check_directions, self->loaded * force,
                             Py_None, force, length, residual_tol, force_tol);
        if (checked == NULL) {
            goto done;
        }
    }
    if (self->solution_type != NULL && centroid != Py_None && checked != Py_None) {
        const double optimum = self->minimise ? r[4] + off : -(r[4] + off);
        double lower = NAN;
        if (self->marginal >= 0.0) {  /* a verdict: the primal proof's margin first */
            if (grasp_pinv == Py_None) {
                PyErr_SetString(PyExc_TypeError, "a verdict's answer needs grasp_pinv");
                Py_DECREF(checked);
                goto done;
            }
            PyObject *proof = margin_impl(V, forces, wrench, grasp_pinv, mus, self->kind,
                                          self->scale, self->check_directions);
            if (proof == NULL) {
                Py_DECREF(checked);
                goto done;
            }
            lower = PyFloat_AsDouble(PyTuple_GET_ITEM(proof, 0));
            Py_DECREF(proof);
            if (lower == -1.0 && PyErr_Occurred()) {
                Py_DECREF(checked);
                goto done;
            }
        }
        result = express_answer(self, checked, forces, centroid, r, optimum, force, length,
                                elapsed, lower, off);
        if (result != Py_None) {  /* the Solution, or NULL with the exception set */
            Py_DECREF(checked);
            goto done;
        }
        Py_DECREF(result);  /* not verified or not finite: the caller decides */
        result = NULL;
    }
    result = Py_BuildValue("(ddddddN)", r[1], r[2], r[3], r[4] + off, r[5] + off, elapsed,
                           checked);

done:
    release(&info);
    release(&offset);
    return result;
}

PyDoc_STRVAR(Express_doc,
"Express(values, directions, mu_scale, lane, sources, frame_slots, info, offset, tol, x,\n"
"        start, kind, scale, check_directions, loaded)\n\n"
"An express lane's first step in one call: e(moment_rows, size, wrench, force, axes,\n"
"normals, mus, V, forces, residual_tol, force_tol) runs stance_values(*values,\n"
"moment_rows, max(size, 1e-12), wrench, force, directions, axes, normals, mus, mu_scale)\n"
"(values: the kept (G, w, a, b)), then lane(sources with axes in the frame slots, info),\n"
"then, where the lane's answer is certified within tol (primal, dual, gap, the gap\n"
"finite), check(V, x, start, force, forces, wrench, mus, kind, scale, check_directions,\n"
"loaded * force, None, force, size, residual_tol, force_tol) unless forces is None.\n"
"Returns None without a certified optimum, else (primal, dual, gap, objective, dual\n"
"objective (both with offset[0]), the lane's seconds, check's answer or None).");

static PyTypeObject ExpressType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "forcedist._kernel.Express",
    .tp_basicsize = sizeof(ExpressObject),
    .tp_dealloc = (destructor)Express_dealloc,
    .tp_call = (ternaryfunc)Express_call,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = Express_doc,
    .tp_new = Express_new,
};

PyDoc_STRVAR(daqp_batch_doc,
"daqp_batch(quadprog, defaults, settings, A, b, c, P, zero, x, y, flags, iterations)\n\n"
"DAQP (as DaqpLane calls it) on N dense instances of one structure, the GIL released for\n"
"all of them: A (N, m, n), b (N, m), c (N, n), P (N, n, n) or None (LPs); writes x\n"
"(N, n), y (N, m), DAQP's exit flags and iteration counts (int64 (N,)).");

static PyObject *daqp_batch(PyObject *self, PyObject *args) {
    (void)self;
    unsigned long long quadprog, defaults;
    PyObject *options, *o[9];
    Py_ssize_t zero;
    if (!PyArg_ParseTuple(args, "KKO!OOOOnOOOO", &quadprog, &defaults, &PyDict_Type, &options,
                          &o[0], &o[1], &o[2], &o[3], &zero, &o[4], &o[5], &o[6], &o[7])) {
        return NULL;
    }
    if (quadprog == 0 || defaults == 0) {
        PyErr_SetString(PyExc_ValueError, "need DAQP's entry points");
        return NULL;
    }
    DaqpSettings settings;
    if (daqp_settings(options, (daqp_defaults_fn)(uintptr_t)defaults, &settings) < 0) {
        return NULL;
    }
    static const char *names[8] = {"A", "b", "c", "P", "x", "y", "flags", "iterations"};
    Py_buffer v[8];
    int held[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    PyObject *result = NULL;
    double *blower = NULL;
    int *sense = NULL;
    for (int i = 0; i < 8; i++) {
        if (i == 3 && o[3] == Py_None) {
            continue;
        }
        if (get_view(o[i], &v[i], PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                     (i >= 4 ? PyBUF_WRITABLE : 0)) < 0) {
            goto done;
        }
        held[i] = 1;
        const int ok = i >= 6 ? is_int64(&v[i])
                              : (v[i].format != NULL && strcmp(v[i].format, "d") == 0);
        if (!ok) {
            PyErr_Format(PyExc_TypeError, "%s must be %s", names[i],
                         i >= 6 ? "int64" : "float64");
            goto done;
        }
    }
    if (v[0].ndim != 3) {
        PyErr_SetString(PyExc_ValueError, "A must be (N, m, n)");
        goto done;
    }
    {
        const Py_ssize_t N = v[0].shape[0], m = v[0].shape[1], n = v[0].shape[2];
        const Py_ssize_t counts[8] = {N * m * n, N * m, N * n, N * n * n, N * n, N * m, N, N};
        for (int i = 0; i < 8; i++) {
            if (held[i] && v[i].len != counts[i] * 8) {
                PyErr_Format(PyExc_ValueError, "%s must have %zd values", names[i], counts[i]);
                goto done;
            }
        }
        if (m < 1 || n < 1 || zero < 0 || zero > m) {
            PyErr_SetString(PyExc_ValueError, "need 0 <= zero <= m and m, n >= 1");
            goto done;
        }
        blower = PyMem_Malloc((size_t)m * sizeof(double));
        sense = PyMem_Malloc((size_t)m * sizeof(int));
        if (blower == NULL || sense == NULL) {
            PyErr_NoMemory();
            goto done;
        }
        double *A = v[0].buf, *b = v[1].buf, *c = v[2].buf;
        double *P = held[3] ? v[3].buf : NULL, *x = v[4].buf, *y = v[5].buf;
        long long *flags = v[6].buf, *iterations = v[7].buf;
        const daqp_quadprog_fn call = (daqp_quadprog_fn)(uintptr_t)quadprog;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < N; k++) {
            int its = 0;
            flags[k] = daqp_run(call, &settings, A + k * m * n, b + k * m, c + k * n,
                                P == NULL ? NULL : P + k * n * n, m, n, zero, x + k * n,
                                y + k * m, blower, sense, &its);
            iterations[k] = its;
        }
        Py_END_ALLOW_THREADS
        Py_INCREF(Py_None);
        result = Py_None;
    }

done:
    PyMem_Free(blower);
    PyMem_Free(sense);
    for (int i = 0; i < 8; i++) {
        if (held[i]) {
            PyBuffer_Release(&v[i]);
        }
    }
    return result;
}

/* A writable float64 C-contiguous view of `o` of N rows, *per values each, into *view: 0;
 * -1 (the view released) with a ValueError naming `what` when it is not such an array. */
static int rows_view(PyObject *o, Py_ssize_t N, Py_buffer *view, Py_ssize_t *per,
                     const char *what) {
    if (get_view(o, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
        return -1;
    }
    const Py_ssize_t total = view->len / 8;
    if (view->format == NULL || strcmp(view->format, "d") != 0 || (N > 0 && total % N != 0) ||
        (N == 0 && total != 0)) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_ValueError, "%s must be float64 with N times an array's values",
                     what);
        return -1;
    }
    *per = N > 0 ? total / N : 0;
    return 0;
}

/* Copy the array `o` (float64, C-contiguous, `per` values) to `to`: 0; -1 when `o` is not
 * such an array (an exception set only where `o` has no buffer at all). */
static int copy_row(PyObject *o, double *to, Py_ssize_t per) {
    Py_buffer v;
    if (get_view(o, &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        return -1;
    }
    const int ok = v.format != NULL && strcmp(v.format, "d") == 0 && v.len == per * 8;
    if (ok) {
        memcpy(to, v.buf, (size_t)per * sizeof(double));
    }
    PyBuffer_Release(&v);
    return ok ? 0 : -1;
}

PyDoc_STRVAR(stack_doc,
"stack(arrays, out) -> None\n\n"
"Copy N float64 C-contiguous arrays of one size, in order, into out (float64, N times\n"
"that size): np.concatenate's work for many small arrays without its per-array\n"
"checks (0.25 us an array there).  ValueError when an array is not float64 of the size.");

static PyObject *stack(PyObject *self, PyObject *args) {
    PyObject *oseq, *oout;
    if (!PyArg_ParseTuple(args, "OO", &oseq, &oout)) {
        return NULL;
    }
    PyObject *fast = PySequence_Fast(oseq, "arrays must be a sequence");
    if (fast == NULL) {
        return NULL;
    }
    PyObject *result = NULL;
    Py_buffer out;
    int out_held = 0;
    const Py_ssize_t N = PySequence_Fast_GET_SIZE(fast);
    Py_ssize_t per;
    if (rows_view(oout, N, &out, &per, "out") < 0) {
        goto done;
    }
    out_held = 1;
    PyObject **items = PySequence_Fast_ITEMS(fast);
    double *to = out.buf;
    for (Py_ssize_t k = 0; k < N; k++) {
        if (copy_row(items[k], to + k * per, per) < 0) {
            if (!PyErr_Occurred()) {
                PyErr_Format(PyExc_ValueError, "arrays[%zd] must be float64 with %zd values",
                             k, per);
            }
            goto done;
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;

done:
    if (out_held) {
        PyBuffer_Release(&out);
    }
    Py_DECREF(fast);
    return result;
}

PyDoc_STRVAR(stack_alike_doc,
"stack_alike(objects, cls, sized, n, absent, fields, outs) -> int\n\n"
"One pass over N objects that should be alike: each an instance of cls, len() of its\n"
"attribute `sized` n, each attribute named in `absent` None or False, and each attribute\n"
"named in `fields` (a tuple of names) a float64 C-contiguous array copied, in order, into\n"
"the matching array of `outs` (float64, N times that array's size): what stacking\n"
"objects' arrays takes, each object's attributes read once and no list made.  Returns -1\n"
"when all N fit, else the index of the first that does not (outs then written only up to\n"
"it; nothing raised: the caller takes its general path).");

static PyObject *stack_alike(PyObject *self, PyObject *args) {
    PyObject *oseq, *cls, *sized, *absent, *fields, *outs;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "OOUnO!O!O!", &oseq, &cls, &sized, &n, &PyTuple_Type, &absent,
                          &PyTuple_Type, &fields, &PyTuple_Type, &outs)) {
        return NULL;
    }
    if (!PyType_Check(cls)) {
        PyErr_SetString(PyExc_TypeError, "cls must be a type");
        return NULL;
    }
    const Py_ssize_t F = PyTuple_GET_SIZE(fields);
    if (PyTuple_GET_SIZE(outs) != F || F > 16) {
        PyErr_SetString(PyExc_ValueError, "fields and outs must match (at most 16)");
        return NULL;
    }
    PyObject *fast = PySequence_Fast(oseq, "objects must be a sequence");
    if (fast == NULL) {
        return NULL;
    }
    const Py_ssize_t N = PySequence_Fast_GET_SIZE(fast);
    Py_buffer out[16];
    Py_ssize_t per[16];
    int held = 0;
    PyObject *result = NULL;
    for (; held < F; held++) {
        char what[32];
        snprintf(what, sizeof what, "outs[%zd]", (Py_ssize_t)held);
        if (rows_view(PyTuple_GET_ITEM(outs, held), N, &out[held], &per[held], what) < 0) {
            goto done;
        }
    }
    for (Py_ssize_t j = 0; j < PyTuple_GET_SIZE(absent) + F; j++) {
        PyObject *name = j < F ? PyTuple_GET_ITEM(fields, j)
                               : PyTuple_GET_ITEM(absent, j - F);
        if (!PyUnicode_Check(name)) {
            PyErr_SetString(PyExc_TypeError, "attribute names must be str");
            goto done;
        }
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    Py_ssize_t misfit = -1;
    for (Py_ssize_t k = 0; k < N && misfit < 0; k++) {
        PyObject *o = items[k];
        if (!PyObject_TypeCheck(o, (PyTypeObject *)cls)) {
            misfit = k;
            break;
        }
        PyObject *v = PyObject_GetAttr(o, sized);
        const Py_ssize_t len = v == NULL ? -1 : PyObject_Length(v);
        Py_XDECREF(v);
        if (len != n) {
            PyErr_Clear();
            misfit = k;
            break;
        }
        for (Py_ssize_t j = 0; j < PyTuple_GET_SIZE(absent); j++) {
            v = PyObject_GetAttr(o, PyTuple_GET_ITEM(absent, j));
            const int none = v == Py_None || v == Py_False;
            Py_XDECREF(v);
            if (!none) {
                PyErr_Clear();
                misfit = k;
                break;
            }
        }
        for (Py_ssize_t j = 0; j < F && misfit < 0; j++) {
            v = PyObject_GetAttr(o, PyTuple_GET_ITEM(fields, j));
            const int ok = v != NULL &&
                           copy_row(v, (double *)out[j].buf + k * per[j], per[j]) == 0;
            Py_XDECREF(v);
            if (!ok) {
                PyErr_Clear();
                misfit = k;
            }
        }
    }
    result = PyLong_FromSsize_t(misfit);

done:
    for (int j = 0; j < held; j++) {
        PyBuffer_Release(&out[j]);
    }
    Py_DECREF(fast);
    return result;
}

static PyMethodDef methods[] = {
    {"lp_solve", lp_solve, METH_VARARGS, lp_solve_doc},
    {"daqp_batch", daqp_batch, METH_VARARGS, daqp_batch_doc},
    {"stance_values", stance_values, METH_VARARGS, stance_values_doc},
    {"gather", gather, METH_VARARGS, gather_doc},
    {"certify", certify, METH_VARARGS, certify_doc},
    {"certify_many", certify_many, METH_VARARGS, certify_many_doc},
    {"lp_gathered", lp_gathered, METH_VARARGS, lp_gathered_doc},
    {"verify", verify, METH_VARARGS, verify_doc},
    {"stack", stack, METH_VARARGS, stack_doc},
    {"stack_alike", stack_alike, METH_VARARGS, stack_alike_doc},
    {"check", check, METH_VARARGS, check_doc},
    {"friction_rows", friction_rows, METH_VARARGS, friction_rows_doc},
    {"margin", margin, METH_VARARGS, margin_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "forcedist._kernel",
    "forcedist's per-solve checks and parameters in compiled code (see _kernel.c).", -1,
    methods, NULL, NULL, NULL, NULL,
};

/* The records' keys, interned once (-1 with the exception set). */
static int intern_all(const char *const *names, PyObject **out, int count) {
    for (int i = 0; i < count; i++) {
        out[i] = PyUnicode_InternFromString(names[i]);
        if (out[i] == NULL) {
            return -1;
        }
    }
    return 0;
}

PyMODINIT_FUNC PyInit__kernel(void) {
#ifdef FD_NUMPY
    import_array();
#endif
    if (PyType_Ready(&GatherType) < 0 || PyType_Ready(&LPLaneType) < 0 ||
        PyType_Ready(&DaqpLaneType) < 0 || PyType_Ready(&ExpressType) < 0) {
        return NULL;
    }
    if (intern_all(check_names, check_keys, 9) < 0 ||
        intern_all(answer_names, answer_keys, ANSWER_KEYS) < 0 ||
        intern_all(solution_names, solution_fields, 13) < 0) {
        return NULL;
    }
    PyObject *mod = PyModule_Create(&module);
    if (mod == NULL) {
        return NULL;
    }
    Py_INCREF(&GatherType);
    if (PyModule_AddObject(mod, "Gather", (PyObject *)&GatherType) < 0) {
        Py_DECREF(&GatherType);
        Py_DECREF(mod);
        return NULL;
    }
    Py_INCREF(&LPLaneType);
    if (PyModule_AddObject(mod, "LPLane", (PyObject *)&LPLaneType) < 0) {
        Py_DECREF(&LPLaneType);
        Py_DECREF(mod);
        return NULL;
    }
    Py_INCREF(&DaqpLaneType);
    if (PyModule_AddObject(mod, "DaqpLane", (PyObject *)&DaqpLaneType) < 0) {
        Py_DECREF(&DaqpLaneType);
        Py_DECREF(mod);
        return NULL;
    }
    Py_INCREF(&ExpressType);
    if (PyModule_AddObject(mod, "Express", (PyObject *)&ExpressType) < 0) {
        Py_DECREF(&ExpressType);
        Py_DECREF(mod);
        return NULL;
    }
#ifdef FD_NUMPY
    const long reads_numpy = 1;
#else
    const long reads_numpy = 0;
#endif
    if (PyModule_AddIntConstant(mod, "READS_NUMPY", reads_numpy) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
