"""One surrogate across gaits: recovery of a known sleigh from several of its own limit
cycles (closed form: the balance equations hold exactly at the truth), the leave-one-out
check on that truth, the second solver, and input validation."""

import numpy as np
import pytest

from swimopt.errors import InvalidParameterError
from swimopt.identify.multi_gait import (
    LeaveOneOut,
    MultiGaitFit,
    identify_multi_gait,
    leave_one_out,
)
from swimopt.periodic import harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip

TRUTH = SleighParams(m=1.3, b=0.8, c=0.6, I=0.7)
SLIP = Slip(A_y=0.03, B_y=-0.02)
GAITS = [(0.6, 0.8), (1.2, 0.8), (0.9, 1.0), (0.6, 1.2), (1.2, 1.2)]


@pytest.fixture(scope="module")
def cycles():
    return [
        harmonic_balance(TRUTH, CosineTorque(A=A, Omega=W), slip=SLIP, harmonics=2)
        for A, W in GAITS
    ]


def test_recovers_the_truth_from_its_own_limit_cycles(cycles):
    fit = identify_multi_gait(cycles)
    assert isinstance(fit, MultiGaitFit)
    assert fit.status == "optimal"
    for name in ("m", "b", "c", "alpha"):
        assert getattr(fit.params, name) == pytest.approx(getattr(TRUTH, name), rel=1e-8)
    assert np.all(fit.gait_residuals < 1e-9)
    assert fit.stats["second_solver_difference"] < 1e-8  # scipy BVLS agrees
    # without the normalization of the blocks, the exact answer is the same
    raw = identify_multi_gait(cycles, normalize=False)
    assert np.allclose(raw.x, fit.x, rtol=1e-8)


def test_dropping_the_slip_terms_breaks_the_recovery(cycles):
    # the affine slip terms of the balance equations matter: without them no sleigh fits
    fit = identify_multi_gait(cycles, use_slip=False)
    assert np.max(fit.gait_residuals) > 1e-4


def test_leave_one_out_on_the_truth_is_exact(cycles):
    loo = leave_one_out(cycles, predict_harmonics=2)
    assert isinstance(loo, LeaveOneOut)
    # the true speeds are the truth's own mean speed (18) at each gait
    assert loo.true_speed[2] == pytest.approx(cycles[2].mean_speed)
    for name in LeaveOneOut.ERRORS:
        assert np.max(np.abs(getattr(loo, name))) < 1e-7, name
    assert loo.gait_ranges("loo_error", 0.01)["n"] == len(GAITS)
    s = loo.summary()["loo_error"]
    assert s["within_1pct"] == len(GAITS) and s["failed"] == 0


def test_one_sleigh_across_gaits_with_a_truncated_balance(cycles, tmp_path):
    # fitted with the paper's one-term balance (K = 1) on 2-harmonic data: the model
    # mismatch gives a small but nonzero leave-one-out error
    loo = leave_one_out(cycles, harmonics=1, predict_harmonics=2)
    e = np.abs(loo.loo_error)
    assert np.all(np.isfinite(e)) and 1e-6 < e.max() < 0.1
    assert len(loo.plot().axes) >= 3
    loo.save(tmp_path)
    assert (tmp_path / "leave_one_out.json").exists()
    assert (tmp_path / "leave_one_out.png").exists()


def test_predict_mean_speed_matches_the_truth(cycles):
    fit = identify_multi_gait(cycles)
    tq = CosineTorque(A=0.8, Omega=1.1)
    truth = harmonic_balance(TRUTH, tq, slip=SLIP, harmonics=3).mean_speed
    assert fit.predict_mean_speed(tq, slip=SLIP) == pytest.approx(truth, rel=1e-8)
    with pytest.raises(InvalidParameterError, match="torque"):
        fit.predict_mean_speed(1.0)


def test_input_validation(cycles):
    with pytest.raises(InvalidParameterError, match="limit_cycles"):
        identify_multi_gait(cycles[0])
    with pytest.raises(InvalidParameterError, match="at least 2"):
        identify_multi_gait(cycles[:1])
    with pytest.raises(InvalidParameterError, match=r"limit_cycles\[1\]"):
        identify_multi_gait([cycles[0], "cycle"])
    with pytest.raises(InvalidParameterError, match="torques"):
        identify_multi_gait(cycles, torques=[None])
    with pytest.raises(InvalidParameterError, match="harmonics"):
        identify_multi_gait(cycles, harmonics=3)
    with pytest.raises(InvalidParameterError, match="normalize"):
        identify_multi_gait(cycles, normalize="yes")
    with pytest.raises(InvalidParameterError, match=r"gait 1: torque\.Omega"):
        identify_multi_gait(cycles[:2], torques=[None, CosineTorque(A=1.0, Omega=3.0)])
    with pytest.raises(InvalidParameterError, match="at least 3"):
        leave_one_out(cycles[:2])
    with pytest.raises(InvalidParameterError, match="mean_speeds"):
        leave_one_out(cycles, mean_speeds=[0.1, 0.2])
    with pytest.raises(InvalidParameterError, match="reference"):
        leave_one_out(cycles, reference=9)
    with pytest.raises(InvalidParameterError, match="predict_harmonics"):
        leave_one_out(cycles, predict_harmonics=0)
