"""The unsteady pitching moment against Theodorsen (1935), amplitude and phase.

Theodorsen's nose-up moment per unit span about the axis ``x = a b`` (``a`` in half chords ``b``
from mid-chord; pitch ``alpha`` nose up, plunge ``h`` down positive, flow speed ``U``):

    M = pi rho b^2 (b a h'' - U b (1/2 - a) alpha' - b^2 (1/8 + a^2) alpha'')
        + 2 pi rho U b^2 (a + 1/2) C(k) (h' + U alpha + b (1/2 - a) alpha'),

written here from the textbook (Bisplinghoff, Ashley & Halfman, eq. 5-311), independently of
``swimopt.foil.theory``, which has only the lift. The axis is the mid-chord (``a = 0``), where
the circulatory part (through ``C(k)``) and the apparent-mass part both enter.

Tolerance: amplitude within 5%, phase within 4 degrees, at k = 0.5 and 1, for a NACA 0006 (160
panels, 80 steps per period, fitted over cycle 3). Thin-airfoil theory is the zero-thickness
limit of the panel model: the 6% thickness changes the loads by a few percent (the lift slope
grows with thickness), and the first-order backward difference of d(phi)/dt adds a phase lag of
a few degrees at 80 steps per period (in heave 3.5 degrees on the lift, see the PanelSolver
docstring); the heave test of test_unsteady.py allows 5% and 5 degrees on the lift for the same
reasons.
Measured: pitch -1.0% / +1.0 deg (k = 0.5), -3.4% / +1.7 deg (k = 1); plunge -0.1% / +1.0 deg,
0.0% / +2.8 deg.
"""

from __future__ import annotations

import numpy as np
import pytest

from swimopt.foil import Pitch, Plunge, naca4, simulate_prescribed
from swimopt.foil.theory import theodorsen


def harmonic(t, y, omega):
    """Least-squares ``y = c0 + Re(C e^{i omega t})``: returns ``C``."""
    A = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return c[1] - 1j * c[2]


def theodorsen_cm(k, a, alpha_hat, h_down_over_b):
    """Complex amplitude of ``cm = M / (1/2 rho U^2 c^2)`` for complex amplitudes of ``alpha``
    (rad) and of ``h/b`` (down positive), time factor ``e^{i omega t}``."""
    C = complex(theodorsen(k))
    s = 1j * k  # d/dt in units of U/b
    h = h_down_over_b
    noncirc = a * s**2 * h - (0.5 - a) * s * alpha_hat - (1 / 8 + a * a) * s**2 * alpha_hat
    circ = 2 * (a + 0.5) * C * (s * h + alpha_hat + (0.5 - a) * s * alpha_hat)
    return np.pi * (noncirc + circ) / 2  # M/(rho U^2 b^2) over 2 (c = 2 b)


@pytest.mark.parametrize("k", [0.5, 1.0])
@pytest.mark.parametrize("kind", ["pitch", "plunge"])
def test_moment_theodorsen(kind, k):
    foil = naca4("0006", n_panels=160)  # chord 1, b = 1/2, mid-chord at x = 0.5
    omega = 2 * k  # k = omega b / U, U = 1
    period = 2 * np.pi / omega
    if kind == "pitch":
        amp = 0.02  # alpha = amp sin(w t) = Re(-i amp e^{iwt}), nose up
        motion = Pitch(amplitude=amp, frequency=1 / period, pivot=0.5)
        ref = theodorsen_cm(k, 0.0, -1j * amp, 0.0)
    else:
        amp = 0.05  # h (up) = amp sin(w t); down positive: Re(+i amp e^{iwt})
        motion = Plunge(amplitude=amp, frequency=1 / period)
        ref = theodorsen_cm(k, 0.0, 0.0, 1j * amp / 0.5)
    run = simulate_prescribed(foil, motion, 3 * period, period / 80, moment_reference=0.5)
    m = run.t > 2 * period
    got = harmonic(run.t[m], run.cm[m], omega)
    assert abs(got) == pytest.approx(abs(ref), rel=0.05)
    assert abs(np.degrees(np.angle(got / ref))) < 4.0
