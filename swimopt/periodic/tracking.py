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
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from .. import torque as torque_module
from .._symbolic import (
    SLEIGH,
    NLPSolver,
    ParameterLayout,
    balance_inputs,
    nlp_solver,
    physical_fields,
)
from .._validation import check_accuracy, check_int, check_positive, enforce_accuracy
from ..errors import ConvergenceError, InfeasibleTargetError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from ..torque import check_amplitude, check_frequency
from .balance import HarmonicLayout, balance_function, mean_speed_function
from .harmonic_balance import HB_MAX_RESIDUAL, harmonic_balance, newton_polish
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
def tracking_unknowns(K: int) -> ParameterLayout:
    """The unknowns of speed tracking: the ``K``-harmonic coefficients ``z`` of (15), then
    the amplitude ``A``."""
    return ParameterLayout((("z", HarmonicLayout(K).size), ("A", 1)))


@lru_cache(maxsize=16)
def _tracking_solver(K: int, maximize: bool) -> NLPSolver:
    U = tracking_unknowns(K)
    w = U.symbol("w", ca.MX)
    z, A = U.unpack(w).z, U.unpack(w).A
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
    return TRACKING.pack(**physical_fields(params, slip), Omega=Omega, v_ref=v_ref)


def _bracket_peak(params, Omega, slip, K, A_start: float, A_max: float):
    """March ``A`` up geometrically with continuation until ``v`` stops rising."""
    A = A_start
    prev = harmonic_balance(
        params, CosineTorque(A=A, Omega=Omega), slip=slip, harmonics=K, accuracy="ignore"
    )
    prev_A, prev_v = A, prev.mean_speed
    best = (prev_A, prev_v, prev)
    lo = prev_A
    while A < A_max:
        # at least one ulp: * 1.25 rounds a subnormal A of 1 or 2 ulps back to itself
        A = min(max(A * 1.25, math.nextafter(A, math.inf)), A_max)
        lc = harmonic_balance(
            params,
            CosineTorque(A=A, Omega=Omega),
            slip=slip,
            harmonics=K,
            guess=prev,
            accuracy="ignore",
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
    accuracy: str = "warn",
    max_residual: float = HB_MAX_RESIDUAL,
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
        Largest amplitude searched [torque]; default ``100 alpha Omega^2``. The
        returned ``A`` never exceeds it.
    accuracy, max_residual
        The accuracy contract of the peak's limit cycle, as in
        :func:`~swimopt.periodic.harmonic_balance`.
    """
    require("params", params, SleighParams)
    Omega = check_frequency("Omega", Omega)
    slip = resolve_slip(slip)
    K = check_int("harmonics", harmonics, low=1, high=40)
    mode, max_residual = check_accuracy(accuracy, max_residual)
    if A_max is not None:
        A_max = check_positive("A_max", check_amplitude("A_max", A_max))
    peak = _peak_cached(params, Omega, slip, K, A_max)
    _enforce(peak.limit_cycle, max_residual, mode, "peak speed")
    return peak


def _enforce(lc: LimitCycle, max_residual: float, mode: str, what: str) -> None:
    # the cycles of speed tracking are harmonic-balance solutions: their forcing is known
    A = lc.torque.A if lc.torque is not None else float("nan")
    enforce_accuracy(
        f"{what} (K={lc.harmonics}) at A={A:g}, Omega={lc.Omega:g}",
        lc.accuracy,
        max_residual,
        mode,
        hint="more harmonics (K) approximate the orbit better",
    )


#: the smallest target mean speed accepted, as a fraction of the peak speed: below
#: it the target sits under the resolution of the tracking solve
MIN_SPEED_FRACTION = 1e-6


#: the smallest amplitude scale ``alpha Omega^2`` [torque] of speed tracking: its bracket
#: starts at 1e-3 of it and must be a normal float (a property case at ``Omega = 6e-164``
#: started it subnormal, and the geometric march stood still)
MIN_AMPLITUDE_SCALE = 1e-290


@lru_cache(maxsize=256)
def _peak_cached(params, Omega, slip, K, A_max) -> SpeedPeak:
    if not params.alpha * Omega**2 >= MIN_AMPLITUDE_SCALE:
        bound = math.sqrt(MIN_AMPLITUDE_SCALE / params.alpha)
        raise InvalidParameterError(
            "Omega",
            Omega,
            f">= {bound:g} = sqrt({MIN_AMPLITUDE_SCALE:g} / alpha) for speed tracking (below it "
            f"the amplitude scale alpha Omega^2 underflows; alpha = {params.alpha:g})",
        )
    if A_max is None:  # the default bracket, within the amplitudes a torque may have
        A_max = min(100 * params.alpha * Omega**2, torque_module.MAX_AMPLITUDE)
    # never start above the user's A_max (the answer must respect it)
    A_start = min(1e-3 * params.alpha * Omega**2, A_max)
    lo, hi, (A_best, v_best, lc_best) = _bracket_peak(params, Omega, slip, K, A_start, A_max)
    if A_best >= A_max:
        return SpeedPeak(speed=v_best, A=A_best, limit_cycle=lc_best)
    U = tracking_unknowns(K)
    w0 = U.pack(z=lc_best.coefficients, A=A_best)
    lbx = np.full(w0.size, -np.inf)
    ubx = np.full(w0.size, np.inf)
    lbx[U.slice("A")], ubx[U.slice("A")] = lo, hi
    sol = _tracking_solver(K, True).solve(
        x0=w0, p=_pvec(params, Omega, slip, 0.0), lbx=lbx, ubx=ubx, lbg=0, ubg=0
    )
    if not sol.ok:
        # the bracketing answer is still a valid lower bound of the peak
        return SpeedPeak(speed=v_best, A=A_best, limit_cycle=lc_best)
    best = U.unpack(np.asarray(sol.x, dtype=float))
    lc = harmonic_balance(
        params,
        CosineTorque(A=float(best.A), Omega=Omega),
        slip=slip,
        harmonics=K,
        guess=best.z,
        accuracy="ignore",
    )
    return SpeedPeak(speed=lc.mean_speed, A=float(best.A), limit_cycle=lc)


def amplitude_for_speed(
    params: SleighParams,
    v_ref: float,
    *,
    Omega: float,
    slip: Slip | None = None,
    harmonics: int = 1,
    A_max: float | None = None,
    accuracy: str = "warn",
    max_residual: float = HB_MAX_RESIDUAL,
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
    accuracy, max_residual
        The accuracy contract, as in :func:`~swimopt.periodic.harmonic_balance`, on
        ``stats["error_estimate"]``: the larger of the bounds of the relative error of
        the amplitude (``amplitude_error``) and of the true mean speed it reaches
        (``speed_error``); ``inf`` when the target is within the balance's error of the
        peak speed (the true target may be out of reach).

    Returns
    -------
    LimitCycle
        Its ``torque.A`` is the amplitude; ``mean_speed == v_ref`` to round-off.

    Raises
    ------
    InfeasibleTargetError
        When ``v_ref`` is outside the speeds of the first branch at ``Omega`` (from the
        speed at the smallest amplitude to the peak); gives that range.
    InvalidParameterError
        Also when ``v_ref`` is below ``MIN_SPEED_FRACTION`` (1e-6) of the peak speed.
    ConvergenceError
        When IPOPT fails (with its status).
    """
    require("params", params, SleighParams)
    v_ref = check_positive("v_ref", v_ref)
    Omega = check_frequency("Omega", Omega)
    slip = resolve_slip(slip)
    K = check_int("harmonics", harmonics, low=1, high=40)
    mode, max_residual = check_accuracy(accuracy, max_residual)
    if A_max is not None:
        A_max = check_positive("A_max", check_amplitude("A_max", A_max))
    peak = _peak_cached(params, Omega, slip, K, A_max)
    if v_ref > peak.speed:
        raise InfeasibleTargetError(
            f"mean speed v_ref={v_ref:g} is out of reach at Omega={Omega:g}",
            reachable=_reachable(params, Omega, slip, K, peak),
        )
    if v_ref < MIN_SPEED_FRACTION * peak.speed:
        raise InvalidParameterError(
            "v_ref",
            v_ref,
            f">= {MIN_SPEED_FRACTION * peak.speed:.3g} (MIN_SPEED_FRACTION={MIN_SPEED_FRACTION:g}"
            " of the peak speed at this Omega; below it the tracking is under the solver's"
            " resolution)",
        )
    wall = time.perf_counter()
    status, iterations, A, z, res = _track(params, Omega, slip, K, peak, v_ref)
    lc = LimitCycle(
        coefficients=z,
        harmonics=K,
        torque=CosineTorque(A=A, Omega=Omega),
        slip=slip,
        params=params,
        stats={
            "solver": "ipopt",
            "status": status,
            "iterations": iterations,
            "wall_time_s": time.perf_counter() - wall,
            "balance_residual": res,
            "v_ref": v_ref,
            "peak_speed": peak.speed,
        },
    )
    # absolute (the solver's tolerance) and relative (a tiny v_ref must not pass on the
    # absolute check alone) agreement with the target
    miss = abs(lc.mean_speed - v_ref)
    if miss > 1e-8 * max(1.0, v_ref) or miss > 1e-6 * v_ref:
        raise ConvergenceError(
            f"speed tracking: mean speed {lc.mean_speed:.9g} != v_ref {v_ref:.9g}",
            status=status,
            hint="the target may sit on the peak; lower v_ref slightly",
        )
    lc = replace(lc, stats={**lc.stats, **_tracking_errors(lc, peak, v_ref)})
    _enforce(lc, max_residual, mode, "speed tracking")
    return replace(lc, stats={**lc.stats, "ode_residual": lc.ode_residual()})


def _track(params, Omega, slip, K, peak: SpeedPeak, v_ref: float):
    """Solve (15) with (18) = ``v_ref`` for ``(z, A)`` on the first branch; returns
    ``(status, iterations, A, z, max|e|)`` with ``z`` Newton-polished."""
    # start on the small-amplitude law v ~ A^2, from the limit cycle at that amplitude
    A0 = peak.A * math.sqrt(v_ref / peak.speed)
    lc0 = harmonic_balance(
        params, CosineTorque(A=A0, Omega=Omega), slip=slip, harmonics=K, accuracy="ignore"
    )
    U = tracking_unknowns(K)
    w0 = U.pack(z=lc0.coefficients, A=A0)
    lbx = np.full(w0.size, -np.inf)
    ubx = np.full(w0.size, np.inf)
    lbx[U.slice("A")], ubx[U.slice("A")] = 0.0, peak.A
    sol = _tracking_solver(K, False).solve(
        x0=w0, p=_pvec(params, Omega, slip, v_ref), lbx=lbx, ubx=ubx, lbg=0, ubg=0
    )
    sol.require(
        f"speed tracking for v_ref={v_ref:g} at Omega={Omega:g} failed",
        hint="try harmonics=1, or a v_ref further below the peak speed",
    )
    found = U.unpack(np.asarray(sol.x, dtype=float))
    A = float(found.A)
    z, res = newton_polish(found.z, K, params.as_vector(), [A, Omega, slip.A_y, slip.B_y])
    return sol.return_status, sol.iterations, A, z, res


def _tracking_errors(lc: LimitCycle, peak: SpeedPeak, v_ref: float) -> dict:
    """The accuracy estimate of speed tracking: bounds of the relative error of the mean
    speed the returned amplitude reaches (``speed_error``: the balance's own estimate at
    it) and of the amplitude (``amplitude_error``).

    The true mean speed at amplitude ``A`` lies within ``eps v`` of the balance's (``eps``
    the cycle's estimate), so the true amplitude for ``v_ref`` lies between the balance's
    amplitudes for ``v_ref (1 - eps)`` and ``v_ref (1 + eps)`` (the branch rises
    monotonically to the peak); ``eps`` is the larger of the estimates at ``A`` and at the
    upper end. When ``v_ref (1 + eps)`` reaches the peak speed the true target may lie at
    the peak or beyond reach: ``inf``.
    """
    P, slip, K, Omega = lc.params, lc.slip, lc.harmonics, lc.Omega
    A = lc.A
    assert P is not None and A is not None  # a tracked cycle has both
    eps = lc.error_estimate()
    out = {"speed_error": eps, "amplitude_error": math.inf}
    for _ in range(2):  # the estimate at the upper end may be the larger
        if not (math.isfinite(eps) and v_ref * (1 + eps) < peak.speed):
            return {**out, "error_estimate": math.inf}
        try:
            _, _, A_hi, z_hi, _ = _track(P, Omega, slip, K, peak, v_ref * (1 + eps))
        except ConvergenceError:
            return {**out, "error_estimate": math.inf}
        hi = LimitCycle(z_hi, K, CosineTorque(A=A_hi, Omega=Omega), slip, P)
        eps_hi = hi.error_estimate()
        if not eps_hi > eps:
            break
        eps = eps_hi
    A_lo = 0.0
    if v_ref * (1 - eps) > MIN_SPEED_FRACTION * peak.speed:
        try:
            A_lo = _track(P, Omega, slip, K, peak, v_ref * (1 - eps))[2]
        except ConvergenceError:
            A_lo = 0.0
    amp = max(A_hi - A, A - A_lo) / A
    return {
        "speed_error": out["speed_error"],
        "amplitude_error": amp,
        "error_estimate": max(out["speed_error"], amp),
    }


def _reachable(params, Omega, slip, K, peak: SpeedPeak) -> tuple[float, float]:
    """The mean speeds of the first branch: from that of the unforced sleigh (``A = 0``,
    nonzero under slip, may be negative) to the peak, ordered low to high."""
    try:
        v0 = harmonic_balance(
            params, CosineTorque(A=0.0, Omega=Omega), slip=slip, harmonics=K, accuracy="ignore"
        ).mean_speed
    except ConvergenceError:
        v0 = 0.0
    return (min(v0, peak.speed), max(v0, peak.speed))
