"""How accurate is harmonic balance? The distance of the K-harmonic limit cycle to the
collocation orbit.

The collocation orbit is compared at its mesh points, where it is superconvergent
(order ``2d`` for Legendre, ``2d - 1`` for Radau), so the distance measures the
truncation error of the harmonic ansatz (13)-(14) rather than the interpolation
error of the collocation polynomial between mesh points.
"""

from __future__ import annotations

import numpy as np

from .._validation import check_int
from ..errors import InvalidParameterError
from ..sleigh.params import require
from .collocation import PeriodicOrbit
from .harmonic_balance import harmonic_balance
from .limit_cycle import LimitCycle

__all__ = ["hb_accuracy", "orbit_distance"]


def orbit_distance(orbit: PeriodicOrbit, limit_cycle: LimitCycle) -> float:
    """Max over the mesh points of ``max(|du_x|, |domega|)`` between the two orbits."""
    require("orbit", orbit, PeriodicOrbit)
    require("limit_cycle", limit_cycle, LimitCycle)
    if abs(orbit.Omega - limit_cycle.Omega) > 1e-12 * orbit.Omega:
        raise InvalidParameterError(
            "limit_cycle", limit_cycle.Omega, f"a limit cycle at the orbit's Omega={orbit.Omega}"
        )
    t = orbit.mesh_times[:-1]
    du = np.abs(limit_cycle.u_x(t) - orbit.mesh_states[:-1, 0])
    dw = np.abs(limit_cycle.omega(t) - orbit.mesh_states[:-1, 1])
    return float(max(du.max(), dw.max()))


def hb_accuracy(
    orbit: PeriodicOrbit, *, harmonics: tuple[int, ...] = (1, 5), guess: LimitCycle | None = None
) -> dict[int, dict[str, float]]:
    """The error of ``K``-harmonic balance against the collocation orbit, for each ``K``.

    Parameters
    ----------
    orbit
        The reference periodic orbit.
    harmonics
        The numbers of harmonics ``K`` to test, each in [1, 40].
    guess
        A starting limit cycle for the balance (e.g. from a neighbouring grid point).

    Returns
    -------
    dict
        ``{K: {"orbit_error", "u_c_error", "mean_speed_error", "limit_cycle"}}`` with
        the max distance over the mesh (:func:`orbit_distance`), the errors of the
        mean ``u_x`` and of the mean speed (18), and the balance's LimitCycle.
    """
    require("orbit", orbit, PeriodicOrbit)
    if not isinstance(harmonics, tuple | list) or not harmonics:
        raise InvalidParameterError("harmonics", harmonics, "a non-empty tuple of integers")
    out: dict[int, dict] = {}
    for K in harmonics:
        K = check_int("harmonics", K, low=1, high=40)
        lc = harmonic_balance(orbit.params, orbit.torque, slip=orbit.slip, harmonics=K, guess=guess)
        guess = lc
        out[K] = {
            "orbit_error": orbit_distance(orbit, lc),
            "u_c_error": abs(lc.u_c - orbit.u_c),
            "mean_speed_error": abs(lc.mean_speed - orbit.mean_speed),
            "limit_cycle": lc,
        }
    return out
