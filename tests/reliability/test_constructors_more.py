"""Issue 11, the remaining constructors and entry points that checked nothing, and the
bounds on forcing frequency and amplitude (named errors stating the bound)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from swimopt import torque as torque_module
from swimopt.controllers.comparison import turn_metrics
from swimopt.controllers.heading import HeadingSchedule
from swimopt.errors import InvalidParameterError
from swimopt.periodic import HarmonicLayout, amplitude_for_speed, harmonic_balance
from swimopt.periodic.stability_map import StabilityMap, stability_map
from swimopt.sleigh import CosineTorque, SleighParams, simulate
from swimopt.torque import OpenLoop, PlantState, TorqueCommand

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
GOOD_STATE = {"t": 0.0, "u_x": 0.1, "omega": 0.0, "x": 0.0, "y": 0.0, "theta": 0.0}


@pytest.mark.parametrize("name", list(GOOD_STATE))
@pytest.mark.parametrize("bad", [math.nan, math.inf, "1", None, True])
def test_plant_state_rejects_non_finite_and_non_numbers(name, bad):
    with pytest.raises(InvalidParameterError, match=f"invalid {name}="):
        PlantState(**(GOOD_STATE | {name: bad}))


def test_plant_state_keeps_good_values_as_floats():
    s = PlantState(**(GOOD_STATE | {"u_x": np.float32(0.5), "x": 3}))
    assert s.u_x == 0.5 and type(s.u_x) is float and type(s.x) is float


@pytest.mark.parametrize(
    "args, name",
    [
        ((math.nan, 1.0, 0.0), "amplitude"),
        ((1.0, -1.0, 0.0), "Omega"),
        ((1.0, math.inf, 0.0), "Omega"),
        ((1.0, 1.0, math.nan), "offset"),
        ((1.0, 1.0, None), "offset"),
        (("1", 1.0, 0.0), "amplitude"),
    ],
)
def test_torque_command_rejects_garbage(args, name):
    # a controller whose solve failed (NaN) must not feed the integrator a NaN torque
    with pytest.raises(InvalidParameterError, match=f"invalid {name}="):
        TorqueCommand(*args)


def test_torque_command_evaluates_its_law():
    cmd = TorqueCommand(2.0, 3.0, 0.5)
    t = np.array([0.0, 0.4])
    assert np.allclose(cmd(t), 2.0 * np.cos(3.0 * t) + 0.5)


def test_open_loop_sample_time_is_none_only():
    with pytest.raises(InvalidParameterError, match="sample_time"):
        OpenLoop(A=1.0, Omega=1.0, sample_time=0.1)
    assert OpenLoop(A=1.0, Omega=1.0).sample_time is None


@pytest.mark.parametrize("K", [0, -1, 1.5, "2", None, True, 10**6])
def test_harmonic_layout_checks_K(K):
    with pytest.raises(InvalidParameterError, match="invalid K="):
        HarmonicLayout(K)


def test_harmonic_layout_size():
    assert HarmonicLayout(np.int64(3)).size == 13


def test_stability_map_checks_its_dataset():
    import xarray as xr

    with pytest.raises(InvalidParameterError, match="dataset"):
        StabilityMap(dataset=None)
    with pytest.raises(InvalidParameterError, match="spectral_radius"):
        StabilityMap(dataset=xr.Dataset({"converged": ("A", [True])}))


def test_truncated_stability_map_checkpoint_says_how_to_recover(tmp_path):
    from swimopt._checkpoint import DirectoryStore
    from swimopt.periodic.stability_map import CHECKPOINT_KEY

    store = DirectoryStore(tmp_path)
    stability_map(P, [0.5], [1.0], intervals=8, progress=False, store=store)
    ckpt = tmp_path / CHECKPOINT_KEY
    data = ckpt.read_bytes()
    ckpt.write_bytes(data[: len(data) // 2])  # killed while copied
    with pytest.raises(InvalidParameterError, match="delete it to start over") as err:
        stability_map(P, [0.5], [1.0], intervals=8, progress=False, store=store)
    assert err.value.name == "store"


# ------------------------------------------------------------------ turn_metrics
class _Traj:
    period = 1.0
    tau = np.array([0.1, -0.2])

    def period_averages(self):
        n = 10
        return type(
            "PA",
            (),
            {
                "t_end": np.arange(1.0, n + 1),
                "mean_heading": np.zeros(n),
                "mean_speed": np.full(n, 0.2),
            },
        )()


SCHEDULE = HeadingSchedule.from_degrees([(0.0, 0.0), (5.0, 10.0)])


@pytest.mark.parametrize(
    "traj, kw, name",
    [
        (_Traj(), {"schedule": None}, "schedule"),
        ("a trajectory", {}, "traj"),
        (_Traj(), {"v_ref": math.nan}, "v_ref"),
        (_Traj(), {"tau_max": -1.0}, "tau_max"),
        (_Traj(), {"band_deg": 0.0}, "band_deg"),
        (_Traj(), {"skip_periods": 1.5}, "skip_periods"),
        (_Traj(), {"skip_periods": 10}, "skip_periods"),  # nothing left to average
        (_Traj(), {"preview_margin": -1.0}, "preview_margin"),
        (_Traj(), {"step_times": [0.1, -0.1]}, "step_times"),
    ],
)
def test_turn_metrics_validates_its_input(traj, kw, name):
    args = {"schedule": SCHEDULE, "v_ref": 0.2} | kw
    schedule = args.pop("schedule")
    with pytest.raises(InvalidParameterError, match=f"invalid {name}="):
        turn_metrics(traj, schedule, **args)


def test_turn_metrics_on_valid_input():
    m = turn_metrics(_Traj(), SCHEDULE, v_ref=0.2, skip_periods=9)
    assert m.speed_error_max == pytest.approx(0.0)  # every period averages 0.2
    assert m.peak_abs_tau == pytest.approx(0.2)


# ------------------------------------------------------------------ bounds
def test_huge_Omega_is_a_named_error_stating_the_bound():
    t0 = time.perf_counter()
    for call in (
        lambda: amplitude_for_speed(P, 0.5, Omega=1.3e154),  # was an OverflowError
        lambda: harmonic_balance(P, CosineTorque(A=1.0, Omega=1.3e154)),
        lambda: CosineTorque(A=1.0, Omega=1e300),
    ):
        with pytest.raises(InvalidParameterError, match=r"Omega.*MAX_OMEGA") as info:
            call()
        assert info.value.name == "Omega"
    assert time.perf_counter() - t0 < 5.0


def test_huge_amplitude_fails_fast():
    # |A| = 1.5e70 made CVODES step for minutes before it failed
    t0 = time.perf_counter()
    with pytest.raises(InvalidParameterError, match=r"A.*MAX_AMPLITUDE"):
        simulate(P, CosineTorque(A=1.5e70, Omega=1.0), 5.0)
    with pytest.raises(InvalidParameterError, match=r"A_max.*MAX_AMPLITUDE"):
        amplitude_for_speed(P, 0.1, Omega=1.0, A_max=1e300)
    assert time.perf_counter() - t0 < 2.0


def test_the_bounds_can_be_raised(monkeypatch):
    with pytest.raises(InvalidParameterError):
        CosineTorque(A=1.0, Omega=2e4)
    monkeypatch.setattr(torque_module, "MAX_OMEGA", 1e5)
    monkeypatch.setattr(torque_module, "MAX_AMPLITUDE", 1e9)
    tq = CosineTorque(A=5e8, Omega=2e4)
    assert (tq.A, tq.Omega) == (5e8, 2e4)


def test_a_huge_list_in_a_problem_file_is_refused_naming_its_key(tmp_path):
    from swimopt.app.problems import MAX_LIST_ITEMS, load_problem
    from swimopt.errors import ProblemFileError

    root = __import__("pathlib").Path(__file__).resolve().parents[2]
    text = (root / "problems" / "floquet_fig2.toml").read_text()
    huge = "[" + ", ".join(["1"] * 100_000) + "]"
    path = tmp_path / "huge.toml"
    path.write_text(text.replace("hb_harmonics = [1, 5, 10]", f"hb_harmonics = {huge}"))
    t0 = time.perf_counter()
    with pytest.raises(ProblemFileError, match=r"floquet\.hb_harmonics.*MAX_LIST_ITEMS") as info:
        load_problem(path)
    assert info.value.key == "floquet.hb_harmonics" and len(str(info.value)) < 300
    assert time.perf_counter() - t0 < 5.0
    ok = text.replace("hb_harmonics = [1, 5, 10]", f"hb_harmonics = [{', '.join(['1'] * 50)}]")
    path.write_text(ok)
    assert MAX_LIST_ITEMS >= 50 and load_problem(path).settings.hb_harmonics[0] == 1


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"name": "../../x"}, "name"),
        ({"kind": ""}, "kind"),
        ({"description": None}, "description"),
        ({"path": 3}, "path"),
        ({"reproduce": "yes"}, "reproduce"),
        ({"sleigh": {"m": 1.0}}, "sleigh"),
        ({"forcing": 1.0}, "forcing"),
        ({"paper": {"u0": float("nan")}}, "paper.u0"),
    ],
)
def test_problem_checks_its_fields(kw, name):
    from swimopt.app.problems import Problem

    args = {"name": "p", "kind": "limit_cycle", "description": "", "path": "p.toml"} | kw
    with pytest.raises(InvalidParameterError, match=f"invalid {name}="):
        Problem(**args)
    # and a good one keeps its values, the path as a Path
    good = Problem(name="p", kind="limit_cycle", description="", path="p.toml")
    assert good.path.name == "p.toml"
