"""The foundation's studies run end to end in their quick form (slow)."""

import importlib.util
from pathlib import Path

import pytest

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load(name):
    spec = importlib.util.spec_from_file_location(name, STUDIES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_hb_error_study(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = load("hb_error_vs_amplitude").main(quick=True)
    rows = out["results"]["1.0"]
    # the one-term error grows with the amplitude and is small for weak forcing
    assert rows[0]["speed_error"] < 1e-4 < rows[-1]["speed_error"]
    assert (tmp_path / "runs/hb_error_vs_amplitude/report.md").is_file()


@pytest.mark.slow
def test_speed_tracking_range_study(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = load("speed_tracking_range").main(quick=True)
    tracked = [r for r in out["rows"] if "tracking_error" in r]
    assert tracked and all(r["tracking_error"] < 5e-3 for r in tracked)


@pytest.mark.slow
def test_bifurcations_study(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = load("bifurcations").main(quick=True)
    kinds = [(r["branch"], r["kind"]) for r in out["special_points"]]
    assert kinds.count(("slip_W1", "BP")) == 2 and kinds.count(("slip_W2", "BP")) == 2
    assert all(r["relative_difference"] < 1e-6 for r in out["special_points"])  # AUTO-07p
    for t in out["turning"]:  # the continuation's turning gait is the simulated one
        assert abs(t["turning_rate_simulated"] - t["turning_rate_continuation"]) < 1e-8
        assert abs(t["radius_simulated"] / t["radius_continuation"] - 1) < 1e-6
    assert [sp["kind"] for sp in out["imperfect"]["special_points"]] == ["LP"]
    assert (tmp_path / "runs/bifurcations/report.md").is_file()


# -- issue 20, item 6: the studies write through the app's writers (swimopt.app.io,
# swimopt.app.plotting): no JSON writer and no matplotlib backend of their own
FORBIDDEN = ("json.dump", "matplotlib.use", ".savefig(")


def _own_writers(text: str) -> list[str]:
    """The forbidden calls in ``text`` (``json.dump`` also matches ``json.dumps``)."""
    return [f for f in FORBIDDEN if f in text]


def test_the_studies_write_through_the_app_writers():
    sample = 'import json\njson.dumps(x)\nmatplotlib.use("Agg")\nfig.savefig("a.png")\n'
    assert _own_writers(sample) == list(FORBIDDEN)  # the check sees each of them
    assert _own_writers("write_json(path, x)\nsave_figure(fig, path)\n") == []
    scripts = sorted(STUDIES.glob("*.py"))
    assert len(scripts) >= 13
    offenders = {p.name: found for p in scripts if (found := _own_writers(p.read_text()))}
    assert not offenders, f"use swimopt.app.io / swimopt.app.plotting: {offenders}"


def test_a_study_output_folder_is_made_and_a_quick_run_has_its_own(tmp_path):
    from swimopt.app.io import study_output
    from swimopt.errors import InvalidParameterError

    full = study_output("demo", root=tmp_path)
    quick = study_output("demo", quick=True, root=tmp_path)
    assert full == tmp_path / "demo" and full.is_dir()
    assert quick == tmp_path / "demo_quick" and quick.is_dir()
    with pytest.raises(InvalidParameterError, match="name"):
        study_output("../elsewhere", root=tmp_path)


def test_a_cache_record_keeps_its_non_finite_numbers():
    import json
    import math

    from swimopt.app.io import json_line

    line = json_line({"a": math.nan, "b": [1.5, math.inf]})
    assert "\n" not in line
    back = json.loads(line)
    assert math.isnan(back["a"]) and back["b"] == [1.5, math.inf]
