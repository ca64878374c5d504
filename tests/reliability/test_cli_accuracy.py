"""Issue 11: the command line reports an accuracy warning in the run's summary and its
exit code (3), and a huge Omega in a problem file is one line and exit 2."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest
from problem_texts import sleigh_tables

from swimopt.app.accuracy import capture_accuracy_warnings
from swimopt.app.cli import EXIT_ACCURACY, MAX_ERROR_LINE, main
from swimopt.errors import AccuracyWarning

ROOT = Path(__file__).resolve().parents[2]

SLOW_FORCING = f"""
name = "slow"
kind = "limit_cycle"
description = "the one-term balance at Omega = 0.01 (its accuracy estimate is above 0.05)"
{sleigh_tables(omega="OMEGA")}
[limit_cycle]
periods = 10
harmonics = 1
"""


def _run(tmp_path, omega: str, *extra):
    path = tmp_path / "p.toml"
    path.write_text(SLOW_FORCING.replace("OMEGA", omega))
    return main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress", *extra])


def test_an_accuracy_warning_is_in_the_summary_and_the_exit_code(tmp_path, capsys):
    assert _run(tmp_path, "0.01") == EXIT_ACCURACY == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all(line.startswith("swimopt: accuracy warning: slow:") for line in err)
    assert all(len(line) <= MAX_ERROR_LINE for line in err)
    record = json.loads((tmp_path / "out" / "result.json").read_text())
    warned = record["summary"]["accuracy_warnings"]
    assert any("harmonic balance (K=1)" in w and "above tolerance 0.05" in w for w in warned)
    assert "Accuracy warnings" in (tmp_path / "out" / "report.md").read_text()
    # a resumed run reports it again (it is in the record, not only on the first screen)
    assert _run(tmp_path, "0.01", "--resume") == EXIT_ACCURACY


def test_an_accurate_run_exits_0_without_accuracy_warnings(tmp_path, capsys):
    assert _run(tmp_path, "1.0") == 0
    assert "accuracy warning" not in capsys.readouterr().err
    record = json.loads((tmp_path / "out" / "result.json").read_text())
    assert "accuracy_warnings" not in record["summary"]


def test_capture_passes_other_warnings_through():
    with pytest.warns(RuntimeWarning, match="other"):
        with capture_accuracy_warnings() as kept:
            warnings.warn("bad fit", AccuracyWarning, stacklevel=1)
            warnings.warn("bad fit", AccuracyWarning, stacklevel=1)  # kept once
            warnings.warn("other", RuntimeWarning, stacklevel=1)
    assert kept == ["bad fit"]


def test_identify_paper_example_with_a_huge_Omega_is_one_line_exit_2(tmp_path, capsys):
    text = (ROOT / "problems" / "identify_paper_example.toml").read_text()
    path = tmp_path / "ipe.toml"
    path.write_text(text.replace("Omega = 6.283185307179586", "Omega = 1e300"))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-progress", "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and len(err[0]) <= MAX_ERROR_LINE, err
    assert "Omega" in err[0] and "MAX_OMEGA" in err[0]
    assert not (out / "result.json").exists()  # no JSON with NaN or Infinity in it


def test_a_huge_periods_names_the_files_key(tmp_path, capsys):
    text = SLOW_FORCING.replace("OMEGA", "1.0").replace("periods = 10", "periods = 1000000000000")
    path = tmp_path / "p.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "key 'limit_cycle.periods'" in err and "150000" in err and "\n" not in err
