"""Newton's method on many harmonic balances (15) in compiled C (issue 22).

:func:`~swimopt.periodic.balance.newton_batch` in numpy spends its time in the overheads
of thin batched arrays (a 13 x 13 solve per point, ~5 us each in the LAPACK loop); the same
iteration per point in C keeps the point's data in the cache. The kernel is a transcript of
:func:`~swimopt.periodic.balance.balance_equations` (residuals on the ``N = 6K + 2``
nodes, projected) and :func:`~swimopt.periodic.balance.balance_jacobian_batch` (the exact
Jacobian), with Gaussian elimination with partial pivoting (LAPACK's ``gesv``); the node
and projection matrices are passed in from :mod:`~swimopt.periodic.balance`, so the
equations are still written once. Built with the system's ``cc`` on first use and cached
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

/* y[r] = sum_c M[r * nc + c] v[c] */
static void mv(int nr, int nc, const double *M, const double *v, double *y) {
  for (int r = 0; r < nr; r++) {
    double s = 0.0;
    for (int c = 0; c < nc; c++) s += M[r * nc + c] * v[c];
    y[r] = s;
  }
}

/* solve J d = e in place (d -> e) by elimination with partial pivoting; 0 if singular */
static int gesv(int L, double *J, double *e) {
  for (int k = 0; k < L; k++) {
    int p = k;
    double best = fabs(J[k * L + k]);
    for (int r = k + 1; r < L; r++)
      if (fabs(J[r * L + k]) > best) { best = fabs(J[r * L + k]); p = r; }
    if (!(best > 0.0)) return 0;
    if (p != k) {
      for (int c = 0; c < L; c++) {
        double t = J[k * L + c];
        J[k * L + c] = J[p * L + c];
        J[p * L + c] = t;
      }
      double t = e[k]; e[k] = e[p]; e[p] = t;
    }
    double inv = 1.0 / J[k * L + k];
    for (int r = k + 1; r < L; r++) {
      double l = J[r * L + k] * inv;
      if (l == 0.0) continue;
      for (int c = k + 1; c < L; c++) J[r * L + c] -= l * J[k * L + c];
      e[r] -= l * e[k];
    }
  }
  for (int k = L - 1; k >= 0; k--) {
    double s = e[k];
    for (int c = k + 1; c < L; c++) s -= J[k * L + c] * e[c];
    e[k] = s / J[k * L + k];
  }
  return 1;
}

/* the mean over a period of T_a(a ph) h(ph) T_b(b ph), T = sin (0) or cos (1), from the
   sine and cosine coefficients hs, hc of h (hc[0] its mean): the product formulas of
   sin and cos, so the Jacobian's entries need no sampling */
static double mS(const double *hs, int k) {
  return k > 0 ? 0.5 * hs[k] : (k < 0 ? -0.5 * hs[-k] : 0.0);
}
static double mC(const double *hc, int k) { return k == 0 ? hc[0] : 0.5 * hc[k < 0 ? -k : k]; }
static double tri(const double *hs, const double *hc, int ta, int a, int tb, int b) {
  if (ta == 0 && tb == 0) return 0.5 * (mC(hc, a - b) - mC(hc, a + b));
  if (ta == 0) return 0.5 * (mS(hs, a + b) + mS(hs, a - b));
  if (tb == 0) return 0.5 * (mS(hs, a + b) - mS(hs, a - b));
  return 0.5 * (mC(hc, a - b) + mC(hc, a + b));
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

/* d e / d z of balance_equations (balance_jacobian_batch) at one point: the linear parts
   from Xd, Xu, Wd, the products by g = -2 mb w - m u_y, mb w and mb u_x as multiplication
   operators in the frequency domain (coefficients hs, hc of length 4K + 1, zeroed) */
static void jacobian(int K, const double *Xd, const double *Xu, const double *Wd, double mb,
                     double m, double c, double alpha, double Om, double Ay, double By,
                     const double *zp, const int *ty, const int *ord, const double *wt,
                     double *hs, double *hc, double *J) {
  const int nx = 2 * K + 1, nw = 2 * K, L = nx + nw, H = 4 * K + 1;
  for (int i = 0; i < nx; i++)
    for (int j = 0; j < nx; j++) J[i * L + j] = m * Om * Xd[i * nx + j] + c * Xu[i * nx + j];
  /* g = -2 mb w - m u_y */
  for (int k = 0; k < H; k++) hs[k] = hc[k] = 0.0;
  for (int k = 1; k <= K; k++) {
    hs[2 * k - 1] = -2.0 * mb * zp[nx + 2 * k - 2];
    hc[2 * k - 1] = -2.0 * mb * zp[nx + 2 * k - 1];
  }
  hs[1] -= m * Ay; hc[1] -= m * By;
  for (int i = 0; i < nx; i++)
    for (int j = nx; j < L; j++) J[i * L + j] = wt[i] * tri(hs, hc, ty[i], ord[i], ty[j], ord[j]);
  /* mb w */
  for (int k = 1; k <= K; k++) {
    hs[2 * k - 1] = mb * zp[nx + 2 * k - 2];
    hc[2 * k - 1] = mb * zp[nx + 2 * k - 1];
  }
  for (int i = nx; i < L; i++)
    for (int j = 0; j < nx; j++) J[i * L + j] = wt[i] * tri(hs, hc, ty[i], ord[i], ty[j], ord[j]);
  /* mb u_x */
  for (int k = 0; k < H; k++) hs[k] = hc[k] = 0.0;
  hc[0] = mb * zp[0];
  for (int k = 1; k <= K; k++) { hs[2 * k] = mb * zp[2 * k - 1]; hc[2 * k] = mb * zp[2 * k]; }
  for (int i = nx; i < L; i++)
    for (int j = nx; j < L; j++)
      J[i * L + j] = alpha * Om * Wd[(i - nx) * nw + (j - nx)]
                     + wt[i] * tri(hs, hc, ty[i], ord[i], ty[j], ord[j]);
}

/* the Jacobians of n points (for the tests): J (n, L, L) */
void hb_jacobian(int n, int K, const double *Xd, const double *Xu, const double *Wd,
                 const double *x, const double *f, const double *z, double *J) {
  const int L = 4 * K + 1, H = 4 * K + 1;
  int *ty = malloc(sizeof(int) * 2 * L), *ord = ty + L;
  double *wt = malloc(sizeof(double) * (L + 2 * H)), *hs = wt + L, *hc = hs + H;
  basis(K, ty, ord, wt);
  for (int p = 0; p < n; p++)
    jacobian(K, Xd, Xu, Wd, x[0], x[1], x[2], x[3], f[4 * p + 1], f[4 * p + 2], f[4 * p + 3],
             z + (size_t)p * L, ty, ord, wt, hs, hc, J + (size_t)p * L * L);
  free(ty); free(wt);
}

/* M: Ux (N, nx), dUx (N, nx), W (N, nw), dW (N, nw), PxT (nx, N), PwT (nw, N), s1, c1 (N),
   Xd = PxT dUx, Xu = PxT Ux (nx, nx), Wd = PwT dW (nw, nw).
   x = (mb, m, c, alpha); f (n, 4) = (A, Omega, A_y, B_y); z (n, nx + nw) in/out;
   tol (n); res (n) out: the max-norm of the last residual (NaN if not finite). */
void hb_newton(int n, int K, int N, const double *Ux, const double *dUx, const double *W,
               const double *dW, const double *PxT, const double *PwT, const double *s1,
               const double *c1, const double *Xd,
               const double *Xu, const double *Wd, const double *x, const double *f,
               const double *tol, int max_iter, double *z, double *res) {
  const int nx = 2 * K + 1, nw = 2 * K, L = nx + nw;
  const double mb = x[0], m = x[1], c = x[2], alpha = x[3];
  double *buf = malloc(sizeof(double) * (8 * N + 5 * L + L * L));
  int *ty = malloc(sizeof(int) * 2 * L), *ord = ty + L;
  double *u = buf, *du = u + N, *w = du + N, *dw = w + N, *uy = dw + N, *duy = uy + N;
  double *r7 = duy + N, *r8 = r7 + N;
  double *e = r8 + N, *zs = e + L, *J = zs + L, *wt = J + L * L, *hs = wt + L, *hc = hs + L;
  basis(K, ty, ord, wt);
  for (int p = 0; p < n; p++) {
    double *zp = z + (size_t)p * L;
    const double A = f[4 * p], Om = f[4 * p + 1], Ay = f[4 * p + 2], By = f[4 * p + 3];
    for (int q = 0; q < N; q++) {
      uy[q] = Ay * s1[q] + By * c1[q]; /* eq. (12) */
      duy[q] = Om * (Ay * c1[q] - By * s1[q]);
    }
    double r = INFINITY;
    for (int it = 0; it <= max_iter; it++) {
      mv(N, nx, Ux, zp, u); mv(N, nx, dUx, zp, du);
      mv(N, nw, W, zp + nx, w); mv(N, nw, dW, zp + nx, dw);
      for (int q = 0; q < N; q++) {
        du[q] *= Om; dw[q] *= Om;
        r7[q] = m * du[q] - mb * w[q] * w[q] - m * w[q] * uy[q] + c * u[q]; /* m (7) */
        r8[q] = alpha * dw[q] - A * c1[q] + mb * w[q] * u[q] + mb * duy[q]; /* alpha (8) */
      }
      mv(nx, N, PxT, r7, e); mv(nw, N, PwT, r8, e + nx);
      r = 0.0;
      for (int i = 0; i < L; i++) {
        double a = fabs(e[i]);
        if (a != a) { r = NAN; break; } /* numpy's max propagates NaN */
        if (a > r) r = a;
      }
      if (!isfinite(r) || r < tol[p] || it == max_iter) break;
      jacobian(K, Xd, Xu, Wd, mb, m, c, alpha, Om, Ay, By, zp, ty, ord, wt, hs, hc, J);
      memcpy(zs, e, sizeof(double) * L);
      if (!gesv(L, J, zs)) { /* singular: NaN, as the numpy path leaves it to the fallback */
        for (int i = 0; i < L; i++) zp[i] = NAN;
        continue;
      }
      for (int i = 0; i < L; i++) zp[i] -= zs[i];
    }
    res[p] = r;
  }
  free(buf);
  free(ty);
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
    lib.hb_newton.argtypes = [ctypes.c_int] * 3 + [arr] * 14 + [ctypes.c_int, arr, arr]
    lib.hb_newton.restype = None
    dbl = ctypes.c_double
    lib.hb_mean_speed.argtypes = [ctypes.c_int] * 3 + [arr] * 7 + [dbl] * 3 + [arr]
    lib.hb_mean_speed.restype = None
    lib.hb_jacobian.argtypes = [ctypes.c_int] * 2 + [arr] * 7
    lib.hb_jacobian.restype = None
    lib.hb_ode_residual.argtypes = [ctypes.c_int] * 3 + [arr] * 10 + [dbl, dbl, arr]
    lib.hb_ode_residual.restype = None
    return lib


@lru_cache(maxsize=16)
def _matrices(K: int) -> tuple[np.ndarray, ...]:
    Ux, dUx, W, dW, PxT, PwT, s1, c1 = balance._projection(K)
    c = np.ascontiguousarray
    mats = (Ux, dUx, W, dW, PxT, PwT, s1.ravel(), c1.ravel())
    return (*(c(a, dtype=float) for a in mats), c(PxT @ dUx), c(PxT @ Ux), c(PwT @ dW))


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
