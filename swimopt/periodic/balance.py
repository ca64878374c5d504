"""The harmonic-balance equations of the sleigh, derived here and written once.

Ansatz with ``K`` harmonics, keeping the half-period symmetry of the forced sleigh
(``t -> t + T/2`` flips ``omega``, ``tau`` and ``u_y``, and leaves ``u_x``), so that
``u_x`` has only even and ``omega`` only odd multiples of ``Omega``:

    u_x   = u_c + sum_k A_x,k sin(2k Omega t)     + B_x,k cos(2k Omega t)     (13)
    omega =       sum_k A_w,k sin((2k-1) Omega t) + B_w,k cos((2k-1) Omega t) (14)

``K = 1`` is the paper's one-term ansatz (13)-(14). The coefficient vector is

    z = (u_c, A_x,1, B_x,1, ..., A_x,K, B_x,K, A_w,1, B_w,1, ..., A_w,K, B_w,K).

The equations are the Galerkin projections of the residuals

    r7 = m du_x/dt - m b omega^2 - m omega u_y + c u_x              (m times (7))
    r8 = alpha domega/dt - tau + m b omega u_x + m b du_y/dt         (alpha times (8))

on ``1, sin(2k Omega t), cos(2k Omega t)`` and ``sin((2k-1) Omega t), cos((2k-1) Omega t)``,
computed exactly by the discrete Fourier transform on ``N = 6K + 2`` nodes (the
residuals are trigonometric polynomials of degree ``<= 4K - 1`` and the basis
functions of degree ``<= 2K``, so the products stay below ``N``: no aliasing). Each projection
is scaled by ``-2`` (constant) or ``-4`` (harmonics) times its mean so that for
``K = 1`` the five equations are, in order, the paper's (15a)-(15e), corrected:

* (15a)-(15c) are printed correctly.
* (15d) and (15e) as printed put the forcing ``+2A`` into (15d), the ``sin(Omega t)``
  balance. For the torque ``A cos(Omega t)`` of the paper it belongs to the
  ``cos(Omega t)`` balance (15e): projecting ``-tau`` gives ``-A`` on ``cos`` only.
  The corrected pair is::

      (15d)  -A_x B_w bm + A_w B_x bm - 2 A_w bm u_c + 2 alpha Omega B_w + 2 B_y Omega bm = 0
      (15e)  -A_x A_w bm - B_x B_w bm - 2 B_w bm u_c - 2 alpha Omega A_w
                 - 2 A_y Omega bm + 2A = 0

  which is also what the printed matrix ``C`` and vector ``d`` of (39) encode (its
  fourth row carries ``2A``). Checked against long simulations in the tests.

The residuals are linear in ``x = (m b, m, c, alpha)``, the unknowns of the
surrogate identification (39): :func:`balance_matrix` returns ``C`` and ``d`` with
``e(z; x) = C(z) x - d``, from this same code.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from .._validation import check_array, check_int, check_real
from ..errors import InvalidParameterError
from ..torque import check_frequency

__all__ = [
    "HarmonicLayout",
    "balance_equations",
    "balance_function",
    "balance_jacobian_batch",
    "balance_matrix",
    "balance_residual_batch",
    "layout",
    "mean_speed_equation",
    "mean_speed_function",
]


#: the most harmonics a coefficient layout holds (solvers bound K lower, at 40)
MAX_LAYOUT_HARMONICS = 1000


@dataclass(frozen=True)
class HarmonicLayout:
    """Where each coefficient sits in ``z`` for ``K`` harmonics.

    Parameters
    ----------
    K
        The number of harmonics, an integer in ``[1, MAX_LAYOUT_HARMONICS]``.
    """

    K: int

    def __post_init__(self) -> None:
        # a float K would slice silently wrong, a huge one allocate without end
        object.__setattr__(self, "K", check_int("K", self.K, low=1, high=MAX_LAYOUT_HARMONICS))

    @property
    def size(self) -> int:
        return 4 * self.K + 1

    @property
    def ux_orders(self) -> np.ndarray:
        """Multiples of ``Omega`` in ``u_x``: ``2, 4, ..., 2K``."""
        return 2 * np.arange(1, self.K + 1)

    @property
    def w_orders(self) -> np.ndarray:
        """Multiples of ``Omega`` in ``omega``: ``1, 3, ..., 2K - 1``."""
        return 2 * np.arange(1, self.K + 1) - 1

    def split(self, z: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(u_c, A_x[K], B_x[K], A_w[K], B_w[K])`` from ``z``."""
        K = self.K
        n = 2 * K + 1
        return z[0], z[1:n:2], z[2:n:2], z[n::2], z[n + 1 :: 2]

    def join(self, u_c, A_x, B_x, A_w, B_w) -> np.ndarray:
        z = np.zeros(self.size)
        K = self.K
        z[0] = u_c
        z[1 : 2 * K + 1 : 2], z[2 : 2 * K + 1 : 2] = A_x, B_x
        z[2 * K + 1 :: 2], z[2 * K + 2 :: 2] = A_w, B_w
        return z

    def resize(self, z: np.ndarray, K: int) -> np.ndarray:
        """``z`` padded with zeros (or truncated) to ``K`` harmonics."""
        u_c, A_x, B_x, A_w, B_w = self.split(np.asarray(z, dtype=float))
        other = HarmonicLayout(K)
        n = min(K, self.K)
        pad = lambda v: np.concatenate([v[:n], np.zeros(K - n)])  # noqa: E731
        return other.join(u_c, pad(A_x), pad(B_x), pad(A_w), pad(B_w))

    def basis(self, phase: np.ndarray):
        """Values and ``d/dphase`` of the basis functions at the phases ``Omega t``.

        Returns ``(Ux, dUx, W, dW)``: ``u_x = Ux @ z[:2K+1]``, ``omega = W @ z[2K+1:]``.
        """
        ph = np.asarray(phase, dtype=float)[:, None]
        kx, kw = self.ux_orders[None, :], self.w_orders[None, :]
        n = ph.shape[0]
        Ux = np.zeros((n, 2 * self.K + 1))
        dUx = np.zeros_like(Ux)
        Ux[:, 0] = 1.0
        Ux[:, 1::2], Ux[:, 2::2] = np.sin(kx * ph), np.cos(kx * ph)
        dUx[:, 1::2], dUx[:, 2::2] = kx * np.cos(kx * ph), -kx * np.sin(kx * ph)
        W = np.zeros((n, 2 * self.K))
        dW = np.zeros_like(W)
        W[:, 0::2], W[:, 1::2] = np.sin(kw * ph), np.cos(kw * ph)
        dW[:, 0::2], dW[:, 1::2] = kw * np.cos(kw * ph), -kw * np.sin(kw * ph)
        return Ux, dUx, W, dW

    def heading_basis(self, phase: np.ndarray) -> np.ndarray:
        """``phi = H @ z[2K+1:] / Omega``: the zero-mean integral of ``omega``."""
        ph = np.asarray(phase, dtype=float)[:, None]
        kw = self.w_orders[None, :]
        H = np.zeros((ph.shape[0], 2 * self.K))
        H[:, 0::2], H[:, 1::2] = -np.cos(kw * ph) / kw, np.sin(kw * ph) / kw
        return H


def layout(K: int) -> HarmonicLayout:
    """The :class:`HarmonicLayout` of ``K`` harmonics."""
    return HarmonicLayout(K)


def _nodes(n: int) -> np.ndarray:
    return 2.0 * np.pi * np.arange(n) / n


@lru_cache(maxsize=16)
def _projection(K: int):
    """Nodes, basis values and projection weights of the ``K``-harmonic balance."""
    L = layout(K)
    N = 6 * K + 2  # > (4K - 1) + 2K: the discrete projections are exact
    ph = _nodes(N)
    Ux, dUx, W, dW = L.basis(ph)
    # projection weights: -2/N on the constant, -4/N on each harmonic (paper scaling)
    Px = Ux * (-4.0 / N)
    Px[:, 0] = -2.0 / N
    Pw = W * (-4.0 / N)
    s1, c1 = np.sin(ph)[:, None], np.cos(ph)[:, None]
    return Ux, dUx, W, dW, Px.T.copy(), Pw.T.copy(), s1, c1


def balance_equations(z, x, f, K: int):
    """The ``4K + 1`` balance equations (15): the single place they are written.

    Works on CasADi symbols (``z`` a column, ``x``, ``f`` of scalars) and on numpy
    arrays batched along the last axis (``z`` of shape ``(4K+1, n)``, entries of
    ``f`` of shape ``(n,)``; complex values allowed, for complex-step derivatives).

    Parameters
    ----------
    z
        Harmonic coefficients.
    x
        ``(m b, m, c, alpha)``.
    f
        ``(A, Omega, A_y, B_y)``: the torque ``A cos(Omega t)`` and the slip (12).
    K
        Number of harmonics.
    """
    Ux, dUx, W, dW, PxT, PwT, s1, c1 = _projection(K)
    mb, m, c, alpha = x[0], x[1], x[2], x[3]
    A, Omega, A_y, B_y = f[0], f[1], f[2], f[3]
    zx, zw = z[: 2 * K + 1], z[2 * K + 1 :]
    u_x, du_x = _mm(Ux, zx), Omega * _mm(dUx, zx)
    w, dw = _mm(W, zw), Omega * _mm(dW, zw)
    u_y = A_y * s1 + B_y * c1  # eq. (12)
    du_y = Omega * (A_y * c1 - B_y * s1)
    r7 = m * du_x - mb * w * w - m * w * u_y + c * u_x  # m times (7)
    r8 = alpha * dw - A * c1 + mb * w * u_x + mb * du_y  # alpha times (8)
    return _mm(PxT, r7), _mm(PwT, r8)


def _mm(M: np.ndarray, v):
    """``M @ v`` for CasADi symbols and for numpy batches ``v`` of shape ``(k, n)``.

    For numpy, a product with a short inner dimension is summed as outer products:
    BLAS is an order of magnitude slower on such thin matrices here.
    """
    if not isinstance(v, np.ndarray):
        return M @ v
    if M.shape[1] > 8:
        return M @ v
    out = M[:, :1] * v[0]
    for j in range(1, M.shape[1]):
        out = out + M[:, j : j + 1] * v[j]
    return out


#: the most harmonics whose balance is built of CasADi's SX scalars (the fastest to
#: evaluate); above, of MX matrix operations: the scalar graph of the balance and of its
#: derivatives grows like K^3 (the first harmonic_balance at K = 40 built for 72 s with SX:
#: IPOPT's derivatives 17 s, the polish's Jacobian 16 s; 0.3 s and 0.03 s with MX)
SX_MAX_HARMONICS = 10


def symbol_type(K: int) -> Any:  # type[SX] | type[MX]: the stubs type each call apart
    """``casadi.SX`` for ``K <= SX_MAX_HARMONICS``, else ``casadi.MX``: the symbols of the
    ``K``-harmonic balance (a function built of MX is called with MX or numbers only)."""
    return ca.SX if K <= SX_MAX_HARMONICS else ca.MX


@lru_cache(maxsize=16)
def balance_function(K: int) -> ca.Function:
    """``e = hb_balance(z, x, f)``: the ``4K + 1`` balance equations as a CasADi Function
    (of SX up to :data:`SX_MAX_HARMONICS`, of MX above).

    Inputs: ``z`` coefficients, ``x = (m b, m, c, alpha)``,
    ``f = (A, Omega, A_y, B_y)``. Output ``e`` (zero on a solution).
    """
    S = symbol_type(K)
    z = S.sym("z", layout(K).size)
    x = S.sym("x", 4)
    f = S.sym("f", 4)
    e7, e8 = balance_equations(z, x, f, K)
    return ca.Function(f"hb_balance_K{K}", [z, x, f], [ca.vertcat(e7, e8)], ["z", "x", "f"], ["e"])


def balance_residual_batch(z: np.ndarray, x, f: np.ndarray, K: int) -> np.ndarray:
    """The balance equations at ``n`` points at once: ``z`` is ``(n, 4K+1)``, ``f`` is
    ``(n, 4)``; returns ``(n, 4K+1)``."""
    fT = np.asarray(f).T
    e7, e8 = balance_equations(np.asarray(z).T, x, fT, K)
    return np.concatenate([e7, e8]).T


@lru_cache(maxsize=16)
def _jacobian_tensors(K: int):
    """Constant tensors of the Jacobian of :func:`balance_equations`.

    The residuals are ``r7 = m Omega dUx zx + c Ux zx - (mb w + m u_y) w`` and
    ``r8 = alpha Omega dW zw + mb w u_x + ...``, so with ``P`` the projections

    * ``de7/dzx = m Omega P7 dUx + c P7 Ux``
    * ``de7/dzw = P7 diag(-2 mb w - m u_y) W``
    * ``de8/dzx = P8 diag(mb w) Ux``
    * ``de8/dzw = alpha Omega P8 dW + P8 diag(mb u_x) W``

    and each ``P diag(g) B`` is ``g @ T`` with ``T[i] = outer(P[:, i], B[i])``.
    """
    Ux, dUx, W, dW, PxT, PwT, _, _ = _projection(K)
    N = Ux.shape[0]

    def outer(P: np.ndarray, B: np.ndarray) -> np.ndarray:
        return np.einsum("ki,ij->ikj", P, B).reshape(N, -1)

    return {
        "x_dUx": PxT @ dUx,
        "x_Ux": PxT @ Ux,
        "w_dW": PwT @ dW,
        "T7w": outer(PxT, W),
        "T8x": outer(PwT, Ux),
        "T8w": outer(PwT, W),
    }


def balance_jacobian_batch(z: np.ndarray, x, f: np.ndarray, K: int) -> np.ndarray:
    """``d e / d z`` of :func:`balance_equations` at ``n`` points, ``(n, 4K+1, 4K+1)``.

    Exact (the derivative of the expressions of :func:`balance_equations`, checked
    against CasADi's automatic differentiation in the tests).
    """
    Ux, _, W, _, _, _, s1, c1 = _projection(K)
    T = _jacobian_tensors(K)
    mb, m, c, alpha = (float(v) for v in x)
    f = np.asarray(f, dtype=float)
    Omega, A_y, B_y = f[:, 1], f[:, 2], f[:, 3]
    z = np.asarray(z, dtype=float)
    n, nx = z.shape[0], 2 * K + 1
    nw = z.shape[1] - nx
    u_x = z[:, :nx] @ Ux.T  # (n, N)
    w = z[:, nx:] @ W.T
    u_y = A_y[:, None] * s1.T + B_y[:, None] * c1.T
    J = np.empty((n, nx + nw, nx + nw))
    J[:, :nx, :nx] = m * Omega[:, None, None] * T["x_dUx"] + c * T["x_Ux"]
    J[:, :nx, nx:] = ((-2 * mb * w - m * u_y) @ T["T7w"]).reshape(n, nx, nw)
    J[:, nx:, :nx] = ((mb * w) @ T["T8x"]).reshape(n, nw, nx)
    J[:, nx:, nx:] = alpha * Omega[:, None, None] * T["w_dW"] + ((mb * u_x) @ T["T8w"]).reshape(
        n, nw, nw
    )
    return J


@lru_cache(maxsize=32)
def _speed_quadrature(K: int, nodes: int | None = None):
    L = layout(K)
    N = 64 + 32 * K if nodes is None else nodes
    ph = _nodes(N)
    Ux, _, W, _ = L.basis(ph)
    return Ux, W, L.heading_basis(ph), np.sin(ph)[:, None], np.cos(ph)[:, None]


def mean_speed_equation(z, b, g, K: int, *, cos=np.cos, sin=np.sin, nodes: int | None = None):
    """Eq. (18) on the ansatz: the single place it is written for limit cycles.

    With the heading ``theta = theta_mean + phi(t)``, ``phi`` the zero-mean integral
    of (14), (18) reads ``mean(u_x cos(phi) - (u_y + b omega) sin(phi))``; the mean
    is taken by the trapezoidal rule, exponentially accurate for this periodic
    integrand (``64 + 32K`` nodes: errors below 1e-15 for ``|phi| < 4 rad``).
    Works on CasADi symbols (pass ``cos=ca.cos, sin=ca.sin``) and on numpy arrays
    batched along the last axis (``z`` of shape ``(4K+1, n)``).

    Parameters
    ----------
    z
        Harmonic coefficients.
    b
        The sleigh's ``b`` [length].
    g
        ``(Omega, A_y, B_y)``.
    K
        Number of harmonics.
    nodes
        Quadrature nodes, by default ``64 + 32K``; a large heading oscillation
        ``|phi|`` needs about ``2 max|omega| / Omega`` more (the accuracy estimate
        passes that many).
    """
    Ux, W, H, s1, c1 = _speed_quadrature(K, nodes)
    Omega, A_y, B_y = g[0], g[1], g[2]
    zx, zw = z[: 2 * K + 1], z[2 * K + 1 :]
    u_x, w = _mm(Ux, zx), _mm(W, zw)
    phi = _mm(H, zw) / Omega
    u_y = A_y * s1 + B_y * c1
    integrand = u_x * cos(phi) - (u_y + b * w) * sin(phi)
    mean = np.full((1, Ux.shape[0]), 1.0 / Ux.shape[0]) @ integrand
    return mean[0] if isinstance(mean, np.ndarray) else mean


@lru_cache(maxsize=16)
def mean_speed_function(K: int) -> ca.Function:
    """``v = hb_mean_speed(z, b, g)``: :func:`mean_speed_equation` as a CasADi Function
    (of SX up to :data:`SX_MAX_HARMONICS`, of MX above: speed tracking's Hessian of the
    SX form took 41 s to build at K = 25)."""
    S = symbol_type(K)
    z = S.sym("z", layout(K).size)
    b = S.sym("b")
    g = S.sym("g", 3)
    v = mean_speed_equation(z, b, g, K, cos=ca.cos, sin=ca.sin)
    return ca.Function(f"hb_mean_speed_K{K}", [z, b, g], [v], ["z", "b", "g"], ["v"])


@lru_cache(maxsize=16)
def _balance_linear_parts(K: int) -> ca.Function:
    L, S = layout(K), symbol_type(K)
    z = S.sym("z", L.size)
    x = S.sym("x", 4)
    f = S.sym("f", 4)
    e = balance_function(K)(z, x, f)
    # e is linear in x: e = C x + e(x=0); MX's Jacobian still names x (constant in it)
    C = ca.substitute(ca.jacobian(e, x), x, ca.DM.zeros(4))
    d = -ca.substitute(e, x, ca.DM.zeros(4))
    return ca.Function(f"hb_linear_K{K}", [z, f], [C, d], ["z", "f"], ["C", "d"])


def balance_matrix(
    z: np.ndarray, *, K: int, A: float, Omega: float, A_y: float = 0.0, B_y: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """``C, d`` of the balance equations written as ``C(z) x - d = 0``.

    ``x = (m b, m, c, alpha)``. For ``K = 1`` and no slip, ``C`` and ``d`` are those
    printed in (39) up to the sign of each row and a factor 2 on the third row
    (the printed third row is (15b) halved).

    Parameters
    ----------
    z
        Harmonic coefficients of a limit cycle (layout of :class:`HarmonicLayout`).
    K
        Number of harmonics in ``z``.
    A, Omega
        The forcing ``A cos(Omega t)``.
    A_y, B_y
        The slip (12).
    """
    K = check_int("K", K, low=1, high=40)
    z = check_array("z", z, ndim=1)
    if z.size != 4 * K + 1:
        raise InvalidParameterError("z", f"{z.size} coefficients", f"{4 * K + 1} for K={K}")
    A = check_real("A", A)
    Omega = check_frequency("Omega", Omega)
    A_y, B_y = check_real("A_y", A_y), check_real("B_y", B_y)
    C, d = _balance_linear_parts(K)(z, [A, Omega, A_y, B_y])
    return np.asarray(C), np.asarray(d).ravel()


def newton_batch(z, x, f, K: int, *, tol: float = 1e-13, max_iter: int = 25):
    """Newton's method on ``n`` independent balance systems at once.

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
    z = np.array(z, dtype=float)
    f = np.asarray(f, dtype=float)
    res = np.full(z.shape[0], np.inf)
    active = np.arange(z.shape[0])
    for _ in range(max_iter + 1):
        za, fa = z[active], f[active]
        e = balance_residual_batch(za, x, fa, K)
        r = np.max(np.abs(e), axis=1)
        res[active] = r
        keep = np.isfinite(r) & (r >= tol)
        active, za, fa, e = active[keep], za[keep], fa[keep], e[keep]
        if active.size == 0 or _ == max_iter:
            break
        J = balance_jacobian_batch(za, x, fa, K)
        try:
            step = np.linalg.solve(J, e[..., None])[..., 0]
        except np.linalg.LinAlgError:
            # a singular point: leave it to the fallback, keep the others going
            step = np.full_like(za, np.nan)
            for k in range(active.size):
                try:
                    step[k] = np.linalg.solve(J[k], e[k])
                except np.linalg.LinAlgError:
                    pass
        z[active] = za - step
    converged = np.isfinite(res) & (res < tol) & np.all(np.isfinite(z), axis=1)
    return z, res, converged
