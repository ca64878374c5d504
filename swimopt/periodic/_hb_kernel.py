"""Newton's method on many harmonic balances (15) in compiled C (issue 22).

:func:`~swimopt.periodic.balance.newton_batch` in numpy spends its time in the overheads
of thin batched arrays (a 13 x 13 solve per point, ~5 us each in the LAPACK loop); the same
iteration per point in C keeps the point's data in the cache. The kernel is a transcript of
:func:`~swimopt.periodic.balance.balance_jacobian_batch` (the exact Jacobian in the
frequency domain, each entry a gather from tables built once per call) with Gaussian
elimination with partial pivoting (LAPACK's ``gesv``). The equations (15) being quadratic
in ``z``, their residual is ``c + (J(z) + J(0)) z / 2`` with ``c`` the residual at ``z = 0``
(issue 22: no sampling on the nodes, and the Jacobian is needed anyway); ``c`` is the
projection of :func:`~swimopt.periodic.balance.balance_equations`' forcing terms with the
node and projection matrices passed in from :mod:`~swimopt.periodic.balance`, so the
equations are still written once (the tests check both against the numpy path). Built
with the system's ``cc`` on first use and cached
(:func:`swimopt.sleigh.compiled.compile_library`); without a compiler, ``None`` and the
numpy path runs.
"""

from __future__ import annotations

import ctypes
from functools import lru_cache
from typing import Any

import numpy as np

from . import balance

__all__ = [
    "mean_speed_compiled",
    "mean_speed_rows",
    "newton_batch",
    "newton_compiled",
    "ode_residual_compiled",
]

_SOURCE = r"""
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* y[r] = sum_c M[r * nc + c] v[c], with M given transposed, MT[c * nr + r]: the rows'
   sums are independent, so the loop over them vectorizes (summing a row at a time is a
   chain of dependent additions, its latency the cost) */
static void mvt(int nr, int nc, const double *MT, const double *v, double *y) {
  for (int r = 0; r < nr; r++) y[r] = 0.0;
  for (int c = 0; c < nc; c++) {
    const double vc = v[c], *col = MT + (size_t)c * nr;
    for (int r = 0; r < nr; r++) y[r] += col[r] * vc;
  }
}

/* MT (nc, nr) = the transpose of M (nr, nc) */
static void transpose(int nr, int nc, const double *M, double *MT) {
  for (int r = 0; r < nr; r++)
    for (int c = 0; c < nc; c++) MT[c * nr + r] = M[r * nc + c];
}

/* The L x L matrices of the Newton iteration are stored in rows of PAD(L) doubles (the
   padding zero), so an elimination step updates whole rows from a multiple of 4 on: loops of
   a constant length that vectorize without remainders (the 13 x 13 elimination of the
   estimate's first reference took 3 times as long row segment by row segment). */
#define PAD(L) (((L) + 3) & ~3)
#define INLINE static inline __attribute__((always_inline))

/* s = sum_j a[j] b[j] in four interleaved partial sums (one sum's additions are a chain) */
INLINE double dot(int n, const double *a, const double *b) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    s0 += a[j] * b[j]; s1 += a[j + 1] * b[j + 1];
    s2 += a[j + 2] * b[j + 2]; s3 += a[j + 3] * b[j + 3];
  }
  for (; j < n; j++) s0 += a[j] * b[j];
  return (s0 + s1) + (s2 + s3);
}

/* LU factors of J (L x L, rows of PAD(L)) by partial pivoting, in place: U in the upper
   triangle, the multipliers in Lt (column-major: Lt[k L + r] of row r at step k; rows
   swapped with J's, LAPACK's convention); the entries below the diagonal of J are left
   as round-off. 0 if singular. */
INLINE int lu(int L, double *J, double *Lt, int *piv) {
  const int P = PAD(L);
  for (int k = 0; k < L; k++) {
    int p = k;
    double best = fabs(J[k * P + k]);
    for (int r = k + 1; r < L; r++) {
      const double a = fabs(J[r * P + k]);
      p = a > best ? r : p;
      best = a > best ? a : best;
    }
    if (!(best > 0.0)) return 0;
    piv[k] = p;
    if (p != k) {
      for (int c = 0; c < P; c++) {
        const double t = J[k * P + c];
        J[k * P + c] = J[p * P + c];
        J[p * P + c] = t;
      }
      for (int j = 0; j < k; j++) {
        const double t = Lt[j * L + k];
        Lt[j * L + k] = Lt[j * L + p];
        Lt[j * L + p] = t;
      }
    }
    const double inv = 1.0 / J[k * P + k];
    const double *Jk = J + k * P;
    const int c0 = k & ~3;
    for (int r = k + 1; r < L; r++) {
      double *Jr = J + r * P;
      const double l = Jr[k] * inv;
      Lt[k * L + r] = l;
      for (int c = c0; c < P; c++) Jr[c] -= l * Jk[c];
    }
  }
  return 1;
}

/* solve J d = e in place (e -> d) with the factors of lu() */
INLINE void lus(int L, const double *J, const double *Lt, const int *piv, double *e) {
  const int P = PAD(L);
  for (int k = 0; k < L; k++)
    if (piv[k] != k) { const double t = e[k]; e[k] = e[piv[k]]; e[piv[k]] = t; }
  for (int k = 0; k < L; k++) { /* by columns of Lt: independent updates */
    const double ek = e[k], *l = Lt + k * L;
    for (int r = k + 1; r < L; r++) e[r] -= l[r] * ek;
  }
  for (int k = L - 1; k >= 0; k--)
    e[k] = (e[k] - dot(L - k - 1, J + k * P + k + 1, e + k + 1)) / J[k * P + k];
}

/* the basis of z: type (0 sin, 1 cos), order and projection weight of each entry */
static void basis(int K, int *ty, int *ord, double *wt) {
  const int nx = 2 * K + 1;
  ty[0] = 1; ord[0] = 0; wt[0] = -2.0;
  for (int k = 1; k <= K; k++) {
    ty[2 * k - 1] = 0; ty[2 * k] = 1; ord[2 * k - 1] = ord[2 * k] = 2 * k;
    ty[nx + 2 * k - 2] = 0; ty[nx + 2 * k - 1] = 1;
    ord[nx + 2 * k - 2] = ord[nx + 2 * k - 1] = 2 * k - 1;
  }
  for (int i = 1; i < 4 * K + 1; i++) wt[i] = -4.0;
}

/* The gather tables of the Jacobian's product parts. Entry e = i L + j of d e / d z is
   lin + w0[e] G[i0[e]] + w1[e] G[i1[e]]: G holds the sine and cosine coefficients (hs at
   off, hc at off + H, length H = 4K + 1) of the three multipliers g = -2 mb w - m u_y
   (block e7/zw, off 0), mb w (e8/zx, off 2H) and mb u_x (e8/zw, off 4H), and a zero at 6H.
   The weights are wt[i] times those of the mean over a period of T_a(a ph) h(ph) T_b(b ph),
   T = sin (0) or cos (1), by the product formulas of sin and cos:
     sin sin: (C(a-b) - C(a+b)) / 2,  sin cos: (S(a+b) + S(a-b)) / 2,
     cos sin: (S(a+b) - S(a-b)) / 2,  cos cos: (C(a-b) + C(a+b)) / 2,
   C(k) = hc[0] (k = 0) or hc[|k|] / 2, S(k) = sign(k) hs[|k|] / 2 (0 at k = 0). */
static void term(int kind, int k, int off, int H, double w, int *idx, double *wgt) {
  if (kind == 1) { /* C(k) */
    *idx = off + H + (k < 0 ? -k : k);
    *wgt = k == 0 ? w : 0.5 * w;
  } else if (k == 0) { /* S(0) = 0 */
    *idx = 6 * H; *wgt = 0.0;
  } else {
    *idx = off + (k < 0 ? -k : k);
    *wgt = k > 0 ? 0.5 * w : -0.5 * w;
  }
}
static void tables(int K, int *i0, int *i1, double *w0, double *w1) {
  const int nx = 2 * K + 1, L = 4 * K + 1, H = 4 * K + 1;
  int ty[L], ord[L];
  double wt[L];
  basis(K, ty, ord, wt);
  for (int i = 0; i < L; i++)
    for (int j = 0; j < L; j++) {
      const int e = i * L + j, a = ord[i], b = ord[j];
      if (i < nx && j < nx) { i0[e] = i1[e] = 6 * H; w0[e] = w1[e] = 0.0; continue; }
      const int off = i < nx ? 0 : (j < nx ? 2 * H : 4 * H);
      const double h = 0.5 * wt[i];
      if (ty[i] == 0 && ty[j] == 0) {
        term(1, a - b, off, H, h, i0 + e, w0 + e); term(1, a + b, off, H, -h, i1 + e, w1 + e);
      } else if (ty[i] == 0) {
        term(0, a + b, off, H, h, i0 + e, w0 + e); term(0, a - b, off, H, h, i1 + e, w1 + e);
      } else if (ty[j] == 0) {
        term(0, a + b, off, H, h, i0 + e, w0 + e); term(0, a - b, off, H, -h, i1 + e, w1 + e);
      } else {
        term(1, a - b, off, H, h, i0 + e, w0 + e); term(1, a + b, off, H, h, i1 + e, w1 + e);
      }
    }
}

/* the workspace of the Newton iteration: the gather tables, one point's constants (lin: the
   Jacobian's linear part, Jc: the Jacobian at z = 0, c: the residual at z = 0), the
   Jacobian J at the iterate and the factors (Jf, Lt, piv) of the last one factored; the
   matrices in rows of PAD(L) */
typedef struct {
  int *i0, *i1, *piv;
  double *w0, *w1, *lin, *Jc, *J, *Jf, *Lt, *G, *c, *zprev, *d, *r8, *PwT_T;
} work;

static void work_free(work *s) { free(s->i0); free(s->w0); }

/* 0 without memory; PwT (nw, N) given: its transpose kept (for setup_point) */
static int work_alloc(int K, int N, const double *PwT, work *s) {
  const int L = 4 * K + 1, P = PAD(L), H = 4 * K + 1;
  s->i0 = calloc(2 * L * L + L, sizeof(int));
  s->w0 = calloc(3 * L * L + 4 * L * P + 6 * H + 1 + 2 * L + P + N + 2 * K * N, sizeof(double));
  if (!s->i0 || !s->w0) { work_free(s); return 0; }
  s->i1 = s->i0 + L * L; s->piv = s->i1 + L * L;
  s->w1 = s->w0 + L * L; s->Lt = s->w1 + L * L; s->lin = s->Lt + L * L; s->Jc = s->lin + L * P;
  s->J = s->Jc + L * P; s->Jf = s->J + L * P; s->G = s->Jf + L * P; s->c = s->G + 6 * H + 1;
  s->zprev = s->c + L; s->d = s->zprev + L; s->r8 = s->d + P; s->PwT_T = s->r8 + N;
  tables(K, s->i0, s->i1, s->w0, s->w1);
  if (PwT) transpose(2 * K, N, PwT, s->PwT_T);
  return 1;
}

/* the Jacobian's linear part at one point: m Omega Xd + c Xu (e7/zx), alpha Omega Wd
   (e8/zw), zero elsewhere (rows of PAD(L)) */
INLINE void linear_part(int K, const double *Xd, const double *Xu, const double *Wd, double m,
                        double c, double alpha, double Om, double *lin) {
  const int nx = 2 * K + 1, nw = 2 * K, L = nx + nw, P = PAD(L);
  for (int e = 0; e < L * P; e++) lin[e] = 0.0;
  for (int i = 0; i < nx; i++)
    for (int j = 0; j < nx; j++) lin[i * P + j] = m * Om * Xd[i * nx + j] + c * Xu[i * nx + j];
  for (int i = 0; i < nw; i++)
    for (int j = 0; j < nw; j++) lin[(nx + i) * P + nx + j] = alpha * Om * Wd[i * nw + j];
}

/* d e / d z of balance_equations (balance_jacobian_batch) at zp into J (rows of PAD(L)):
   the multipliers' coefficients into G (whose other entries stay zero), then one gather
   per entry */
INLINE void jacobian(int K, double mb, double m, double Ay, double By, const double *zp,
                     const work *s, double *J) {
  const int nx = 2 * K + 1, L = 4 * K + 1, P = PAD(L), H = 4 * K + 1;
  double *G = s->G;
  for (int k = 1; k <= K; k++) {
    const double ws = zp[nx + 2 * k - 2], wc = zp[nx + 2 * k - 1];
    G[2 * k - 1] = -2.0 * mb * ws; G[H + 2 * k - 1] = -2.0 * mb * wc; /* g */
    G[2 * H + 2 * k - 1] = mb * ws; G[3 * H + 2 * k - 1] = mb * wc;   /* mb w */
    G[4 * H + 2 * k] = mb * zp[2 * k - 1]; G[5 * H + 2 * k] = mb * zp[2 * k]; /* mb u_x */
  }
  G[1] -= m * Ay; G[H + 1] -= m * By;
  G[5 * H] = mb * zp[0];
  for (int i = 0; i < L; i++) {
    const int *a = s->i0 + i * L, *b = s->i1 + i * L;
    const double *wa = s->w0 + i * L, *wb = s->w1 + i * L, *li = s->lin + i * P;
    double *Ji = J + i * P;
    for (int j = 0; j < L; j++) Ji[j] = li[j] + wa[j] * G[a[j]] + wb[j] * G[b[j]];
  }
}

/* one point's constants: lin, Jc = the Jacobian at z = 0 (lin and the slip's term) and
   c = the residual at z = 0: in (7) zero, in (8) the projection of -A cos + mb du_y/dt */
static void setup_point(int K, int N, const double *s1, const double *c1, const double *Xd,
                        const double *Xu, const double *Wd, const double *x, const double *fp,
                        work *s) {
  const int nx = 2 * K + 1, L = 4 * K + 1;
  const double A = fp[0], Om = fp[1], Ay = fp[2], By = fp[3];
  for (int q = 0; q < N; q++) s->r8[q] = -A * c1[q] + x[0] * Om * (Ay * c1[q] - By * s1[q]);
  linear_part(K, Xd, Xu, Wd, x[1], x[2], x[3], Om, s->lin);
  for (int i = 0; i < L; i++) s->d[i] = 0.0;
  jacobian(K, x[0], x[1], Ay, By, s->d, s, s->Jc);
  for (int i = 0; i < nx; i++) s->c[i] = 0.0;
  mvt(2 * K, N, s->PwT_T, s->r8, s->c + nx);
}

/* the Jacobian J at zp and the residual e there, returning its max-norm (NaN if one entry is
   not finite, as numpy's max propagates it). The equations are quadratic in z: with
   e = c + Jc z + q(z), q homogeneous quadratic, dq/dz z = 2 q(z), so e = c + (J + Jc) z / 2:
   no sampling, and the Jacobian is needed anyway */
INLINE double evaluate(int K, const double *x, const double *fp, const double *zp, work *s,
                       double *e) {
  const int L = 4 * K + 1, P = PAD(L);
  jacobian(K, x[0], x[1], fp[2], fp[3], zp, s, s->J);
  double r = 0.0;
  for (int i = 0; i < L; i++) {
    const double *Ji = s->J + i * P, *Jci = s->Jc + i * P;
    double acc = 0.0;
    for (int j = 0; j < L; j++) acc += (Ji[j] + Jci[j]) * zp[j];
    e[i] = s->c[i] + 0.5 * acc;
    const double a = fabs(e[i]);
    if (a != a) r = NAN;
    else if (a > r) r = a; /* NaN stays: a > NaN is false */
  }
  return r;
}

/* the balance equations (15) of n points, e (n, L), as hb_newton evaluates them (for the
   tests); arguments as hb_newton's */
void hb_residual(int n, int K, int N, const double *PwT, const double *s1, const double *c1,
                 const double *Xd, const double *Xu, const double *Wd, const double *x,
                 const double *f, const double *z, double *e) {
  const int L = 4 * K + 1;
  work s;
  if (!work_alloc(K, N, PwT, &s)) return;
  for (int p = 0; p < n; p++) {
    setup_point(K, N, s1, c1, Xd, Xu, Wd, x, f + 4 * p, &s);
    evaluate(K, x, f + 4 * p, z + (size_t)p * L, &s, e + (size_t)p * L);
  }
  work_free(&s);
}

/* the Jacobians of n points (for the tests): J (n, L, L) */
void hb_jacobian(int n, int K, const double *Xd, const double *Xu, const double *Wd,
                 const double *x, const double *f, const double *z, double *J) {
  const int L = 4 * K + 1, P = PAD(L);
  work s;
  if (!work_alloc(K, 1, NULL, &s)) return;
  for (int p = 0; p < n; p++) {
    linear_part(K, Xd, Xu, Wd, x[1], x[2], x[3], f[4 * p + 1], s.lin);
    jacobian(K, x[0], x[1], f[4 * p + 2], f[4 * p + 3], z + (size_t)p * L, &s, s.J);
    for (int i = 0; i < L; i++)
      memcpy(J + (size_t)p * L * L + i * L, s.J + i * P, sizeof(double) * L);
  }
  work_free(&s);
}

/* Newton's iteration at one point from zp (set up by setup_point), in place, at most
   max_iter steps: the final residual's max-norm. Inlined into hb_newton for a few sizes K,
   its loops' bounds then constants */
INLINE double newton_point(int K, const double *x, const double *fp, double tol, int max_iter,
                           double *zp, work *s, double *e) {
  const int L = 4 * K + 1;
  double r = evaluate(K, x, fp, zp, s, e);
  for (int it = 0; it < max_iter && isfinite(r) && !(r < tol); it++) {
    memcpy(s->Jf, s->J, sizeof(double) * L * PAD(L));
    if (!lu(L, s->Jf, s->Lt, s->piv)) { /* singular: NaN, left to the fallback */
      for (int i = 0; i < L; i++) zp[i] = NAN;
      return NAN;
    }
    memcpy(s->d, e, sizeof(double) * L);
    lus(L, s->Jf, s->Lt, s->piv, s->d);
    for (int i = 0; i < L; i++) zp[i] -= s->d[i];
    r = evaluate(K, x, fp, zp, s, e);
  }
  return r;
}

/* Newton's method on n balances (15) of K harmonics: PwT (nw, N), s1, c1 (N) the
   projection on the N nodes of balance._projection, Xd = PxT dUx, Xu = PxT Ux (nx, nx),
   Wd = PwT dW (nw, nw); x = (mb, m, c, alpha); f (n, 4) = (A, Omega, A_y, B_y);
   z (n, nx + nw) in/out; tol (n); at most max_iter steps; res (n) out: the max-norm of the
   last residual (NaN if not finite) */
void hb_newton(int n, int K, int N, const double *PwT, const double *s1, const double *c1,
               const double *Xd, const double *Xu, const double *Wd, const double *x,
               const double *f, const double *tol, int max_iter, double *z, double *res) {
  const int L = 4 * K + 1;
  work s;
  double *e = malloc(sizeof(double) * L);
  if (!e || !work_alloc(K, N, PwT, &s)) {
    free(e);
    for (int p = 0; p < n; p++) res[p] = NAN;
    return;
  }
  for (int p = 0; p < n; p++) {
    double *zp = z + (size_t)p * L;
    const double *fp = f + 4 * p;
    setup_point(K, N, s1, c1, Xd, Xu, Wd, x, fp, &s);
#define NEWTON(k) newton_point(k, x, fp, tol[p], max_iter, zp, &s, e)
    switch (K) { /* constant sizes: the grid's, and the first references of K = 1, 2, 3 */
      case 1: res[p] = NEWTON(1); break;
      case 3: res[p] = NEWTON(3); break;
      case 4: res[p] = NEWTON(4); break;
      case 5: res[p] = NEWTON(5); break;
      case 8: res[p] = NEWTON(8); break;
      default: res[p] = NEWTON(K);
    }
#undef NEWTON
  }
  free(e);
  work_free(&s);
}
/* eq. (18) on n K-harmonic cycles by the trapezoidal rule on N nodes, of which the first
   M = N / 2 are passed: the integrand has period pi in the phase (t -> t + T/2 flips
   omega, the zero-mean heading phi and u_y, and keeps u_x), so the other half repeats
   them. Ux (M, nx), W (M, nw), H (M, nw): balance._speed_quadrature's rows. */
void hb_mean_speed(int n, int K, int M, const double *Ux, const double *W, const double *H,
                   const double *s1, const double *c1, const double *z, const double *Om,
                   double Ay, double By, double b, double *out) {
  const int nx = 2 * K + 1, nw = 2 * K, L = nx + nw;
  for (int p = 0; p < n; p++) {
    const double *zx = z + (size_t)p * L, *zw = zx + nx;
    double acc = 0.0;
    for (int q = 0; q < M; q++) {
      double u = 0.0, w = 0.0, ph = 0.0;
      for (int j = 0; j < nx; j++) u += Ux[q * nx + j] * zx[j];
      for (int j = 0; j < nw; j++) { w += W[q * nw + j] * zw[j]; ph += H[q * nw + j] * zw[j]; }
      ph /= Om[p];
      acc += u * cos(ph) - (Ay * s1[q] + By * c1[q] + b * w) * sin(ph);
    }
    out[p] = acc / M;
  }
}
/* the relative ODE residual of n K-term cycles (hb_error.ode_residual_exact): the RMS of
   d(u_x, omega)/dt - f over M of the 8K + 4 nodes of its exact quadrature (the squared
   residual has period pi in the phase, as the integrand of (18)), over the RMS of d/dt.
   P = (m, b, c, mb, alpha); basis rows Ux, dUx (M, nx), W, dW (M, nw) */
void hb_ode_residual(int n, int K, int M, const double *Ux, const double *dUx, const double *W,
                     const double *dW, const double *s1, const double *c1, const double *P,
                     const double *z, const double *A, const double *Om, double Ay, double By,
                     double *out) {
  const int nx = 2 * K + 1, nw = 2 * K, L = nx + nw;
  const double m = P[0], b = P[1], c = P[2], mb = P[3], alpha = P[4];
  for (int p = 0; p < n; p++) {
    const double *zx = z + (size_t)p * L, *zw = zx + nx;
    double num = 0.0, den = 0.0;
    for (int q = 0; q < M; q++) {
      double u = 0.0, du = 0.0, w = 0.0, dw = 0.0;
      for (int j = 0; j < nx; j++) { u += Ux[q * nx + j] * zx[j]; du += dUx[q * nx + j] * zx[j]; }
      for (int j = 0; j < nw; j++) { w += W[q * nw + j] * zw[j]; dw += dW[q * nw + j] * zw[j]; }
      du *= Om[p]; dw *= Om[p];
      const double uy = Ay * s1[q] + By * c1[q], duy = Om[p] * (Ay * c1[q] - By * s1[q]);
      const double fu = b * w * w + w * uy - c / m * u;
      const double fw = (A[p] * c1[q] - mb * w * u - mb * duy) / alpha;
      num += (du - fu) * (du - fu) + (dw - fw) * (dw - fw);
      den += du * du + dw * dw;
    }
    num = sqrt(num / M); den = sqrt(den / M);
    out[p] = den == 0.0 ? (num == 0.0 ? 0.0 : INFINITY) : num / den;
  }
}
"""


@lru_cache(maxsize=1)
def _kernel() -> Any:
    """The compiled ``hb_newton`` (ctypes), or ``None`` without a working compiler."""
    from ..sleigh.compiled import compile_library

    library = compile_library(_SOURCE, "hb_newton")
    if library is None:
        return None
    lib = ctypes.CDLL(str(library))
    arr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    lib.hb_newton.argtypes = [ctypes.c_int] * 3 + [arr] * 9 + [ctypes.c_int, arr, arr]
    lib.hb_newton.restype = None
    dbl = ctypes.c_double
    lib.hb_mean_speed.argtypes = [ctypes.c_int] * 3 + [arr] * 7 + [dbl] * 3 + [arr]
    lib.hb_mean_speed.restype = None
    lib.hb_residual.argtypes = [ctypes.c_int] * 3 + [arr] * 10
    lib.hb_residual.restype = None
    lib.hb_jacobian.argtypes = [ctypes.c_int] * 2 + [arr] * 7
    lib.hb_jacobian.restype = None
    lib.hb_ode_residual.argtypes = [ctypes.c_int] * 3 + [arr] * 10 + [dbl, dbl, arr]
    lib.hb_ode_residual.restype = None
    return lib


@lru_cache(maxsize=16)
def _matrices(K: int) -> tuple[np.ndarray, ...]:
    """``hb_newton``'s matrices: ``PwT, s1, c1, Xd, Xu, Wd`` (see the C source)."""
    Ux, dUx, _, dW, PxT, PwT, s1, c1 = balance._projection(K)
    c = np.ascontiguousarray
    mats = (PwT, s1.ravel(), c1.ravel(), PxT @ dUx, PxT @ Ux, PwT @ dW)
    return tuple(c(a, dtype=float) for a in mats)


def newton_compiled(
    z: np.ndarray, x, f: np.ndarray, K: int, tol: float, max_iter: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`~swimopt.periodic.balance.newton_batch`'s iteration in C: the final
    coefficients ``(n, 4K+1)`` and residual max-norms ``(n,)``, or ``None`` without the
    compiled kernel."""
    lib = _kernel()
    if lib is None:
        return None
    z = np.array(z, dtype=float, order="C")  # a copy: updated in place
    f = np.ascontiguousarray(f, dtype=float)
    n = z.shape[0]
    res = np.empty(n)
    x = np.ascontiguousarray([float(v) for v in x])
    tols = np.full(n, float(tol))
    lib.hb_newton(n, K, 6 * K + 2, *_matrices(K), x, f, tols, int(max_iter), z, res)
    return z, res


@lru_cache(maxsize=32)
def _speed_rows(K: int, nodes: int | None) -> tuple[np.ndarray, ...]:
    Ux, W, H, s1, c1 = balance._speed_quadrature(K, nodes)
    M = Ux.shape[0] // 2
    return tuple(
        np.ascontiguousarray(a[:M], dtype=float) for a in (Ux, W, H, s1.ravel(), c1.ravel())
    )


def mean_speed_compiled(
    z: np.ndarray,
    b: float,
    Omega: np.ndarray,
    A_y: float,
    B_y: float,
    K: int,
    *,
    nodes: int | None = None,
) -> np.ndarray | None:
    """:func:`~swimopt.periodic.balance.mean_speed_equation` of ``(n, 4K+1)`` cycles in C
    (the same nodes, the half period's symmetry halving the work): ``(n,)``
    [length/time], or ``None`` without the compiled kernel or for an odd node count."""
    lib = _kernel()
    rows = _speed_rows(K, nodes)
    if lib is None or (rows[0].shape[0] * 2 != (64 + 32 * K if nodes is None else nodes)):
        return None
    z = np.ascontiguousarray(z, dtype=float)
    Om = np.ascontiguousarray(np.broadcast_to(np.asarray(Omega, dtype=float), z.shape[:1]))
    out = np.empty(z.shape[0])
    M = rows[0].shape[0]
    lib.hb_mean_speed(z.shape[0], K, M, *rows, z, Om, float(A_y), float(B_y), float(b), out)
    return out


def mean_speed_rows(
    z: np.ndarray,
    b: float,
    Omega: np.ndarray,
    A_y: float,
    B_y: float,
    K: int,
    *,
    nodes: int | None = None,
) -> np.ndarray:
    """Eq. (18) of ``(n, 4K+1)`` cycles ``(n,)``: compiled, else
    :func:`~swimopt.periodic.balance.mean_speed_equation` in numpy."""
    out = mean_speed_compiled(z, b, Omega, A_y, B_y, K, nodes=nodes)
    if out is not None:
        return out
    n = z.shape[0]
    g = np.stack([np.broadcast_to(Omega, (n,)), np.full(n, A_y), np.full(n, B_y)])
    return np.asarray(balance.mean_speed_equation(z.T, b, g, K, nodes=nodes))


def jacobian_compiled(z: np.ndarray, x, f: np.ndarray, K: int) -> np.ndarray | None:
    """The compiled kernel's Jacobians ``(n, 4K+1, 4K+1)`` (frequency domain), to check
    them against :func:`~swimopt.periodic.balance.balance_jacobian_batch`; ``None``
    without the kernel."""
    lib = _kernel()
    if lib is None:
        return None
    z = np.ascontiguousarray(z, dtype=float)
    L = z.shape[1]
    J = np.empty((z.shape[0], L, L))
    xv = np.ascontiguousarray([float(v) for v in x])
    Xd, Xu, Wd = _matrices(K)[-3:]
    lib.hb_jacobian(z.shape[0], K, Xd, Xu, Wd, xv, np.ascontiguousarray(f, dtype=float), z, J)
    return J


def residual_compiled(z: np.ndarray, x, f: np.ndarray, K: int) -> np.ndarray | None:
    """The balance equations (15) ``(n, 4K+1)`` at ``(n, 4K+1)`` points as the compiled
    Newton iteration evaluates them (from its Jacobian, the equations being quadratic), to
    check them against :func:`~swimopt.periodic.balance.balance_residual_batch`; ``None``
    without the kernel."""
    lib = _kernel()
    if lib is None:
        return None
    z = np.ascontiguousarray(z, dtype=float)
    e = np.empty_like(z)
    xv = np.ascontiguousarray([float(v) for v in x])
    fv = np.ascontiguousarray(f, dtype=float)
    lib.hb_residual(z.shape[0], K, 6 * K + 2, *_matrices(K), xv, fv, z, e)
    return e


def newton_batch(z, x, f, K: int, *, tol: float = 1e-13, max_iter: int = 25):
    """Newton's method on ``n`` independent balance systems at once, compiled (the
    iteration of the numpy ``balance.newton_batch`` point by point in C, with the exact
    Jacobian of :func:`~swimopt.periodic.balance.balance_equations`; that numpy function
    without a compiler).

    Parameters
    ----------
    z
        Starting coefficients, ``(n, 4K+1)``.
    x
        ``(m b, m, c, alpha)``.
    f
        ``(n, 4)``: ``(A, Omega, A_y, B_y)`` per point.
    K
        Number of harmonics.
    tol
        Max-norm of the equations accepted as converged.
    max_iter
        Newton iterations at most.

    Returns
    -------
    z, residual, converged
        ``(n, 4K+1)``, ``(n,)``, ``(n,)`` boolean.
    """
    fast = newton_compiled(z, x, f, K, tol, max_iter)
    if fast is None:
        return balance.newton_batch(z, x, f, K, tol=tol, max_iter=max_iter)
    zn, res = fast
    return zn, res, np.isfinite(res) & (res < tol) & np.all(np.isfinite(zn), axis=1)


@lru_cache(maxsize=16)
def _residual_rows(K: int) -> tuple[np.ndarray, ...]:
    n = 8 * K + 4  # ode_residual_exact's nodes; the first half
    ph = 2 * np.pi * np.arange(n // 2) / n
    Ux, dUx, W, dW = balance.HarmonicLayout(K).basis(ph)
    return tuple(np.ascontiguousarray(a) for a in (Ux, dUx, W, dW, np.sin(ph), np.cos(ph)))


def ode_residual_compiled(
    params, slip, K: int, z: np.ndarray, A: np.ndarray, Omega: np.ndarray
) -> np.ndarray | None:
    """:func:`~swimopt.periodic.hb_error.ode_residual_exact` in C on half its nodes (the
    squared residual repeats every half period): ``(n,)``, or ``None`` without the
    kernel."""
    lib = _kernel()
    if lib is None:
        return None
    z = np.ascontiguousarray(z, dtype=float)
    n = z.shape[0]
    A = np.ascontiguousarray(np.broadcast_to(np.asarray(A, dtype=float), (n,)))
    Om = np.ascontiguousarray(np.broadcast_to(np.asarray(Omega, dtype=float), (n,)))
    P = np.array([params.m, params.b, params.c, params.mb, params.alpha], dtype=float)
    rows = _residual_rows(K)
    out = np.empty(n)
    lib.hb_ode_residual(
        n, K, rows[0].shape[0], *rows, P, z, A, Om, float(slip.A_y), float(slip.B_y), out
    )
    return out
