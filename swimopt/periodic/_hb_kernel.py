"""Newton's method on many harmonic balances (15) in compiled C (issue 22).

:func:`~swimopt.periodic.balance.newton_batch` in numpy spends its time in the overheads
of thin batched arrays (a 13 x 13 solve per point, ~5 us each in the LAPACK loop); the same
iteration in C keeps the points' data in the cache. The kernel is a transcript of
:func:`~swimopt.periodic.balance.balance_jacobian_batch` (the exact Jacobian in the
frequency domain, each entry a gather from tables built once per call). The equations (15)
being quadratic in ``z``, their residual is ``c + (J(z) + J(0)) z / 2`` with ``c`` the
residual at ``z = 0``: no sampling on the nodes, and the Jacobian is needed anyway; ``c``
is the projection of :func:`~swimopt.periodic.balance.balance_equations`' forcing terms
with the node and projection matrices passed in from :mod:`~swimopt.periodic.balance`, so
the equations are still written once (the tests check the residual, the Jacobian and one
Newton step against the numpy path and CasADi). The linear systems are solved by Gaussian
elimination with partial pivoting (LAPACK's ``gesv``) or, from ``K = 3`` on, by block
elimination: (7) is linear in ``u_x``, so ``d e7 / d u_x`` is block diagonal and only its
Schur complement (``2K x 2K``) is eliminated with pivoting. Four points run at once, their
numbers interleaved in lanes of one vector (the eliminations of one point are chains of
dependent operations; four hide each other's latency). Built with the system's ``cc`` on
first use and cached (:func:`swimopt.sleigh.compiled.compile_library`); without a compiler,
``None`` and the numpy path runs.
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

/* The Newton iteration runs on NL points at once, their numbers interleaved (x[i][l]: entry
   i of point l): every loop over the points' lanes is one vector operation, and NL
   independent eliminations hide each other's latencies (one 13 x 13 elimination at a time
   is a chain of dependent pivot searches, divisions and row updates: the benchmark grid's
   references, 1,801 of 13 and 257 of 33 unknowns, took 9.0 and 6.1 ms point by point, 5.5
   and 4.4 ms in lanes, before the block elimination below). Each lane computes what one
   point's iteration computes, in the same order. */
#define NL 4
#define INLINE static inline __attribute__((always_inline))
typedef double lane[NL];
/* a lane as one vector (GCC's and Clang's vector extension; without AVX two SSE2 halves):
   the hot loops are written with it, the compiler's own vectorization of the loops over the
   lanes fell back to shuffles and scalar stores for the larger sizes (K = 6, 8) */
typedef double vec __attribute__((vector_size(8 * NL), aligned(8), may_alias));
#define V(x) (*(vec *)(x))
#define CV(x) (*(const vec *)(x))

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

/* the workspace of NL points: the gather tables (i0, i1, w0, w1), the points' constants
   (lin: the Jacobian's linear part, Jc: the Jacobian at z = 0, c: the residual at z = 0,
   f: A, Omega, A_y, B_y), the iterate z, its Jacobian J (factored in place: U and the
   multipliers Lt, piv) and residual e, the step d, the multipliers G; L x L matrices by
   rows */
typedef struct {
  int *i0, *i1;
  double *w0, *w1, *PwT_T;
  lane *lin, *Jc, *J, *Lt, *G, *c, *z, *e, *d, *f, *r8, *Ai, *X, *S;
  int (*piv)[NL];
} work;

static void work_free(work *s) { free(s->i0); free(s->w0); free(s->lin); }

/* 0 without memory; PwT (nw, N) given: its transpose kept (for setup) */
static int work_alloc(int K, int N, const double *PwT, work *s) {
  const int L = 4 * K + 1, H = 4 * K + 1;
  s->i0 = calloc(2 * L * L, sizeof(int));
  s->w0 = calloc(2 * L * L + 2 * K * N, sizeof(double));
  /* lin, Jc, J, Lt; G; c, z, e, d; f; r8; piv (L ints a lane: within L lanes); Ai, X, S */
  s->lin = calloc(5 * L * L + 6 * H + 1 + 6 * L + 4 + N, sizeof(lane));
  if (!s->i0 || !s->w0 || !s->lin) { work_free(s); return 0; }
  s->i1 = s->i0 + L * L; s->w1 = s->w0 + L * L; s->PwT_T = s->w1 + L * L;
  s->Jc = s->lin + L * L; s->J = s->Jc + L * L; s->Lt = s->J + L * L;
  s->G = s->Lt + L * L; s->c = s->G + 6 * H + 1; s->z = s->c + L; s->e = s->z + L;
  s->d = s->e + L; s->f = s->d + L; s->r8 = s->f + 4;
  s->piv = (int (*)[NL])(s->r8 + N);
  s->Ai = s->r8 + N + L; s->X = s->Ai + L; s->S = s->X + (2 * K + 1) * 2 * K;
  tables(K, s->i0, s->i1, s->w0, s->w1);
  if (PwT) {
    for (int r = 0; r < 2 * K; r++)
      for (int q = 0; q < N; q++) s->PwT_T[q * 2 * K + r] = PwT[r * N + q];
  }
  return 1;
}

/* d e / d z of balance_equations (balance_jacobian_batch) at z into J: the multipliers'
   coefficients into G (whose other entries stay zero), then one gather per entry of the
   product blocks; the block e7/zx has no product, J there is lin */
INLINE void jacobian(int K, double mb, double m, const lane *z, work *s, lane *J) {
  const int nx = 2 * K + 1, L = 4 * K + 1, H = 4 * K + 1;
  lane *G = s->G;
  const lane *Ay = s->f + 2, *By = s->f + 3;
  for (int k = 1; k <= K; k++)
    for (int l = 0; l < NL; l++) {
      const double ws = z[nx + 2 * k - 2][l], wc = z[nx + 2 * k - 1][l];
      G[2 * k - 1][l] = -2.0 * mb * ws; G[H + 2 * k - 1][l] = -2.0 * mb * wc; /* g */
      G[2 * H + 2 * k - 1][l] = mb * ws; G[3 * H + 2 * k - 1][l] = mb * wc;   /* mb w */
      G[4 * H + 2 * k][l] = mb * z[2 * k - 1][l]; G[5 * H + 2 * k][l] = mb * z[2 * k][l];
    }
  for (int l = 0; l < NL; l++) {
    G[1][l] -= m * (*Ay)[l]; G[H + 1][l] -= m * (*By)[l];
    G[5 * H][l] = mb * z[0][l];
  }
  for (int i = 0; i < nx; i++) memcpy(J + i * L, s->lin + i * L, sizeof(lane) * nx);
  for (int i = 0; i < L; i++)
    for (int j = i < nx ? nx : 0; j < L; j++) {
      const int e = i * L + j;
      const double a = s->w0[e], b = s->w1[e];
      const lane *ga = G + s->i0[e], *gb = G + s->i1[e], *li = s->lin + e;
      V(J[e]) = CV(*li) + a * CV(*ga) + b * CV(*gb);
    }
}

/* the NL points' constants: lin, Jc = the Jacobian at z = 0 (lin and the slip's term) and
   c = the residual at z = 0: in (7) zero, in (8) the projection of -A cos + mb du_y/dt */
static void setup(int K, int N, const double *s1, const double *c1, const double *Xd,
                  const double *Xu, const double *Wd, const double *x, work *s) {
  const int nx = 2 * K + 1, nw = 2 * K, L = 4 * K + 1;
  const double mb = x[0], m = x[1], c = x[2], alpha = x[3];
  const lane *f = s->f;
  for (int q = 0; q < N; q++)
    for (int l = 0; l < NL; l++)
      s->r8[q][l] = -f[0][l] * c1[q] + mb * f[1][l] * (f[2][l] * c1[q] - f[3][l] * s1[q]);
  for (int i = 0; i < nx; i++) /* the blocks e7/zw, e8/zx of lin stay zero (calloc) */
    for (int j = 0; j < nx; j++)
      for (int l = 0; l < NL; l++)
        s->lin[i * L + j][l] = m * f[1][l] * Xd[i * nx + j] + c * Xu[i * nx + j];
  for (int i = 0; i < nw; i++)
    for (int j = 0; j < nw; j++)
      for (int l = 0; l < NL; l++)
        s->lin[(nx + i) * L + nx + j][l] = alpha * f[1][l] * Wd[i * nw + j];
  for (int i = 0; i < L; i++)
    for (int l = 0; l < NL; l++) s->d[i][l] = 0.0;
  jacobian(K, mb, m, s->d, s, s->Jc);
  for (int i = 0; i < L; i++)
    for (int l = 0; l < NL; l++) s->c[i][l] = 0.0;
  for (int q = 0; q < N; q++) /* c8 = PwT r8 */
    for (int i = 0; i < nw; i++)
      for (int l = 0; l < NL; l++) s->c[nx + i][l] += s->PwT_T[q * nw + i] * s->r8[q][l];
}

/* the Jacobian J at s->z and the residual s->e there; r: its max-norm per point (NaN if an
   entry is not finite, as numpy's max propagates it). The equations are quadratic in z:
   with e = c + Jc z + q(z), q homogeneous quadratic, dq/dz z = 2 q(z), so
   e = c + (J + Jc) z / 2: no sampling, and the Jacobian is needed anyway */
INLINE void evaluate(int K, const double *x, work *s, double *r) {
  const int L = 4 * K + 1;
  jacobian(K, x[0], x[1], s->z, s, s->J);
  lane mx = {0.0}, bad = {0.0};
  for (int i = 0; i < L; i++) {
    lane acc = {0.0};
    const lane *Ji = s->J + i * L, *Jci = s->Jc + i * L;
    for (int j = 0; j < L; j++)
      V(acc) += (CV(Ji[j]) + CV(Jci[j])) * CV(s->z[j]);
    for (int l = 0; l < NL; l++) {
      const double ei = s->c[i][l] + 0.5 * acc[l], a = fabs(ei);
      s->e[i][l] = ei;
      bad[l] = a != a ? 1.0 : bad[l];
      mx[l] = a > mx[l] ? a : mx[l];
    }
  }
  for (int l = 0; l < NL; l++) r[l] = bad[l] != 0.0 ? NAN : mx[l];
}

/* LU factors of the NL matrices Jf by partial pivoting, in place: U in the upper triangle,
   the multipliers in Lt (Lt[k L + r] of row r at step k; rows swapped with Jf's, LAPACK's
   convention); below the diagonal Jf keeps its old entries. ok[l] = 0 if singular. */
INLINE void lu(int L, lane *Jf, lane *Lt, int (*piv)[NL], int *ok) {
  for (int k = 0; k < L; k++) {
    int p[NL];
    lane best;
    for (int l = 0; l < NL; l++) { p[l] = k; best[l] = fabs(Jf[k * L + k][l]); }
    for (int r = k + 1; r < L; r++)
      for (int l = 0; l < NL; l++) {
        const double a = fabs(Jf[r * L + k][l]);
        p[l] = a > best[l] ? r : p[l];
        best[l] = a > best[l] ? a : best[l];
      }
    for (int l = 0; l < NL; l++) {
      ok[l] &= best[l] > 0.0;
      piv[k][l] = p[l];
      if (p[l] != k) { /* this lane's rows k and p from column k on, and its multipliers */
        for (int c = k; c < L; c++) {
          const double t = Jf[k * L + c][l];
          Jf[k * L + c][l] = Jf[p[l] * L + c][l];
          Jf[p[l] * L + c][l] = t;
        }
        for (int j = 0; j < k; j++) {
          const double t = Lt[j * L + k][l];
          Lt[j * L + k][l] = Lt[j * L + p[l]][l];
          Lt[j * L + p[l]][l] = t;
        }
      }
    }
    lane inv;
    for (int l = 0; l < NL; l++) inv[l] = 1.0 / Jf[k * L + k][l];
    for (int r = k + 1; r < L; r++) {
      lane m;
      for (int l = 0; l < NL; l++) { m[l] = Jf[r * L + k][l] * inv[l]; Lt[k * L + r][l] = m[l]; }
      for (int c = k + 1; c < L; c++) V(Jf[r * L + c]) -= CV(m) * CV(Jf[k * L + c]);
    }
  }
}

/* solve Jf d = d in place with the factors of lu() */
INLINE void lus(int L, const lane *Jf, const lane *Lt, int (*piv)[NL], lane *d) {
  for (int k = 0; k < L; k++)
    for (int l = 0; l < NL; l++) {
      const int p = piv[k][l];
      const double t = d[k][l];
      d[k][l] = d[p][l];
      d[p][l] = t;
    }
  for (int k = 0; k < L; k++)
    for (int r = k + 1; r < L; r++)
      V(d[r]) -= CV(Lt[k * L + r]) * CV(d[k]);
  for (int k = L - 1; k >= 0; k--) {
    lane acc;
    for (int l = 0; l < NL; l++) acc[l] = d[k][l];
    for (int c = k + 1; c < L; c++)
      V(acc) -= CV(Jf[k * L + c]) * CV(d[c]);
    for (int l = 0; l < NL; l++) d[k][l] = acc[l] / Jf[k * L + k][l];
  }
}

/* The block elimination of J = [[A, B], [C, D]], A = d e7 / d zx: (7) is linear in u_x, so A
   is lin's block m Omega Xd + c Xu, one 1 x 1 and K 2 x 2 blocks (the harmonics of u_x; the
   rest of A is round-off of the projections, which a Newton step may ignore: the residual is
   evaluated whole). J's factors are then A's blocks' inverses Ai, X = A^-1 B and the LU of the
   Schur complement S = D - C X (nw x nw): for K = 3 and 8 the 6 x 6 and 16 x 16
   eliminations replace the 13 x 13 and 33 x 33 ones. Used where c > 0 (A invertible: its
   blocks' determinants are 4c^2 and 4c^2 + (4 k m Omega)^2 up to the projections'
   weights). */
INLINE void schur(int K, work *s, int *ok) {
  const int nx = 2 * K + 1, nw = 2 * K, L = 4 * K + 1;
  const lane *restrict J = s->J;
  lane *restrict Ai = s->Ai, *restrict X = s->X, *restrict S = s->S;
  for (int l = 0; l < NL; l++) Ai[0][l] = 1.0 / J[0][l];
  for (int k = 1; k <= K; k++) {
    const int a = 2 * k - 1, b = 2 * k;
    for (int l = 0; l < NL; l++) {
      const double p = J[a * L + a][l], q = J[a * L + b][l], r = J[b * L + a][l];
      const double t = J[b * L + b][l], det = p * t - q * r;
      Ai[4 * k - 3][l] = t / det; Ai[4 * k - 2][l] = -q / det;
      Ai[4 * k - 1][l] = -r / det; Ai[4 * k][l] = p / det;
    }
  }
  for (int j = 0; j < nw; j++) { /* X = A^-1 B */
    for (int l = 0; l < NL; l++) X[j][l] = Ai[0][l] * J[nx + j][l];
    for (int k = 1; k <= K; k++) {
      const int a = 2 * k - 1, b = 2 * k;
      for (int l = 0; l < NL; l++) {
        const double ba = J[a * L + nx + j][l], bb = J[b * L + nx + j][l];
        X[a * nw + j][l] = Ai[4 * k - 3][l] * ba + Ai[4 * k - 2][l] * bb;
        X[b * nw + j][l] = Ai[4 * k - 1][l] * ba + Ai[4 * k][l] * bb;
      }
    }
  }
  for (int i = 0; i < nw; i++) { /* S = D - C X */
    const lane *restrict Ci = J + (nx + i) * L;
    lane *restrict Si = S + i * nw;
    for (int j = 0; j < nw; j++)
      for (int l = 0; l < NL; l++) Si[j][l] = Ci[nx + j][l];
    for (int c = 0; c < nx; c++) {
      const lane *restrict Xc = X + c * nw;
      for (int j = 0; j < nw; j++)
        V(Si[j]) -= CV(Ci[c]) * CV(Xc[j]);
    }
  }
  lu(nw, S, s->Lt, s->piv, ok);
}

/* solve J d = d in place with the factors of schur() */
INLINE void schur_solve(int K, const work *s, lane *d) {
  const int nx = 2 * K + 1, nw = 2 * K, L = 4 * K + 1;
  const lane *J = s->J, *Ai = s->Ai, *X = s->X;
  for (int l = 0; l < NL; l++) d[0][l] *= Ai[0][l]; /* y = A^-1 e_x */
  for (int k = 1; k <= K; k++)
    for (int l = 0; l < NL; l++) {
      const double ea = d[2 * k - 1][l], eb = d[2 * k][l];
      d[2 * k - 1][l] = Ai[4 * k - 3][l] * ea + Ai[4 * k - 2][l] * eb;
      d[2 * k][l] = Ai[4 * k - 1][l] * ea + Ai[4 * k][l] * eb;
    }
  for (int i = 0; i < nw; i++) /* e_w - C y */
    for (int c = 0; c < nx; c++)
      for (int l = 0; l < NL; l++) d[nx + i][l] -= J[(nx + i) * L + c][l] * d[c][l];
  lus(nw, s->S, s->Lt, s->piv, d + nx);
  for (int c = 0; c < nx; c++) /* d_x = y - X d_w */
    for (int j = 0; j < nw; j++)
      for (int l = 0; l < NL; l++) d[c][l] -= X[c * nw + j][l] * d[nx + j][l];
}

/* Newton's iteration on the NL points of s (set up), in place, each at most max_iter steps
   (a point stops at its tolerance, its numbers then kept): the final residuals' max-norms.
   Inlined into hb_newton for a few sizes K, its loops' bounds then constants */
INLINE void newton_lanes(int K, const double *x, const double *tol, int max_iter, work *s,
                         double *res) {
  /* the block elimination from K = 3 on (the benchmark grid's references, K = 3 and 8,
     took 3.5 and 3.1 ms with it, 3.6 and 4.9 ms with the whole elimination), where A is
     invertible */
  const int L = 4 * K + 1, schur_ok = K >= 3 && x[2] > 0.0;
  double r[NL];
  int live[NL], ok[NL];
  evaluate(K, x, s, res);
  for (int l = 0; l < NL; l++) live[l] = isfinite(res[l]) && !(res[l] < tol[l]);
  for (int it = 0; it < max_iter; it++) {
    int any = 0;
    for (int l = 0; l < NL; l++) any |= live[l];
    if (!any) break;
    for (int l = 0; l < NL; l++) ok[l] = 1;
    memcpy(s->d, s->e, sizeof(lane) * L);
    if (schur_ok) {
      schur(K, s, ok);
      schur_solve(K, s, s->d);
    } else {
      lu(L, s->J, s->Lt, s->piv, ok); /* in place: evaluate() writes all of J again */
      lus(L, s->J, s->Lt, s->piv, s->d);
    }
    for (int l = 0; l < NL; l++)
      if (live[l] && !ok[l]) { /* singular: NaN, left to the fallback */
        for (int i = 0; i < L; i++) s->z[i][l] = NAN;
        res[l] = NAN;
        live[l] = 0;
      }
    for (int i = 0; i < L; i++)
      for (int l = 0; l < NL; l++) s->z[i][l] -= live[l] ? s->d[i][l] : 0.0;
    evaluate(K, x, s, r);
    for (int l = 0; l < NL; l++)
      if (live[l]) {
        res[l] = r[l];
        live[l] = isfinite(r[l]) && !(r[l] < tol[l]);
      }
  }
}

/* points p0 .. p0 + NL - 1 of (n, L) z and (n, 4) f into the lanes (the last point repeated
   past n) */
static void load(int K, int n, int p0, const double *z, const double *f, work *s) {
  const int L = 4 * K + 1;
  for (int l = 0; l < NL; l++) {
    const int p = p0 + l < n ? p0 + l : n - 1;
    for (int i = 0; i < L; i++) s->z[i][l] = z[(size_t)p * L + i];
    for (int i = 0; i < 4; i++) s->f[i][l] = f[4 * p + i];
  }
}

/* the balance equations (15) of n points, e (n, L), as hb_newton evaluates them, and their
   Jacobians J (n, L, L) (for the tests); arguments as hb_newton's */
void hb_residual(int n, int K, int N, const double *PwT, const double *s1, const double *c1,
                 const double *Xd, const double *Xu, const double *Wd, const double *x,
                 const double *f, const double *z, double *e, double *J) {
  const int L = 4 * K + 1;
  work s;
  double r[NL];
  if (!work_alloc(K, N, PwT, &s)) return;
  for (int p0 = 0; p0 < n; p0 += NL) {
    load(K, n, p0, z, f, &s);
    setup(K, N, s1, c1, Xd, Xu, Wd, x, &s);
    evaluate(K, x, &s, r);
    for (int l = 0; l < NL && p0 + l < n; l++) {
      for (int i = 0; i < L; i++) e[(size_t)(p0 + l) * L + i] = s.e[i][l];
      for (int i = 0; i < L * L; i++) J[(size_t)(p0 + l) * L * L + i] = s.J[i][l];
    }
  }
  work_free(&s);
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
  if (!work_alloc(K, N, PwT, &s)) {
    for (int p = 0; p < n; p++) res[p] = NAN;
    return;
  }
  for (int p0 = 0; p0 < n; p0 += NL) {
    double tl[NL], rl[NL];
    for (int l = 0; l < NL; l++) tl[l] = tol[p0 + l < n ? p0 + l : n - 1];
    load(K, n, p0, z, f, &s);
    setup(K, N, s1, c1, Xd, Xu, Wd, x, &s);
#define NEWTON(k) newton_lanes(k, x, tl, max_iter, &s, rl)
    switch (K) { /* constant sizes: the grid's, and the first references of K = 1, 2, 3 */
      case 1: NEWTON(1); break;
      case 3: NEWTON(3); break;
      case 4: NEWTON(4); break;
      case 5: NEWTON(5); break;
      case 8: NEWTON(8); break;
      default: NEWTON(K);
    }
#undef NEWTON
    for (int l = 0; l < NL && p0 + l < n; l++) {
      res[p0 + l] = rl[l];
      for (int i = 0; i < L; i++) z[(size_t)(p0 + l) * L + i] = s.z[i][l];
    }
  }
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
  lane *zl = malloc(sizeof(lane) * L);
  if (!zl) {
    for (int p = 0; p < n; p++) out[p] = NAN;
    return;
  }
  for (int p0 = 0; p0 < n; p0 += NL) { /* NL cycles in lanes, as hb_newton */
    lane Oml, acc = {0.0};
    for (int l = 0; l < NL; l++) {
      const int p = p0 + l < n ? p0 + l : n - 1;
      for (int j = 0; j < L; j++) zl[j][l] = z[(size_t)p * L + j];
      Oml[l] = Om[p];
    }
    for (int q = 0; q < M; q++) {
      vec u = {0.0}, w = {0.0}, ph = {0.0};
      lane cs, sn;
      for (int j = 0; j < nx; j++) u += Ux[q * nx + j] * CV(zl[j]);
      for (int j = 0; j < nw; j++) {
        w += W[q * nw + j] * CV(zl[nx + j]);
        ph += H[q * nw + j] * CV(zl[nx + j]);
      }
      ph /= CV(Oml);
      for (int l = 0; l < NL; l++) { cs[l] = cos(ph[l]); sn[l] = sin(ph[l]); }
      V(acc) += u * CV(cs) - (Ay * s1[q] + By * c1[q] + b * w) * CV(sn);
    }
    for (int l = 0; l < NL && p0 + l < n; l++) out[p0 + l] = acc[l] / M;
  }
  free(zl);
}
/* the relative ODE residual of n K-term cycles (hb_error.ode_residual_exact): the RMS of
   d(u_x, omega)/dt - f over M of the 8K + 4 nodes of its exact quadrature (the squared
   residual has period pi in the phase, as the integrand of (18)), over the RMS of d/dt.
   P = (m, b, c, mb, alpha); basis rows Ux, dUx (M, nx), W, dW (M, nw). NL points at once in
   lanes, as hb_newton (the sums of a point are a chain of dependent additions) */
void hb_ode_residual(int n, int K, int M, const double *Ux, const double *dUx, const double *W,
                     const double *dW, const double *s1, const double *c1, const double *P,
                     const double *z, const double *A, const double *Om, double Ay, double By,
                     double *out) {
  const int nx = 2 * K + 1, nw = 2 * K, L = nx + nw;
  const double m = P[0], b = P[1], c = P[2], mb = P[3], alpha = P[4];
  lane *zl = malloc(sizeof(lane) * L);
  if (!zl) {
    for (int p = 0; p < n; p++) out[p] = NAN;
    return;
  }
  for (int p0 = 0; p0 < n; p0 += NL) {
    lane Al, Oml, num = {0.0}, den = {0.0};
    for (int l = 0; l < NL; l++) {
      const int p = p0 + l < n ? p0 + l : n - 1;
      for (int j = 0; j < L; j++) zl[j][l] = z[(size_t)p * L + j];
      Al[l] = A[p]; Oml[l] = Om[p];
    }
    for (int q = 0; q < M; q++) {
      vec u = {0.0}, du = {0.0}, w = {0.0}, dw = {0.0};
      for (int j = 0; j < nx; j++) {
        u += Ux[q * nx + j] * CV(zl[j]);
        du += dUx[q * nx + j] * CV(zl[j]);
      }
      for (int j = 0; j < nw; j++) {
        w += W[q * nw + j] * CV(zl[nx + j]);
        dw += dW[q * nw + j] * CV(zl[nx + j]);
      }
      const double uy = Ay * s1[q] + By * c1[q];
      const vec d_u = du * CV(Oml), d_w = dw * CV(Oml);
      const vec duy = CV(Oml) * (Ay * c1[q] - By * s1[q]);
      const vec fu = b * w * w + w * uy - c / m * u;
      const vec fw = (CV(Al) * c1[q] - mb * w * u - mb * duy) / alpha;
      V(num) += (d_u - fu) * (d_u - fu) + (d_w - fw) * (d_w - fw);
      V(den) += d_u * d_u + d_w * d_w;
    }
    for (int l = 0; l < NL && p0 + l < n; l++) {
      const double nu = sqrt(num[l] / M), de = sqrt(den[l] / M);
      out[p0 + l] = de == 0.0 ? (nu == 0.0 ? 0.0 : INFINITY) : nu / de;
    }
  }
  free(zl);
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
    lib.hb_residual.argtypes = [ctypes.c_int] * 3 + [arr] * 11
    lib.hb_residual.restype = None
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


def residual_compiled(
    z: np.ndarray, x, f: np.ndarray, K: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """The balance equations (15) ``(n, 4K+1)`` and their Jacobians ``(n, 4K+1, 4K+1)``
    (frequency domain) at ``(n, 4K+1)`` points as the compiled Newton iteration evaluates
    them (the residual from the Jacobian, the equations being quadratic), to check them
    against :func:`~swimopt.periodic.balance.balance_residual_batch` and
    :func:`~swimopt.periodic.balance.balance_jacobian_batch`; ``None`` without the
    kernel."""
    lib = _kernel()
    if lib is None:
        return None
    z = np.ascontiguousarray(z, dtype=float)
    n, L = z.shape
    e, J = np.empty_like(z), np.empty((n, L, L))
    xv = np.ascontiguousarray([float(v) for v in x])
    fv = np.ascontiguousarray(f, dtype=float)
    lib.hb_residual(n, K, 6 * K + 2, *_matrices(K), xv, fv, z, e, J)
    return e, J


def jacobian_compiled(z: np.ndarray, x, f: np.ndarray, K: int) -> np.ndarray | None:
    """The compiled kernel's Jacobians ``(n, 4K+1, 4K+1)`` (:func:`residual_compiled`'s
    second part); ``None`` without the kernel."""
    out = residual_compiled(z, x, f, K)
    return None if out is None else out[1]


def newton_batch(z, x, f, K: int, *, tol: float = 1e-13, max_iter: int = 25):
    """Newton's method on ``n`` independent balance systems at once, compiled (the
    iteration of the numpy ``balance.newton_batch`` per point in C, four at a time, with
    the exact Jacobian of :func:`~swimopt.periodic.balance.balance_equations`; that numpy
    function without a compiler).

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
