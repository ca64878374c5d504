"""Issue 11, the accuracy contract of the remaining approximating results: collocation
orbits, stability maps, HB grids, fitted limit cycles and surrogates each carry an
accuracy estimate, checked here against independent references (a long direct
simulation, the sleigh a cycle came from, a second implementation), and a result worse
than its tolerance raises, warns or passes as the ``accuracy`` keyword says."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from swimopt.errors import AccuracyError, AccuracyWarning, InvalidParameterError
from swimopt.identify import fit_limit_cycle, identify_surrogate
from swimopt.periodic import harmonic_balance, harmonic_balance_grid, periodic_orbit
from swimopt.periodic.stability_map import stability_map
from swimopt.sleigh import CosineTorque, SleighParams, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
MAP_CORNER = CosineTorque(A=5.0, Omega=0.2)  # the paper's Fig. 2 map corner


@pytest.fixture(scope="module")
def reference_cycle():
    """The true periodic orbit at MAP_CORNER: the last period of a long CVODES run."""
    T = MAP_CORNER.period
    tr = simulate(P, MAP_CORNER, 80 * T, rtol=1e-11, atol=1e-12, points_per_period=400)
    keep = tr.t >= 79 * T - 1e-9
    return tr.t[keep] - 79 * T, tr.u_x[keep], tr.omega[keep]


def _true_error(orbit, ref) -> float:
    t, u, w = ref
    tm = orbit.mesh_times[:-1]
    du = np.interp(tm, t, u) - orbit.mesh_states[:-1, 0]
    dw = np.interp(tm, t, w) - orbit.mesh_states[:-1, 1]
    return float(max(np.abs(du).max() / np.abs(u).max(), np.abs(dw).max() / np.abs(w).max()))


# ------------------------------------------------------------------ collocation
def test_collocation_accuracy_estimate_tracks_the_true_error(reference_cycle):
    coarse = periodic_orbit(P, MAP_CORNER, intervals=6, degree=1, accuracy="ignore")
    fine = periodic_orbit(P, MAP_CORNER, accuracy="raise")  # the default mesh passes
    # the estimate separates what the long simulation separates
    assert coarse.accuracy > 1e-2 and _true_error(coarse, reference_cycle) > 0.02
    assert fine.accuracy < 1e-2 and _true_error(fine, reference_cycle) < 1e-4
    assert fine.stats["relative_defect"] == fine.accuracy


def test_collocation_contract_raise_warn_ignore():
    kw = {"intervals": 6, "degree": 1}
    with pytest.raises(AccuracyError, match="collocation orbit") as info:
        periodic_orbit(P, MAP_CORNER, accuracy="raise", **kw)
    assert info.value.tolerance == 1e-2 and info.value.estimate > 1e-2
    with pytest.warns(AccuracyWarning, match="more intervals"):
        periodic_orbit(P, MAP_CORNER, **kw)  # default: warn
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        periodic_orbit(P, MAP_CORNER, accuracy="ignore", **kw)
        periodic_orbit(P, MAP_CORNER, max_defect=10.0, **kw)  # a looser tolerance
    with pytest.raises(InvalidParameterError, match="max_defect"):
        periodic_orbit(P, MAP_CORNER, max_defect=-1.0)
    with pytest.raises(InvalidParameterError, match="accuracy"):
        periodic_orbit(P, MAP_CORNER, accuracy=True)


def test_stability_map_applies_the_contract_once_over_its_points():
    args = (P, [1.0, 5.0], [0.2])
    with pytest.warns(AccuracyWarning, match=r"stability map \(\d of 2 converged"):
        coarse = stability_map(*args, intervals=6, degree=1, progress=False)
    assert coarse.accuracy > 1e-2
    assert coarse.summary()["max_relative_defect"] == coarse.accuracy
    assert coarse.dataset["relative_defect"].shape == (1, 1, 2)
    with pytest.raises(AccuracyError):
        stability_map(*args, intervals=6, degree=1, progress=False, accuracy="raise")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fine = stability_map(*args, progress=False, accuracy="raise")
    assert fine.accuracy < 1e-2


# ------------------------------------------------------------------ HB grid
def test_hb_grid_carries_each_points_error_estimate():
    A, W = np.array([1.0, 3.0]), np.array([1e-3, 2.0])
    with pytest.warns(AccuracyWarning, match=r"grid \(K=1: 2 of 4 converged"):
        ds = harmonic_balance_grid(P, A, W)
    for i, a in enumerate(A):
        for j, w in enumerate(W):
            # the single balance's own estimate (the same estimator, not batched)
            lc = harmonic_balance(P, CosineTorque(A=a, Omega=w), accuracy="ignore")
            assert ds["error_estimate"].values[i, j] == pytest.approx(lc.accuracy, rel=1e-6)
            assert ds["ode_residual"].values[i, j] == pytest.approx(lc.ode_residual(), rel=1e-9)
    # Omega = 1e-3 is where the one-term balance is 15% off the true mean of u_x; at
    # Omega = 2 a long direct simulation agrees with it to better than 1%
    assert ds["accurate"].values.tolist() == [[False, True], [False, True]]
    T = 2 * np.pi / 2.0
    tr = simulate(P, CosineTorque(A=3.0, Omega=2.0), 60 * T, rtol=1e-10, atol=1e-12)
    t = np.linspace(59 * T, 60 * T, 2001)[:-1]
    u_mean = float(np.mean(np.interp(t, tr.t, tr.u_x)))
    true = abs(float(ds.u_c.values[1, 1]) - u_mean) / u_mean
    assert true <= float(ds.error_estimate.values[1, 1]) <= 0.05
    with pytest.raises(AccuracyError):
        harmonic_balance_grid(P, A, W, accuracy="raise")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        harmonic_balance_grid(P, A, W[1:], accuracy="raise")


# ------------------------------------------------------------------ fits
ROBOT = SleighParams(m=2.0, b=0.08, c=8.0, I=0.03)
TORQUE = CosineTorque(A=0.67, Omega=2 * np.pi)


@pytest.fixture(scope="module")
def record():
    tr = simulate(ROBOT, TORQUE, 30.0, points_per_period=60)
    return tr


def test_fit_accuracy_and_a_wrong_Omega(record):
    tr = record
    good = fit_limit_cycle(tr.t, tr.u_x, tr.omega, TORQUE.Omega, accuracy="raise")
    # independent reference: the record's own mean over its last whole period
    last = tr.t >= tr.t[-1] - TORQUE.period + 1e-9
    assert good.u_c == pytest.approx(np.mean(tr.u_x[last]), rel=1e-3)
    assert good.accuracy < 0.05
    with pytest.raises(AccuracyError, match="limit-cycle fit"):
        fit_limit_cycle(tr.t, tr.u_x, tr.omega, 2 * TORQUE.Omega, drift_tol=None, accuracy="raise")
    with pytest.warns(AccuracyWarning, match="the right Omega"):
        bad = fit_limit_cycle(tr.t, tr.u_x, tr.omega, 2 * TORQUE.Omega, drift_tol=None)
    assert bad.accuracy > 0.5


def test_surrogate_accuracy_recovers_the_sleigh_and_flags_a_wrong_torque():
    lc = harmonic_balance(ROBOT, TORQUE)
    fit = identify_surrogate(lc, accuracy="raise")
    # independent reference: the sleigh the cycle was balanced for
    assert fit.accuracy < 1e-8
    for name in ("m", "c", "alpha"):
        assert getattr(fit, name) == pytest.approx(getattr(ROBOT, name), rel=1e-6)
    wrong = CosineTorque(A=-TORQUE.A, Omega=TORQUE.Omega)  # the mirrored forcing
    with pytest.raises(AccuracyError, match="surrogate identification"):
        identify_surrogate(lc, wrong, accuracy="raise")
    with pytest.warns(AccuracyWarning):
        fit = identify_surrogate(lc, wrong)
    assert fit.accuracy > 0.5


def test_hb_map_run_reports_its_accuracy(tmp_path):
    import xarray as xr

    from swimopt.app.problems import load_problem
    from swimopt.app.run import run_problem

    # the one-term Fig. 2 map is not within 5 % everywhere (the shipped file uses 7 terms
    # for that): at its corner A = 5, Omega = 0.2 the true mean of u_x is far from it
    # (tests/reliability/test_silently_wrong.py); the run says so (in its summary), and
    # flags the points
    problem = load_problem("hb_map_fig2")
    one_term = dataclasses.replace(problem.settings, harmonics=1)
    problem = dataclasses.replace(problem, settings=one_term)
    out = run_problem(problem, tmp_path, quick=True, progress=False)
    s = out.summary
    assert 0 < s["inaccurate_points"] < s["points"]
    assert any("harmonic balance grid" in w for w in s["accuracy_warnings"])
    with xr.open_dataset(tmp_path / "hb_map.nc") as ds:
        # a flagged point's estimate is that of its own balance
        est = ds.error_estimate.values
        i, j = np.unravel_index(int(np.argmax(np.where(np.isfinite(est), est, -1))), est.shape)
        torque = CosineTorque(A=float(ds.A[i]), Omega=float(ds.Omega[j]))
        assert not bool(ds.accurate[i, j])
    lc = harmonic_balance(P, torque, accuracy="ignore")
    assert float(est[i, j]) == pytest.approx(lc.accuracy, rel=1e-6)
    # the summary's maximum is at least the grid's own value there (the single balance's
    # estimate agrees with it to round-off, above, in either direction)
    assert s["error_tolerance"] == 0.05 and s["max_error_estimate"] >= float(est[i, j])
