"""Speed tracking: the torque amplitude whose limit cycle has a given mean speed.

Eqs. (15) and (18) together: the balance equations plus ``v(z) = v_ref`` form a
square system in ``(z, A)``, posed as an NLP and solved with IPOPT. The mean speed
(18) is not monotonic in ``A``: it rises from 0, peaks, and falls again once the
heading oscillation ``phi`` grows large (``cos(phi)`` averages less), so the targets
that can be reached at a given ``Omega`` are ``[0, v_peak]``. The smaller amplitude
is the one returned (the first branch, least torque).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .._symbolic import SLEIGH, NLPSolver, balance_inputs, nlp_solver
from .._validation import check_int, check_positive
from ..errors import ConvergenceError, InfeasibleTargetError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .balance import HarmonicLayout, balance_function, mean_speed_function
from .harmonic_balance import harmonic_balance, newton_polish
from .limit_cycle import LimitCycle

__all__ = ["SpeedPeak", "amplitude_for_speed", "peak_speed"]


@dataclass(frozen=True)
class SpeedPeak:
    """The largest mean speed (18) reachable at a forcing frequency (first branch).

    Attributes
    ----------
    speed
        ``v_peak`` [length/time].
    A
        The amplitude that reaches it [torque].
    limit_cycle
        The limit cycle there.
    """

    speed: float
    A: float
    limit_cycle: LimitCycle


#: the sleigh's parameters without the amplitude (a decision variable here), then the
#: target mean speed
TRACKING = SLEIGH.without("A", "offset").extend(("v_ref", 1))


@lru_cache(maxsize=16)
def _tracking_solver(K: int, maximize: bool) -> NLPSolver:
    L = HarmonicLayout(K)
    w = ca.MX.sym("w", L.size + 1)  # (z, A)
    z, A = w[: L.size], w[L.size]
    p = TRACKING.symbol("p", ca.MX)
    q = TRACKING.unpack(p)
    e = balance_function(K)(z, *balance_inputs(q, A=A))
    v = mean_speed_function(K)(z, q.b, ca.vertcat(q.Omega, q.A_y, q.B_y))
    if maximize:
        nlp = {"x": w, "p": p, "f": -v, "g": e}
    else:
        nlp = {"x": w, "p": p, "f": 0, "g": ca.vertcat(e, v - q.v_ref)}
    return nlp_solver(f"track_K{K}_{'max' if maximize else 'eq'}", nlp)


def _pvec(params: SleighParams, Omega: float, slip: Slip, v_ref: float) -> np.ndarray:
    return TRACKING.pack(
        m=params.m,
        b=params.b,
        c=params.c,
        alpha=params.alpha,
        A_y=slip.A_y,
        B_y=slip.B_y,
        Omega=Omega,
        v_ref=v_ref,
    )


def _bracket_peak(params, Omega, slip, K, A_start: float, A_max: float):
    """March ``A`` up geometrically with continuation until ``v`` stops rising."""
    A = A_start
    prev = harmonic_balance(params, CosineTorque(A=A, Omega=Omega), slip=slip, harmonics=K)
    prev_A, prev_v = A, prev.mean_speed
    best = (prev_A, prev_v, prev)
    lo = prev_A
    while A < A_max:
        A = min(A * 1.25, A_max)
        lc = harmonic_balance(
            params, CosineTorque(A=A, Omega=Omega), slip=slip, harmonics=K, guess=prev
        )
        v = lc.mean_speed
        if v < best[1]:
            return lo, A, best
        lo = best[0]
        best = (A, v, lc)
        prev = lc
    return lo, A_max, best


def peak_speed(
    params: SleighParams,
    *,
    Omega: float,
    slip: Slip | None = None,
    harmonics: int = 1,
    A_max: float | None = None,
) -> SpeedPeak:
    """The largest mean speed (18) on the first branch of limit cycles at ``Omega``.

    Parameters
    ----------
    params
        The sleigh.
    Omega
        Forcing frequency [rad/time], > 0.
    slip
        The prescribed slip (12), or ``None``.
    harmonics
        ``K`` of the balance.
    A_max
        Largest amplitude searched [torque]; default ``100 alpha Omega^2``.
    """
    require("params", params, SleighParams)
    Omega = check_positive("Omega", Omega)
    slip = resolve_slip(slip)
    K = check_int("harmonics", harmonics, low=1, high=40)
    return _peak_cached(params, Omega, slip, K, A_max)


@lru_cache(maxsize=256)
def _peak_cached(params, Omega, slip, K, A_max) -> SpeedPeak:
    A_max = check_positive("A_max", A_max) if A_max is not None else 100 * params.alpha * Omega**2
    A_start = 1e-3 * params.alpha * Omega**2
    lo, hi, (A_best, v_best, lc_best) = _bracket_peak(params, Omega, slip, K, A_start, A_max)
    if A_best >= A_max:
        return SpeedPeak(speed=v_best, A=A_best, limit_cycle=lc_best)
    w0 = np.concatenate([lc_best.coefficients, [A_best]])
    lbx = np.full(w0.size, -np.inf)
    ubx = np.full(w0.size, np.inf)
    lbx[-1], ubx[-1] = lo, hi
    sol = _tracking_solver(K, True).solve(
        x0=w0, p=_pvec(params, Omega, slip, 0.0), lbx=lbx, ubx=ubx, lbg=0, ubg=0
    )
    if not sol.ok:
        # the bracketing answer is still a valid lower bound of the peak
        return SpeedPeak(speed=v_best, A=A_best, limit_cycle=lc_best)
    w = sol.x
    lc = harmonic_balance(
        params, CosineTorque(A=float(w[-1]), Omega=Omega), slip=slip, harmonics=K, guess=w[:-1]
    )
    return SpeedPeak(speed=lc.mean_speed, A=float(w[-1]), limit_cycle=lc)


def amplitude_for_speed(
    params: SleighParams,
    v_ref: float,
    *,
    Omega: float,
    slip: Slip | None = None,
    harmonics: int = 1,
    A_max: float | None = None,
) -> LimitCycle:
    """The torque amplitude ``A`` whose limit cycle has mean speed (18) ``v_ref``.

    Parameters
    ----------
    params
        The sleigh.
    v_ref
        Target mean speed [length/time], > 0.
    Omega
        Forcing frequency [rad/time], > 0.
    slip
        The prescribed slip (12), or ``None``.
    harmonics
        ``K`` of the balance (1 is the paper's).
    A_max
        Largest amplitude considered [torque]; default ``100 alpha Omega^2``.

    Returns
    -------
    LimitCycle
        Its ``torque.A`` is the amplitude; ``mean_speed == v_ref`` to round-off.

    Raises
    ------
    InfeasibleTargetError
        When ``v_ref`` exceeds the peak speed at ``Omega``; gives the reachable range.
    ConvergenceError
        When IPOPT fails (with its status).
    """
    require("params", params, SleighParams)
    v_ref = check_positive("v_ref", v_ref)
    Omega = check_positive("Omega", Omega)
    slip = resolve_slip(slip)
    K = check_int("harmonics", harmonics, low=1, high=40)
    peak = _peak_cached(params, Omega, slip, K, A_max)
    if v_ref > peak.speed:
        raise InfeasibleTargetError(
            f"mean speed v_ref={v_ref:g} is out of reach at Omega={Omega:g}",
            reachable=(0.0, peak.speed),
        )
    wall = time.perf_counter()
    # start on the small-amplitude law v ~ A^2, from the limit cycle at that amplitude
    A0 = peak.A * math.sqrt(v_ref / peak.speed)
    lc0 = harmonic_balance(params, CosineTorque(A=A0, Omega=Omega), slip=slip, harmonics=K)
    w0 = np.concatenate([lc0.coefficients, [A0]])
    lbx = np.full(w0.size, -np.inf)
    ubx = np.full(w0.size, np.inf)
    lbx[-1], ubx[-1] = 0.0, peak.A
    sol = _tracking_solver(K, False).solve(
        x0=w0, p=_pvec(params, Omega, slip, v_ref), lbx=lbx, ubx=ubx, lbg=0, ubg=0
    )
    sol.require(
        f"speed tracking for v_ref={v_ref:g} at Omega={Omega:g} failed",
        hint="try harmonics=1, or a v_ref further below the peak speed",
    )
    status, w = sol.return_status, sol.x
    A = float(w[-1])
    torque = CosineTorque(A=A, Omega=Omega)
    z, res = newton_polish(w[:-1], K, params.as_vector(), [A, Omega, slip.A_y, slip.B_y])
    lc = LimitCycle(
        coefficients=z,
        harmonics=K,
        torque=torque,
        slip=slip,
        params=params,
        stats={
            "solver": "ipopt",
            "status": status,
            "iterations": sol.iterations,
            "wall_time_s": time.perf_counter() - wall,
            "balance_residual": res,
            "v_ref": v_ref,
            "peak_speed": peak.speed,
        },
    )
    if abs(lc.mean_speed - v_ref) > 1e-8 * max(1.0, v_ref):
        raise ConvergenceError(
            f"speed tracking: mean speed {lc.mean_speed:.9g} != v_ref {v_ref:.9g}",
            status=status,
            hint="the target may sit on the peak; lower v_ref slightly",
        )
    return lc
