"""The app layer's promises: paths stay in the output folder, unreadable problem files are a
clear error, the CLI's exit codes and one-line errors, atomic files, strict JSON, --resume
that rewrites what is missing, and file names that match what is written."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest
from problem_texts import GOOD

import swimopt as so
from swimopt import InvalidParameterError, ProblemFileError
from swimopt import _io as app_io
from swimopt.app.cli import MAX_ERROR_LINE, main
from swimopt.app.problems import load_problem

ROOT = Path(__file__).resolve().parents[1]


def _write(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- paths
@pytest.mark.parametrize("name", ["../../x", "/tmp/abs", "a/b", "..", ".hidden", "x" * 101, ""])
def test_problem_name_must_stay_in_runs(tmp_path, name):
    path = _write(tmp_path, GOOD.replace('name = "t"', f"name = {json.dumps(name)}"))
    with pytest.raises(ProblemFileError) as err:
        load_problem(path)
    assert err.value.key == "name"


@pytest.mark.parametrize(("key", "value"), [("figure", '"../x"'), ("panels", '["a", "/b"]')])
def test_file_name_settings_stay_in_the_folder(tmp_path, key, value):
    path = _write(tmp_path, GOOD.replace("periods = 20", f"periods = 20\n{key} = {value}"))
    with pytest.raises(ProblemFileError) as err:
        load_problem(path)
    assert err.value.key == f"limit_cycle.{key}"


def test_result_saves_stay_in_their_folder(tmp_path):
    lc = so.harmonic_balance(so.SleighParams(m=1, b=1, c=0.5, I=1), so.CosineTorque(A=1, Omega=1))
    for name in ("../../x", "/tmp/x", "a/b"):
        with pytest.raises(InvalidParameterError, match="name"):
            lc.save(tmp_path / "d", name)
    traj = so.simulate(so.SleighParams(m=1, b=1, c=0.5, I=1), so.CosineTorque(A=1, Omega=1), 2.0)
    with pytest.raises(InvalidParameterError, match="name"):
        traj.save(tmp_path / "d", "../../x")
    assert not (tmp_path.parent / "x.json").exists()
    lc.save(tmp_path / "d", "ok")
    assert (tmp_path / "d" / "ok.json").is_file()


# --------------------------------------------------------------------------- reading
def test_binary_problem_file_is_a_clear_error(tmp_path):
    path = tmp_path / "bin.toml"
    path.write_bytes(b'name = "x"\n\xff\xfe\x00\x81garbage')
    with pytest.raises(ProblemFileError, match="not UTF-8") as err:
        load_problem(path)
    assert str(path) in str(err.value)


def test_list_survives_a_binary_problem_file(tmp_path, capsys):
    (tmp_path / "bin.toml").write_bytes(bytes(range(256)))
    _write(tmp_path, GOOD, "good.toml")
    assert main(["list", "--dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "not loadable" in out and "limit_cycle" in out


# --------------------------------------------------------------------------- exit codes
def test_out_onto_an_existing_file_is_a_user_error(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    code = main(["run", str(_write(tmp_path, GOOD)), "--out", str(target), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert "\n" not in err and len(err) < 300 and "--out" in err and str(target) in err


def test_user_error_is_one_short_line_naming_file_and_key(tmp_path, capsys):
    huge = "[" + ", ".join(["1.0"] * 50_000) + "]"
    path = _write(tmp_path, GOOD.replace("periods = 20", f"periods = 20\npanels = {huge}"))
    assert main(["run", str(path), "--no-progress", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and len(err) <= MAX_ERROR_LINE
    assert str(path) in err and "limit_cycle.panels" in err


def test_internal_error_exits_1_with_a_pointer(tmp_path, capsys, monkeypatch):
    import swimopt.app.cli as cli

    def boom(args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(cli, "_cmd_list", boom)
    assert main(["list"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert "internal error" in lines[0] and "a bug" in lines[0]
    assert "report" in lines[1]
    log = Path(re.search(r"(\S+swimopt-crash-\S+\.log)", lines[1]).group(1))
    assert "RuntimeError: a bug" in log.read_text()
    log.unlink()


# --------------------------------------------------------------------------- files
def test_atomic_write_keeps_the_old_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "f.txt"
    app_io.write_text(target, "old")

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(app_io.os, "replace", fail)
    with pytest.raises(OSError):
        app_io.write_text(target, "new")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["f.txt"]  # no temporary file left behind


def test_json_is_strict_with_a_note_for_non_finite_numbers(tmp_path):
    path = app_io.write_json(
        tmp_path / "s.json",
        {"a": math.nan, "b": [1.0, math.inf], "c": np.float64(2.5), "d": {"e": -math.inf}},
    )

    def reject(constant):
        raise AssertionError(f"non-strict JSON constant {constant}")

    data = json.loads(path.read_text(), parse_constant=reject)
    assert data["a"] is None and data["b"] == [1.0, None] and data["c"] == 2.5
    assert data[app_io.NON_FINITE_KEY] == {"a": "nan", "b[1]": "inf", "d.e": "-inf"}


def test_resume_rewrites_missing_artifacts(tmp_path, capsys):
    path = _write(tmp_path, GOOD)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    record = json.loads((out / "result.json").read_text())
    # the CLI names exactly the files that are there
    for name in record["artifacts"]:
        assert (out / name).is_file() and name in printed
    assert "summary.json" in record["artifacts"] and "report.md" in record["artifacts"]
    stamp = (out / "result.json").stat().st_mtime_ns
    # a deleted report is rewritten from the record, without running again
    (out / "report.md").unlink()
    assert main(["run", str(path), "--out", str(out), "--no-progress", "--resume"]) == 0
    assert (out / "report.md").is_file()
    assert (out / "result.json").stat().st_mtime_ns == stamp
    # deleted data make the problem run again
    (out / "trajectory.csv").unlink()
    assert main(["run", str(path), "--out", str(out), "--no-progress", "--resume"]) == 0
    assert (out / "trajectory.csv").is_file()
    assert (out / "result.json").stat().st_mtime_ns > stamp


def test_readme_names_the_summary_files_the_runners_write():
    readme = (ROOT / "README.md").read_text()
    runners = ROOT / "swimopt" / "app" / "runners"
    names = set()
    for f in runners.glob("*.py"):
        names |= set(re.findall(r'write_json\(out_dir / "([\w.]+)"', f.read_text()))
    assert {"summary.json", "summary_foil.json", "summary_pipeline.json"} <= names
    for name in names:
        assert name in readme


def test_atomic_writes_get_the_permissions_of_an_ordinary_write(tmp_path):
    """The temporary file of an atomic write is private (mkstemp); the written file is not."""
    ordinary = tmp_path / "ordinary.txt"
    ordinary.write_text("x")
    atomic = app_io.write_text(tmp_path / "atomic.txt", "x")
    assert (atomic.stat().st_mode & 0o777) == (ordinary.stat().st_mode & 0o777)


def test_library_saves_write_strict_json(tmp_path):
    """A result's own .save writes strict JSON too: an infinite margin becomes null, noted."""
    import math
    from dataclasses import replace

    from swimopt.controllers.design import integral_gain
    from swimopt.periodic.tracking import amplitude_for_speed
    from swimopt.sleigh import SleighParams

    lc = amplitude_for_speed(SleighParams(m=1.0, b=1.0, c=0.5, I=1.0), 0.2, Omega=1.0)
    design = replace(integral_gain(lc, samples_per_period=8), gain_margin=math.inf)
    design.save(tmp_path)

    def reject(name):
        raise ValueError(f"non-strict JSON constant {name}")

    data = json.loads((tmp_path / "integral_gain.json").read_text(), parse_constant=reject)
    assert data["gain_margin"] is None
    assert data[app_io.NON_FINITE_KEY] == {"gain_margin": "inf"}


def test_atomic_path_replaces_only_on_success(tmp_path):
    """A writer that takes a file name (np.savetxt here) writes through a temporary file: an
    exception leaves the old file and no temporary behind; success replaces it whole."""
    import numpy as np
    import pytest

    target = tmp_path / "data.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError), app_io.atomic_path(target) as tmp:
        np.savetxt(tmp, np.ones((2, 2)), delimiter=",")
        raise RuntimeError("killed mid-run")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.csv"]
    with app_io.atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".csv"
        np.savetxt(tmp, np.ones((2, 2)), delimiter=",")
    np.testing.assert_array_equal(np.loadtxt(target, delimiter=","), np.ones((2, 2)))
    assert (target.stat().st_mode & 0o777) == app_io.FILE_MODE
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.csv"]
