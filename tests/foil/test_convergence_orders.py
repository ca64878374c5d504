"""Observed orders of convergence of the unsteady panel method in time step and panel count.

Case: small-amplitude heave of a NACA 0006 (``h = 0.05 c sin(w t)``, k = 1) from an impulsive
start; the quantities are the complex first-harmonic amplitude of the lift coefficient and the
mean thrust coefficient over the third cycle. Each is computed at four resolutions halving
``h`` (the time step at 80 panels; the panel size at 80 steps per period) and the observed order
is the slope of ``log |Q_h - Q_{h/2}|`` against ``log h`` fitted over the three successive
differences (Richardson's estimate: for ``Q_h = Q + C h^p`` the differences fall like ``h^p``,
with no need for the exact ``Q``; the error held fixed by the other resolution cancels).

Expected: first order in the time step (the backward difference of ``d phi/dt`` and the
explicit Euler convection are first order, as is the shedding of the wake panel's circulation
at its midpoint). In the panel count the order is between one and two (the integrated surface
potential and the midpoint rule are second order, the trailing-edge region, where the Kutta
condition acts on the two TE panels only, first order); the lift is still pre-asymptotic at
40-320 panels (successive pairwise orders 0.59 and 0.86), the thrust near 1.5.

Measured: time step cl 0.97, ct 1.22; panels cl 0.72, ct 1.47. Bands: [0.8, 1.25] and
[0.8, 1.6] (time step), [0.5, 1.2] and [1.1, 1.9] (panels).
"""

from __future__ import annotations

import numpy as np
import pytest

from swimopt.foil import Plunge, naca4, simulate_prescribed

K = 1.0
OMEGA = 2 * K  # k = omega c / (2 U), c = U = 1
PERIOD = 2 * np.pi / OMEGA


def harmonic(t, y, omega):
    A = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return c[1] - 1j * c[2]


def quantities(n_panels: int, steps_per_period: int) -> tuple[complex, float]:
    foil = naca4("0006", n_panels=n_panels)
    motion = Plunge(amplitude=0.05, frequency=1 / PERIOD)
    run = simulate_prescribed(foil, motion, 3 * PERIOD, PERIOD / steps_per_period)
    m = run.t > 2 * PERIOD
    return harmonic(run.t[m], run.cl[m], OMEGA), -float(np.mean(run.cd[m]))


def observed_order(values) -> float:
    """Slope of ``log |Q_h - Q_{h/2}|`` against ``log h`` for values at ``h, h/2, h/4, ...``."""
    d = np.abs(np.diff(np.asarray(values)))
    log_h = np.log(2.0 ** -np.arange(d.size))
    return float(np.polyfit(log_h, np.log(d), 1)[0])


def test_observed_order_helper():
    """The estimator recovers the order of a synthetic ``Q + C h^p`` (with a complex C)."""
    h = 2.0 ** -np.arange(4)
    for p in (1.0, 1.5, 2.0):
        assert observed_order(3.0 + (0.4 - 0.2j) * h**p) == pytest.approx(p, abs=1e-12)


@pytest.mark.slow
def test_order_in_time_step():
    res = [quantities(80, m) for m in (20, 40, 80, 160)]
    p_cl = observed_order([r[0] for r in res])
    p_ct = observed_order([r[1] for r in res])
    assert 0.8 <= p_cl <= 1.25, p_cl
    assert 0.8 <= p_ct <= 1.6, p_ct


@pytest.mark.slow
def test_order_in_panel_count():
    res = [quantities(n, 80) for n in (40, 80, 160, 320)]
    p_cl = observed_order([r[0] for r in res])
    p_ct = observed_order([r[1] for r in res])
    assert 0.5 <= p_cl <= 1.2, p_cl
    assert 1.1 <= p_ct <= 1.9, p_ct
