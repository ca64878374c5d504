"""The sweep's settings (issue 20): one frozen, validated SweepSettings for ``swimopt sweep``
and the kind ``sweep`` alike; ``--quick`` is its transform (the quick grid, each point's
quick version). The point counts are the grids written in the shipped sweep files."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from swimopt.app.kinds import KINDS
from swimopt.app.problems import load_problem
from swimopt.app.sweeping.kind import SweepRunner
from swimopt.app.sweeps import SweepSettings, load_sweep
from swimopt.errors import InvalidParameterError, ProblemFileError

ROOT = Path(__file__).resolve().parents[2]
FOIL_SWEEP = ROOT / "problems" / "foil_sweep.toml"


def test_the_kind_settings_are_the_sweep_settings_and_quick_is_a_transform():
    assert KINDS["sweep"] is SweepRunner and SweepRunner.Settings is SweepSettings
    s = load_problem(FOIL_SWEEP).settings
    assert isinstance(s, SweepSettings) and dataclasses.is_dataclass(s)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.retries = 3  # type: ignore[misc]
    assert s.name == "foil_sweep" and s.max_points == 400 and not s.quick
    assert s.spec().n_points == 8 * 8 and s.spec().shape == (8, 8)  # [sweep.grid]
    quick = SweepRunner().quick(s)
    assert quick.quick and quick.quick_grid is None
    assert quick.spec().n_points == 3 * 3 and quick.spec().quick  # [sweep.quick_grid]
    # swimopt sweep FILE [--quick] builds the same sweeps
    assert load_sweep(FOIL_SWEEP).fingerprint() == s.spec().fingerprint()
    assert load_sweep(FOIL_SWEEP, quick=True).fingerprint() == quick.spec().fingerprint()
    assert quick.spec().fingerprint() != s.spec().fingerprint()


@pytest.mark.parametrize(
    ("change", "field"),
    [({"retries": 11}, "retries"), ({"max_points": 0}, "max_points"), ({"quick": 1}, "quick")],
)
def test_a_bad_field_is_named(change, field):
    s = load_problem(FOIL_SWEEP).settings
    with pytest.raises(InvalidParameterError) as err:
        dataclasses.replace(s, **change)
    assert err.value.name == field


def test_the_table_is_checked_by_key(tmp_path):
    text = FOIL_SWEEP.read_text()
    path = tmp_path / "foil_sweep.toml"
    path.write_text(text.replace("retries = 0", "retries = 11"))
    with pytest.raises(ProblemFileError, match=r"sweep\.retries"):
        load_problem(path)
    path.write_text(text.replace('"forcing.A" = [6.0, 8.1, 10.0]', '"forcing.Q" = [1.0]'))
    with pytest.raises(ProblemFileError, match=r"sweep\.quick_grid"):
        load_problem(path)  # the quick grid is validated with the file, before any run
    path.write_text(text.replace("max_points = 400", "max_points = 10"))
    with pytest.raises(ProblemFileError, match="64 points"):
        load_problem(path)
