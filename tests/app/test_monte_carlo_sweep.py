"""The Monte Carlo of the turn on the sweep machinery: chunks of sleighs as Dask tasks on a
LocalCluster, joined from the store, against the same draw run in one process by
:func:`~swimopt.controllers.robustness.turn_robustness` (no chunks, no Dask)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from problem_texts import sleigh_tables

from swimopt.app.problems import load_problem
from swimopt.app.sweeps import run_sweep, sweep_output, sweep_spec
from swimopt.controllers import HeadingSchedule
from swimopt.controllers.robustness import turn_robustness
from swimopt.sleigh import SleighParams, Slip

BASE = f"""
name = "mc_chunks"
kind = "monte_carlo_turn"
description = "a small Monte Carlo in chunks"
{sleigh_tables(slip=True, amplitude=False)}
[monte_carlo_turn]
headings = [[0.0, 0.0], [40.0, 90.0]]
t_final = 100.0
n = 5
n_mpc = 3
chunk_size = 2
mpc_samples_per_period = 8
mpc_horizon_periods = 2
"""


@pytest.mark.slow  # three MPC runs twice (~1 min on a quiet machine)
def test_monte_carlo_chunks_on_dask_equal_the_serial_run(tmp_path):
    base = tmp_path / "mc.toml"
    base.write_text(BASE)
    spec = sweep_spec(load_problem(base), {"monte_carlo_turn.chunk": [0, 1, 2]}, name="mc")
    result = run_sweep(spec, tmp_path / "store", n_workers=2, progress=False)
    assert result.stats["n_ok"] == 3, result.dataset["error"].values
    out = sweep_output(result, tmp_path / "store")

    reference = turn_robustness(
        SleighParams(m=1.0, b=1.0, c=0.5, I=1.0), 0.2, Omega=1.0,
        headings=HeadingSchedule.from_degrees([(0.0, 0.0), (40.0, 90.0)]), t_final=100.0,
        slip=Slip(A_y=0.03, B_y=0.03), n=5, n_mpc=3,
        mpc_options={"samples_per_period": 8, "horizon_periods": 2},
    )  # fmt: skip
    from swimopt.app.runners.monte_carlo_turn import result_from_sweep

    joined, coverage = result_from_sweep(result.dataset, spec.base.sleigh)
    assert coverage["sleighs"] == 5 and coverage["contiguous"]
    np.testing.assert_array_equal(joined.samples, reference.samples)
    for ctrl in ("integral", "mpc"):
        for name, values in reference.metrics[ctrl].items():
            assert joined.metrics[ctrl][name].shape == values.shape
            np.testing.assert_allclose(joined.metrics[ctrl][name], values, rtol=1e-8,
                                       atol=1e-10, err_msg=f"{ctrl} {name}")  # fmt: skip
    assert "5 of 5 sleighs in 3 chunks" in out.markdown
    assert "| mpc | 3 | heading_error_deg |" in out.markdown
    assert "The MPC ran on the first 3 of the 5 sleighs" in out.markdown
    assert (tmp_path / "store" / "monte_carlo.png").is_file()
    assert math.isfinite(joined.summary()["mpc"]["heading_error_deg"]["p50"])

    # resumed: nothing recomputed
    again = run_sweep(spec, tmp_path / "store", n_workers=1, resume=True, progress=False)
    assert again.stats["computed"] == 0 and again.stats["reused"] == 3
