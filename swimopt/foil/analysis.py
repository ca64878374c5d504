"""Analysis of a free-swimming foil run: the harmonics of its limit cycle and the features
of the figure-8 (paper, Sect. 4, Fig. 12b): omega at Omega with zero mean, u_x at 2 Omega
about a nonzero mean, period-to-period repeatability."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["figure_eight_checks", "spectrum"]


def spectrum(run, periods: int = 1) -> dict[str, np.ndarray]:
    """Amplitudes of the harmonics ``k Omega`` (k = 0..6) of ``u_x`` and ``omega`` over the
    last ``periods`` whole periods (trapezoidal = exact for periodic samples)."""
    N = run.steps_per_period
    n = run.n_periods * N
    sl = slice(n - periods * N, n)
    ph = run.Omega * run.t[sl]
    out = {}
    for name in ("u_x", "omega"):
        v = getattr(run, name)[sl]
        amps = [abs(float(np.mean(v)))]
        for k in range(1, 7):
            amps.append(
                float(np.hypot(2 * np.mean(v * np.sin(k * ph)), 2 * np.mean(v * np.cos(k * ph))))
            )
        out[name] = np.array(amps)
    return out


def figure_eight_checks(run, periods: int = 1) -> dict:
    """The acceptance features of the limit cycle: omega at Omega with zero mean, u_x at
    2 Omega about a nonzero mean, period-to-period repeatability."""
    sp = spectrum(run, periods)
    ax, aw = sp["u_x"], sp["omega"]
    return {
        "omega_dominant_harmonic": int(np.argmax(aw[1:]) + 1),
        "u_x_dominant_harmonic": int(np.argmax(ax[1:]) + 1),
        "omega_mean_over_amplitude": float(aw[0] / aw[1]),
        "u_x_mean_m_s": float(ax[0]),
        "u_x_mean_bl_per_s": float(ax[0] / run.chord),
        "u_x_2Omega_amplitude_bl_per_s": float(ax[2] / run.chord),
        "omega_Omega_amplitude_deg_s": math.degrees(float(aw[1])),
        "orbit_repeatability": run.orbit_repeatability(),
        "orbit_repeatability_range": run.orbit_repeatability(relative_to="range"),
    }
