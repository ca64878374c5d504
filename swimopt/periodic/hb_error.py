"""The calibrated accuracy estimate of a harmonic balance: a bound on the relative error
of what a :class:`~swimopt.periodic.LimitCycle` reports (issue 19).

The ODE residual of a ``K``-term ansatz (:func:`ode_residual_exact`) measures how far
the ansatz is from solving (7)-(8), but not how wrong the numbers a user reads are:
the mean speed (18) is a small difference of large terms (a one-term balance at
``A = 20, Omega = 1`` has residual 0.27 and a mean speed 52 % off). So the estimate
compares the reported quantities with a *reference* balance of more harmonics,
continued from the ``K``-term answer by Newton's method (vectorized over points), on a
ladder ``R = K + 3, 2K + 6, 4K + 12, ...`` (at most 40) until the reference's own ODE
residual is below :data:`REFERENCE_RESIDUAL`. The reference's mean speed is evaluated
with enough quadrature nodes for the heading's oscillation (the instantaneous
frequency of ``cos(phi)`` is ``|omega| / Omega`` per radian of phase), so the
quadrature error of the reported mean speed is part of what is measured.

For each reported quantity ``q`` (the mean speed (18), ``u_c``, and the complex first
harmonics ``A_x + i B_x`` of ``u_x`` and ``A_w + i B_w`` of ``omega``) the estimate is
``(|q_K - q_R| + e_R) / (|q_R| - e_R)`` with ``e_R = MARGIN * rho_R * |q_R|`` a margin
for the reference's own error (``rho_R`` its ODE residual); the point's estimate is the
largest over the quantities. A point whose reference does not converge or does not
reach the residual gets ``inf`` (flagged), and so does a cycle that is unstable
(:func:`_turning_exponent` >= 0: the true steady state is a turning orbit outside
the ansatz, as with slip at small forcing). Calibration: ``tests/periodic/
test_hb_calibration.py`` against the independent scipy reference in
``tests/data/hb_reference``.

Two shortcuts keep the estimate cheap (issue 22). A one-term balance (``K = 1``) whose
ODE residual ``rho_1`` is at most :data:`ONE_TERM_RESIDUAL` and which is well
conditioned (stable, ``u_c > 0``, a heading swing below 1 rad, ``u_c`` and (18) without
cancellation) is certified without a reference: its error is, to first order,
``(2/3) rho_1`` at most (``_one_term_certified``), and its estimate is
``ONE_TERM_FACTOR * rho_1``. And a caller with a tolerance (the grid) may stop the ladder
where a reference already shows the error above it (``settled_above``): the estimate is
then that reference's looser bound, the point flagged either way.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .._symbolic import slip_velocity
from ..sleigh.params import SleighParams, Slip
from ._hb_kernel import mean_speed_rows, newton_batch, ode_residual_compiled
from .balance import HarmonicLayout

__all__ = [
    "MARGIN",
    "ONE_TERM_FACTOR",
    "ONE_TERM_RESIDUAL",
    "REFERENCE_RESIDUAL",
    "hb_error_batch",
    "ode_residual_exact",
]

#: the ODE residual below which a reference balance is trusted (its relative errors are
#: then below ~1e-4 on the calibration grid, far below any sensible tolerance)
REFERENCE_RESIDUAL = 1e-3
#: the reference's own relative error, as a multiple of its ODE residual
MARGIN = 10.0
#: the largest number of harmonics of a reference
MAX_REFERENCE = 40
#: the most quadrature nodes of a reference's mean speed (18): a heading swing
#: ``max|omega| / Omega`` beyond about 4,000 rad (650 turns a period) needs more; (18) is
#: then a cancellation of terms 10^3 times the speed, no reference is computed and the
#: estimate is ``inf`` (a property case at ``Omega = 1e-4`` asked for 10^6 nodes: 70 s)
MAX_SPEED_NODES = 8192
#: points per Newton chunk x (4R+1)^2: bounds the memory of the batched Jacobians
_CHUNK = 4_000_000
#: a one-term balance (K = 1) with an ODE residual at most this, and well conditioned
#: (``_one_term_certified``), gets the a-priori estimate ``ONE_TERM_FACTOR * rho_1``
#: instead of a reference balance
ONE_TERM_RESIDUAL = 0.05
#: the a-priori estimate's factor: 1.5 times the first-order ratio 2/3 of the error to
#: the residual (see ``_one_term_certified``); where the certificate holds, the
#: reference ladder's estimate was at most 0.78 rho_1 on grids of 10^4 and 3,600 points
#: (three sleighs, three slips; the calibration grid's points included)
ONE_TERM_FACTOR = 1.0
#: the largest heading swing [rad] of a certified one-term balance (no cancellation in (18))
_ONE_TERM_SWING = 1.0
#: the largest condition number of u_c and of the mean speed (18) of a certified balance
_ONE_TERM_CONDITION = 4.0


def ode_residual_exact(params: SleighParams, slip: Slip, K: int, z, A, Omega) -> np.ndarray:
    """The ODE residual of :meth:`LimitCycle.ode_residual
    <swimopt.periodic.LimitCycle.ode_residual>` for many cycles, with the exact
    quadrature: the squared residual is a trigonometric polynomial of degree ``8K - 2``
    in the phase, so ``8K + 4`` equispaced samples give its mean to round-off (512
    samples did no better, at 30 times the cost).

    ``z`` is ``(n, 4K+1)``, ``A`` and ``Omega`` ``(n,)``; returns ``(n,)`` (NaN where
    ``z`` is not finite; ``inf`` for a constant cycle that is not an equilibrium).
    """
    z = np.asarray(z, dtype=float)
    if z.ndim == 2 and z.shape[1] == 4 * K + 1:  # the same sums in C, on half the nodes
        fast = ode_residual_compiled(params, slip, K, z, A, Omega)
        if fast is not None:
            return fast
    n = 8 * K + 4
    L = HarmonicLayout(K)
    A, W = np.asarray(A, dtype=float)[:, None], np.asarray(Omega, dtype=float)[:, None]
    ph = 2 * np.pi * np.arange(n) / n
    Ux, dUx, Wb, dWb = L.basis(ph)
    zx, zw = z[:, : 2 * K + 1], z[:, 2 * K + 1 :]
    u, w = zx @ Ux.T, zw @ Wb.T
    du, dw = W * (zx @ dUx.T), W * (zw @ dWb.T)
    # in phase: u_y = A_y sin(ph) + B_y cos(ph), tau = A cos(ph) (eq. (12), the forcing)
    u_y, du_y = slip_velocity(slip.A_y, slip.B_y, np.sin(ph), np.cos(ph), W)
    P = params
    f_u = P.b * w**2 + w * u_y - P.c / P.m * u
    f_w = (A * np.cos(ph) - P.mb * w * u - P.mb * du_y) / P.alpha
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        num = np.sqrt(np.mean((du - f_u) ** 2 + (dw - f_w) ** 2, axis=1))
        den = np.sqrt(np.mean(du**2 + dw**2, axis=1))
        out = num / den
    zero = den == 0.0
    out[zero] = np.where(num[zero] == 0.0, 0.0, np.inf)
    return out


@lru_cache(maxsize=1)
def _blas_controller():
    """threadpoolctl's view of the loaded BLAS libraries, found once (a scan of the
    process's libraries took 2-5 ms per estimate)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def _ladder(K: int) -> list[int]:
    steps = [K + 2, 2 * K + 6, 4 * K + 12, 8 * K + 24, MAX_REFERENCE]
    return sorted({min(R, MAX_REFERENCE) for R in steps if min(R, MAX_REFERENCE) > K})


def _resize_batch(z: np.ndarray, K: int, R: int) -> np.ndarray:
    """:meth:`HarmonicLayout.resize` of ``(n, 4K+1)`` rows to ``R >= K`` harmonics."""
    out = np.zeros((z.shape[0], 4 * R + 1))
    out[:, : 2 * K + 1] = z[:, : 2 * K + 1]
    out[:, 2 * R + 1 : 2 * R + 1 + 2 * K] = z[:, 2 * K + 1 :]
    return out


def _newton_reference(params, slip, R, z0, A, Omega) -> np.ndarray:
    """``R``-term balances continued from ``z0`` ``(n, 4R+1)`` (NaN rows: not converged)."""
    n = z0.shape[0]
    x = params.as_vector()
    f = np.column_stack([A, Omega, np.full(n, slip.A_y), np.full(n, slip.B_y)])
    zR = np.full_like(z0, np.nan)
    chunk = max(1, _CHUNK // (4 * R + 1) ** 2)
    for lo in range(0, n, chunk):
        sl = slice(lo, lo + chunk)
        # 1e-8 of the (quadratic) terms of (15): far below any tolerance of the
        # estimate, and a Newton step cheaper than round-off
        scale = 1.0 + np.max(np.abs(z0[sl]), axis=1)
        zi, res, _ = newton_batch(z0[sl], x, f[sl], R, tol=1e-8, max_iter=30)
        ok = np.all(np.isfinite(zi), axis=1) & (res <= 1e-8 * scale**2)
        zR[sl][ok] = zi[ok]
    return zR


def _quantities(z: np.ndarray, K: int) -> np.ndarray:
    """``(u_c, A_x + i B_x, A_w + i B_w)`` (first harmonics) of ``(n, 4K+1)``."""
    n1 = 2 * K + 1
    return np.stack([z[:, 0] + 0j, z[:, 1] + 1j * z[:, 2], z[:, n1] + 1j * z[:, n1 + 1]], axis=1)


def _reference_speed(params, slip, R: int, zR: np.ndarray, Omega: np.ndarray) -> np.ndarray:
    """The mean speed (18) of ``R``-term cycles with enough quadrature nodes; ``inf``
    where that is more than :data:`MAX_SPEED_NODES` (no reference)."""
    n1 = 2 * R + 1
    w_max = np.sum(np.abs(zR[:, n1:]), axis=1)
    # the integrand of (18) is band-limited to about max|omega| / Omega (the heading's
    # instantaneous frequency per radian of phase; beyond it the spectrum of cos(phi)
    # decays like the Bessel J_n(n) tail) plus the 4R - 1 of u_x and omega: twice that,
    # with a margin, in buckets of 32 nodes (each bucket one batch)
    need = 2.0 * w_max / Omega + 4 * R + 16.0
    nodes = (32 * np.ceil(need / 32)).astype(int)
    out = np.full(zR.shape[0], np.inf)
    for N in np.unique(nodes[nodes <= MAX_SPEED_NODES]):
        sel = nodes == N
        out[sel] = mean_speed_rows(
            zR[sel], params.b, Omega[sel], slip.A_y, slip.B_y, R, nodes=int(N)
        )
    return out


def _turning_exponent(params, slip, R: int, zR: np.ndarray, Omega: np.ndarray) -> np.ndarray:
    """The averaged Floquet exponent [1/time] of the mean turning rate about ``R``-term
    cycles: a constant ``d omega`` drives ``d u_x = L^-1 (2 b omega + u_y) d omega`` by
    (7) (``L = d/dt + c/m``), which (8) feeds back, so on average
    ``d omega' = -(m b / alpha) (u_c + <omega L^-1 (2 b omega + u_y)>) d omega``.

    Where it is positive the symmetric cycle is unstable and the sleigh settles on a
    turning orbit (mean ``omega`` nonzero) that the ansatz (13)-(14) cannot hold: with
    slip and a small forcing, ``u_c < 0``. It matches the true multiplier of the
    calibration grid's orbits to 3 digits where the mode is slow.
    """
    P = params
    n1 = 2 * R + 1
    k = (2 * np.arange(1, R + 1) - 1)[None, :]
    w_hat = zR[:, n1 + 1 :: 2] - 1j * zR[:, n1::2]  # omega = Re(sum w_hat e^{i k Omega t})
    g_hat = 2 * P.b * w_hat
    g_hat[:, 0] += slip.B_y - 1j * slip.A_y  # u_y (12): the first harmonic
    resp = g_hat / (1j * k * Omega[:, None] + P.c / P.m)
    mean = 0.5 * np.sum(np.real(np.conj(w_hat) * resp), axis=1)
    return -(P.mb / P.alpha) * (zR[:, 0] + mean)


def _one_term_certified(
    params: SleighParams,
    slip: Slip,
    z: np.ndarray,
    Omega: np.ndarray,
    rho: np.ndarray,
    v: np.ndarray | None,
) -> np.ndarray:
    """Where a one-term balance ``z`` ``(n, 5)`` is certified by its ODE residual ``rho``
    alone: a boolean ``(n,)``.

    Why it suffices there: with ``K = 1`` equation (7) is balanced exactly (``omega^2``
    and ``omega u_y`` hold the harmonics 0 and 2 only), and the whole residual is the
    third harmonic ``m b (omega u_x)_3 / alpha`` of (8). To first order it drives
    ``omega_3 = -(m b / alpha) (omega_1 u_2)_3 / (3 i Omega + m b u_c / alpha)``, which
    feeds back into ``u_2`` and ``omega_1`` with a relative size ``2 |omega_3| /
    |omega_1|``: at most ``(2/3) rho`` (the ``1/3`` from the third harmonic's
    ``d/dt``; ``rho``'s denominator only adds the ``d u_x / dt`` part), and ``u_c`` and
    (18) follow with relative errors of the same order when they are well conditioned.
    So the certificate asks for a small residual (:data:`ONE_TERM_RESIDUAL`), ``u_c >
    0`` (the ``omega_3`` response is damped, not resonant), a stable cycle (the turning
    exponent negative with a margin), a heading swing ``|omega_1| / Omega`` below 1 rad
    (no cancellation in (18), whose quadrature is then exact to round-off), and
    condition numbers of ``u_c`` and (18) below :data:`_ONE_TERM_CONDITION`.
    Elsewhere the reference ladder runs.
    """
    P = params
    u_c, u2 = z[:, 0], np.hypot(z[:, 1], z[:, 2])
    w1 = np.hypot(z[:, 3], z[:, 4])
    s = float(np.hypot(slip.A_y, slip.B_y))
    swing = w1 / Omega
    with np.errstate(invalid="ignore", divide="ignore"):
        # (15a): 2 c u_c = m b |omega_1|^2 + m (A_w A_y + B_w B_y), the slip term may cancel
        cond_uc = (P.mb * w1**2 + P.m * w1 * s) / (2 * P.c * u_c)
        ok = (rho <= ONE_TERM_RESIDUAL) & (u_c > 0) & (swing <= _ONE_TERM_SWING)
        ok &= cond_uc <= _ONE_TERM_CONDITION
        if v is not None:  # (18) = mean(u_x cos(phi) - u_y sin(phi)): its terms' size
            ok &= (v > 0) & ((u_c + u2 + s * swing) / v <= _ONE_TERM_CONDITION)
    idx = np.flatnonzero(ok)  # the stability of those that pass the rest
    lam = _turning_exponent(P, slip, 1, z[idx], Omega[idx])
    ok[idx] = lam <= -0.5 * (P.mb / P.alpha) * u_c[idx]
    return ok


def _relative(q, qR, rho) -> np.ndarray:
    e_R = MARGIN * rho * np.abs(qR)
    num, den = np.abs(q - qR) + e_R, np.abs(qR) - e_R
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf)
    return np.where((num == 0.0) & (qR == 0.0), 0.0, out)  # an exactly zero quantity


def _lower(q, qR, rho) -> np.ndarray:
    """The smallest relative error of ``q`` that the reference ``qR`` (relative error at
    most ``MARGIN * rho``) allows: the counterpart of ``_relative``."""
    e_R = MARGIN * rho * np.abs(qR)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.maximum(np.abs(q - qR) - e_R, 0.0) / (np.abs(qR) + e_R)


def hb_error_batch(
    params: SleighParams,
    slip: Slip,
    K: int,
    z,
    A,
    Omega,
    *,
    mean_speed=None,
    settled_above: float | None = None,
    ode_residual: np.ndarray | None = None,
) -> np.ndarray:
    """The calibrated accuracy estimate of many ``K``-term balances (see the module).

    Parameters
    ----------
    params, slip
        The sleigh and its slip (12).
    K
        Harmonics of the balances.
    z
        Their coefficients, ``(n, 4K+1)`` (rows with a NaN get NaN).
    A, Omega
        Their forcings ``(n,)``: torque amplitude [torque], frequency [rad/time].
    mean_speed
        The mean speeds (18) the balances report ``(n,)`` [length/time], or ``None``
        when none is reported (the estimate then bounds ``u_c`` and the amplitudes).
    settled_above
        A tolerance (relative error), or ``None``: a point whose reference already
        shows an error above it (the smallest error its margin allows)
        climbs the ladder no further, its estimate is that reference's bound (looser,
        still above the tolerance: the point's flag is the same). ``None``: every
        point climbs until its reference is accurate.
    ode_residual
        The balances' ODE residuals :func:`ode_residual_exact` ``(n,)`` if the caller
        has them (the grid reports them), else ``None`` (computed here where needed).

    Returns
    -------
    numpy.ndarray
        ``(n,)``: an upper bound of the relative error of each balance's reported
        quantities (dimensionless; ``inf`` where no reference could be found).
    """
    z = np.atleast_2d(np.asarray(z, dtype=float))
    A, Omega = np.asarray(A, dtype=float).ravel(), np.asarray(Omega, dtype=float).ravel()
    v = None if mean_speed is None else np.asarray(mean_speed, dtype=float).ravel()
    finite = np.isfinite(z).all(axis=1)
    est = np.where(finite, np.inf, np.nan)
    todo = np.flatnonzero(finite)
    if K == 1 or not _ladder(K):  # the residual of the balances themselves is used
        if ode_residual is None:
            rho_K = ode_residual_exact(params, slip, K, z[todo], A[todo], Omega[todo])
        else:  # the caller's (the grid reports them): not computed twice
            rho_K = np.asarray(ode_residual, dtype=float).ravel()[todo]
    if not _ladder(K):  # K = 40: no larger reference; the margin of a trusted reference
        rho = rho_K
        lam = _turning_exponent(params, slip, K, z[todo], Omega[todo])
        e = MARGIN * rho
        ok = (rho <= REFERENCE_RESIDUAL) & (lam < 0.0)
        est[todo] = np.where(ok, e / np.where(ok, 1.0 - e, 1.0), np.inf)
        return est
    if K == 1:  # the a-priori estimate where it is certified (most accurate points)
        rho = rho_K
        vt = None if v is None else v[todo]
        cert = _one_term_certified(params, slip, z[todo], Omega[todo], rho, vt)
        est[todo[cert]] = ONE_TERM_FACTOR * rho[cert]
        todo = todo[~cert]
    start, K_start = z[todo], K
    # one BLAS thread: the products here are thin, and threads only contend for them
    with _blas_controller().limit(limits=1, user_api="blas"):
        for R in _ladder(K):
            if todo.size == 0:
                break
            zR = _newton_reference(
                params, slip, R, _resize_batch(start, K_start, R), A[todo], Omega[todo]
            )
            conv = np.flatnonzero(np.all(np.isfinite(zR), axis=1))  # else: inf (no reference)
            rho = ode_residual_exact(params, slip, R, zR[conv], A[todo[conv]], Omega[todo[conv]])
            qK, qR = _quantities(z[todo[conv]], K), _quantities(zR[conv], R)
            if v is not None:
                vR = _reference_speed(params, slip, R, zR[conv], Omega[todo[conv]])
                qK = np.column_stack([qK, v[todo[conv]]])
                qR = np.column_stack([qR, vR])
            unreferenced = ~np.all(np.isfinite(qR), axis=1)  # (18) beyond MAX_SPEED_NODES
            qR = np.where(np.isfinite(qR), qR, 1.0)
            bound = np.max(_relative(qK, qR, rho[:, None]), axis=1)
            seen = np.max(_relative(qK, qR, np.zeros((rho.size, 1))), axis=1)
            # a reference is good enough when it is accurate, or when its own margin is
            # a small part of the difference it shows (the bound is then already tight)
            accept = (rho <= REFERENCE_RESIDUAL) | (MARGIN * rho <= np.minimum(0.25 * seen, 0.5))
            if settled_above is not None:  # above the tolerance whatever the reference's error
                accept |= np.max(_lower(qK, qR, rho[:, None]), axis=1) > settled_above
            # an unstable cycle is not the steady state the user reads it as
            lam = _turning_exponent(params, slip, R, zR[conv], Omega[todo[conv]])
            bound = np.where((lam >= 0.0) | unreferenced, np.inf, bound)
            accept |= unreferenced  # a larger reference needs still more nodes
            est[todo[conv[accept]]] = bound[accept]
            more = conv[~accept]
            todo, start, K_start = todo[more], zR[more], R
    return est
