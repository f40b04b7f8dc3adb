/*
 * flexbody.dynamics._compiled_loops: the two generalized-alpha step loops of the
 * prescribed-motion modal system, compiled ahead of time.
 *
 *   generalized_alpha_steps  -- flexbody/dynamics/step_kernel.py (one scene, pivoting)
 *   batched_frame_steps      -- flexbody/dynamics/sweep_kernel.py (B scenes, no pivoting)
 *
 * Each is a translation of the Python function of the same name, operation for
 * operation and with the additions in the same order, so that (built with
 * -ffp-contract=off: no fused multiply-add) it gives the same numbers as the plain
 * Python function and its numba compilation, bit for bit on IEEE double hardware.
 * The Python functions are the specification: their docstrings give the arguments,
 * shapes and units.
 *
 * A plain CPython extension without numpy's C API: the arrays are read through the
 * buffer protocol (C-contiguous float64 "d" or int64 "q"/"l"), their shapes checked
 * before the loop, and every index read from an array (slot rows, monomials, rates,
 * rise-time groups) checked against the array it indexes, so that a wrong argument
 * raises a one-line TypeError / ValueError naming it instead of reading or writing out
 * of bounds.  The loops run with the GIL released.  No global state.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The loops are also compiled for AVX2, chosen at load time where the CPU has it (GCC's
 * function multi-versioning, Linux x86-64): the same IEEE operations on 4 doubles at once
 * where the loop is element-wise (no FMA: "avx2" does not enable it, and -ffp-contract=off
 * forbids contraction anyway; no reassociation: the sums stay in order), so the same bits. */
#ifndef LOOP_CLONES /* -DLOOP_CLONES= builds the baseline only */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define LOOP_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define LOOP_CLONES
#endif
#endif

/* sweep_kernel.PIVOT_FLOOR and N_MONOMIALS (the Python module passes neither) */
#define PIVOT_FLOOR 1e-6
#define N_MONOMIALS 12

/* ------------------------------------------------------------------ buffers */

enum kind { FLOAT64, INT64 };

typedef struct {
    Py_buffer view;
    int held;
} arg_buffer;

static const char *
kind_name(enum kind kind)
{
    return kind == FLOAT64 ? "float64" : "int64";
}

/* 1 if the buffer's format is a native 8-byte float (kind FLOAT64) or signed int. */
static int
format_matches(const Py_buffer *view, enum kind kind)
{
    const char *f = view->format == NULL ? "B" : view->format;
    if (view->itemsize != 8) {
        return 0;
    }
    if (f[0] == '@' || f[0] == '=') {
        f++;
    }
#if PY_LITTLE_ENDIAN
    else if (f[0] == '<') {
        f++;
    }
#else
    else if (f[0] == '>' || f[0] == '!') {
        f++;
    }
#endif
    if (f[0] == '\0' || f[1] != '\0') {
        return 0;
    }
    if (kind == FLOAT64) {
        return f[0] == 'd';
    }
    return f[0] == 'q' || f[0] == 'l';
}

/* Take the buffer of ``obj`` (argument ``name`` of ``func``): C-contiguous, of ``kind``,
 * ``ndim`` dimensions, writable if ``writable``.  0 on success, -1 with an exception. */
static int
get_array(const char *func, const char *name, PyObject *obj, enum kind kind, int ndim,
          int writable, arg_buffer *buf)
{
    if (PyObject_GetBuffer(obj, &buf->view, PyBUF_RECORDS_RO) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError,
                     "%s: argument '%s' must be a %s array (a buffer), got %.100s", func,
                     name, kind_name(kind), Py_TYPE(obj)->tp_name);
        return -1;
    }
    buf->held = 1;
    if (!format_matches(&buf->view, kind)) {
        PyErr_Format(PyExc_TypeError,
                     "%s: argument '%s' must be %s, got buffer format '%s' (%zd-byte items)",
                     func, name, kind_name(kind),
                     buf->view.format == NULL ? "B" : buf->view.format,
                     buf->view.itemsize);
        return -1;
    }
    if (buf->view.ndim != ndim) {
        PyErr_Format(PyExc_ValueError, "%s: argument '%s' must have %d dimension%s, got %d",
                     func, name, ndim, ndim == 1 ? "" : "s", buf->view.ndim);
        return -1;
    }
    if (!PyBuffer_IsContiguous(&buf->view, 'C')) {
        PyErr_Format(PyExc_ValueError,
                     "%s: argument '%s' must be C-contiguous (pass np.ascontiguousarray(%s))",
                     func, name, name);
        return -1;
    }
    if (writable && buf->view.readonly) {
        PyErr_Format(PyExc_ValueError, "%s: argument '%s' must be writable (it is read-only)",
                     func, name);
        return -1;
    }
    return 0;
}

static void
release_all(arg_buffer *bufs, int n)
{
    for (int i = 0; i < n; i++) {
        if (bufs[i].held) {
            PyBuffer_Release(&bufs[i].view);
            bufs[i].held = 0;
        }
    }
}

static Py_ssize_t
dim(const arg_buffer *buf, int axis)
{
    return buf->view.shape[axis];
}

static double *
fdata(const arg_buffer *buf)
{
    return (double *)buf->view.buf;
}

static int64_t *
idata(const arg_buffer *buf)
{
    return (int64_t *)buf->view.buf;
}

/* "(2, 3)"-style rendering of a buffer's shape into ``text`` (at least 96 bytes). */
static void
shape_text(const arg_buffer *buf, char *text, size_t size)
{
    size_t used = 0;
    used += (size_t)snprintf(text + used, size - used, "(");
    for (int i = 0; i < buf->view.ndim && used < size; i++) {
        used += (size_t)snprintf(text + used, size - used, i ? ", %zd" : "%zd",
                                 buf->view.shape[i]);
    }
    if (buf->view.ndim == 1 && used < size) {
        used += (size_t)snprintf(text + used, size - used, ",");
    }
    if (used < size) {
        snprintf(text + used, size - used, ")");
    }
}

/* ValueError: argument ``name`` has the wrong shape (``expected`` says which). */
static int
bad_shape(const char *func, const char *name, const arg_buffer *buf, const char *expected)
{
    char got[128];
    shape_text(buf, got, sizeof got);
    PyErr_Format(PyExc_ValueError, "%s: argument '%s' must have shape %s, got %s", func, name,
                 expected, got);
    return -1;
}

/* ValueError unless every entry of the int64 array ``buf`` lies in [low, high). */
static int
check_indices(const char *func, const char *name, const arg_buffer *buf, int64_t low,
              int64_t high, const char *what)
{
    const int64_t *v = idata(buf);
    Py_ssize_t n = buf->view.len / 8;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (v[i] < low || v[i] >= high) {
            PyErr_Format(PyExc_ValueError,
                         "%s: argument '%s' has entry %lld at %zd, outside [%lld, %lld) (%s)",
                         func, name, (long long)v[i], i, (long long)low, (long long)high,
                         what);
            return -1;
        }
    }
    return 0;
}

/* ValueError if a written buffer (writable[i] != 0) shares memory with another one: the
 * loops read their inputs while they write (C "restrict"). */
static int
check_disjoint(const char *func, const arg_buffer *bufs, const char *const *names,
               const int *writable, int n)
{
    for (int i = 0; i < n; i++) {
        if (!writable[i] || !bufs[i].held || bufs[i].view.len == 0) {
            continue;
        }
        const char *lo = (const char *)bufs[i].view.buf;
        const char *hi = lo + bufs[i].view.len;
        for (int k = 0; k < n; k++) {
            if (k == i || !bufs[k].held || bufs[k].view.len == 0) {
                continue;
            }
            const char *lo_k = (const char *)bufs[k].view.buf;
            const char *hi_k = lo_k + bufs[k].view.len;
            if (lo < hi_k && lo_k < hi) {
                PyErr_Format(PyExc_ValueError,
                             "%s: argument '%s' shares memory with '%s' (pass a copy)", func,
                             names[i], names[k]);
                return -1;
            }
        }
    }
    return 0;
}

static int
unpack(const char *func, PyObject *args, Py_ssize_t n, PyObject **items)
{
    if (!PyTuple_Check(args) || PyTuple_GET_SIZE(args) != n) {
        PyErr_Format(PyExc_TypeError, "%s() takes exactly %zd positional arguments (%zd given)",
                     func, n, PyTuple_Check(args) ? PyTuple_GET_SIZE(args) : (Py_ssize_t)0);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        items[i] = PyTuple_GET_ITEM(args, i);
    }
    return 0;
}

/* ------------------------------------------------- generalized_alpha_steps */

typedef struct {
    Py_ssize_t nu, m, pg, pk;
    const double *g_const, *g_coef, *g_basis, *k_const, *k_coef, *k_basis, *r, *h, *params;
    double *x;
    const int64_t *slot;
    double *out;
    double *work; /* 3 nu^2 + 3 nu */
} single_loop;

/* step_kernel.generalized_alpha_steps, line by line: -1, or the first singular step.
 * The ν × ν loops over (a, b) that do the same to every entry run over the flat index
 * a ν + b: per entry the same operations in the same order. */
LOOP_CLONES static Py_ssize_t
run_single(const single_loop *p)
{
    const Py_ssize_t nu = p->nu, m = p->m, pg = p->pg, pk = p->pk, nn = p->nu * p->nu;
    const double am = p->params[0];
    const double af = p->params[1];
    const double gamma = p->params[2];
    const double beta = p->params[3];
    double *restrict gmat = p->work;
    double *restrict kmat = gmat + nn;
    double *restrict lhs = kmat + nn;
    double *restrict rhs = lhs + nn;
    double *restrict qf = rhs + nu;
    double *restrict vf = qf + nu;
    double *restrict x = p->x;
    const double *restrict g_const = p->g_const;
    const double *restrict k_const = p->k_const;
    for (Py_ssize_t j = 0; j < m; j++) {
        const double hj = p->h[j];
        const double c_q = hj * hj * (0.5 - beta);
        const double c_v = hj * (1.0 - gamma);
        const double lg = (1.0 - af) * gamma * hj;
        const double lk = (1.0 - af) * beta * hj * hj;
        for (Py_ssize_t e = 0; e < nn; e++) {
            gmat[e] = g_const[e];
            kmat[e] = k_const[e];
        }
        for (Py_ssize_t q = 0; q < pg; q++) {
            const double cg = p->g_coef[j * pg + q];
            const double *restrict basis = p->g_basis + q * nn;
            for (Py_ssize_t e = 0; e < nn; e++) {
                gmat[e] += cg * basis[e];
            }
        }
        for (Py_ssize_t q = 0; q < pk; q++) {
            const double ck = p->k_coef[j * pk + q];
            const double *restrict basis = p->k_basis + q * nn;
            for (Py_ssize_t e = 0; e < nn; e++) {
                kmat[e] += ck * basis[e];
            }
        }
        for (Py_ssize_t e = 0; e < nn; e++) {
            lhs[e] = lg * gmat[e] + lk * kmat[e];
        }
        for (Py_ssize_t a = 0; a < nu; a++) {
            lhs[a * nu + a] += 1.0 - am;
        }
        for (Py_ssize_t i = 0; i < nu; i++) {
            const double qi = x[i];
            const double vi = x[nu + i];
            const double ai = x[2 * nu + i];
            qf[i] = qi + (1.0 - af) * (hj * vi + c_q * ai);
            vf[i] = vi + (1.0 - af) * c_v * ai;
        }
        for (Py_ssize_t a = 0; a < nu; a++) {
            double acc = p->r[j * nu + a] - am * x[2 * nu + a];
            const double *restrict k_row = kmat + a * nu;
            const double *restrict g_row = gmat + a * nu;
            for (Py_ssize_t b = 0; b < nu; b++) {
                acc -= k_row[b] * qf[b] + g_row[b] * vf[b];
            }
            rhs[a] = acc;
        }
        /* Gaussian elimination with partial pivoting, in place on lhs / rhs */
        for (Py_ssize_t c = 0; c < nu; c++) {
            Py_ssize_t piv = c;
            double big = fabs(lhs[c * nu + c]);
            for (Py_ssize_t i = c + 1; i < nu; i++) {
                const double val = fabs(lhs[i * nu + c]);
                if (val > big) {
                    big = val;
                    piv = i;
                }
            }
            if (big == 0.0) {
                return j;
            }
            if (piv != c) {
                for (Py_ssize_t b = c; b < nu; b++) {
                    const double tmp = lhs[c * nu + b];
                    lhs[c * nu + b] = lhs[piv * nu + b];
                    lhs[piv * nu + b] = tmp;
                }
                const double tmp = rhs[c];
                rhs[c] = rhs[piv];
                rhs[piv] = tmp;
            }
            const double *restrict row_c = lhs + c * nu;
            const double inv = 1.0 / row_c[c];
            for (Py_ssize_t i = c + 1; i < nu; i++) {
                double *restrict row_i = lhs + i * nu;
                const double f = row_i[c] * inv;
                if (f != 0.0) {
                    for (Py_ssize_t b = c + 1; b < nu; b++) {
                        row_i[b] -= f * row_c[b];
                    }
                    rhs[i] -= f * rhs[c];
                }
            }
        }
        for (Py_ssize_t c = nu - 1; c >= 0; c--) {
            double acc = rhs[c];
            for (Py_ssize_t b = c + 1; b < nu; b++) {
                acc -= lhs[c * nu + b] * rhs[b];
            }
            rhs[c] = acc / lhs[c * nu + c];
        }
        const double bh2 = beta * hj * hj;
        const double gh = gamma * hj;
        for (Py_ssize_t i = 0; i < nu; i++) {
            const double qi = x[i];
            const double vi = x[nu + i];
            const double ai = x[2 * nu + i];
            const double anew = rhs[i];
            x[i] = qi + hj * vi + c_q * ai + bh2 * anew;
            x[nu + i] = vi + c_v * ai + gh * anew;
            x[2 * nu + i] = anew;
        }
        const int64_t row = p->slot[j];
        if (row >= 0) {
            memcpy(p->out + row * 3 * nu, x, (size_t)(3 * nu) * sizeof(double));
        }
    }
    return -1;
}

static const char *const SINGLE_NAMES[] = {"g_const", "g_coef", "g_basis", "k_const",
                                           "k_coef",  "k_basis", "r",       "h",
                                           "params",  "x",       "slot",    "out"};

PyDoc_STRVAR(generalized_alpha_steps_doc,
             "generalized_alpha_steps(g_const, g_coef, g_basis, k_const, k_coef, k_basis, r, "
             "h, params, x, slot, out) -> int\n\n"
             "flexbody.dynamics.step_kernel.generalized_alpha_steps compiled ahead of time: "
             "m generalized-alpha steps of q'' + G q' + K q = r from the state x (overwritten), "
             "kept states written to out.  Returns -1, or the index of the first step whose "
             "matrix L is singular.  Arrays C-contiguous float64 (slot int64).");

static PyObject *
py_generalized_alpha_steps(PyObject *self, PyObject *args)
{
    static const char func[] = "generalized_alpha_steps";
    enum { N = 12 };
    PyObject *items[N];
    arg_buffer b[N];
    single_loop loop;
    Py_ssize_t failed = -1;
    char expected[160];
    (void)self;
    memset(b, 0, sizeof b);
    if (unpack(func, args, N, items) < 0) {
        return NULL;
    }
    static const int ndims[N] = {2, 2, 3, 2, 2, 3, 2, 1, 1, 1, 1, 2};
    static const int written[N] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 1};
    for (int i = 0; i < N; i++) {
        const enum kind kind = i == 10 ? INT64 : FLOAT64;
        if (get_array(func, SINGLE_NAMES[i], items[i], kind, ndims[i], written[i], &b[i]) < 0) {
            goto fail;
        }
    }
    if (check_disjoint(func, b, SINGLE_NAMES, written, N) < 0) {
        goto fail;
    }
    const Py_ssize_t nu = dim(&b[0], 0);
    const Py_ssize_t m = dim(&b[7], 0);
    const Py_ssize_t pg = dim(&b[1], 1);
    const Py_ssize_t pk = dim(&b[4], 1);
    if (dim(&b[0], 1) != nu) {
        snprintf(expected, sizeof expected, "(nu, nu) = (%zd, %zd)", nu, nu);
        bad_shape(func, "g_const", &b[0], expected);
        goto fail;
    }
    if (dim(&b[1], 0) != m) {
        snprintf(expected, sizeof expected, "(m, pg) with m = len(h) = %zd", m);
        bad_shape(func, "g_coef", &b[1], expected);
        goto fail;
    }
    if (dim(&b[2], 0) != pg || dim(&b[2], 1) != nu || dim(&b[2], 2) != nu) {
        snprintf(expected, sizeof expected, "(pg, nu, nu) = (%zd, %zd, %zd)", pg, nu, nu);
        bad_shape(func, "g_basis", &b[2], expected);
        goto fail;
    }
    if (dim(&b[3], 0) != nu || dim(&b[3], 1) != nu) {
        snprintf(expected, sizeof expected, "(nu, nu) = (%zd, %zd)", nu, nu);
        bad_shape(func, "k_const", &b[3], expected);
        goto fail;
    }
    if (dim(&b[4], 0) != m) {
        snprintf(expected, sizeof expected, "(m, pk) with m = len(h) = %zd", m);
        bad_shape(func, "k_coef", &b[4], expected);
        goto fail;
    }
    if (dim(&b[5], 0) != pk || dim(&b[5], 1) != nu || dim(&b[5], 2) != nu) {
        snprintf(expected, sizeof expected, "(pk, nu, nu) = (%zd, %zd, %zd)", pk, nu, nu);
        bad_shape(func, "k_basis", &b[5], expected);
        goto fail;
    }
    if (dim(&b[6], 0) != m || dim(&b[6], 1) != nu) {
        snprintf(expected, sizeof expected, "(m, nu) = (%zd, %zd)", m, nu);
        bad_shape(func, "r", &b[6], expected);
        goto fail;
    }
    if (dim(&b[8], 0) != 4) {
        bad_shape(func, "params", &b[8], "(4,) (alpha_m, alpha_f, gamma, beta)");
        goto fail;
    }
    if (dim(&b[9], 0) != 3 * nu) {
        snprintf(expected, sizeof expected, "(3 nu,) = (%zd,)", 3 * nu);
        bad_shape(func, "x", &b[9], expected);
        goto fail;
    }
    if (dim(&b[10], 0) != m) {
        snprintf(expected, sizeof expected, "(m,) = (%zd,)", m);
        bad_shape(func, "slot", &b[10], expected);
        goto fail;
    }
    if (dim(&b[11], 1) != 3 * nu) {
        snprintf(expected, sizeof expected, "(rows, 3 nu) with 3 nu = %zd", 3 * nu);
        bad_shape(func, "out", &b[11], expected);
        goto fail;
    }
    if (check_indices(func, "slot", &b[10], -1, dim(&b[11], 0), "a row of out, or -1") < 0) {
        goto fail;
    }
    loop.nu = nu;
    loop.m = m;
    loop.pg = pg;
    loop.pk = pk;
    loop.g_const = fdata(&b[0]);
    loop.g_coef = fdata(&b[1]);
    loop.g_basis = fdata(&b[2]);
    loop.k_const = fdata(&b[3]);
    loop.k_coef = fdata(&b[4]);
    loop.k_basis = fdata(&b[5]);
    loop.r = fdata(&b[6]);
    loop.h = fdata(&b[7]);
    loop.params = fdata(&b[8]);
    loop.x = fdata(&b[9]);
    loop.slot = idata(&b[10]);
    loop.out = fdata(&b[11]);
    loop.work = malloc(((size_t)(3 * nu * nu + 3 * nu) + 1) * sizeof(double));
    if (loop.work == NULL) {
        PyErr_NoMemory();
        goto fail;
    }
    Py_BEGIN_ALLOW_THREADS
    failed = run_single(&loop);
    Py_END_ALLOW_THREADS
    free(loop.work);
    release_all(b, N);
    return PyLong_FromSsize_t(failed);
fail:
    release_all(b, N);
    return NULL;
}

/* ----------------------------------------------------- batched_frame_steps */

typedef struct {
    Py_ssize_t nu, nb, m, ng, nk, nr, n_spin, n_groups;
    const double *g_diag, *g_frame, *k_const, *k_frame, *r_frame;
    const int64_t *g_on, *k_on, *r_on, *pattern;
    const double *frames, *spin;
    const int64_t *spin_group;
    const double *spin_phase, *h, *params;
    double *x;
    const int64_t *slot;
    double *out;
    int64_t *flags;
    const double *reach, *star;
    double norm;
    double *bounds;
    Py_ssize_t rows;
    double *work;
} batch_loop;

/* Work doubles of batch_loop (mu, fr, lhs, rhs, qf, vf, kv, gv, fv, inv). */
static size_t
batch_work_size(Py_ssize_t nu, Py_ssize_t nb)
{
    return (size_t)nb * (size_t)(N_MONOMIALS + 9 + nu * nu + 3 * nu + 4);
}

/* sweep_kernel.batched_frame_steps, line by line (the scene index s innermost). */
LOOP_CLONES static void
run_batch(const batch_loop *p)
{
    const Py_ssize_t nu = p->nu, nb = p->nb, m = p->m, ng = p->ng;
    const double am = p->params[0];
    const double af = p->params[1];
    const double gamma = p->params[2];
    const double beta = p->params[3];
    const double floor_ = PIVOT_FLOOR * (1.0 - am);
    double *const restrict mu = p->work;      /* (12, nb) */
    double *const restrict fr = mu + N_MONOMIALS * nb; /* (9, nb) */
    double *const restrict lhs = fr + 9 * nb;  /* (nu, nu, nb), zeroed by the caller */
    double *const restrict rhs = lhs + nu * nu * nb; /* (nu, nb) */
    double *const restrict qf = rhs + nu * nb;
    double *const restrict vf = qf + nu * nb;
    double *const restrict kv = vf + nu * nb; /* (nb,) */
    double *const restrict gv = kv + nb;
    double *const restrict fv = gv + nb;
    double *const restrict inv = fv + nb;
    double *const restrict x = p->x;
    const int64_t *pattern = p->pattern;
#define X(i, s) x[(i) * nb + (s)]
#define LHS(a, b, s) lhs[((a) * nu + (b)) * nb + (s)]
    for (Py_ssize_t j = 0; j < m; j++) {
        const double hj = p->h[j];
        const double c_q = hj * hj * (0.5 - beta);
        const double c_v = hj * (1.0 - gamma);
        const double lg = (1.0 - af) * gamma * hj;
        const double lk = (1.0 - af) * beta * hj * hj;
        const double bh2 = beta * hj * hj;
        const double gh = gamma * hj;
        if (p->n_spin > 0) { /* Eq. 1, as SpinUp.states evaluates it */
            for (Py_ssize_t s = 0; s < nb; s++) {
                const int64_t g = p->spin_group[s];
                const double *phase = p->spin_phase + g * 3 * m;
                const double *sp = p->spin + s * 5;
                const double where = phase[j];
                double rate = 0.0;
                double rate_dot = 0.0;
                if (where == 1.0) {
                    rate = sp[4] * phase[m + j];
                    rate_dot = sp[4] * phase[2 * m + j];
                }
                else if (where == 2.0) {
                    rate = sp[3];
                }
                for (int c = 0; c < 3; c++) {
                    fr[c * nb + s] = 0.0;
                    fr[(3 + c) * nb + s] = rate_dot * sp[c];
                    fr[(6 + c) * nb + s] = rate * sp[c];
                }
            }
        }
        else {
            memcpy(fr, p->frames + j * 9 * nb, (size_t)(9 * nb) * sizeof(double));
        }
        memcpy(mu, fr, (size_t)(6 * nb) * sizeof(double));
        for (Py_ssize_t s = 0; s < nb; s++) {
            const double w0 = fr[6 * nb + s];
            const double w1 = fr[7 * nb + s];
            const double w2 = fr[8 * nb + s];
            mu[6 * nb + s] = w0 * w0;
            mu[7 * nb + s] = w1 * w1;
            mu[8 * nb + s] = w2 * w2;
            mu[9 * nb + s] = w0 * w1;
            mu[10 * nb + s] = w1 * w2;
            mu[11 * nb + s] = w2 * w0;
        }
        for (Py_ssize_t i = 0; i < nu; i++) {
            for (Py_ssize_t s = 0; s < nb; s++) {
                const double vi = X(nu + i, s);
                const double ai = X(2 * nu + i, s);
                qf[i * nb + s] = X(i, s) + (1.0 - af) * (hj * vi + c_q * ai);
                vf[i * nb + s] = vi + (1.0 - af) * c_v * ai;
            }
        }
        for (Py_ssize_t a = 0; a < nu; a++) {
            double *restrict ra_row = rhs + a * nb;
            for (Py_ssize_t s = 0; s < nb; s++) {
                ra_row[s] = 0.0;
            }
            for (Py_ssize_t n = 0; n < p->nr; n++) {
                const int64_t mono = p->r_on[n];
                const double ra = p->r_frame[mono * nu + a];
                const double *mu_row = mu + mono * nb;
                for (Py_ssize_t s = 0; s < nb; s++) {
                    ra_row[s] += mu_row[s] * ra;
                }
            }
            for (Py_ssize_t s = 0; s < nb; s++) {
                ra_row[s] -= am * X(2 * nu + a, s);
            }
            for (Py_ssize_t b = 0; b < nu; b++) {
                if (pattern[a * nu + b] == 0) {
                    continue;
                }
                const double k0 = p->k_const[a * nu + b];
                for (Py_ssize_t s = 0; s < nb; s++) {
                    kv[s] = k0;
                }
                for (Py_ssize_t n = 0; n < p->nk; n++) {
                    const int64_t mono = p->k_on[n];
                    const double basis = p->k_frame[(mono * nu + a) * nu + b];
                    if (basis != 0.0) {
                        const double *mu_row = mu + mono * nb;
                        for (Py_ssize_t s = 0; s < nb; s++) {
                            kv[s] += mu_row[s] * basis;
                        }
                    }
                }
                const double *qf_row = qf + b * nb;
                if (ng == 0 && a != b) { /* G is zero here: L and the balance need K only */
                    for (Py_ssize_t s = 0; s < nb; s++) {
                        LHS(a, b, s) = lk * kv[s];
                        ra_row[s] -= kv[s] * qf_row[s];
                    }
                    continue;
                }
                if (a == b) {
                    for (Py_ssize_t s = 0; s < nb; s++) {
                        gv[s] = p->g_diag[a * nb + s];
                    }
                }
                else {
                    for (Py_ssize_t s = 0; s < nb; s++) {
                        gv[s] = 0.0;
                    }
                }
                for (Py_ssize_t n = 0; n < ng; n++) {
                    const int64_t rate = p->g_on[n];
                    const double basis = p->g_frame[(rate * nu + a) * nu + b];
                    if (basis != 0.0) {
                        const double *w_row = fr + (6 + rate) * nb;
                        for (Py_ssize_t s = 0; s < nb; s++) {
                            gv[s] += w_row[s] * basis;
                        }
                    }
                }
                const double *vf_row = vf + b * nb;
                for (Py_ssize_t s = 0; s < nb; s++) {
                    LHS(a, b, s) = lg * gv[s] + lk * kv[s];
                    ra_row[s] -= kv[s] * qf_row[s] + gv[s] * vf_row[s];
                }
            }
            for (Py_ssize_t s = 0; s < nb; s++) {
                LHS(a, a, s) += 1.0 - am;
            }
        }
        /* Gaussian elimination without row exchanges, all scenes at once */
        for (Py_ssize_t c = 0; c < nu; c++) {
            for (Py_ssize_t s = 0; s < nb; s++) {
                const double piv = LHS(c, c, s);
                if (fabs(piv) < floor_) {
                    p->flags[s] = 1;
                }
                inv[s] = 1.0 / piv;
            }
            for (Py_ssize_t i = c + 1; i < nu; i++) {
                if (pattern[i * nu + c] == 0) {
                    continue;
                }
                for (Py_ssize_t s = 0; s < nb; s++) {
                    fv[s] = LHS(i, c, s) * inv[s];
                }
                for (Py_ssize_t b = c + 1; b < nu; b++) {
                    if (pattern[c * nu + b] != 0) {
                        double *restrict target = &LHS(i, b, 0);
                        const double *restrict source = &LHS(c, b, 0);
                        for (Py_ssize_t s = 0; s < nb; s++) {
                            target[s] -= fv[s] * source[s];
                        }
                    }
                }
                for (Py_ssize_t s = 0; s < nb; s++) {
                    rhs[i * nb + s] -= fv[s] * rhs[c * nb + s];
                }
            }
        }
        for (Py_ssize_t c = nu - 1; c >= 0; c--) {
            for (Py_ssize_t b = c + 1; b < nu; b++) {
                if (pattern[c * nu + b] != 0) {
                    for (Py_ssize_t s = 0; s < nb; s++) {
                        rhs[c * nb + s] -= LHS(c, b, s) * rhs[b * nb + s];
                    }
                }
            }
            for (Py_ssize_t s = 0; s < nb; s++) {
                rhs[c * nb + s] = rhs[c * nb + s] / LHS(c, c, s);
            }
        }
        for (Py_ssize_t i = 0; i < nu; i++) {
            for (Py_ssize_t s = 0; s < nb; s++) {
                const double qi = X(i, s);
                const double vi = X(nu + i, s);
                const double ai = X(2 * nu + i, s);
                const double anew = rhs[i * nb + s];
                X(i, s) = qi + hj * vi + c_q * ai + bh2 * anew;
                X(nu + i, s) = vi + c_v * ai + gh * anew;
                X(2 * nu + i, s) = anew;
            }
        }
        const int64_t row = p->slot[j];
        if (row >= 0) {
            for (Py_ssize_t s = 0; s < nb; s++) {
                double squares = 0.0;
                double spread = 0.0;
                double finite = 1.0;
                double *q_out = p->out + (s * p->rows + row) * nu;
                for (Py_ssize_t i = 0; i < nu; i++) {
                    const double v = X(i, s);
                    q_out[i] = v;
                    squares += v * v;
                    spread += fabs(v) * p->reach[i];
                    if (!isfinite(v)) {
                        finite = 0.0;
                    }
                }
                double tip = 0.0;
                for (int c = 0; c < 3; c++) {
                    double u = 0.0;
                    for (Py_ssize_t i = 0; i < nu; i++) {
                        u += p->star[c * nu + i] * X(i, s);
                    }
                    tip += u * u;
                }
                /* Python's min(a, b): b if b < a, else a */
                const double by_norm = p->norm * sqrt(squares);
                const double upper = spread < by_norm ? spread : by_norm;
                double *bound = p->bounds + (s * p->rows + row) * 3;
                bound[0] = finite != 0.0 ? upper : HUGE_VAL;
                bound[1] = sqrt(tip);
                bound[2] = finite;
            }
        }
    }
#undef X
#undef LHS
}

/* Positions of batched_frame_steps' arguments. */
enum {
    B_G_DIAG,
    B_G_FRAME,
    B_K_CONST,
    B_K_FRAME,
    B_R_FRAME,
    B_G_ON,
    B_K_ON,
    B_R_ON,
    B_PATTERN,
    B_FRAMES,
    B_SPIN,
    B_SPIN_GROUP,
    B_SPIN_PHASE,
    B_H,
    B_PARAMS,
    B_X,
    B_SLOT,
    B_OUT,
    B_FLAGS,
    B_REACH,
    B_STAR,
    B_NORM,
    B_BOUNDS,
    B_N
};

static const char *const BATCH_NAMES[B_N] = {
    "g_diag", "g_frame", "k_const",    "k_frame", "r_frame", "g_on",  "k_on",   "r_on",
    "pattern", "frames", "spin",       "spin_group", "spin_phase", "h", "params", "x",
    "slot",   "out",     "flags",      "reach",   "star",    "norm",  "bounds"};

PyDoc_STRVAR(batched_frame_steps_doc,
             "batched_frame_steps(g_diag, g_frame, k_const, k_frame, r_frame, g_on, k_on, "
             "r_on, pattern, frames, spin, spin_group, spin_phase, h, params, x, slot, out, "
             "flags, reach, star, norm, bounds) -> None\n\n"
             "flexbody.dynamics.sweep_kernel.batched_frame_steps compiled ahead of time: m "
             "generalized-alpha steps of B scenes at once (scene index innermost), states x "
             "overwritten, kept coordinates and deflection bounds written to out and bounds, "
             "flags set for a scene that met a small pivot.  Arrays C-contiguous float64 "
             "(g_on, k_on, r_on, pattern, spin_group, slot, flags int64); norm a float.");

static PyObject *
py_batched_frame_steps(PyObject *self, PyObject *args)
{
    static const char func[] = "batched_frame_steps";
    PyObject *items[B_N];
    arg_buffer b[B_N];
    batch_loop loop;
    char expected[160];
    (void)self;
    memset(b, 0, sizeof b);
    if (unpack(func, args, B_N, items) < 0) {
        return NULL;
    }
    static const int ndims[B_N] = {2, 3, 2, 3, 2, 1, 1, 1, 2, 3, 2, 1,
                                   3, 1, 1, 2, 1, 3, 1, 1, 2, 0, 3};
    int written[B_N];
    for (int i = 0; i < B_N; i++) {
        written[i] = i == B_X || i == B_OUT || i == B_FLAGS || i == B_BOUNDS;
        if (i == B_NORM) {
            continue;
        }
        const int is_int = i == B_G_ON || i == B_K_ON || i == B_R_ON || i == B_PATTERN ||
                           i == B_SPIN_GROUP || i == B_SLOT || i == B_FLAGS;
        if (get_array(func, BATCH_NAMES[i], items[i], is_int ? INT64 : FLOAT64, ndims[i],
                      written[i], &b[i]) < 0) {
            goto fail;
        }
    }
    if (check_disjoint(func, b, BATCH_NAMES, written, B_N) < 0) {
        goto fail;
    }
    const double norm = PyFloat_AsDouble(items[B_NORM]);
    if (norm == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s: argument 'norm' must be a float, got %.100s", func,
                     Py_TYPE(items[B_NORM])->tp_name);
        goto fail;
    }
    const Py_ssize_t nu = dim(&b[B_K_CONST], 0);
    const Py_ssize_t nb = dim(&b[B_X], 1);
    const Py_ssize_t m = dim(&b[B_H], 0);
    const Py_ssize_t n_spin = dim(&b[B_SPIN], 0);
    if (dim(&b[B_K_CONST], 1) != nu) {
        snprintf(expected, sizeof expected, "(nu, nu) = (%zd, %zd)", nu, nu);
        bad_shape(func, "k_const", &b[B_K_CONST], expected);
        goto fail;
    }
    if (dim(&b[B_X], 0) != 3 * nu) {
        snprintf(expected, sizeof expected, "(3 nu, B) with 3 nu = %zd", 3 * nu);
        bad_shape(func, "x", &b[B_X], expected);
        goto fail;
    }
    if (dim(&b[B_G_DIAG], 0) != nu || dim(&b[B_G_DIAG], 1) != nb) {
        snprintf(expected, sizeof expected, "(nu, B) = (%zd, %zd)", nu, nb);
        bad_shape(func, "g_diag", &b[B_G_DIAG], expected);
        goto fail;
    }
    if (dim(&b[B_G_FRAME], 0) != 3 || dim(&b[B_G_FRAME], 1) != nu ||
        dim(&b[B_G_FRAME], 2) != nu) {
        snprintf(expected, sizeof expected, "(3, nu, nu) = (3, %zd, %zd)", nu, nu);
        bad_shape(func, "g_frame", &b[B_G_FRAME], expected);
        goto fail;
    }
    if (dim(&b[B_K_FRAME], 0) != N_MONOMIALS || dim(&b[B_K_FRAME], 1) != nu ||
        dim(&b[B_K_FRAME], 2) != nu) {
        snprintf(expected, sizeof expected, "(12, nu, nu) = (12, %zd, %zd)", nu, nu);
        bad_shape(func, "k_frame", &b[B_K_FRAME], expected);
        goto fail;
    }
    if (dim(&b[B_R_FRAME], 0) != N_MONOMIALS || dim(&b[B_R_FRAME], 1) != nu) {
        snprintf(expected, sizeof expected, "(12, nu) = (12, %zd)", nu);
        bad_shape(func, "r_frame", &b[B_R_FRAME], expected);
        goto fail;
    }
    if (check_indices(func, "g_on", &b[B_G_ON], 0, 3, "a rate of g_frame") < 0 ||
        check_indices(func, "k_on", &b[B_K_ON], 0, N_MONOMIALS, "a monomial") < 0 ||
        check_indices(func, "r_on", &b[B_R_ON], 0, N_MONOMIALS, "a monomial") < 0) {
        goto fail;
    }
    if (dim(&b[B_PATTERN], 0) != nu || dim(&b[B_PATTERN], 1) != nu) {
        snprintf(expected, sizeof expected, "(nu, nu) = (%zd, %zd)", nu, nu);
        bad_shape(func, "pattern", &b[B_PATTERN], expected);
        goto fail;
    }
    if (dim(&b[B_SPIN], 1) != 5 || (n_spin != 0 && n_spin != nb)) {
        snprintf(expected, sizeof expected, "(B, 5) = (%zd, 5) or (0, 5)", nb);
        bad_shape(func, "spin", &b[B_SPIN], expected);
        goto fail;
    }
    if (n_spin > 0) {
        if (dim(&b[B_SPIN_GROUP], 0) != nb) {
            snprintf(expected, sizeof expected, "(B,) = (%zd,)", nb);
            bad_shape(func, "spin_group", &b[B_SPIN_GROUP], expected);
            goto fail;
        }
        if (dim(&b[B_SPIN_PHASE], 1) != 3 || dim(&b[B_SPIN_PHASE], 2) != m) {
            snprintf(expected, sizeof expected, "(G, 3, m) with m = len(h) = %zd", m);
            bad_shape(func, "spin_phase", &b[B_SPIN_PHASE], expected);
            goto fail;
        }
        if (check_indices(func, "spin_group", &b[B_SPIN_GROUP], 0, dim(&b[B_SPIN_PHASE], 0),
                          "a row of spin_phase") < 0) {
            goto fail;
        }
    }
    else if (dim(&b[B_FRAMES], 0) != m || dim(&b[B_FRAMES], 1) != 9 ||
             dim(&b[B_FRAMES], 2) != nb) {
        snprintf(expected, sizeof expected, "(m, 9, B) = (%zd, 9, %zd) (spin has no rows)", m,
                 nb);
        bad_shape(func, "frames", &b[B_FRAMES], expected);
        goto fail;
    }
    if (dim(&b[B_PARAMS], 0) != 4) {
        bad_shape(func, "params", &b[B_PARAMS], "(4,) (alpha_m, alpha_f, gamma, beta)");
        goto fail;
    }
    if (dim(&b[B_SLOT], 0) != m) {
        snprintf(expected, sizeof expected, "(m,) = (%zd,)", m);
        bad_shape(func, "slot", &b[B_SLOT], expected);
        goto fail;
    }
    const Py_ssize_t rows = dim(&b[B_OUT], 1);
    if (dim(&b[B_OUT], 0) != nb || dim(&b[B_OUT], 2) != nu) {
        snprintf(expected, sizeof expected, "(B, rows, nu) = (%zd, rows, %zd)", nb, nu);
        bad_shape(func, "out", &b[B_OUT], expected);
        goto fail;
    }
    if (check_indices(func, "slot", &b[B_SLOT], -1, rows, "a row of out, or -1") < 0) {
        goto fail;
    }
    if (dim(&b[B_FLAGS], 0) != nb) {
        snprintf(expected, sizeof expected, "(B,) = (%zd,)", nb);
        bad_shape(func, "flags", &b[B_FLAGS], expected);
        goto fail;
    }
    if (dim(&b[B_REACH], 0) != nu) {
        snprintf(expected, sizeof expected, "(nu,) = (%zd,)", nu);
        bad_shape(func, "reach", &b[B_REACH], expected);
        goto fail;
    }
    if (dim(&b[B_STAR], 0) != 3 || dim(&b[B_STAR], 1) != nu) {
        snprintf(expected, sizeof expected, "(3, nu) = (3, %zd)", nu);
        bad_shape(func, "star", &b[B_STAR], expected);
        goto fail;
    }
    if (dim(&b[B_BOUNDS], 0) != nb || dim(&b[B_BOUNDS], 1) != rows ||
        dim(&b[B_BOUNDS], 2) != 3) {
        snprintf(expected, sizeof expected, "(B, rows, 3) = (%zd, %zd, 3)", nb, rows);
        bad_shape(func, "bounds", &b[B_BOUNDS], expected);
        goto fail;
    }
    loop.nu = nu;
    loop.nb = nb;
    loop.m = m;
    loop.ng = dim(&b[B_G_ON], 0);
    loop.nk = dim(&b[B_K_ON], 0);
    loop.nr = dim(&b[B_R_ON], 0);
    loop.n_spin = n_spin;
    loop.n_groups = dim(&b[B_SPIN_PHASE], 0);
    loop.g_diag = fdata(&b[B_G_DIAG]);
    loop.g_frame = fdata(&b[B_G_FRAME]);
    loop.k_const = fdata(&b[B_K_CONST]);
    loop.k_frame = fdata(&b[B_K_FRAME]);
    loop.r_frame = fdata(&b[B_R_FRAME]);
    loop.g_on = idata(&b[B_G_ON]);
    loop.k_on = idata(&b[B_K_ON]);
    loop.r_on = idata(&b[B_R_ON]);
    loop.pattern = idata(&b[B_PATTERN]);
    loop.frames = fdata(&b[B_FRAMES]);
    loop.spin = fdata(&b[B_SPIN]);
    loop.spin_group = idata(&b[B_SPIN_GROUP]);
    loop.spin_phase = fdata(&b[B_SPIN_PHASE]);
    loop.h = fdata(&b[B_H]);
    loop.params = fdata(&b[B_PARAMS]);
    loop.x = fdata(&b[B_X]);
    loop.slot = idata(&b[B_SLOT]);
    loop.out = fdata(&b[B_OUT]);
    loop.flags = idata(&b[B_FLAGS]);
    loop.reach = fdata(&b[B_REACH]);
    loop.star = fdata(&b[B_STAR]);
    loop.norm = norm;
    loop.bounds = fdata(&b[B_BOUNDS]);
    loop.rows = rows;
    /* calloc: L's entries outside the pattern stay zero, as np.zeros in the Python loop */
    loop.work = calloc(batch_work_size(nu, nb) + 1, sizeof(double));
    if (loop.work == NULL) {
        PyErr_NoMemory();
        goto fail;
    }
    Py_BEGIN_ALLOW_THREADS
    run_batch(&loop);
    Py_END_ALLOW_THREADS
    free(loop.work);
    release_all(b, B_N);
    Py_RETURN_NONE;
fail:
    release_all(b, B_N);
    return NULL;
}

/* ------------------------------------------------------------------ module */

static PyMethodDef methods[] = {
    {"generalized_alpha_steps", py_generalized_alpha_steps, METH_VARARGS,
     generalized_alpha_steps_doc},
    {"batched_frame_steps", py_batched_frame_steps, METH_VARARGS, batched_frame_steps_doc},
    {NULL, NULL, 0, NULL}};

PyDoc_STRVAR(module_doc,
             "The generalized-alpha step loops of flexbody.dynamics.step_kernel and "
             "flexbody.dynamics.sweep_kernel, compiled ahead of time (optional; built by pip "
             "where a C compiler is present).");

static PyModuleDef_Slot slots[] = {{0, NULL}};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_compiled_loops", module_doc, 0, methods, slots, NULL, NULL, NULL};

PyMODINIT_FUNC
PyInit__compiled_loops(void)
{
    return PyModuleDef_Init(&module);
}
