/* The jerk rows of the banded solver, compiled: joulepath.timelaw.solvers._jerk_native.
 *
 * The same arithmetic as JerkBlock.values / evaluate / hessian_sum in _banded_jerk.py,
 * operation for operation and in the same order (IEEE double, no FMA contraction: the
 * build passes -ffp-contract=off), so both give the same bits. NumPy spends most of an
 * evaluation on ~60 passes over (M, R) temporaries; here it is one pass over the anchors.
 * Shapes and meaning of every argument are documented at the Python side
 * (_banded_jerk.py, which checks them before calling); this file takes contiguous float64
 * buffers (int64 for the jump-count codes) and checks their sizes again.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

/* Bumped whenever a signature or a result changes: the Python side ignores a stale build. */
#define JERK_NATIVE_VERSION 6

typedef struct {
    Py_buffer buf;
    int held;
} Buf;

static void release(Buf *b, int n) {
    for (int i = 0; i < n; i++)
        if (b[i].held) PyBuffer_Release(&b[i].buf);
}

static int need(Buf *b, Py_ssize_t n, size_t item, const char *name) {
    if (b->buf.len != n * (Py_ssize_t)item) {
        PyErr_Format(PyExc_ValueError, "_jerk_native: %s has %zd bytes, expected %zd", name,
                     b->buf.len, n * (Py_ssize_t)item);
        return 0;
    }
    return 1;
}

/* The jump count c(x) of a family and its first two derivatives (_banded_jerk._counts). */
static void counts(long code, double x, double *c, double *c1, double *c2) {
    if (code == 1) {
        double x2 = x * x;
        double iq = 1.0 / (1.0 + x2);
        double t = (1.0 + 2.0 * x - x2) * iq * iq;
        *c = (x - 1.0) * x2 * iq;
        *c1 = 1.0 - t;
        *c2 = (2.0 * x - 2.0) * iq * iq + 4.0 * x * t * iq;
    } else if (code == 2) {
        double whole = floor(x);
        double f = x - whole;
        double f2 = f * f;
        double f4 = f2 * f2;
        double f10 = f4 * f4 * f2;
        *c = 1.0 + whole + f10 * f2;
        *c1 = 12.0 * f10 * f;
        *c2 = 132.0 * f10;
    } else {
        *c = 1.0;
        *c1 = 0.0;
        *c2 = 0.0;
    }
}

/* u_i, w_i = √u_i at anchor k (the node after the last is 0), as JerkBlock._nodes. */
static void nodes(const double *b, Py_ssize_t m, Py_ssize_t k, double u[3], double w[3]) {
    u[0] = b[k];
    u[1] = b[k + 1];
    u[2] = k < m - 1 ? b[k + 2] : 0.0;
    for (int i = 0; i < 3; i++) {
        if (!(u[i] >= 0.0)) u[i] = u[i] < 0.0 ? 0.0 : u[i]; /* np.maximum(u, 0): NaN stays */
        w[i] = sqrt(u[i]);
    }
}

/* rows(mode, b, pc, pc2, lc, sc, sc2, sx, codes, dt_c, has_l, m, r, f, g0, g1, g2, ld, off)
 * mode 0: the values f only; mode 1: f and the gradients g0, g1 (written at
 * [k * ld + off + j], so straight into the solver's concatenated row block) and g2 ((M, R)).
 * has_l 0: no L terms (the L blocks are zero). */
static PyObject *rows(PyObject *self, PyObject *args) {
    (void)self;
    int mode, has_l;
    double dt_c;
    Py_ssize_t m, r, ld, off;
    Buf in[8] = {0}, out[4] = {0};
    if (!PyArg_ParseTuple(args, "iy*y*y*y*y*y*y*y*dinnw*w*w*w*nn", &mode, &in[0].buf,
                          &in[1].buf, &in[2].buf, &in[3].buf, &in[4].buf, &in[5].buf,
                          &in[6].buf, &in[7].buf, &dt_c, &has_l, &m, &r, &out[0].buf,
                          &out[1].buf, &out[2].buf, &out[3].buf, &ld, &off))
        return NULL;
    (void)has_l;
    for (int i = 0; i < 8; i++) in[i].held = 1;
    for (int i = 0; i < 4; i++) out[i].held = 1;
    const char *names[8] = {"b", "pc", "pc2", "lc", "sc", "sc2", "sx", "codes"};
    Py_ssize_t sizes[8] = {m + 1, 3 * m * r, 3 * m * r, 3 * m * r, 3 * m, 3 * m, 3 * m, r};
    int ok = m >= 1 && r >= 0 && ld >= off + r && off >= 0;
    if (!ok) PyErr_SetString(PyExc_ValueError, "_jerk_native: bad m, r, ld or off");
    for (int i = 0; ok && i < 8; i++) ok = need(&in[i], sizes[i], 8, names[i]);
    Py_ssize_t need_fg = (m - 1) * ld + off + r;
    ok = ok && out[0].buf.len >= need_fg * 8;
    if (ok && mode == 1)
        ok = out[1].buf.len >= need_fg * 8 && out[2].buf.len >= need_fg * 8 &&
             out[3].buf.len == m * r * 8;
    if (!ok) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "_jerk_native: output buffers too small");
        release(in, 8);
        release(out, 4);
        return NULL;
    }
    const double *b = in[0].buf.buf, *pc = in[1].buf.buf, *pc2 = in[2].buf.buf,
                 *lc = in[3].buf.buf, *sc = in[4].buf.buf, *sc2 = in[5].buf.buf,
                 *sx = in[6].buf.buf;
    const long long *codes = in[7].buf.buf;
    double *f = out[0].buf.buf, *g0 = out[1].buf.buf, *g1 = out[2].buf.buf,
           *g2 = out[3].buf.buf;
    Py_ssize_t blk = m * r, n = m + 1;
    /* scratch: per node w, ½/w; per anchor S·w, S_2·w and the counts of codes 1, 2 */
    size_t n_scr = (size_t)(2 * n + 7 * m + 2 * (r > 0 ? r : 1));
    double *scr = PyMem_RawMalloc(n_scr * sizeof(double));
    if (scr == NULL) {
        release(in, 8);
        release(out, 4);
        return PyErr_NoMemory();
    }
    double *wn = scr, *hn = wn + n, *swk = hn + n, *sw2k = swk + m, *c1k = sw2k + m,
           *d1k = c1k + m, *c2k = d1k + m, *d2k = c2k + m, *sxk = d2k + m, *gc = sxk + m,
           *gd = gc + r;
    Py_BEGIN_ALLOW_THREADS
    /* pass 1, per node (as JerkBlock._nodes: max(b, 0), NaN kept) */
    for (Py_ssize_t i = 0; i < n; i++) {
        double bi = b[i];
        bi = bi < 0.0 ? 0.0 : bi;
        wn[i] = sqrt(bi);
        hn[i] = 0.5 * (wn[i] > 0 ? 1.0 / wn[i] : 0.0);
    }
    /* pass 2, per anchor: the S sums (every node block: a zero block adds 0, as
     * _dot's skipping it) and the jump counts of codes 1 and 2 */
    for (Py_ssize_t k = 0; k < m; k++) {
        double w0 = wn[k], w1 = wn[k + 1], w2 = k < m - 1 ? wn[k + 2] : 0.0;
        swk[k] = (sc[k] * w0 + sc[m + k] * w1) + sc[2 * m + k] * w2;
        sw2k[k] = (sc2[k] * w0 + sc2[m + k] * w1) + sc2[2 * m + k] * w2;
        sxk[k] = (sx[k] * w0 + sx[m + k] * w1) + sx[2 * m + k] * w2;
    }
    for (Py_ssize_t k = 0; k < m; k++) {
        double cpp;
        counts(1, dt_c * sxk[k], &c1k[k], &d1k[k], &cpp);
        d1k[k] = dt_c * d1k[k];
    }
    for (Py_ssize_t k = 0; k < m; k++) {
        double cpp;
        counts(2, dt_c * sxk[k], &c2k[k], &d2k[k], &cpp);
        d2k[k] = dt_c * d2k[k];
    }
    /* pass 3, per anchor and column */
    for (Py_ssize_t k = 0; k < m; k++) {
        double u[3], dsw[3], dsw2[3], dsx[3];
        u[0] = b[k] < 0.0 ? 0.0 : b[k];
        u[1] = b[k + 1] < 0.0 ? 0.0 : b[k + 1];
        u[2] = k < m - 1 ? (b[k + 2] < 0.0 ? 0.0 : b[k + 2]) : 0.0;
        double hk[3] = {hn[k], hn[k + 1], k < m - 1 ? hn[k + 2] : 0.0};
        for (int i = 0; i < 3; i++) {
            dsw[i] = sc[i * m + k] * hk[i];
            dsw2[i] = sc2[i * m + k] * hk[i];
            dsx[i] = sx[i * m + k] * hk[i];
        }
        double sw = swk[k], sw2 = sw2k[k];
        double cnt[3] = {1.0, c1k[k], c2k[k]}, cp[3] = {0.0, d1k[k], d2k[k]};
        double *fk = f + k * ld + off, *g0k = g0 + k * ld + off, *g1k = g1 + k * ld + off;
        double *g2k = g2 + k * r;
        /* Every node block in every sum, the all-zero ones included: NumPy skips those
         * (JerkBlock._nz), and a zero term added changes no bit but the sign of a zero.
         * Without L terms (has_l 0) the L blocks are zero and their terms add 0. */
        const double *p0 = pc + k * r, *p1 = p0 + blk, *p2 = p1 + blk;
        const double *q0 = pc2 + k * r, *q1 = q0 + blk, *q2 = q1 + blk;
        const double *l0 = lc + k * r, *l1 = l0 + blk, *l2 = l1 + blk;
        /* the jump count and its derivative per column (gathered once per anchor, so the
         * loops below have no indirect loads) */
        for (Py_ssize_t j = 0; j < r; j++) {
            long long code = codes[j];
            code = code == 1 || code == 2 ? code : 0;
            gc[j] = cnt[code];
            gd[j] = cp[code];
        }
        if (mode == 0) {
            for (Py_ssize_t j = 0; j < r; j++) {
                double pu = (p0[j] * u[0] + p1[j] * u[1]) + p2[j] * u[2];
                double pu2 = (q0[j] * u[0] + q1[j] * u[1]) + q2[j] * u[2];
                double lu = (l0[j] * u[0] + l1[j] * u[1]) + l2[j] * u[2];
                fk[j] = (pu * sw + pu2 * sw2) + lu * gc[j];
            }
            continue;
        }
        for (Py_ssize_t j = 0; j < r; j++) {
            double pu = (p0[j] * u[0] + p1[j] * u[1]) + p2[j] * u[2];
            double pu2 = (q0[j] * u[0] + q1[j] * u[1]) + q2[j] * u[2];
            double lu = (l0[j] * u[0] + l1[j] * u[1]) + l2[j] * u[2];
            double cj = gc[j], lg = lu * gd[j];
            fk[j] = (pu * sw + pu2 * sw2) + lu * cj;
            /* ∂f/∂u_i in evaluate's order: P, S, P_2, S_2, L, S_x terms */
            g0k[j] = ((((p0[j] * sw + pu * dsw[0]) + q0[j] * sw2) + pu2 * dsw2[0])
                      + l0[j] * cj) + lg * dsx[0];
            g1k[j] = ((((p1[j] * sw + pu * dsw[1]) + q1[j] * sw2) + pu2 * dsw2[1])
                      + l1[j] * cj) + lg * dsx[1];
            g2k[j] = ((((p2[j] * sw + pu * dsw[2]) + q2[j] * sw2) + pu2 * dsw2[2])
                      + l2[j] * cj) + lg * dsx[2];
        }
    }
    Py_END_ALLOW_THREADS
    PyMem_RawFree(scr);
    release(in, 8);
    release(out, 4);
    Py_RETURN_NONE;
}

/* hessian(b, coef, weights, ld, off, slots, sc, sc2, sx, quart, dt_c, has_l, m, kk, r, h)
 * JerkBlock.hessian_sum: coef (M, R, K) the coefficient blocks (_agg_coef laid out per
 * anchor), weights the
 * duals (M, R) at [k * ld + off + j] (a column slice of the solver's row block), slots
 * (4, 3) int64 the block of each (term, node) or −1 (terms: P of sc, P of sc2, L of code 1,
 * L of code 2), quart (N,) = −¼ b^(−3/2) per node from NumPy (its power rounds unlike
 * libm's pow), h (6, M) out. The aggregation Σ_j w_j coef_j runs over j in order, as
 * NumPy's einsum does. */
static PyObject *hessian(PyObject *self, PyObject *args) {
    (void)self;
    int has_l;
    double dt_c;
    Py_ssize_t m, kk, r, ld, off;
    Buf in[8] = {0}, out[1] = {0};
    if (!PyArg_ParseTuple(args, "y*y*y*nny*y*y*y*y*dinnnw*", &in[0].buf, &in[1].buf,
                          &in[2].buf, &ld, &off, &in[3].buf, &in[4].buf, &in[5].buf,
                          &in[6].buf, &in[7].buf, &dt_c, &has_l, &m, &kk, &r, &out[0].buf))
        return NULL;
    for (int i = 0; i < 8; i++) in[i].held = 1;
    out[0].held = 1;
    int ok = m >= 1 && kk >= 0 && kk <= 16 && r >= 0 && off >= 0 && ld >= off + r;
    if (!ok) PyErr_SetString(PyExc_ValueError, "_jerk_native: bad m, K, R, ld or off");
    const char *names[8] = {"b", "coef", "weights", "slots", "sc", "sc2", "sx", "quart"};
    Py_ssize_t sizes[8] = {m + 1, r * kk * m, 0, 12, 3 * m, 3 * m, 3 * m, m + 1};
    for (int i = 0; ok && i < 8; i++) {
        if (i == 2) {
            ok = in[2].buf.len >= ((m - 1) * ld + off + r) * 8;
            if (!ok) PyErr_SetString(PyExc_ValueError, "_jerk_native: weights too small");
        } else {
            ok = need(&in[i], sizes[i], 8, names[i]);
        }
    }
    ok = ok && need(&out[0], 6 * m, 8, "h");
    const long long *slots = ok ? in[3].buf.buf : NULL;
    for (int i = 0; ok && i < 12; i++) {
        if (slots[i] >= kk) {
            PyErr_SetString(PyExc_ValueError, "_jerk_native: slot past the coefficient blocks");
            ok = 0;
        }
    }
    if (!ok) {
        release(in, 8);
        release(out, 1);
        return NULL;
    }
    const double *b = in[0].buf.buf, *coef = in[1].buf.buf, *wts = in[2].buf.buf,
                 *sc = in[4].buf.buf, *sc2 = in[5].buf.buf, *sx = in[6].buf.buf,
                 *qn = in[7].buf.buf;
    double *h = out[0].buf.buf;
    int code_there[2] = {0, 0};
    for (int c = 0; c < 2; c++)
        for (int i = 0; i < 3; i++) code_there[c] |= slots[(2 + c) * 3 + i] >= 0;
    const int pairs[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < m; k++) {
        /* each block's sum over the columns j in order (as einsum), all blocks at once */
        double agg[16] = {0.0};
        const double *wk = wts + k * ld + off, *ck = coef + k * kk * r;
        for (Py_ssize_t j = 0; j < r; j++)
            for (Py_ssize_t q = 0; q < kk; q++) agg[q] = agg[q] + ck[j * kk + q] * wk[j];
        double u[3], w[3], half[3], qt[3];
        nodes(b, m, k, u, w);
        for (int i = 0; i < 3; i++) half[i] = 0.5 * (w[i] > 0 ? 1.0 / w[i] : 0.0);
        qt[0] = qn[k];
        qt[1] = qn[k + 1];
        qt[2] = k < m - 1 ? qn[k + 2] : 0.0;
        double hm[3][3] = {{0.0}};
        double diag[3] = {0.0, 0.0, 0.0};
        const double *scs[2] = {sc, sc2};
        for (int t = 0; t < 2; t++) {
            double pbar[3], dsw[3], scv[3];
            for (int i = 0; i < 3; i++) {
                long long s = slots[t * 3 + i];
                pbar[i] = s >= 0 ? agg[s] : 0.0;
                scv[i] = scs[t][i * m + k];
                dsw[i] = scv[i] * half[i];
            }
            for (int a = 0; a < 3; a++)
                for (int c = 0; c < 3; c++)
                    hm[a][c] = hm[a][c] + (pbar[a] * dsw[c] + dsw[a] * pbar[c]);
            double pu = pbar[0] * u[0];
            pu = pu + pbar[1] * u[1];
            pu = pu + pbar[2] * u[2];
            for (int i = 0; i < 3; i++) diag[i] = diag[i] + pu * (scv[i] * qt[i]);
        }
        if (has_l && (code_there[0] || code_there[1])) {
            double sxv[3], dsx[3];
            for (int i = 0; i < 3; i++) {
                sxv[i] = sx[i * m + k];
                dsx[i] = sxv[i] * half[i];
            }
            double sigma = sxv[0] * w[0];
            sigma = sigma + sxv[1] * w[1];
            sigma = sigma + sxv[2] * w[2];
            double a_bar[3] = {0.0, 0.0, 0.0}, b_bar = 0.0, c_bar = 0.0;
            for (int c = 0; c < 2; c++) {
                if (!code_there[c]) continue;
                double cv, c1, c2;
                counts(c + 1, dt_c * sigma, &cv, &c1, &c2);
                double gp = dt_c * c1, gpp = dt_c * dt_c * c2;
                double lbar[3];
                for (int i = 0; i < 3; i++) {
                    long long s = slots[(2 + c) * 3 + i];
                    lbar[i] = s >= 0 ? agg[s] : 0.0;
                }
                double lu = lbar[0] * u[0];
                lu = lu + lbar[1] * u[1];
                lu = lu + lbar[2] * u[2];
                for (int i = 0; i < 3; i++) a_bar[i] = a_bar[i] + gp * lbar[i];
                b_bar = b_bar + lu * gpp;
                c_bar = c_bar + lu * gp;
            }
            for (int a = 0; a < 3; a++)
                for (int c = 0; c < 3; c++)
                    hm[a][c] = hm[a][c] + (a_bar[a] * dsx[c] + dsx[a] * a_bar[c]
                                           + b_bar * (dsx[a] * dsx[c]));
            for (int i = 0; i < 3; i++) diag[i] = diag[i] + c_bar * (sxv[i] * qt[i]);
        }
        for (int i = 0; i < 3; i++) hm[i][i] = hm[i][i] + diag[i];
        for (int p = 0; p < 6; p++) h[p * m + k] = hm[pairs[p][0]][pairs[p][1]];
    }
    Py_END_ALLOW_THREADS
    release(in, 8);
    release(out, 1);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------
 * The row block with its jerk tail in the Newton iteration (banded_ipm._rows_t, _rows_jv,
 * _rows_band where jerk rows are written). The rows are (M, R): the first c0 columns the
 * limit rows, the last R − c0 the jerk rows, whose third node's gradient is g2
 * (M, R − c0). _rows_jv's products are NumPy's to the bit; the sums over a row (NumPy
 * takes them as a BLAS matrix-vector product, whose order depends on the BLAS kernel)
 * run here left to right.
 */

/* The arguments of rows_t and rows_jv: four inputs, c0, m, r, one output; their sizes
 * checked (jv: rows_jv's layout, else rows_t's). Returns 0 with the exception set and
 * every buffer released on bad input. */
static int parse_rows(PyObject *args, Buf in[4], Buf out[1], Py_ssize_t *c0, Py_ssize_t *m,
                      Py_ssize_t *r, int jv) {
    if (!PyArg_ParseTuple(args, "y*y*y*y*nnnw*", &in[0].buf, &in[1].buf, &in[2].buf,
                          &in[3].buf, c0, m, r, &out[0].buf))
        return 0;
    for (int i = 0; i < 4; i++) in[i].held = 1;
    out[0].held = 1;
    Py_ssize_t mm = *m, rr = *r, cc = *c0;
    int ok = mm >= 1 && cc >= 0 && rr >= cc;
    if (!ok) PyErr_SetString(PyExc_ValueError, "_jerk_native: bad m, r or c0");
    const char *names_t[4] = {"w", "g0", "g1", "g2"}, *names_jv[4] = {"g0", "g1", "g2", "dv"};
    Py_ssize_t sizes_t[4] = {mm * rr, mm * rr, mm * rr, mm * (rr - cc)},
               sizes_jv[4] = {mm * rr, mm * rr, mm * (rr - cc), mm + 1};
    for (int i = 0; ok && i < 4; i++)
        ok = need(&in[i], jv ? sizes_jv[i] : sizes_t[i], 8, jv ? names_jv[i] : names_t[i]);
    ok = ok && need(&out[0], jv ? mm * rr : mm + 1, 8, "out");
    if (!ok) {
        release(in, 4);
        release(out, 1);
    }
    return ok;
}

/* rows_t(w, g0, g1, g2, c0, m, r, out): out (N,) = Jᵀ w. */
static PyObject *rows_t(PyObject *self, PyObject *args) {
    (void)self;
    Py_ssize_t c0, m, r;
    Buf in[4] = {0}, out[1] = {0};
    if (!parse_rows(args, in, out, &c0, &m, &r, 0)) return NULL;
    const double *w = in[0].buf.buf, *g0 = in[1].buf.buf, *g1 = in[2].buf.buf,
                 *g2 = in[3].buf.buf;
    double *o = out[0].buf.buf;
    Py_ssize_t rj = r - c0;
    Py_BEGIN_ALLOW_THREADS
    /* as _grad: out = 0; out[:-1] += Σ w g0; out[1:] += Σ w g1; then out[2:] += Σ w g2 */
    for (Py_ssize_t i = 0; i <= m; i++) o[i] = 0.0;
    for (Py_ssize_t k = 0; k < m; k++) {
        const double *wk = w + k * r, *a = g0 + k * r;
        double acc = 0.0;
        for (Py_ssize_t j = 0; j < r; j++) acc = acc + wk[j] * a[j];
        o[k] = o[k] + acc;
    }
    for (Py_ssize_t k = 0; k < m; k++) {
        const double *wk = w + k * r, *a = g1 + k * r;
        double acc = 0.0;
        for (Py_ssize_t j = 0; j < r; j++) acc = acc + wk[j] * a[j];
        o[k + 1] = o[k + 1] + acc;
    }
    for (Py_ssize_t k = 0; k + 1 < m; k++) {
        const double *wk = w + k * r + c0, *a = g2 + k * rj;
        double acc = 0.0;
        for (Py_ssize_t j = 0; j < rj; j++) acc = acc + wk[j] * a[j];
        o[k + 2] = o[k + 2] + acc;
    }
    Py_END_ALLOW_THREADS
    release(in, 4);
    release(out, 1);
    Py_RETURN_NONE;
}

/* rows_jv(g0, g1, g2, dv, c0, m, r, out): out (M, R) = J dv (NumPy's bits). */
static PyObject *rows_jv(PyObject *self, PyObject *args) {
    (void)self;
    Py_ssize_t c0, m, r;
    Buf in[4] = {0}, out[1] = {0};
    if (!parse_rows(args, in, out, &c0, &m, &r, 1)) return NULL;
    const double *g0 = in[0].buf.buf, *g1 = in[1].buf.buf, *g2 = in[2].buf.buf,
                 *dv = in[3].buf.buf;
    double *o = out[0].buf.buf;
    Py_ssize_t rj = r - c0;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < m; k++) {
        double d0 = dv[k], d1 = dv[k + 1], d2 = k + 1 < m ? dv[k + 2] : 0.0;
        const double *a = g0 + k * r, *b = g1 + k * r, *c = g2 + k * rj;
        double *ok_ = o + k * r;
        for (Py_ssize_t j = 0; j < c0; j++) ok_[j] = a[j] * d0 + b[j] * d1;
        for (Py_ssize_t j = 0; j < rj; j++)
            ok_[c0 + j] = (a[c0 + j] * d0 + b[c0 + j] * d1) + c[j] * d2;
    }
    Py_END_ALLOW_THREADS
    release(in, 4);
    release(out, 1);
    Py_RETURN_NONE;
}

/* rows_band(sig, curv, g0, g1, h00, h11, g2, hs, c0, m, r, ab): Jᵀ Σ J + Σ (z_U − z_L) ∇²r of
 * the rows added to the Newton matrix ab (3, N) (LAPACK lower band storage), in
 * _rows_band's order of additions; hs (6, M) the jerk rows' dual-weighted Hessian sum
 * (JerkBlock.hessian_sum of curv's jerk columns), h00, h11 (M, c0) the limit rows'. */
static PyObject *rows_band(PyObject *self, PyObject *args) {
    (void)self;
    Py_ssize_t c0, m, r;
    Buf in[8] = {0}, out[1] = {0};
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*nnnw*", &in[0].buf, &in[1].buf, &in[2].buf,
                          &in[3].buf, &in[4].buf, &in[5].buf, &in[6].buf, &in[7].buf, &c0, &m,
                          &r, &out[0].buf))
        return NULL;
    for (int i = 0; i < 8; i++) in[i].held = 1;
    out[0].held = 1;
    int ok = m >= 1 && c0 >= 0 && r >= c0;
    if (!ok) PyErr_SetString(PyExc_ValueError, "_jerk_native: bad m, r or c0");
    const char *names[8] = {"sig", "curv", "g0", "g1", "h00", "h11", "g2", "hs"};
    Py_ssize_t sizes[8] = {m * r, m * r, m * r, m * r, m * c0, m * c0, m * (r - c0), 6 * m};
    for (int i = 0; ok && i < 8; i++) ok = need(&in[i], sizes[i], 8, names[i]);
    ok = ok && need(&out[0], 3 * (m + 1), 8, "ab");
    double *scr = ok ? PyMem_RawMalloc((size_t)(8 * m) * sizeof(double)) : NULL;
    if (ok && scr == NULL) {
        PyErr_NoMemory();
        ok = 0;
    }
    if (!ok) {
        release(in, 8);
        release(out, 1);
        return NULL;
    }
    const double *sig = in[0].buf.buf, *curv = in[1].buf.buf, *g0 = in[2].buf.buf,
                 *g1 = in[3].buf.buf, *h00 = in[4].buf.buf, *h11 = in[5].buf.buf,
                 *g2 = in[6].buf.buf, *hs = in[7].buf.buf;
    double *ab = out[0].buf.buf;
    Py_ssize_t rj = r - c0, n = m + 1;
    double *a00 = scr, *a01 = a00 + m, *a11 = a01 + m, *c00 = a11 + m, *c11 = c00 + m,
           *t02 = c11 + m, *t12 = t02 + m, *t22 = t12 + m;
    double *ab0 = ab, *ab1 = ab + n, *ab2 = ab + 2 * n;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < m; k++) {
        const double *sk = sig + k * r, *ck = curv + k * r, *x = g0 + k * r, *y = g1 + k * r;
        const double *hx = h00 + k * c0, *hy = h11 + k * c0, *z = g2 + k * rj;
        double s00 = 0.0, s01 = 0.0, s11 = 0.0, q00 = 0.0, q11 = 0.0;
        for (Py_ssize_t j = 0; j < r; j++) {
            double sg0 = sk[j] * x[j];
            s00 = s00 + sg0 * x[j];
            s01 = s01 + sg0 * y[j];
            s11 = s11 + sk[j] * (y[j] * y[j]);
        }
        for (Py_ssize_t j = 0; j < c0; j++) {
            q00 = q00 + ck[j] * hx[j];
            q11 = q11 + ck[j] * hy[j];
        }
        double s02 = 0.0, s12 = 0.0, s22 = 0.0;
        for (Py_ssize_t j = 0; j < rj; j++) {
            double sg2 = sk[c0 + j] * z[j];
            s02 = s02 + sg2 * x[c0 + j];
            s12 = s12 + sg2 * y[c0 + j];
            s22 = s22 + sg2 * z[j];
        }
        a00[k] = s00;
        a01[k] = s01;
        a11[k] = s11;
        c00[k] = q00;
        c11[k] = q11;
        t02[k] = s02 + hs[2 * m + k];
        t12[k] = s12 + hs[4 * m + k];
        t22[k] = s22 + hs[5 * m + k];
    }
    /* band.add_intervals(a00, a01, a11); add_intervals(c00, 0, c11);
     * add_intervals(hs00, hs01, hs11); then the third-node entries */
    for (Py_ssize_t k = 0; k < m; k++) ab0[k] = ab0[k] + a00[k];
    for (Py_ssize_t k = 0; k < m; k++) ab0[k + 1] = ab0[k + 1] + a11[k];
    for (Py_ssize_t k = 0; k < m; k++) ab1[k] = ab1[k] + a01[k];
    for (Py_ssize_t k = 0; k < m; k++) ab0[k] = ab0[k] + c00[k];
    for (Py_ssize_t k = 0; k < m; k++) ab0[k + 1] = ab0[k + 1] + c11[k];
    for (Py_ssize_t k = 0; k < m; k++) ab1[k] = ab1[k] + 0.0;
    for (Py_ssize_t k = 0; k < m; k++) ab0[k] = ab0[k] + hs[k];
    for (Py_ssize_t k = 0; k < m; k++) ab0[k + 1] = ab0[k + 1] + hs[3 * m + k];
    for (Py_ssize_t k = 0; k < m; k++) ab1[k] = ab1[k] + hs[m + k];
    for (Py_ssize_t k = 0; k + 1 < m; k++) ab2[k] = ab2[k] + t02[k];
    for (Py_ssize_t k = 0; k + 1 < m; k++) ab1[k + 1] = ab1[k + 1] + t12[k];
    for (Py_ssize_t k = 0; k + 1 < m; k++) ab0[k + 2] = ab0[k + 2] + t22[k];
    Py_END_ALLOW_THREADS
    PyMem_RawFree(scr);
    release(in, 8);
    release(out, 1);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"rows", rows, METH_VARARGS, "The jerk rows' values (and gradients) at b."},
    {"hessian", hessian, METH_VARARGS, "Σ_r w_r ∇²r_r per anchor from the aggregated rows."},
    {"rows_t", rows_t, METH_VARARGS, "Jᵀ w of the row block with its jerk tail."},
    {"rows_jv", rows_jv, METH_VARARGS, "J dv of the row block with its jerk tail."},
    {"rows_band", rows_band, METH_VARARGS, "The row block's part of the Newton matrix."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_jerk_native",
                                    "The jerk rows of the banded solver, compiled.", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__jerk_native(void) {
    PyObject *mod = PyModule_Create(&module);
    if (mod != NULL && PyModule_AddIntConstant(mod, "VERSION", JERK_NATIVE_VERSION) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
