"""Monte Carlo robustness of the Fig. 3 turn: the batch integral-law runs against the
per-sleigh CVODES simulator with IntegralHeading, the metrics against hand-made signals."""

import math

import numpy as np
import pytest

from swimopt.controllers import HeadingSchedule
from swimopt.controllers.design import design_turn
from swimopt.controllers.robustness import (
    RobustnessResult,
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
        headings=SCHEDULE,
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
        headings=SCHEDULE,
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
        headings=SCHEDULE,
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
    ck = tmp_path / "mpc.jsonl"
    kwargs = dict(
        Omega=1.0,
        headings=SCHEDULE,
        t_final=T_FINAL,
        slip=SLIP,
        n=5,
        n_mpc=1,
        controllers=("mpc",),
        checkpoint=ck,
    )
    first = turn_robustness(NOMINAL, 0.2, **kwargs)
    assert first.metrics["mpc"]["heading_error_deg"].shape == (1,)
    assert abs(first.metrics["mpc"]["heading_error_deg"][0]) < 2.0
    assert len(ck.read_text().splitlines()) == 1

    import swimopt.controllers.robustness as rob

    def no_rerun(*args, **kw):
        raise AssertionError("a checkpointed run was recomputed")

    monkeypatch.setattr(rob, "simulate", no_rerun)
    again = turn_robustness(NOMINAL, 0.2, **kwargs)
    assert np.array_equal(
        again.metrics["mpc"]["settling_time"], first.metrics["mpc"]["settling_time"]
    )
    with pytest.raises(InvalidParameterError, match="checkpoint"):
        turn_robustness(NOMINAL, 0.2, **(kwargs | {"seed": 9}))


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"v_ref": -0.1}, "v_ref"),
        ({"headings": HeadingSchedule.constant(0.0)}, "headings"),
        ({"headings": [(0, 0), (60, 90)]}, "headings"),
        ({"t_final": 65.0}, "t_final"),
        ({"n": 0}, "n"),
        ({"spread": 1.5}, "spread"),
        ({"controllers": ("pid",)}, "controllers"),
        ({"controllers": "integral"}, "controllers"),
        ({"n_mpc": 11}, "n_mpc"),
        ({"band_deg": 0.0}, "band_deg"),
        ({"mpc_options": 3}, "mpc_options"),
        ({"nominal": "sleigh"}, "nominal"),
    ],
)
def test_input_validation(change, name):
    args = dict(
        nominal=NOMINAL,
        v_ref=0.2,
        Omega=1.0,
        headings=SCHEDULE,
        t_final=T_FINAL,
        n=10,
        controllers=("integral",),
    )
    args |= change
    with pytest.raises(InvalidParameterError) as info:
        turn_robustness(args.pop("nominal"), args.pop("v_ref"), **args)
    assert info.value.name == name
