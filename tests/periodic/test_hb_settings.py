"""Issue 20: harmonic balance and its grid take one validated settings object each
(``HarmonicBalanceSettings``, ``HarmonicBalanceGridSettings``), with the fields also as
keyword shorthand; the ``hb_map`` kind's table is the grid's settings, its ``[grid]``
table a :class:`~swimopt.periodic.grid.ForcingGrid`."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from swimopt import InvalidParameterError
from swimopt.periodic import (
    HarmonicBalanceGridSettings,
    HarmonicBalanceSettings,
    harmonic_balance,
    harmonic_balance_grid,
)
from swimopt.periodic.grid import ForcingGrid
from swimopt.sleigh import CosineTorque, SleighParams, Slip

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = CosineTorque(A=1.0, Omega=2.0)
SLIP = Slip(A_y=0.03, B_y=0.03)


def test_settings_object_and_shorthand_are_one_call():
    a = harmonic_balance(P, TORQUE, HarmonicBalanceSettings(harmonics=3), slip=SLIP)
    b = harmonic_balance(P, TORQUE, slip=SLIP, harmonics=3)
    # shorthand replaces a field of the object
    c = harmonic_balance(P, TORQUE, HarmonicBalanceSettings(harmonics=2), slip=SLIP, harmonics=3)
    assert a.harmonics == b.harmonics == c.harmonics == 3
    assert np.array_equal(a.coefficients, b.coefficients)
    assert np.array_equal(a.coefficients, c.coefficients)
    g1 = harmonic_balance_grid(P, [1.0], [2.0], HarmonicBalanceGridSettings(harmonics=3), slip=SLIP)
    g2 = harmonic_balance_grid(P, [1.0], [2.0], slip=SLIP, harmonics=3)
    assert np.array_equal(g1.coefficients.values, g2.coefficients.values)
    # the grid's point is the single balance (IPOPT + Newton polish against batch Newton)
    assert np.allclose(g1.coefficients.values[0, 0], a.coefficients, atol=1e-10)


def test_unknown_keywords_are_a_type_error_naming_the_fields():
    with pytest.raises(TypeError, match=r"harmonic_balance.*hamonics.*harmonics, tol"):
        harmonic_balance(P, TORQUE, hamonics=3)
    with pytest.raises(TypeError, match=r"harmonic_balance_grid.*tol.*mean_speed"):
        harmonic_balance_grid(P, [1.0], [2.0], tol=1e-9)  # the grid has no IPOPT tolerance
    with pytest.raises(InvalidParameterError, match="settings"):
        harmonic_balance(P, TORQUE, HarmonicBalanceGridSettings())  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "cls, field, value",
    [
        (HarmonicBalanceSettings, "harmonics", 41),
        (HarmonicBalanceSettings, "tol", 1e-2),
        (HarmonicBalanceSettings, "tol", 0.0),
        (HarmonicBalanceSettings, "accuracy", "loud"),
        (HarmonicBalanceSettings, "max_residual", 0.0),
        (HarmonicBalanceGridSettings, "harmonics", 0),
        (HarmonicBalanceGridSettings, "mean_speed", 1),
        (HarmonicBalanceGridSettings, "accuracy", None),
        (HarmonicBalanceGridSettings, "max_residual", -1.0),
        (ForcingGrid, "points", 1),
        (ForcingGrid, "A_range", (2.0, 1.0)),
        (ForcingGrid, "A_range", (1.0,)),
        (ForcingGrid, "Omega_range[0]", None),
    ],
)
def test_settings_validate_once_naming_the_field(cls, field, value):
    name = field.split("[")[0]
    kw = {name: (0.0, 1.0) if field == "Omega_range[0]" else value}
    with pytest.raises(InvalidParameterError, match="invalid " + re.escape(field)):
        cls(**kw)


def test_settings_are_frozen_and_hold_validated_values():
    s = HarmonicBalanceGridSettings(harmonics=np.int64(7), max_residual=1)  # type: ignore[arg-type]
    assert type(s.harmonics) is int and s.harmonics == 7 and s.max_residual == 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.harmonics = 2  # type: ignore[misc]
    g = ForcingGrid(A_range=[0.5, 1.0], Omega_range=[1, 3], points=3)  # type: ignore[arg-type]
    assert g.A_range == (0.5, 1.0) and np.array_equal(g.Omega_values, [1.0, 2.0, 3.0])


def test_the_hb_map_kind_maps_its_tables_and_quick_is_a_transform():
    from swimopt.app.kinds import KINDS
    from swimopt.app.problems import load_problem

    runner = KINDS["hb_map"]
    assert runner.Settings is HarmonicBalanceGridSettings
    problem = load_problem("hb_map_fig2")
    assert problem.settings == HarmonicBalanceGridSettings(harmonics=7)
    grid = problem.tables["grid"]
    assert grid == ForcingGrid(A_range=(0.1, 5.0), Omega_range=(0.2, 5.0), points=100)
    quick = runner().quick_tables(problem.tables)["grid"]
    assert quick == dataclasses.replace(grid, points=40)
    assert runner().quick_tables({"grid": None})["grid"] == ForcingGrid(points=40)
