"""Speed tracking (15) + (18) checked by closed-loop (open-loop torque) simulation."""

import numpy as np
import pytest

from swimopt import InfeasibleTargetError, InvalidParameterError
from swimopt.periodic.tracking import amplitude_for_speed, peak_speed
from swimopt.sleigh import SleighParams, Slip, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


@pytest.mark.parametrize("slip", [None, Slip(A_y=0.03, B_y=0.03)])
@pytest.mark.parametrize("v_ref", [0.1, 0.2, 0.3])
def test_simulated_mean_speed_meets_target(v_ref, slip):
    lc = amplitude_for_speed(P, v_ref, slip=slip, Omega=1.0)
    assert lc.mean_speed == pytest.approx(v_ref, rel=1e-10)
    traj = simulate(P, lc.torque, 150 * lc.period, slip=slip)
    assert abs(traj.mean_speed() - v_ref) / v_ref < 5e-3


def test_peak_speed_is_a_maximum_of_the_simulated_speed():
    peak = peak_speed(P, Omega=1.0)
    speeds = []
    for factor in (0.8, 1.0, 1.2):
        lc_torque = peak.limit_cycle.torque.__class__(A=peak.A * factor, Omega=1.0)
        speeds.append(simulate(P, lc_torque, 150 * lc_torque.period).mean_speed())
    assert speeds[1] > speeds[0] and speeds[1] > speeds[2]
    assert abs(speeds[1] - peak.speed) / peak.speed < 0.02  # one-term HB accuracy there


def test_unreachable_target_reports_reachable_range():
    peak = peak_speed(P, Omega=1.0)
    with pytest.raises(InfeasibleTargetError) as err:
        amplitude_for_speed(P, 2 * peak.speed, Omega=1.0)
    low, high = err.value.reachable
    assert low == 0.0 and high == pytest.approx(peak.speed)
    assert f"{peak.speed:.6g}"[:5] in str(err.value)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"v_ref": 0.0, "Omega": 1.0}, "v_ref"),
        ({"v_ref": -0.1, "Omega": 1.0}, "v_ref"),
        ({"v_ref": np.nan, "Omega": 1.0}, "v_ref"),
        ({"v_ref": 0.2, "Omega": 0.0}, "Omega"),
        ({"v_ref": 0.2, "Omega": np.inf}, "Omega"),
    ],
)
def test_tracking_rejects_bad_input(kwargs, name):
    with pytest.raises(InvalidParameterError, match=name):
        amplitude_for_speed(P, kwargs["v_ref"], Omega=kwargs["Omega"])


def test_peak_speed_rejects_bad_input():
    with pytest.raises(InvalidParameterError, match="Omega"):
        peak_speed(P, Omega=-1.0)
    with pytest.raises(InvalidParameterError, match="harmonics"):
        peak_speed(P, harmonics=0, Omega=1.0)
    with pytest.raises(InvalidParameterError, match="params"):
        peak_speed("sleigh", Omega=1.0)


@pytest.mark.parametrize("Omega", [5.79e-164, 1e-300, 5e-324])
def test_a_frequency_whose_amplitude_scale_underflows_is_refused(Omega):
    """A property case (``Omega = 5.79e-164``) started the amplitude bracket at a subnormal
    A, which ``* 1.25`` rounds back to itself: the march never ended. The frequency is now
    refused by name, with the bound."""
    with pytest.raises(InvalidParameterError, match=r"Omega=.*>= 7.07107e-146"):
        amplitude_for_speed(P, 0.1, Omega=Omega)
    with pytest.raises(InvalidParameterError, match="Omega"):
        peak_speed(P, Omega=Omega)


def test_the_amplitude_march_moves_from_a_subnormal_start():
    """``A * 1.25`` rounds a subnormal A of one ulp back to itself: the march steps at
    least one ulp and reaches the bound (the mean speed (18) grows like A^2, zero in
    doubles here, so it never turns down)."""
    from swimopt.periodic.tracking import _bracket_peak

    _, hi, (A_best, v_best, _) = _bracket_peak(P, 1.0, Slip(), 1, 5e-324, 1e-321)
    assert hi == 1e-321 and A_best == 1e-321
    assert v_best == 0.0
