"""The multi_gait problem kind: the shipped problem file, a quick run's report and files, and
one leave-one-out error of the report against direct simulation (CVODES) of the truth and of
the sleigh fitted without that gait (a second method for both mean speeds)."""

import json
import math

import numpy as np
import pytest

from swimopt.app.kinds import KINDS
from swimopt.app.problems import load_problem
from swimopt.app.runners import multi_gait as runner
from swimopt.errors import InvalidParameterError, ProblemFileError
from swimopt.identify import MultiGaitSettings, identify_multi_gait
from swimopt.periodic import harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate

PROBLEM = "problems/identify_multi_gait.toml"


def test_kind_is_registered_and_the_file_loads():
    assert KINDS[runner.KIND] is runner.MultiGaitRunner
    p = load_problem(PROBLEM)
    # the kind's settings are the library's (leave_one_out_grid), quick a transform of them
    assert isinstance(p.settings, MultiGaitSettings)
    assert len(p.settings.gaits()) == 36
    assert len(runner.MultiGaitRunner().quick(p.settings).gaits()) == 9


def _sim_mean_speed(params, torque, slip) -> float:
    T = 2 * math.pi / torque.Omega
    traj = simulate(params, torque, 120 * T, slip=slip, rtol=1e-10, atol=1e-12)
    return traj.mean_speed(periods=20)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("multi_gait")
    return runner.run(load_problem(PROBLEM), out, quick=True, progress=False), out


def test_quick_run_writes_the_report_section(quick_run):
    output, out = quick_run
    assert "| slip | leave-one-out (one sleigh, gait left out) |" in output.markdown
    assert "| no_slip | per-gait (each gait its own sleigh) |" in output.markdown
    assert "within 1% over" in output.markdown
    for name in ("slip", "no_slip"):
        assert (out / name / "leave_one_out.png").is_file()
        assert output.summary[name]["summary"]["loo_error"]["n"] == 9
    assert (out / "summary_multi_gait.json").is_file()


def test_a_leave_one_out_error_against_direct_simulation(quick_run):
    _, out = quick_run
    saved = json.loads((out / "no_slip" / "leave_one_out.json").read_text())
    truth, slip = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0), Slip(A_y=0.03, B_y=0.03)
    gaits = [(g["A"], g["Omega"]) for g in saved["gaits"]]
    g = gaits.index((2.0, 1.4))  # a corner gait: extrapolated from the others
    cycles = [harmonic_balance(truth, CosineTorque(A=A, Omega=W), slip=slip, harmonics=3)
              for A, W in gaits]  # fmt: skip
    rest = [c for i, c in enumerate(cycles) if i != g]
    fit = identify_multi_gait(rest, harmonics=1, use_slip=False)
    torque = CosineTorque(A=2.0, Omega=1.4)
    predicted = _sim_mean_speed(fit.params, torque, None)  # a no-slip sleigh
    true_speed = _sim_mean_speed(truth, torque, slip)
    reported = saved["loo_error"][g]
    assert reported == pytest.approx(predicted / true_speed - 1.0, abs=2e-4)
    assert abs(reported) > 1e-3  # the unmodelled slip shows: not a trivial zero


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"amplitudes": [1.0], "frequencies": [1.0, 2.0]}, "amplitudes"),
        ({"frequencies": [1.0, -1.0, 2.0]}, "frequencies"),
        ({"fits": ["both"]}, "fits"),
        ({"fits": "slip"}, "fits"),
        ({"harmonics": 4}, "harmonics"),
        ({"reference": [1.0]}, "reference"),
    ],
)
def test_settings_validation(change, name):
    with pytest.raises(InvalidParameterError) as info:
        MultiGaitSettings(**change)
    assert info.value.name == name
    with pytest.raises(ProblemFileError, match=f"multi_gait.{name}"):
        runner.settings_from_table(change, "x.toml")


def test_good_rectangle_of_a_hand_made_error_map():
    from types import SimpleNamespace

    A, W = np.meshgrid([1.0, 2.0, 3.0, 4.0], [0.5, 1.0, 1.5])  # rows Omega, columns A
    err = np.array([[0.2, 0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 0.3],
                    [0.0, 0.0, 0.0, 0.0]])  # fmt: skip
    loo = SimpleNamespace(A=A.ravel(), Omega=W.ravel(), loo_error=-err.ravel())
    # two blocks of 6 good gaits (A 2-3 x Omega 0.5-1.5, A 1-3 x Omega 1-1.5), more than the
    # row Omega = 1.5 (4): the first found (the lowest Omega) is kept
    assert runner.good_rectangle(loo, "loo_error", 0.01) == {
        "A": [2.0, 3.0], "Omega": [0.5, 1.5], "n": 6}  # fmt: skip
    assert runner.good_rectangle(loo, "loo_error", 0.25)["n"] == 9
    assert runner.good_rectangle(loo, "loo_error", 0.5)["n"] == 12
    none = SimpleNamespace(A=A.ravel(), Omega=W.ravel(), loo_error=np.ones(12))
    assert runner.good_rectangle(none, "loo_error", 0.01)["n"] == 0
