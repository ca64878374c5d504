"""The identification's settings objects (issue 20): one frozen, validated dataclass per
method (IdentifySettings, FitSettings, LeaveOneOutSettings, MultiGaitSettings,
FromRestSettings); a settings object and the keyword shorthand are one call; errors name
the field. Numbers are checked against the paper's printed (39) and a known truth."""

import dataclasses
import math

import numpy as np
import pytest

from swimopt.errors import InvalidParameterError
from swimopt.identify import (
    FitSettings,
    FromRestSettings,
    IdentifySettings,
    LeaveOneOutSettings,
    MultiGaitSettings,
    fit_limit_cycle,
    identify_surrogate,
    leave_one_out,
    leave_one_out_grid,
    simulate_from_rest,
)
from swimopt.periodic import HarmonicLayout, LimitCycle, harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip

PAPER_TORQUE = CosineTorque(A=12.0, Omega=2 * math.pi)
TRUTH = SleighParams(m=1.3, b=0.8, c=0.6, I=0.7)


def _paper_limit_cycle() -> LimitCycle:
    z = HarmonicLayout(1).join(0.434879, [0.001779], [-0.000932], [0.115531], [0.699560])
    return LimitCycle(coefficients=z, harmonics=1, torque=PAPER_TORQUE, slip=Slip())


def test_identify_settings_and_shorthand_are_one_call():
    lc = _paper_limit_cycle()
    by_object = identify_surrogate(lc, PAPER_TORQUE, IdentifySettings(weights="paper"))
    by_keyword = identify_surrogate(lc, PAPER_TORQUE, weights="paper")
    assert by_object.b == pytest.approx(0.0959, rel=5e-3)  # printed in Sect. 5
    assert by_object.alpha == pytest.approx(0.4450, rel=5e-3)
    assert np.array_equal(by_object.x, by_keyword.x)
    # the shorthand replaces the object's field: the unit weighting is another answer
    unit = identify_surrogate(lc, PAPER_TORQUE, IdentifySettings(), weights="unit")
    assert abs(unit.m / by_object.m - 1) > 1e-3
    # explicit weights equal to the paper's weighting are that weighting
    explicit = identify_surrogate(lc, PAPER_TORQUE, weights=(1.0, 0.5, 1.0, 1.0, 1.0))
    assert np.allclose(explicit.x, by_object.x, rtol=1e-9)


@pytest.mark.parametrize(
    ("cls", "field", "value"),
    [
        (IdentifySettings, "weights", "best"),
        (IdentifySettings, "weights", (1.0, 0.0)),
        (IdentifySettings, "harmonics", 0),
        (IdentifySettings, "use_slip", 1),
        (IdentifySettings, "accuracy", "loud"),
        (IdentifySettings, "max_residual", -1.0),
        (FitSettings, "harmonics", 41),
        (FitSettings, "periods", 0),
        (FitSettings, "drift_tol", 0.0),
        (FitSettings, "max_transient", 0.0),
        (LeaveOneOutSettings, "predict_harmonics", 0),
        (LeaveOneOutSettings, "reference", -1),
        (MultiGaitSettings, "fits", ("both",)),
        (MultiGaitSettings, "harmonics", 4),
        (MultiGaitSettings, "reference", (1.0,)),
        (FromRestSettings, "periods", 9),
        (FromRestSettings, "points_per_period", 4),
    ],
)
def test_a_bad_field_is_named(cls, field, value):
    with pytest.raises(InvalidParameterError) as err:
        cls(**{field: value})
    assert err.value.name == field
    assert dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen


def test_an_unknown_keyword_names_the_fields():
    with pytest.raises(TypeError, match="IdentifySettings: harmonics"):
        identify_surrogate(_paper_limit_cycle(), tolerance=1e-3)
    with pytest.raises(TypeError, match="FitSettings"):
        fit_limit_cycle(np.linspace(0, 10, 100), np.ones(100), np.ones(100), 1.0, K=1)
    with pytest.raises(InvalidParameterError, match="settings"):
        identify_surrogate(_paper_limit_cycle(), None, FitSettings())


def test_fit_settings_and_leave_one_out_settings_carry_the_method():
    torque = CosineTorque(A=1.0, Omega=1.0)
    hb = harmonic_balance(TRUTH, torque, harmonics=3)
    t = np.linspace(0.0, 12 * torque.period, 12 * 200 + 1)
    # a record that is the truth's periodic orbit: the fit recovers its harmonics
    lc = fit_limit_cycle(t, hb.u_x(t), hb.omega(t), 1.0, FitSettings(harmonics=3, periods=4))
    assert lc.harmonics == 3 and lc.stats["periods"] == 4
    assert np.allclose(lc.coefficients, hb.coefficients, atol=1e-9)
    gaits = [(0.6, 0.8), (1.2, 0.8), (0.9, 1.0), (0.6, 1.2)]
    cycles = [harmonic_balance(TRUTH, CosineTorque(A=A, Omega=W), harmonics=2) for A, W in gaits]
    loo = leave_one_out(cycles, settings=LeaveOneOutSettings(predict_harmonics=2, reference=1))
    assert loo.reference == 1 and loo.stats["predict_harmonics"] == 2
    # the balance equations hold exactly at the truth: every prediction is the truth's
    assert np.nanmax(np.abs(loo.loo_error)) < 1e-6
    with pytest.raises(InvalidParameterError, match="reference"):
        leave_one_out(cycles, reference=4)  # only 4 gaits


def test_leave_one_out_grid_is_the_check_on_the_truths_limit_cycles():
    s = MultiGaitSettings(amplitudes=(0.5, 1.0), frequencies=(0.8, 1.2), fits=("slip",))
    shorthand = {"truth_harmonics": 2, "harmonics": 2, "predict_harmonics": 2}
    maps = leave_one_out_grid(TRUTH, s, **shorthand)
    assert list(maps) == ["slip"]
    loo = maps["slip"]
    assert sorted(zip(loo.A.tolist(), loo.Omega.tolist(), strict=True)) == sorted(s.gaits())
    assert np.nanmax(np.abs(loo.loo_error)) < 1e-6  # a sleigh's own orbits: exact
    # the reference is the gait nearest (1, 1): (1.0, 0.8) and (1.0, 1.2) tie, the first kept
    assert (loo.A[loo.reference], loo.Omega[loo.reference]) == (1.0, 0.8)


def test_simulate_from_rest_runs_the_given_periods():
    torque = CosineTorque(A=1.0, Omega=1.0)
    tr = simulate_from_rest(TRUTH, torque, FromRestSettings(periods=10, points_per_period=16))
    assert tr.t[-1] == pytest.approx(10 * torque.period)
    assert tr.n_periods == 10
