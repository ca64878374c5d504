"""swimopt._io.jsonable_items, the one filter of a result's stats for its JSON (it was
five private copies), and the results whose to_dict use it."""

from __future__ import annotations

import json
import math

import numpy as np

import swimopt as so
from swimopt._io import jsonable_items


def test_keeps_what_json_writes_and_drops_the_rest():
    loop: list = []
    loop.append(loop)  # a circular reference: json.dumps raises ValueError
    stats = {"n": 3, "status": "ok", "nan": math.nan, "nested": {"a": [1, 2.5]},
             "array": np.zeros(2), "fn": len, "loop": loop, "none": None}  # fmt: skip
    kept = jsonable_items(stats)
    assert list(kept) == ["n", "status", "nan", "nested", "none"]
    assert kept["nested"] == {"a": [1, 2.5]} and math.isnan(kept["nan"])
    assert jsonable_items({}) == {}


def test_a_limit_cycle_writes_its_stats_without_solver_objects():
    """A solver object put into a result's stats is left out of its JSON, the rest kept."""
    lc = so.harmonic_balance(so.SleighParams(m=1, b=1, c=0.5, I=1), so.CosineTorque(A=1, Omega=1))
    lc.stats["solver_object"] = object()
    d = lc.to_dict()
    json.dumps(d)  # the whole dict writes
    assert "solver_object" not in d["stats"]
    assert d["stats"]["iterations"] == lc.stats["iterations"] and d["stats"]["status"]
