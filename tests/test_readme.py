"""The README's code runs as written (nothing injected), and its numbers hold."""

import re
from pathlib import Path

import numpy as np
import pytest
from doc_blocks import blocks, run_python

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks():
    return [b for b in blocks(README) if b.language == "python"]


def test_readme_tour_runs():
    namespace = run_python(README, limit=1)
    assert abs(namespace["traj"].period_averages().mean_u_x[-1] - 0.2545) / 0.2545 < 1e-3
    assert namespace["orbit"].is_stable
    grid = namespace["grid"]
    assert bool(grid.converged.all()) and grid.sizes["A"] * grid.sizes["Omega"] == 10_000
    assert namespace["surrogate"].status == "optimal"
    # the real-time MPC's turn ends at 90 degrees and 0.2; its C was written
    pa = namespace["rti_turn"].period_averages()
    assert abs(np.degrees(pa.mean_heading[-1]) - 90.0) < 0.05
    assert abs(pa.mean_speed[-1] - 0.2) < 0.002
    assert (namespace["c_code"].folder / "swimopt_rti.c").is_file()


def test_readme_python_blocks_are_all_run_but_the_marked_one():
    python = _python_blocks()
    assert len(python) == 5  # the tour, beyond the paper, sweeps (2), adding a kind
    not_run = [b for b in python if b.not_run]
    assert len(not_run) == 1 and "scheduler" in not_run[0].not_run
    assert 'Client("tcp://' in not_run[0].code  # the one that needs a scheduler


def test_readme_opens_with_the_two_setup_commands_then_the_docs_command():
    text = README.read_text()
    bash = re.findall(r"```bash\n(.*?)```", text, re.S)
    assert "swimopt reproduce" in bash[0]
    assert "pytest" in bash[1]
    assert "pip install -e '.[docs]'" in bash[2] and "sphinx-build -W -n" in bash[2]
    # .ci/run reads and runs exactly these three blocks
    assert "README.md" in (README.parent / ".ci" / "run").read_text()


@pytest.mark.slow
def test_readme_beyond_the_paper_and_sweep_blocks_run(tmp_path, monkeypatch):
    """The second and third blocks run as written after the first, and their claims hold
    (the third in a fresh folder holding the checkout's problems/)."""
    (tmp_path / "problems").symlink_to(README.parent / "problems")
    monkeypatch.chdir(tmp_path)
    namespace = run_python(README, limit=3)
    gait = namespace["gait"]
    assert gait.gain > 0.5  # the square wave beats the cosine of the same peak torque
    assert namespace["front"].is_monotone()
    assert namespace["batch"].mean_speed.shape[0] == 100
    # the real-time MPC + EKF on the slow-corner sleigh: "within 0.1%" of the target speed
    assert abs(namespace["rti_mc"].metrics["mpc"]["speed_error"][0]) < 1e-3
    assert namespace["result"].stats["n_ok"] == 9
    assert (tmp_path / "runs" / "fs" / "sweep.nc").exists()
