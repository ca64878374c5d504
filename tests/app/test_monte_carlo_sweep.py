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
schedule = [[0.0, 0.0], [40.0, 90.0]]
t_final = 100.0
n = 5
n_mpc = 3
chunk_size = 2
mpc_options = {{ samples_per_period = 8, horizon_periods = 2 }}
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


@pytest.mark.slow  # a LocalCluster and 2 RTI runs (with the integral law on 50: 146 s at load 11)
def test_the_shipped_rti_sweep_quick_writes_its_report(tmp_path):
    """problems/monte_carlo_turn_rti_sweep.toml --quick on Dask: the kind's report hook
    joins the chunks into the RTI's distributions and its table against issue 21's targets
    (the lead's full run fills docs/results/realtime_mpc/ the same way)."""
    from swimopt.app.sweeps import load_sweep

    spec = load_sweep("problems/monte_carlo_turn_rti_sweep.toml", quick=True)
    result = run_sweep(spec, tmp_path / "store", n_workers=1, progress=False)
    assert result.stats["n_ok"] == 1, result.dataset["error"].values
    out = sweep_output(result, tmp_path / "store")
    assert "20 of 50 sleighs in 1 chunks" in out.markdown  # chunk 0 of the quick draw of 50
    assert "| integral |" not in out.markdown  # the MPC only
    assert "| mpc (RTI + EKF) | 2 | heading_error_deg |" in out.markdown
    assert "| worst abs final heading error |" in out.markdown
    assert (tmp_path / "store" / "monte_carlo.png").is_file()
    from swimopt.app.runners.monte_carlo_turn import result_from_sweep

    joined, _ = result_from_sweep(result.dataset, spec.base.sleigh)
    assert joined.settings["mpc"]["method"] == "rti"
    # the targets on the two sleighs (the turn's own references: 90 deg, v_ref)
    assert np.max(np.abs(joined.metrics["mpc"]["heading_error_deg"])) <= 0.05
    assert np.max(np.abs(joined.metrics["mpc"]["speed_error"])) <= 0.01
    assert joined.stats["mpc_peak_abs_tau"] <= 5.0 * joined.settings["mpc"]["A"]
