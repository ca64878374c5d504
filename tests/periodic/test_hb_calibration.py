"""Issue 19: the harmonic balance's accuracy estimate bounds the relative error of what it
reports (mean speed (18), u_c, the first harmonics of u_x and omega), calibrated against
an independent scipy reference: DOP853 shooting to the periodic steady state,
``tests/data/hb_reference`` (its script and README beside it)."""

from __future__ import annotations

import csv
import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest

from swimopt.errors import AccuracyError, AccuracyWarning, ConvergenceError
from swimopt.periodic import harmonic_balance, harmonic_balance_grid
from swimopt.periodic.harmonic_balance import HB_MAX_ERROR
from swimopt.sleigh import CosineTorque, SleighParams, Slip

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
DATA = Path(__file__).resolve().parents[1] / "data" / "hb_reference"
#: the reference's own precision: its mean speed at A = 0.01, Omega = 10 (multiplier
#: 1 - 8e-8, a mean speed of 2.5e-7) is good to 4e-6 relative
REF_PRECISION = 1e-5


def _reference_module():
    spec = importlib.util.spec_from_file_location("make_reference", DATA / "make_reference.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _rows() -> list[dict]:
    with (DATA / "reference.csv").open() as fh:
        rows = [
            {k: (v == "True" if k == "ok" else float(v)) for k, v in r.items()}
            for r in csv.DictReader(fh)
        ]
    assert len(rows) == 162 and all(r["ok"] for r in rows)
    return rows


def _true_error(q: np.ndarray, r: dict) -> float:
    """The largest relative error of ``(u_c, A_x + i B_x, A_w + i B_w, mean speed)``."""
    t = np.array([r["u_c"], r["A_x"] + 1j * r["B_x"], r["A_w"] + 1j * r["B_w"], r["mean_speed"]])
    return float(np.max(np.abs(q - t) / np.abs(t)))


def _grid_errors(K: int):
    """(true error, estimate) of every converged grid point, both slips."""
    rows = _rows()
    out = []
    for slip in ((0.0, 0.0), (0.03, 0.03)):
        rs = [r for r in rows if (r["A_y"], r["B_y"]) == slip]
        A, W = sorted({r["A"] for r in rs}), sorted({r["Omega"] for r in rs})
        ds = harmonic_balance_grid(
            P, A, W, slip=Slip(A_y=slip[0], B_y=slip[1]), harmonics=K, accuracy="ignore"
        )
        for r in rs:
            i, j = A.index(r["A"]), W.index(r["Omega"])
            if not ds.converged.values[i, j]:
                continue  # no answer is reported there (converged = False)
            z = ds.coefficients.values[i, j]
            n1 = 2 * K + 1
            q = np.array(
                [z[0], z[1] + 1j * z[2], z[n1] + 1j * z[n1 + 1], ds.mean_speed.values[i, j]]
            )
            out.append((_true_error(q, r), float(ds.error_estimate.values[i, j])))
    return np.array(out)


@pytest.mark.parametrize("K", [1, 2, 3])
def test_no_inaccurate_point_goes_unflagged_on_the_calibration_grid(K):
    """Over the 9 x 9 log grid A in [0.01, 50] x Omega in [0.01, 100], with and without
    slip (162 points): every point whose true error exceeds the tolerance (0.05) is
    flagged, and the estimate bounds the true error at every point (to the reference's
    precision). Measured: K = 1, all 162 points converged, 87 truly above the
    tolerance, all flagged; 1 false alarm (A = 0.24, Omega = 0.32, slip: true error
    0.048, estimate 0.050) among the 75 accurate points, a false-alarm rate of 1.3 %.
    K = 2: 73 above, 0 of 89 false alarms; K = 3: 65 above, 1 of 97 (1.0 %)."""
    e = _grid_errors(K)
    true, est = e[:, 0], e[:, 1]
    flagged = ~(est <= HB_MAX_ERROR)
    assert len(e) >= 150
    unflagged_bad = (true > HB_MAX_ERROR) & ~flagged
    assert not unflagged_bad.any(), e[unflagged_bad]
    assert np.all(~np.isfinite(est) | (est >= true - REF_PRECISION)), e[est < true - REF_PRECISION]
    false_alarms = int((flagged & (true <= HB_MAX_ERROR)).sum())
    accurate = int((true <= HB_MAX_ERROR).sum())
    assert accurate >= 40  # the grid tests both sides of the tolerance
    assert false_alarms <= 1, (false_alarms, accurate)


def test_the_issue_probes_are_flagged_and_bounded():
    """The three one-term balances of issue 19 that passed the old estimate (ODE residual
    0.27, 0.95, 0.60 < 1.5): now flagged, each estimate above its true error."""
    ref = _reference_module()
    for A, W in [(20.0, 1.0), (1.0, 0.1), (5.0, 0.3)]:
        r = ref.steady_state(A, W, 0.0, 0.0)
        with pytest.raises(AccuracyError):
            harmonic_balance(P, CosineTorque(A=A, Omega=W), accuracy="raise")
        with pytest.warns(AccuracyWarning):
            lc = harmonic_balance(P, CosineTorque(A=A, Omega=W))
        q = np.array([lc.u_c, lc.A_x + 1j * lc.B_x, lc.A_w + 1j * lc.B_w, lc.mean_speed])
        true = _true_error(q, r)
        assert true > 0.3  # mean speeds -0.752, 0.0333, -0.222 against -0.493, 0.0054, -0.132
        assert lc.accuracy >= true


def test_an_accurate_balance_passes_and_its_estimate_is_tight():
    ref = _reference_module()
    r = ref.steady_state(1.0, 2.0, 0.0, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lc = harmonic_balance(P, CosineTorque(A=1.0, Omega=2.0), accuracy="raise")
    q = np.array([lc.u_c, lc.A_x + 1j * lc.B_x, lc.A_w + 1j * lc.B_w, lc.mean_speed])
    true = _true_error(q, r)
    assert true <= lc.accuracy <= max(3 * true, 1e-3)
    # the grid's estimate is the single balance's (one implementation, batched)
    ds = harmonic_balance_grid(P, [1.0], [2.0])
    assert float(ds.error_estimate[0, 0]) == pytest.approx(lc.accuracy, rel=1e-6)


def test_a_turning_steady_state_is_flagged():
    """With slip at a small forcing the symmetric cycle has u_c < 0 and is unstable: the
    sleigh settles on a turning orbit (mean omega 0.014 in the reference), which the
    ansatz cannot hold. Both the one-term and a 3-term balance agree with each other
    there (to 1e-6), so only the stability check can tell."""
    r = next(x for x in _rows() if (x["A"], x["Omega"], x["A_y"]) == (0.01, 1.0, 0.03))
    assert abs(r["w_mean"]) > 1e-2
    with pytest.raises(AccuracyError):
        harmonic_balance(
            P, CosineTorque(A=0.01, Omega=1.0), slip=Slip(A_y=0.03, B_y=0.03), accuracy="raise"
        )


@pytest.mark.slow
def test_random_points_off_the_calibration_grid():
    """24 seeded log-uniform points in A in [0.01, 50] x Omega in [0.01, 100], half with
    slip, off the cached grid, against live scipy shooting: no inaccurate one-term point
    goes unflagged, and every finite estimate bounds the true error."""
    ref = _reference_module()
    rng = np.random.default_rng(19)
    A = 10 ** rng.uniform(-2, np.log10(50), 24)
    W = 10 ** rng.uniform(-2, 2, 24)
    for k, (a, w) in enumerate(zip(A, W, strict=True)):
        slip = (0.03, 0.03) if k % 2 else (0.0, 0.0)
        try:
            lc = harmonic_balance(
                P, CosineTorque(A=a, Omega=w), slip=Slip(A_y=slip[0], B_y=slip[1]),
                accuracy="ignore",
            )  # fmt: skip
        except ConvergenceError:  # a named failure: no answer to check
            continue
        r = ref.steady_state(float(a), float(w), *slip)
        q = np.array([lc.u_c, lc.A_x + 1j * lc.B_x, lc.A_w + 1j * lc.B_w, lc.mean_speed])
        true = _true_error(q, r)
        assert not (true > HB_MAX_ERROR and lc.accuracy <= HB_MAX_ERROR), (a, w, slip, true)
        assert not np.isfinite(lc.accuracy) or lc.accuracy >= true - REF_PRECISION, (a, w)


@pytest.mark.slow
def test_the_largest_balance_has_a_finite_estimate():
    # K = 40 has no larger reference: the margin of its own residual stands in for one
    # (slow: building the K = 40 IPOPT solver takes about two minutes)
    ref = _reference_module()
    r = ref.steady_state(1.0, 1.0, 0.0, 0.0)
    lc = harmonic_balance(P, CosineTorque(A=1.0, Omega=1.0), harmonics=40, accuracy="raise")
    q = np.array([lc.u_c, lc.A_x + 1j * lc.B_x, lc.A_w + 1j * lc.B_w, lc.mean_speed])
    assert _true_error(q, r) <= 1e-8 and lc.accuracy < 1e-6
