"""Monte Carlo robustness of the Fig. 3 turn: the batch integral-law runs against the
per-sleigh CVODES simulator with IntegralHeading, the metrics against hand-made signals."""

import math

import numpy as np
import pytest

from swimopt._checkpoint import DirectoryStore, MemoryStore
from swimopt.controllers import HeadingSchedule
from swimopt.controllers.design import design_turn
from swimopt.controllers.robustness import (
    RobustnessResult,
    RobustnessSettings,
    draw_sleighs,
    turn_metrics_batch,
    turn_robustness,
)
from swimopt.errors import InvalidParameterError
from swimopt.sleigh import SleighParams, Slip, simulate

NOMINAL = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
SCHEDULE = HeadingSchedule.from_degrees([(0.0, 0.0), (60.0, 90.0)])
T_FINAL = 32 * 2 * math.pi  # whole periods


def test_draw_is_seeded_and_within_the_spread():
    a = draw_sleighs(NOMINAL, 200, spread=0.2, seed=4)
    b = draw_sleighs(NOMINAL, 200, spread=0.2, seed=4)
    assert [p.to_dict() for p in a] == [p.to_dict() for p in b]
    X = np.array([[p.m, p.b, p.c, p.I] for p in a]) / [1.0, 1.0, 0.5, 1.0]
    assert np.all(X >= 0.8) and np.all(X <= 1.2)
    assert X.min() < 0.82 and X.max() > 1.18  # the whole range is used


def test_metrics_of_a_hand_made_heading_record():
    t_end = np.arange(1.0, 21.0)
    heading = np.full(20, 90.0)
    heading[:12] = 80.0  # outside the 2 degree band until the window ending at t = 12
    heading[15] = 87.0  # and once more at t = 16
    speed = np.full(20, 0.21)
    m = turn_metrics_batch(
        t_end,
        np.radians(heading)[None],
        speed[None],
        target_deg=90.0,
        t_switch=5.0,
        v_ref=0.2,
        band_deg=2.0,
        tail_periods=3,
    )
    # inside for good from the window ending at t = 17 (swimopt.metrics.settling_time)
    assert m["settling_time"][0] == pytest.approx(17.0 - 5.0)
    assert m["heading_error_deg"][0] == pytest.approx(0.0)
    assert m["speed_error"][0] == pytest.approx(0.05)
    heading[-1] = 95.0  # still outside at the end: not settled
    m = turn_metrics_batch(
        t_end, np.radians(heading), speed, target_deg=90.0, t_switch=5.0, v_ref=0.2
    )
    assert math.isinf(m["settling_time"][0])


def test_integral_law_batch_matches_the_cvodes_maneuver_on_drawn_sleighs():
    res = turn_robustness(
        NOMINAL,
        0.2,
        Omega=1.0,
        schedule=SCHEDULE,
        t_final=T_FINAL,
        slip=SLIP,
        n=3,
        seed=1,
        controllers=("integral",),
    )
    law = design_turn(NOMINAL, 0.2, SCHEDULE, Omega=1.0, method="integral", slip=SLIP).controller
    assert res.settings["K_I"] == pytest.approx(law.K_I)
    for i, row in enumerate(res.samples):
        p = SleighParams(m=row[0], b=row[1], c=row[2], I=row[3])
        pa = simulate(p, law, T_FINAL, slip=SLIP).period_averages()
        ref = turn_metrics_batch(
            pa.t_end,
            pa.mean_heading,
            pa.mean_speed,
            target_deg=90.0,
            t_switch=60.0,
            v_ref=0.2,
        )
        got = {k: v[i] for k, v in res.metrics["integral"].items()}
        # the trajectory averages theta by the trapezoid over 64 samples per period, the
        # batch by a quadrature state: 2e-6 deg apart while the held torque steps
        assert got["heading_error_deg"] == pytest.approx(ref["heading_error_deg"][0], abs=1e-4)
        assert got["speed_error"] == pytest.approx(ref["speed_error"][0], abs=1e-7)
        assert got["settling_time"] == pytest.approx(ref["settling_time"][0])
    # a wrong surrogate changes the speed (the integral law has no speed feedback) ...
    assert np.max(np.abs(res.metrics["integral"]["speed_error"])) > 0.01
    # ... but the integral action still takes the heading to the target
    assert np.max(np.abs(res.metrics["integral"]["heading_error_deg"])) < 2.0


def test_nominal_draw_reproduces_the_design_speed():
    res = turn_robustness(
        NOMINAL,
        0.2,
        Omega=1.0,
        schedule=SCHEDULE,
        t_final=T_FINAL,
        slip=SLIP,
        n=2,
        spread=0.0,
        controllers=("integral",),
    )
    # spread 0: every sleigh is the nominal one, swimming at v_ref (harmonic balance K=1
    # amplitude, so within the one-harmonic error of about 0.5%)
    assert np.all(np.abs(res.metrics["integral"]["speed_error"]) < 0.01)


def test_result_summary_plot_save(tmp_path):
    res = turn_robustness(
        NOMINAL,
        0.2,
        Omega=1.0,
        schedule=SCHEDULE,
        t_final=T_FINAL,
        slip=SLIP,
        n=4,
        controllers=("integral",),
    )
    assert isinstance(res, RobustnessResult)
    s = res.summary()["integral"]
    assert s["heading_error_deg"]["n"] == 4
    assert s["settling_time"]["p5"] <= s["settling_time"]["p95"]
    assert len(res.plot().axes) == 3
    res.save(tmp_path)
    for suffix in ("json", "nc", "png"):
        assert (tmp_path / f"monte_carlo.{suffix}").exists()


@pytest.mark.slow
def test_mpc_subset_and_checkpoint_resume(tmp_path, monkeypatch):
    store = DirectoryStore(tmp_path / "checkpoints")
    kwargs = dict(
        Omega=1.0,
        schedule=SCHEDULE,
        t_final=T_FINAL,
        slip=SLIP,
        n=5,
        n_mpc=1,
        controllers=("mpc",),
        store=store,
    )
    first = turn_robustness(NOMINAL, 0.2, **kwargs)
    assert first.metrics["mpc"]["heading_error_deg"].shape == (1,)
    assert abs(first.metrics["mpc"]["heading_error_deg"][0]) < 2.0
    assert len(store.records("mpc_runs.jsonl")) == 1
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == ["mpc_runs.jsonl"]

    import swimopt.controllers.robustness as rob

    def no_rerun(*args, **kw):
        raise AssertionError("a checkpointed run was recomputed")

    monkeypatch.setattr(rob, "simulate", no_rerun)
    again = turn_robustness(NOMINAL, 0.2, **kwargs)
    assert np.array_equal(
        again.metrics["mpc"]["settling_time"], first.metrics["mpc"]["settling_time"]
    )
    with pytest.raises(InvalidParameterError, match="checkpoint") as info:
        turn_robustness(NOMINAL, 0.2, **(kwargs | {"seed": 9}))
    assert info.value.name == "store"
    # the old keyword: a file, now a store in its folder keyed by its name (one release)
    memory = MemoryStore()
    memory.logs["mpc_runs.jsonl"] = store.records("mpc_runs.jsonl")
    kwargs.pop("store")
    with pytest.deprecated_call(match="checkpoint"):
        old = turn_robustness(NOMINAL, 0.2, **kwargs, checkpoint=store.path("mpc_runs.jsonl"))
    assert np.array_equal(
        old.metrics["mpc"]["settling_time"], first.metrics["mpc"]["settling_time"]
    )
    from_memory = turn_robustness(NOMINAL, 0.2, **kwargs, store=memory)
    assert np.array_equal(
        from_memory.metrics["mpc"]["settling_time"], first.metrics["mpc"]["settling_time"]
    )


def test_deprecated_keywords_nominal_and_headings_are_the_new_ones():
    base = dict(Omega=1.0, t_final=T_FINAL, slip=SLIP, n=2, seed=3, controllers=("integral",))
    new = turn_robustness(NOMINAL, 0.2, schedule=SCHEDULE, **base)
    with pytest.deprecated_call(match=r"nominal=.*pass params="):
        with pytest.deprecated_call(match=r"headings=.*pass schedule="):
            old = turn_robustness(nominal=NOMINAL, v_ref=0.2, headings=SCHEDULE, **base)
    for name, values in new.metrics["integral"].items():
        np.testing.assert_array_equal(old.metrics["integral"][name], values)
    assert old.settings == new.settings
    with pytest.raises(InvalidParameterError) as info, pytest.deprecated_call():
        turn_robustness(NOMINAL, 0.2, headings=SCHEDULE, schedule=SCHEDULE, **base)
    assert info.value.name == "headings"


def test_settings_object_and_shorthand_are_one_call():
    """A settings object, its fields as keywords, and a mix: the same (validated) run."""
    settings = RobustnessSettings(
        v_ref=0.2,
        schedule=[(0.0, 0.0), (60.0, 90.0)],
        t_final=T_FINAL,
        n=3,
        controllers=["integral"],
    )  # the problem file's forms: [t, deg] pairs, a list
    assert settings.schedule == SCHEDULE and settings.controllers == ("integral",)
    a = turn_robustness(NOMINAL, settings=settings, Omega=1.0, slip=SLIP)
    b = turn_robustness(
        NOMINAL,
        0.2,
        Omega=1.0,
        slip=SLIP,
        schedule=SCHEDULE,
        t_final=T_FINAL,
        n=3,
        controllers=("integral",),
    )
    c = turn_robustness(
        NOMINAL,
        settings=RobustnessSettings(n=3),
        Omega=1.0,
        slip=SLIP,
        v_ref=0.2,
        schedule=SCHEDULE,
        t_final=T_FINAL,
        controllers=("integral",),
    )
    for other in (b, c):
        np.testing.assert_array_equal(
            a.metrics["integral"]["settling_time"], other.metrics["integral"]["settling_time"]
        )
    with pytest.raises(TypeError, match="n_sleighs"):
        turn_robustness(NOMINAL, 0.2, Omega=1.0, n_sleighs=3)


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"v_ref": -0.1}, "v_ref"),
        ({"v_ref": None}, "v_ref"),
        ({"schedule": HeadingSchedule.constant(0.0)}, "schedule"),
        ({"schedule": [(0, 0), (60,)]}, "schedule"),
        ({"t_final": 65.0}, "t_final"),
        ({"n": 0}, "n"),
        ({"spread": 1.5}, "spread"),
        ({"controllers": ("pid",)}, "controllers"),
        ({"controllers": "integral"}, "controllers"),
        ({"n_mpc": 11}, "n_mpc"),
        ({"band_deg": 0.0}, "band_deg"),
        ({"mpc_options": 3}, "mpc_options"),
        ({"mpc": "acados"}, "mpc"),
        ({"sleigh_range": (3, 3)}, "sleigh_range[1]"),
        ({"chunk": 1, "chunk_size": 10}, "chunk"),
        ({"chunk": 0, "sleigh_range": (0, 2)}, "chunk"),
        ({"params": "sleigh"}, "params"),
    ],
)
def test_input_validation(change, name):
    args = dict(
        params=NOMINAL,
        v_ref=0.2,
        Omega=1.0,
        schedule=SCHEDULE,
        t_final=T_FINAL,
        n=10,
        controllers=("integral",),
    )
    args |= change
    with pytest.raises(InvalidParameterError) as info:
        turn_robustness(args.pop("params"), args.pop("v_ref"), **args)
    assert info.value.name == name
    with pytest.raises(InvalidParameterError) as info, pytest.deprecated_call():
        turn_robustness(nominal="sleigh", v_ref=0.2, Omega=1.0)
    assert info.value.name == "nominal"
