"""The library studies behind the kinds ``limit_cycle`` and ``continuation``
(:func:`~swimopt.periodic.limit_cycle_study.limit_cycle_study`,
:func:`~swimopt.periodic.continuation_study.continuation_study`): their numbers against
independent references, their settings (one object or the keyword shorthand) and the
runners' quick transforms."""

from __future__ import annotations

import dataclasses

import pytest

from swimopt import CosineTorque, InvalidParameterError, SleighParams, Slip
from swimopt._checkpoint import MemoryStore
from swimopt.app.runners.continuation import ContinuationRunner
from swimopt.app.runners.limit_cycle import LimitCycleRunner
from swimopt.periodic.collocation import periodic_orbit
from swimopt.periodic.continuation import CHECKPOINT_KEY
from swimopt.periodic.continuation_study import ContinuationStudySettings, continuation_study
from swimopt.periodic.limit_cycle_study import LimitCycleStudySettings, limit_cycle_study

SLEIGH = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
FIG2C = Slip(A_y=0.03, B_y=0.03)
#: the Fig. 2 orbits' mean u_x by long direct simulations (CVODES, verified; as in
#: tests/periodic_orbit/test_collocation.py)
U0, U0_SLIP = 0.2532158, 0.2543917


def test_limit_cycle_study_against_the_long_simulation_values():
    torque = CosineTorque(A=1.0, Omega=1.0)
    study = limit_cycle_study(SLEIGH, torque, slip=FIG2C, periods=60, harmonics=5, progress=False)
    assert study.settings == LimitCycleStudySettings(periods=60, harmonics=5)
    # 60 periods from rest: the transient (multipliers ~0.6 per period) is long gone
    mean = study.trajectory.period_averages().mean_u_x
    assert mean.size == 60 and abs(mean[-1] - U0_SLIP) < 1e-6
    assert abs(study.hbK.u_c - U0_SLIP) < 1e-6  # five harmonics: the orbit
    assert 1e-5 < abs(study.hb1.u_c - U0_SLIP) < 1e-3  # one term: (15)'s approximation


def test_limit_cycle_settings_are_validated_and_named():
    with pytest.raises(InvalidParameterError) as err:
        LimitCycleStudySettings(periods=5)
    assert err.value.name == "periods"
    with pytest.raises(InvalidParameterError) as err:
        LimitCycleStudySettings(panels=("a", "../b"))
    assert err.value.name == "panels"
    with pytest.raises(TypeError, match="period"):
        limit_cycle_study(SLEIGH, CosineTorque(A=1.0, Omega=1.0), period=60)
    s = LimitCycleStudySettings(periods=200)
    assert LimitCycleRunner().quick(s).periods == 120
    assert LimitCycleRunner().quick(dataclasses.replace(s, periods=30)).periods == 30


def test_continuation_study_branch_lands_on_the_orbit_of_its_last_amplitude():
    torque = CosineTorque(A=1.0, Omega=1.0)
    settings = ContinuationStudySettings(bounds=(0.3, 1.5), max_points=6, switch=False)
    store = MemoryStore()
    study = continuation_study(SLEIGH, torque, settings, slip=FIG2C, store=store)
    assert len(study.branch) == 6 and study.turning == () and study.curve is None
    assert study.branch.values[-1] < 1.0  # direction -1: down in A
    # a second solver: Newton from harmonic balance at the last point's amplitude
    last = float(study.branch.values[-1])
    orbit = periodic_orbit(SLEIGH, CosineTorque(A=last, Omega=1.0), slip=FIG2C)
    assert abs(float(study.branch.dataset.u_c.values[-1]) - orbit.u_c) < 1e-9
    assert store.read(CHECKPOINT_KEY) is not None  # the branch kept its checkpoint there
    # resumed from it with more points: the first six are the same points
    more = continuation_study(
        SLEIGH, torque, settings, slip=FIG2C, store=store, resume=True, max_points=8
    )
    assert len(more.branch) == 8
    assert more.branch.values[:6].tolist() == study.branch.values.tolist()


def test_continuation_settings_map_onto_the_branch_and_quick_shrinks_them():
    s = ContinuationStudySettings(step=0.01, max_step=0.04, max_points=300, intervals=20)
    c = s.continuation
    assert (c.step, c.max_step, c.max_points, c.intervals, c.checkpoint_every) == (
        0.01,
        0.04,
        300,
        20,
        25,
    )
    q = ContinuationRunner().quick(s)
    assert (q.max_points, q.curve_points, q.step) == (80, 30, 0.01)
    for kwargs, name in (
        ({"intervals": 41}, "intervals"),
        ({"max_step": 0.001}, "max_step"),
        ({"map_A": (0.1, 0.2)}, "map_A"),
        ({"curve_points": 1}, "curve_points"),
    ):
        with pytest.raises(InvalidParameterError) as err:
            ContinuationStudySettings(**kwargs)
        assert err.value.name == name
