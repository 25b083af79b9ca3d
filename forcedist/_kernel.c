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
 * Each computes what its numpy version computes, in the same order of
 * operations where it matters (the results agree to rounding; the tests hold
 * them to it), and all are pure functions of their arguments.  Arrays come
 * through the buffer protocol: C-contiguous float64 (the callers' arrays are),
 * anything else is a TypeError.  Nothing here imports numpy or keeps state.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#include "_lp.h"

/* Entries past this mean a diverged back-end (certify.HUGE). */
#define HUGE_ENTRY 1e100

typedef struct {
    Py_buffer view;
    int held;
} Buf;

static int get_doubles(PyObject *obj, Buf *buf, Py_ssize_t expected, const char *name) {
    buf->held = 0;
    if (PyObject_GetBuffer(obj, &buf->view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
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
    Py_ssize_t sizes_small[64];
    Py_ssize_t *sizes = sizes_small;
    Py_ssize_t cones = 0;

    if (get_doubles(ox, &x, -1, "x") < 0 || get_doubles(oy, &y, -1, "y") < 0) {
        goto done;
    }
    const Py_ssize_t n = COUNT(x), m = COUNT(y);
    if (get_doubles(oA, &A, m * n, "A") < 0 || get_doubles(ob, &b, m, "b") < 0 ||
        get_doubles(oc, &c, n, "c") < 0) {
        goto done;
    }
    const int quadratic = oP != Py_None;
    if (quadratic && get_doubles(oP, &P, n * n, "P") < 0) {
        goto done;
    }
    if (!PyTuple_Check(osoc)) {
        PyErr_SetString(PyExc_TypeError, "soc must be a tuple of cone sizes");
        goto done;
    }
    cones = PyTuple_GET_SIZE(osoc);
    if (cones > 64) {
        sizes = PyMem_Malloc(sizeof(Py_ssize_t) * (size_t)cones);
        if (sizes == NULL) {
            PyErr_NoMemory();
            goto done;
        }
    }
    Py_ssize_t total = zero + nonneg;
    for (Py_ssize_t k = 0; k < cones; k++) {
        Py_ssize_t q = PyLong_AsSsize_t(PyTuple_GET_ITEM(osoc, k));
        if (q == -1 && PyErr_Occurred()) {
            goto done;
        }
        if (q < 1) {
            PyErr_SetString(PyExc_ValueError, "a second-order cone has at least one row");
            goto done;
        }
        sizes[k] = q;
        total += q;
    }
    if (zero < 0 || nonneg < 0 || total != m) {
        PyErr_Format(PyExc_ValueError, "the cone has %zd rows, y has %zd", total, m);
        goto done;
    }

    const double *Ad = DATA(A), *bd = DATA(b), *cd = DATA(c), *xd = DATA(x), *yd = DATA(y);
    const double *Pd = quadratic ? DATA(P) : NULL;
    const double x_norm = inf_norm(xd, n), y_norm = inf_norm(yd, m);
    if (!(x_norm < HUGE_ENTRY && y_norm < HUGE_ENTRY)) {
        Py_INCREF(Py_None);
        result = Py_None;
        goto done;
    }
    work = PyMem_Malloc(sizeof(double) * (size_t)(m + 2 * n + 1));
    if (work == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    double *s = work, *residual = work + m, *Px = work + m + n;

    /* s = b - A x; residual = A'y + c + P x */
    for (Py_ssize_t j = 0; j < n; j++) {
        residual[j] = 0.0;
    }
    for (Py_ssize_t i = 0; i < m; i++) {
        const double *row = Ad + i * n;
        double dot = 0.0, yi = yd[i];
        for (Py_ssize_t j = 0; j < n; j++) {
            dot += row[j] * xd[j];
            residual[j] += row[j] * yi;
        }
        s[i] = bd[i] - dot;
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
    result = Py_BuildValue("(ddddd)", primal, dual, gap, pobj, dobj);

done:
    if (sizes != sizes_small) {
        PyMem_Free(sizes);
    }
    PyMem_Free(work);
    release(&A);
    release(&b);
    release(&c);
    release(&P);
    release(&x);
    release(&y);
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
    double *work = NULL;
    if (force_set(oV, oq, ow, omu, &V, &q, &w, &mu) < 0) {
        goto done;
    }
    const Py_ssize_t dof = COUNT(q), n = dof / 3;
    Py_ssize_t facets = 0;
    if (friction_form(kind, odir, &dir, &facets) < 0) {
        goto done;
    }
    const int limited = olim != Py_None;
    if (limited && get_doubles(olim, &lim, n, "limits") < 0) {
        goto done;
    }
    work = PyMem_Malloc(sizeof(double) * (size_t)(dof + n));
    if (work == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    const double *Vd = DATA(V), *qd = DATA(q), *wd = DATA(w), *mud = DATA(mu);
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
            const double *u = DATA(dir), mm = scale * mud[i];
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
            const double over = zn - DATA(lim)[i];
            if (over > limit) {
                limit = over;
            }
        }
    }
    const double sum_force = compensated_sum(mags, n);
    PyObject *oratio = loaded ? PyFloat_FromDouble(ratio) : (Py_INCREF(Py_None), Py_None);
    if (oratio == NULL) {
        goto done;
    }
    result = Py_BuildValue("(ddddNddd)", force_res, moment_res, max_force, sum_force, oratio,
                           min_normal, fric, limit);

done:
    PyMem_Free(work);
    release(&V);
    release(&q);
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
    if (PyObject_GetBuffer(oout, &out, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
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

static PyObject *margin(PyObject *self, PyObject *args) {
    PyObject *oV, *oq, *ow, *oG, *omu, *odir;
    int kind;
    double scale;
    if (!PyArg_ParseTuple(args, "OOOOOidO", &oV, &oq, &ow, &oG, &omu, &kind, &scale, &odir)) {
        return NULL;
    }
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
    for (; got_s < ns; got_s++) {
        if (get_doubles(PyTuple_GET_ITEM(osources, got_s), &src[got_s], -1, "a source") < 0) {
            release(&src[got_s]);  /* held when only its format was wrong */
            goto done;
        }
    }
    for (; got_t < nt; got_t++) {
        Buf *t = &dst[got_t];
        t->held = 0;
        if (PyObject_GetBuffer(PyTuple_GET_ITEM(otargets, got_t), &t->view,
                               PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
            goto done;
        }
        t->held = 1;
        if (t->view.format == NULL || strcmp(t->view.format, "d") != 0) {
            PyErr_SetString(PyExc_TypeError, "a target must hold float64 values");
            release(t);
            goto done;
        }
    }
    if (get_doubles(ocoef, &coef, -1, "coef") < 0) {
        goto done;
    }
    if (PyObject_GetBuffer(osizes, &sizes, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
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
    if (PyObject_GetBuffer(oplan, &plan, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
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
    const long long *P = (const long long *)plan.buf;
    for (Py_ssize_t k = 0; k < K; k++) {
        const long long *row = P + 4 * k;
        if (row[0] < 0 || row[0] >= ns || row[2] < 0 || row[2] >= nt || row[1] < 0 ||
            row[1] >= COUNT(src[row[0]]) || row[3] < 0 || row[3] >= COUNT(dst[row[2]])) {
            PyErr_Format(PyExc_ValueError, "plan row %zd is out of range", k);
            goto done;
        }
    }
    const double *c = DATA(coef);
    for (Py_ssize_t k = 0; k < K; k++) {
        const long long *row = P + 4 * k;
        ((double *)dst[row[2]].view.buf)[row[3]] = c[k] * DATA(src[row[0]])[row[1]];
    }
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

PyDoc_STRVAR(stance_values_doc,
"stance_values(G, w, a, b, moment_rows, length, wrench, force, directions, axes, normals,\n"
"              mus, scale) -> None\n\n"
"A stance's shared parameter values in the problem's units\n"
"(forcedist.formulations.convex.StanceProblem.set_stance), written into new arrays:\n"
"G (3, 3n) = moment_rows / length; w (6,) = the wrench's force over force and its moment\n"
"over force * length; with directions (k, 2), a (n k, 3) = friction_rows of m_i = scale\n"
"mus_i (b None); without (None: the cone), a (n, 3) = mus_i n_i and b (n,) =\n"
"sqrt(1 + mus_i^2).  The same operations as the numpy path, in the same order.");

static int get_out(PyObject *obj, Py_buffer *view, Py_ssize_t count, const char *name) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) {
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

static PyObject *stance_values(PyObject *self, PyObject *args) {
    PyObject *oG, *ow, *oa, *ob, *omr, *owr, *odir, *oaxes, *onorm, *omu;
    double length, force, scale;
    if (!PyArg_ParseTuple(args, "OOOOOdOdOOOOd", &oG, &ow, &oa, &ob, &omr, &length, &owr,
                          &force, &odir, &oaxes, &onorm, &omu, &scale)) {
        return NULL;
    }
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

PyDoc_STRVAR(lp_solve_doc,
"lp_solve(A, b, c, m, n, zero, x, y, status, iterations, max_iterations, basis=None)\n\n"
"forcedist's own LP solver (_lp.c) on N instances of min c'x s.t. A[:zero] x = b[:zero],\n"
"A[zero:] x <= b[zero:]: A (N, m, n) dense, b (N, m), c (N, n); writes x (N, n), y (N, m)\n"
"and the int64 status (N,) (0 optimal, 1 infeasible with y a Farkas ray, 2 unbounded with\n"
"x a ray, 3 iteration limit, 4 numerical trouble) and iterations (N,).  max_iterations 0:\n"
"20 (m + n + 1) + 100.  basis: None, or an int64 (n + 2,) state kept between calls: [:n+1]\n"
"a working set, [n+1] the count of warm starts missed in a row.  On entry, when\n"
"basis[0] >= 0, the first instance starts from that working set (an earlier optimum's,\n"
"taken when regular and feasible), and each instance from the one before it; after two\n"
"misses in a row only every 16th instance tries (a failed try costs a factorisation).\n"
"On exit the last optimum's working set (basis[0] = -1 when the last instance was not\n"
"optimal).  The GIL is released while it solves.");

static PyObject *lp_solve(PyObject *self, PyObject *args) {
    PyObject *oA, *ob, *oc, *ox, *oy, *ostatus, *oiter, *obasis = Py_None;
    Py_ssize_t m, n, zero;
    int max_iterations;
    if (!PyArg_ParseTuple(args, "OOOnnnOOOOi|O", &oA, &ob, &oc, &m, &n, &zero, &ox, &oy,
                          &ostatus, &oiter, &max_iterations, &obasis)) {
        return NULL;
    }
    if (m < 0 || n < 0 || zero < 0 || zero > m || m > (1 << 20) || n > (1 << 20)) {
        PyErr_SetString(PyExc_ValueError, "need 0 <= zero <= m and sizes below 2**20");
        return NULL;
    }
    Buf A = {0}, b = {0}, c = {0};
    Py_buffer x, y, status, iters, basis;
    int hx = 0, hy = 0, hs = 0, hi = 0, hb = 0;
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
    if (PyObject_GetBuffer(ostatus, &status, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                           PyBUF_WRITABLE) < 0) {
        goto done;
    }
    hs = 1;
    if (PyObject_GetBuffer(oiter, &iters, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                           PyBUF_WRITABLE) < 0) {
        goto done;
    }
    hi = 1;
    if (!is_int64(&status) || status.len != N * 8 || !is_int64(&iters) || iters.len != N * 8) {
        PyErr_SetString(PyExc_TypeError, "status and iterations must be int64 (N,)");
        goto done;
    }
    if (obasis != Py_None) {
        if (PyObject_GetBuffer(obasis, &basis, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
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
        for (Py_ssize_t k = 0; k <= n; k++) {  /* out of range: no start */
            ibasis[k] = (pb0[k] >= 0 && pb0[k] <= m) ? (int)pb0[k] : -1;
        }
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
        for (Py_ssize_t k = 0; k < N; k++) {
            int it = 0, warmed = 0;
            int *start = NULL;
            if (ibasis != NULL) {
                start = ibasis;
                if (ibasis[0] >= 0 && misses >= 2 && misses % 16 != 0) {
                    ibasis[0] = -1;  /* skip this try: the working set is rewritten below */
                }
            }
            const int had = start != NULL && start[0] >= 0;
            ps[k] = lp_solve_dense(pA + k * m * n, pb + k * m, pc + k * n, (int)m, (int)n,
                                   (int)zero, px + k * n, py + k * m, max_iterations, &it,
                                   work, iwork, start, &warmed);
            pi[k] = it;
            if (ibasis != NULL) {
                misses = warmed ? 0 : misses + (had || misses > 0);
            }
        }
        Py_END_ALLOW_THREADS
        if (ibasis != NULL) {
            long long *pb0 = basis.buf;
            for (Py_ssize_t k = 0; k <= n; k++) {
                pb0[k] = ibasis[0] < 0 ? -1 : ibasis[k];
            }
            pb0[n + 1] = misses;
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;

done:
    PyMem_RawFree(work);
    PyMem_RawFree(iwork);
    PyMem_RawFree(ibasis);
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

static PyMethodDef methods[] = {
    {"lp_solve", lp_solve, METH_VARARGS, lp_solve_doc},
    {"stance_values", stance_values, METH_VARARGS, stance_values_doc},
    {"gather", gather, METH_VARARGS, gather_doc},
    {"certify", certify, METH_VARARGS, certify_doc},
    {"verify", verify, METH_VARARGS, verify_doc},
    {"friction_rows", friction_rows, METH_VARARGS, friction_rows_doc},
    {"margin", margin, METH_VARARGS, margin_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "forcedist._kernel",
    "forcedist's per-solve checks and parameters in compiled code (see _kernel.c).", -1,
    methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernel(void) { return PyModule_Create(&module); }
