"""The README's API tour runs as written, and its numbers hold."""

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_tour_runs():
    text = README.read_text()
    block = re.search(r"## A tour of the API\s+```python\n(.*?)```", text, re.S).group(1)
    namespace = {"A_values": np.linspace(0.1, 5, 20), "Omega_values": np.linspace(0.2, 5, 20)}
    exec(compile(block, "README.md", "exec"), namespace)
    assert abs(namespace["traj"].period_averages().mean_u_x[-1] - 0.2545) / 0.2545 < 1e-3
    assert namespace["orbit"].is_stable
    assert bool(namespace["grid"].converged.all())
    assert namespace["surrogate"].status == "optimal"
    # the real-time MPC's turn ends at 90 degrees and 0.2; its C was written
    pa = namespace["rti_turn"].period_averages()
    assert abs(np.degrees(pa.mean_heading[-1]) - 90.0) < 0.05
    assert abs(pa.mean_speed[-1] - 0.2) < 0.002
    assert (namespace["c_code"].folder / "swimopt_rti.c").is_file()


def test_readme_opens_with_the_two_setup_commands():
    text = README.read_text()
    blocks = re.findall(r"```bash\n(.*?)```", text, re.S)
    assert "swimopt reproduce" in blocks[0]
    assert "pytest" in blocks[1]
    # .ci/run reads and runs exactly these two blocks
    assert "README.md" in (README.parent / ".ci" / "run").read_text()


@pytest.mark.slow
def test_readme_beyond_the_paper_tour_runs():
    """The second tour block runs as written after the first, and its claims hold."""
    text = README.read_text()
    first = re.search(r"## A tour of the API\s+```python\n(.*?)```", text, re.S).group(1)
    second = re.search(r"Beyond the paper:.*?```python\n(.*?)```", text, re.S).group(1)
    namespace = {"A_values": np.linspace(0.1, 5, 5), "Omega_values": np.linspace(0.2, 5, 5)}
    exec(compile(first, "README.md", "exec"), namespace)
    exec(compile(second, "README.md", "exec"), namespace)
    gait = namespace["gait"]
    assert gait.gain > 0.5  # the square wave beats the cosine of the same peak torque
    assert namespace["front"].is_monotone()
    assert namespace["batch"].mean_speed.shape[0] == 100
