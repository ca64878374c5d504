"""The digitized U2DIIF results (Teng 1987) for pitch, plunge and a pitch ramp.

Both codes are Basu-Hancock panel methods. The resolution here is close to, but not the same
as, that of the public ubem2d validation that digitized the data (its scripts
``validation/u2diif_*/*.py``, run with ``res = 50`` steps at the fastest time scale, the shorter
of the period and ``c/U``):

* pitch, k = 10: the 51-point von Mises file as given and 50 steps per period, as in ubem2d
  (the period, 0.31 c/U, is its fastest scale);
* plunge, k = 2.15: NACA 0015 with 100 panels and 50 steps per period. ubem2d takes 74 steps
  per period (50 per ``c/U``, which is shorter than the period, 1.46 c/U) and spaces the nodes by
  a half-cosine ``x = 1 - cos t``, ``t`` in ``[0, pi/2]`` (dense at the LE only), where
  ``naca4`` here uses the full cosine (dense at both LE and TE);
* ramp: 50 steps per ``c/U`` (ubem2d: 501 steps over 6 c/U, about 84 per ``c/U``).

Both ubem2d and the runs here shed point vortices (ubem2d with a 1e-6 core, here a Gaussian core
of 2% of the chord), but ubem2d starts from the steady (Hess-Smith) solution at the initial
attitude, with the bound circulation already set up, where the runs here start impulsively from
rest (the starting vortex is shed in the first steps); the data cover cycles 2-4, after the
start-up transient. At this resolution the lift is within 5% RMS of the data range; the
remaining difference is mostly a phase lag of the U2DIIF curves of about 6 degrees (the
converged panel solution is closer to Theodorsen's phase; see the validation report of
``studies/foil_validation.py``).
"""

from __future__ import annotations

import numpy as np

from swimopt.foil import (
    Pitch,
    PitchRamp,
    Plunge,
    load_foil,
    naca4,
    simulate_prescribed,
    solve_steady,
)


def rms_of_range(t_sim, y_sim, ref):
    y = np.interp(ref[:, 0], t_sim, y_sim)
    return np.sqrt(np.mean((y - ref[:, 1]) ** 2)) / np.ptp(ref[:, 1])


def test_u2diif_pitch(validation):
    """Pitch about the LE at k = 10 from an impulsive start, the von Mises file as given and 50
    steps per period (ubem2d's validation: the same file and steps, a steady start)."""
    foil = load_foil(validation / "u2diif_pitch" / "von_mises.txt")
    omega = 2 * 10.0  # k = omega c/(2U) = 10, c = U = 1
    period = 2 * np.pi / omega
    motion = Pitch(amplitude=0.01, frequency=1 / period, pivot=0.0)
    run = simulate_prescribed(foil, motion, 4.1 * period, period / 50)
    ref = np.loadtxt(validation / "u2diif_pitch" / "u2diif_CL.txt")
    assert ref[:, 0].min() > 1.95 and ref[:, 0].max() <= run.t[-1] / period  # cycles 2-4
    assert rms_of_range(run.t / period, run.cl, ref) < 0.05
    # moment about the LE (nose up positive) and drag: same conventions, looser (not acceptance)
    cm = np.loadtxt(validation / "u2diif_pitch" / "u2diif_CM.txt")
    assert rms_of_range(run.t / period, run.cm, cm) < 0.06
    cd = np.loadtxt(validation / "u2diif_pitch" / "u2diif_100CD.txt")
    assert rms_of_range(run.t / period, 100 * run.cd, cd) < 0.08


def test_u2diif_plunge(validation):
    """Plunge at k = 2.15 from an impulsive start, 50 steps per period and full-cosine spacing
    (ubem2d's validation: 74 steps per period, half-cosine spacing, a steady start)."""
    foil = naca4("0015", n_panels=100)
    omega = 2 * 2.15
    period = 2 * np.pi / omega
    motion = Plunge(amplitude=-0.018, frequency=1 / period)
    run = simulate_prescribed(foil, motion, 4.1 * period, period / 50)
    ref = np.loadtxt(validation / "u2diif_plunge" / "u2diif_CL.txt")
    assert rms_of_range(run.t / period, run.cl, ref) < 0.05
    cm = np.loadtxt(validation / "u2diif_plunge" / "u2diif_CM.txt")
    assert rms_of_range(run.t / period, run.cm, cm) < 0.06
    cd = np.loadtxt(validation / "u2diif_plunge" / "u2diif_50CD.txt")
    assert rms_of_range(run.t / period, 50 * run.cd, cd) < 0.08


def test_u2diif_ramp(validation):
    foil = load_foil(validation / "u2diif_ramp" / "von_mises.txt")
    ref = np.loadtxt(validation / "u2diif_ramp" / "u2diif_CL.txt")
    steady = solve_steady(foil, alpha=0.1)
    motion = PitchRamp(delta_alpha=0.1, ramp_time=1.5, pivot=0.5)
    run = simulate_prescribed(foil, motion, 6.5, 0.02)
    assert run.t[-1] >= ref[-1, 0]
    assert rms_of_range(run.t, run.cl / steady.cl, ref) < 0.05
