"""The problem kinds ``gait`` and ``turn_optimal``: files load, runners run (quick)."""

import json

import pytest

from swimopt.app.kinds import runner_for
from swimopt.app.problems import load_problem
from swimopt.errors import ProblemFileError

NAMES = ("gait_max_speed", "gait_cost_of_transport", "turn_optimal")


@pytest.mark.parametrize("name", NAMES)
def test_problem_files_load(name):
    p = load_problem(f"problems/{name}.toml")
    assert p.name == name and runner_for(p.kind).KIND == p.kind


def _load_error(tmp_path, name: str, old: str, new: str) -> ProblemFileError:
    """The error of loading the shipped problem ``name`` with ``old`` replaced by ``new``."""
    text = open(f"problems/{name}.toml").read()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new))
    with pytest.raises(ProblemFileError) as err:
        load_problem(bad)
    return err.value


def test_bad_gait_setting_names_the_key(tmp_path):
    err = _load_error(tmp_path, "gait_max_speed", "tau_max = 1.0", "tau_max = -1.0")
    assert err.key == "gait.tau_max"


def test_bad_stability_margin_names_the_key(tmp_path):
    err = _load_error(tmp_path, "gait_max_speed", "intervals = 32",
                      "intervals = 32\nstability_margin = 1.0")  # fmt: skip
    assert err.key == "gait.stability_margin"
    assert "[0.0, 1.0)" in str(err)  # the range, not an unknown key


def test_gait_runner_quick(tmp_path):
    p = load_problem("problems/gait_max_speed.toml")
    out = runner_for(p.kind).run(p, tmp_path, quick=True, progress=False)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["gain"] > 0.5 and s["status"] == "stable"
    assert s["replayed_mean_speed"] == pytest.approx(s["mean_speed"], rel=1e-6)
    assert out.figures["gait"].stat().st_size > 1000


def test_turn_settings_are_checked(tmp_path):
    err = _load_error(tmp_path, "turn_optimal", "samples_per_period = 16",
                      "samples_per_period = 2")  # fmt: skip
    assert err.key == "turn_optimal.samples_per_period"
