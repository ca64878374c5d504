"""The Fig. 11 study (studies/fig11_wake_velocity.py) in its quick form: it runs, writes its
table, and shows its finding on short runs too (slow: about 30 s of free-swimmer runs)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

STUDY = Path(__file__).resolve().parents[2] / "studies" / "fig11_wake_velocity.py"


@pytest.mark.slow
def test_fig11_study_quick(tmp_path):
    spec = importlib.util.spec_from_file_location("fig11_wake_velocity", STUDY)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main(quick=True, out_dir=tmp_path)
    assert "| default |" in (tmp_path / "table.md").read_text()
    rows = {r["case"]: r for r in json.loads((tmp_path / "results.json").read_text())["rows"]}
    d = rows["default"]
    assert result["quick"] and len(rows) == 3
    # the replay of the recorded motion reproduces the free swimmer's wake velocity at the TE
    assert d["replay_mismatch"] < 0.1
    # the finding: the free vortices' velocity at the TE is a fraction of the TE velocity, a
    # smaller core raises it, and the vortex shed at the step (the wake panel) makes up most of
    # the rest
    assert d["ratio_fluid_over_body"] < 0.4
    assert rows["core 2% chord"]["ratio_fluid_over_body"] > d["ratio_fluid_over_body"]
    assert d["replay_point_with_new_ratio"] > 0.6
